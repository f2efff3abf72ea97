//! The calibration page: the timeline, the comparison table, the notes, each pose with its
//! residual and w-test, the figures and the provenance.

use imu_lsq::W_TEST_CRITICAL;
use imu_model::nalgebra::Vector3;
use maud::{Markup, PreEscaped, html};

use super::timeline::{self, pose_id};
use super::{Provenance, page, provenance};
use crate::text::{SUMMARY_ROWS, sig, unit_of};
use crate::{CalibrateError, Calibrated, CalibrationReport, Fit, Recording};

impl Calibrated {
    /// The calibration as one self-contained HTML page (see [the module](crate::html)):
    /// `rec` is the recording it was made from (its samples draw the timeline).
    pub fn html(&self, rec: &Recording, made: &Provenance) -> Result<String, CalibrateError> {
        let r = &self.report;
        let sensor = match r.sensor {
            imu_model::SensorKind::Accelerometer => "accelerometer",
            imu_model::SensorKind::Gyroscope => "gyroscope",
        };
        let title = format!("imu-calib: {sensor} calibration of {}", r.recording);
        let poses_marked = timeline::report_poses(r);
        let timeline = timeline::svg(
            &r.recording,
            &rec.log,
            rec.input_units,
            &poses_marked,
            &timeline::report_exclusions(r),
            rec.given_poses.as_ref(),
        )?;
        let figures = self.figures()?;
        let settings = serde_json::to_string_pretty(&r.settings).ok();
        let body = html! {
            header {
                h1 { (title) }
                p.muted { (summary(r)) }
            }
            section id="timeline" {
                h2 { "The recording" }
                p {
                    "Each sensor's magnitude over time (the smallest and largest value in each pixel column, so no spike is lost). "
                    "Shaded: the " (r.poses.len()) " still poses the fits used, numbered; "
                    @match r.exclusions.len() {
                        0 => "no stretch was kept out.",
                        1 => "marked at the foot: the one stretch kept out and why.",
                        n => { "marked at the foot: the " (n) " stretches kept out and why." },
                    }
                    " Hover a span for its details."
                }
                p.legend {
                    span { i style="background:#2b8a3e55" {} "pose" }
                    @if poses_marked.iter().any(|p| p.left_out) {
                        span { i style="background:#868e9666" {} "left out by the preferred fit" }
                    }
                    @if !r.exclusions.is_empty() {
                        span { i style="background:#e0313155" {} "excluded" }
                    }
                    @if rec.given_poses.is_some() {
                        span { i style="border:1.5px dashed #1864ab" {} "given pose" }
                        span { i style="background:#5f3dc48c" {} "still, as the detector found" }
                    }
                }
                figure { (PreEscaped(timeline)) }
                (segmentation(r))
                @if !r.exclusions.is_empty() {
                    details {
                        summary { "The stretches kept out" }
                        div.scroll { table id="exclusions" {
                            thead { tr { th { "reason" } th { "stream" } th { "start (s)" } th { "end (s)" } th { "duration (s)" } } }
                            tbody {
                                @for e in &r.exclusions {
                                    tr {
                                        td { (e.reason) } td { (e.stream.as_deref().unwrap_or("")) }
                                        td data-value=(e.start_s) { (format!("{:.2}", e.start_s)) }
                                        td data-value=(e.end_s) { (format!("{:.2}", e.end_s)) }
                                        td { (format!("{:.2}", e.end_s - e.start_s)) }
                                    }
                                }
                            }
                        } }
                    }
                }
            }
            section id="result" {
                h2 { "The result" }
                div.scroll { (comparison_table(r)) }
                (notes(r))
            }
            (poses(self))
            section id="figures" {
                h2 { "Figures" }
                @for f in figures.iter().filter(|f| f.file_name == "parameters.svg") {
                    figure { (PreEscaped(&f.svg)) }
                }
                @for fit in r.fits.iter().filter(|f| f.estimate.is_some()) {
                    @let tag = format!("{}_{}", fit.method, fit.input);
                    details {
                        summary { (fit.method) "/" (fit.input) ": residuals and correlations" }
                        div.grid {
                            @for f in figures.iter().filter(|f| f.file_name.ends_with(&format!("_{tag}.svg"))) {
                                figure { (PreEscaped(&f.svg)) }
                            }
                        }
                    }
                }
            }
            (provenance(made, &r.tool, settings.as_deref()))
        };
        Ok(page(&title, body))
    }
}

fn summary(r: &CalibrationReport) -> String {
    let reference = match r.reference_magnitude {
        Some(g) => format!("reference {} ({})", sig(g), r.reference_source),
        None => format!("reference: {}", r.reference_source),
    };
    let best = r
        .best()
        .map(|f| format!("; preferred fit {}/{}", f.method, f.input))
        .unwrap_or_default();
    format!(
        "{} model, readings in {}, {reference}; {} poses, {} fits{best}.",
        r.model,
        r.input_units,
        r.poses.len(),
        r.fits.len()
    )
}

fn segmentation(r: &CalibrationReport) -> Markup {
    let s = &r.segmentation;
    html! {
        p.muted {
            "Still spans found: " (s.still_spans) "; removed by excluded stretches: " (s.removed_by_exclusions)
            "; too short: " (s.removed_too_short) "; with the gyroscope moving: " (s.gyroscope_moving) "."
        }
    }
}

/// A number cell: the value as the text table prints it, the exact value in `data-value`.
fn cell(v: f64, std: Option<f64>) -> Markup {
    html! {
        td data-value=(v) data-std=[std] {
            (sig(v)) @if let Some(s) = std { " ± " (sig(s)) }
        }
    }
}

fn fit_tag(f: &Fit) -> String {
    format!("{}/{}", f.method, f.input)
}

/// The comparison table: every parameter with its std per fit, then the fits' figures.
fn comparison_table(r: &CalibrationReport) -> Markup {
    let mut names: Vec<&str> = r.model.param_names().to_vec();
    if r.fits.iter().any(|f| {
        f.estimate
            .as_ref()
            .is_some_and(|e| e.parameters.get("gxx").is_some())
    }) {
        names.extend(crate::G_SENSITIVITY_NAMES);
    }
    html! {
        table id="comparison" {
            thead {
                tr {
                    th { "parameter" } th { "unit" }
                    @for f in &r.fits { th data-fit=(fit_tag(f)) { (fit_tag(f)) } }
                }
            }
            tbody {
                @for name in &names {
                    tr data-param=(name) {
                        td { (name) } td { (unit_of(name, r.units)) }
                        @for f in &r.fits {
                            @match f.estimate.as_ref().and_then(|e| Some((e.parameters.get(name)?, e.std.get(name)?))) {
                                Some((p, s)) => (cell(p, Some(s))),
                                None => td { "—" },
                            }
                        }
                    }
                }
                @for (label, value, _) in SUMMARY_ROWS {
                    tr {
                        td { (label) } td {}
                        @for f in &r.fits {
                            td { (f.estimate.as_ref().and_then(value).unwrap_or_else(|| "—".into())) }
                        }
                    }
                }
            }
        }
    }
}

/// The notes with their severity: a fit that could not run is an error, a warning a
/// warning, a pose a fit left out information.
fn notes(r: &CalibrationReport) -> Markup {
    let notes = r.notes();
    let run_warnings = &r.warnings;
    html! {
        @if !notes.is_empty() || !run_warnings.is_empty() {
            h3 { "Notes" }
            ul.notes {
                @for w in run_warnings {
                    li.warning { span.sev { "warning" } (w.message)
                        @if let Some(h) = &w.hint { " (" (super::hint_words(h)) ")" } }
                }
                @for n in &notes {
                    @let severity = n.severity.name();
                    li class=(severity) {
                        span.sev { (severity) }
                        "(" (n.fits.join(", ")) ") " (n.message)
                        @if let Some(h) = &n.hint { " (" (super::hint_words(h)) ")" }
                    }
                }
            }
        }
    }
}

/// Each pose: its span, samples, face and tilt from it, its residual under the preferred
/// fit and its reliability figures, the failing w-tests highlighted and every pose linked to
/// its place on the timeline.
fn poses(run: &Calibrated) -> Markup {
    let r = &run.report;
    // The reliability figures come from the preferred fit, or else the first fit that has
    // them (MP or SPS on pose means).
    let with_reliability = r
        .best()
        .filter(|f| {
            f.estimate
                .as_ref()
                .is_some_and(|e| !e.reliability.is_empty())
        })
        .or_else(|| {
            r.fits.iter().find(|f| {
                f.estimate
                    .as_ref()
                    .is_some_and(|e| !e.reliability.is_empty())
            })
        });
    let best = r.best();
    let corrector = best
        .and_then(|f| f.sensor_calibration().ok())
        .and_then(|c| c.calibration.corrector().ok());
    let reference = r.reference_magnitude;
    let faces = timeline::faces(r);
    let left = timeline::left_out_by(r);
    html! {
        section id="poses" {
            h2 { "The poses" }
            p {
                "Residual: |corrected pose mean| − reference under "
                (best.map(fit_tag).unwrap_or_else(|| "no fit".into()))
                "; tilt (of the poses SPS matched to a face): the angle between the corrected mean and the nearest device axis. "
                @if let Some(f) = with_reliability {
                    "w-test, redundancy number and minimal detectable bias (MDB) of " (fit_tag(f))
                    "; a |w| above " (W_TEST_CRITICAL) " marks a pose that does not fit the others."
                }
            }
            div.scroll {
                table id="pose-table" {
                    thead { tr {
                        th { "#" } th { "pose" } th { "start (s)" } th { "duration (s)" } th { "samples" }
                        th { "face" } th { "tilt (deg)" } th { "residual" } th { "w" } th { "redundancy" } th { "MDB" } th { "left out by" }
                    } }
                    tbody {
                        @for (i, p) in r.poses.iter().enumerate() {
                            @let rel = with_reliability
                                .and_then(|f| f.estimate.as_ref())
                                .and_then(|e| e.reliability.iter().find(|x| x.pose == p.label));
                            @let fails = rel.is_some_and(|x| x.w.abs() > W_TEST_CRITICAL);
                            @let mean = run.poses.iter().find(|s| s.label == p.label).map(|s| {
                                s.samples.iter().sum::<Vector3<f64>>() / s.samples.len().max(1) as f64
                            });
                            @let corrected = mean.zip(corrector.as_ref()).map(|(m, c)| c.correct(&m));
                            tr class=[fails.then_some("fail")] data-pose=(p.label) {
                                td { a href=(format!("#{}", pose_id(i))) { (i + 1) } }
                                td { (p.label) }
                                td data-value=(p.start_s) { (format!("{:.2}", p.start_s)) }
                                td { (format!("{:.1}", p.end_s - p.start_s)) }
                                td { (p.samples) }
                                td { (faces[i]) }
                                td { (corrected.filter(|_| !faces[i].is_empty()).map(|c| format!("{:.2}", tilt_deg(&c))).unwrap_or_default()) }
                                td { (corrected.zip(reference).map(|(c, g)| sig(c.norm() - g)).unwrap_or_default()) }
                                td { (rel.map(|x| format!("{:.2}", x.w)).unwrap_or_default()) }
                                td { (rel.map(|x| format!("{:.3}", x.redundancy)).unwrap_or_default()) }
                                td { (rel.and_then(|x| x.mdb).map(sig).unwrap_or_default()) }
                                td { (left[i].join(", ")) }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The angle between a vector and the device axis nearest it, degrees.
fn tilt_deg(v: &Vector3<f64>) -> f64 {
    let n = v.norm();
    if n == 0.0 {
        return f64::NAN;
    }
    (v.abs().max() / n).clamp(-1.0, 1.0).acos().to_degrees()
}

#[cfg(test)]
#[allow(clippy::float_cmp, reason = "acos(1) is exactly 0")]
mod tests {
    use super::*;

    #[test]
    fn tilt_of_an_axis_is_zero_and_of_a_diagonal_is_its_angle() {
        assert_eq!(tilt_deg(&Vector3::new(0.0, 0.0, -9.8)), 0.0);
        let d = tilt_deg(&Vector3::new(1.0, 1.0, 0.0));
        assert!((d - 45.0).abs() < 1e-12);
        let corner = tilt_deg(&Vector3::new(1.0, 1.0, 1.0));
        assert!((corner - (1.0f64 / 3f64.sqrt()).acos().to_degrees()).abs() < 1e-12);
    }
}
