//! The pages of `inspect` (what the reader and the detector found) and of `allan` (a still
//! recording's noise).

use maud::{PreEscaped, html};

use super::timeline::{self, ExclusionMark, PoseMark, pose_id};
use super::{Provenance, page, provenance};
use crate::inspect::Inspection;
use crate::report::Tool;
use crate::still::{KalibrFigures, StillNoise, StillRecording};
use crate::text::sig;
use crate::{CalibrateError, Recording, SensorKind};

impl Inspection {
    /// What reading and the detector found in `rec`, as one self-contained HTML page (see
    /// [the module](crate::html)): the streams, the timeline with every still segment and
    /// every excluded stretch, each segment's attitude, the findings, local gravity.
    ///
    /// ```
    /// use imu_calibrate::html::Provenance;
    /// use imu_calibrate::inspect::Inspection;
    /// use imu_calibrate::{Recording, SensorKind};
    /// # let (t, v) = imu_calibrate::doc_support::attitudes();
    /// let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
    /// let page = Inspection::of(&rec)?.html(&rec, &Provenance::default())?;
    /// assert!(page.contains(r#"id="segments""#));
    /// # Ok::<(), imu_calibrate::CalibrateError>(())
    /// ```
    pub fn html(&self, rec: &Recording, made: &Provenance) -> Result<String, CalibrateError> {
        let title = format!("imu-calib: inspection of {}", rec.name);
        let s = |ns: i64| ns as f64 * 1e-9;
        let gyro_only = self.segments_from == SensorKind::Gyroscope;
        let poses: Vec<PoseMark> = self
            .static_segments
            .iter()
            .enumerate()
            .map(|(i, g)| PoseMark {
                start_s: s(g.start_ns),
                end_s: s(g.end_ns),
                title: format!(
                    "segment {}: {}, {:.1} s, {} samples, gyroscope {}",
                    i + 1,
                    attitude_words(g.attitude),
                    s(g.end_ns) - s(g.start_ns),
                    self.samples_of(g),
                    if g.gyro_still { "still" } else { "moving" }
                ),
                left_out: false,
            })
            .collect();
        let exclusions: Vec<ExclusionMark<'_>> = self
            .excluded
            .iter()
            .map(|e| ExclusionMark {
                start_s: s(e.start_ns),
                end_s: s(e.end_ns),
                reason: &e.reason,
                stream: e.stream.as_deref(),
            })
            .collect();
        let timeline = timeline::svg(
            &rec.name,
            &rec.log,
            rec.input_units,
            &poses,
            &exclusions,
            rec.given_poses.as_ref(),
        )?;
        let g = &self.gravity;
        let body = html! {
            header {
                h1 { (title) }
                p.muted { "Read as " (self.format) "; " (self.static_segments.len()) " still segments "
                    (if gyro_only {
                        "of the gyroscope alone (no accelerometer: no attitudes)".to_string()
                    } else {
                        format!("in {} distinct attitudes", self.distinct_attitudes)
                    })
                    "; " (self.excluded.len()) " stretches kept out." }
            }
            section id="streams" {
                h2 { "Streams" }
                div.scroll { table {
                    thead { tr { th { "stream" } th { "samples" } th { "rate (Hz)" } th { "duration (s)" } th { "period IQR (ms)" } } }
                    tbody { @for st in &self.streams { tr {
                        td { (st.name) } td { (st.samples) } td { (st.rate_hz.map(|r| format!("{r:.3}")).unwrap_or_else(|| "one sample".into())) }
                        td { (format!("{:.1}", s(st.end_ns) - s(st.start_ns))) } td { (st.period_iqr_ns.map(|p| format!("{:.3}", p * 1e-6)).unwrap_or_default()) }
                    } } }
                } }
                @if !self.topics.is_empty() {
                    h3 { "Topics" }
                    div.scroll { table {
                        thead { tr { th { "topic" } th { "type" } th { "messages" } th { "rate (Hz)" } } }
                        tbody { @for t in &self.topics { tr {
                            td { (t.name) } td { (t.msgtype) } td { (t.messages) }
                            td { (t.rate_hz.map(|r| format!("{r:.3}")).unwrap_or_default()) }
                        } } }
                    } }
                }
            }
            section id="timeline" {
                h2 { "The recording" }
                p { "Each sensor's magnitude (the smallest and largest value in each pixel column). Shaded: the still segments the detector found, numbered; marked at the foot: the stretches kept out and why." }
                figure { (PreEscaped(timeline)) }
            }
            section id="segments" {
                h2 { "Still segments" }
                div.scroll { table {
                    thead { tr { th { "#" } th { "start (s)" } th { "duration (s)" } th { "samples" } th { "attitude" } th { "gyroscope" } th { "mean x" } th { "mean y" } th { "mean z" } } }
                    tbody { @for (i, g) in self.static_segments.iter().enumerate() { tr {
                        td { a href=(format!("#{}", pose_id(i))) { (i + 1) } }
                        td data-value=(s(g.start_ns)) { (format!("{:.2}", s(g.start_ns))) }
                        td { (format!("{:.1}", s(g.end_ns) - s(g.start_ns))) }
                        td { (self.samples_of(g)) }
                        td { (g.attitude.map_or("-".to_string(), |k| (k + 1).to_string())) }
                        td { (if g.gyro_still { "still" } else { "moving" }) }
                        @for m in g.mean { td { (sig(m)) } }
                    } } }
                } }
            }
            @if !self.findings.is_empty() || !self.warnings.is_empty() {
                section id="findings" {
                    h2 { "What reading found" }
                    ul.notes {
                        @for w in &self.warnings { li.warning { span.sev { "warning" } (w.message)
                            @if let Some(h) = &w.hint { " (" (super::hint_words(h)) ")" } } }
                        @for f in &self.findings { li { (f.to_string()) } }
                    }
                }
            }
            section id="gravity" {
                h2 { "Local gravity" }
                p { @match g.value { Some(v) => { (sig(v)) " m/s^2 (" (g.source) ")" }, None => { "none: " (g.source) } } }
            }
            (provenance(made, &Tool::this(), None))
        };
        Ok(page(&title, body))
    }
}

impl StillNoise {
    /// A still recording's noise as one self-contained HTML page (see [the
    /// module](crate::html)): the timeline, the Allan deviation of each axis with its fitted
    /// lines, the noise figures and Kalibr's; `rec` is the still recording they came from.
    pub fn html(&self, rec: &StillRecording, made: &Provenance) -> Result<String, CalibrateError> {
        let sensor = match self.sensor {
            imu_model::SensorKind::Accelerometer => "accelerometer",
            imu_model::SensorKind::Gyroscope => "gyroscope",
        };
        let title = format!("imu-calib: {sensor} noise of {}", rec.name);
        let timeline = timeline::svg(&rec.name, &rec.log, rec.units, &[], &[], None)?;
        let figure = self.figure()?;
        let u = &self.units;
        let (kn, kk) = KalibrFigures::keys(self.sensor);
        let body = html! {
            header {
                h1 { (title) }
                p.muted { (self.samples) " samples at " (format!("{:.3}", self.rate_hz)) " Hz ("
                    (format!("{:.1}", self.samples as f64 / self.rate_hz)) " s), overlapping Allan deviation." }
            }
            section id="timeline" {
                h2 { "The recording" }
                figure { (PreEscaped(timeline)) }
            }
            section id="allan" {
                h2 { "Allan deviation" }
                figure { (PreEscaped(figure.svg)) }
                div.scroll { table id="noise" {
                    thead { tr { th { "axis" } th { "white-noise density (" (u.white_noise_density) ")" }
                        th { "bias instability (" (u.bias_instability) ")" } th { "at tau (s)" } th { "rate random walk (" (u.rate_random_walk) ")" } } }
                    tbody { @for (name, a) in ["x", "y", "z"].iter().zip(self.axes()) { tr {
                        td { (name) }
                        td data-value=(a.white_noise_density) { (format!("{:.4e}", a.white_noise_density)) }
                        td data-value=(a.bias_instability) {
                            @if a.bias_instability_is_upper_bound { "< " }
                            (format!("{:.4e}", a.bias_instability))
                        }
                        td { (format!("{:.3}", a.bias_instability_tau)) }
                        td { @match a.rate_random_walk { Some(k) => (format!("{k:.4e}")), None => "not visible" } }
                    } } }
                } }
                h3 { "Kalibr" }
                p { @match (&self.kalibr, &self.kalibr_error) {
                    (Some(k), _) => {
                        code { (kn) } ": " (format!("{:.4e}", k.noise.white_noise_density)) ", "
                        code { (kk) } ": " (format!("{:.4e}", k.noise.random_walk))
                        @if k.noise.random_walk_is_bound { " (an upper bound at 95 % confidence: the curve shows none)" }
                        " (the worst axis)"
                    },
                    (None, e) => { "no figures: " (e.as_deref().unwrap_or("?")) },
                } }
                @if !self.warnings.is_empty() {
                    ul.notes { @for w in &self.warnings { li.warning { span.sev { "warning" } (w.message) } } }
                }
            }
            (provenance(made, &Tool::this(), None))
        };
        Ok(page(&title, body))
    }
}

/// A segment's attitude in a title, counted from 1 as the command line counts it.
fn attitude_words(attitude: Option<usize>) -> String {
    attitude.map_or("the gyroscope alone".into(), |k| {
        format!("attitude {}", k + 1)
    })
}
