//! A recording's timeline: each track's magnitude over time as its minimum and maximum per
//! pixel column (every spike and every still stretch stays visible however long the
//! recording), with spans shaded over all tracks: the still poses, the poses a user gave,
//! the stretches kept out and why.
//!
//! Written as SVG directly rather than through plotters, because each span carries what a
//! page needs to find it: an `id` to link to, its times as `data-start-s`/`data-end-s`, its
//! kind as a class, and a `<title>` a browser shows on hover.

use std::fmt::Write as _;

use crate::PlotError;

/// The minimum and maximum of a signal in each of `columns` equal stretches of time.
///
/// ```
/// use imu_plot::Envelope;
/// let e = Envelope::of((0..100).map(|i| (i as f64 * 0.1, (i % 10) as f64)), 0.0, 10.0, 5);
/// assert_eq!(e.min, vec![0.0; 5]);
/// assert_eq!(e.max, vec![9.0; 5]);
/// ```
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Envelope {
    /// Where the first column starts, s.
    pub t0_s: f64,
    /// Where the last column ends, s.
    pub t1_s: f64,
    /// The smallest value in each column (NaN where the column holds no sample).
    pub min: Vec<f64>,
    /// The largest.
    pub max: Vec<f64>,
}

impl Envelope {
    /// The envelope of `(t_s, value)` points over `[t0_s, t1_s]` in `columns` columns, in one
    /// pass and constant memory per column (points outside the range and non-finite values
    /// are left out).
    pub fn of(
        points: impl IntoIterator<Item = (f64, f64)>,
        t0_s: f64,
        t1_s: f64,
        columns: usize,
    ) -> Self {
        let columns = columns.max(1);
        let mut min = vec![f64::NAN; columns];
        let mut max = vec![f64::NAN; columns];
        let width = (t1_s - t0_s) / columns as f64;
        if width > 0.0 && width.is_finite() {
            for (t, v) in points {
                if !(v.is_finite() && t >= t0_s && t <= t1_s) {
                    continue;
                }
                let k = (((t - t0_s) / width) as usize).min(columns - 1);
                // `f64::min` and `max` skip NaN: a column's first value replaces it.
                min[k] = min[k].min(v);
                max[k] = max[k].max(v);
            }
        }
        Self {
            t0_s,
            t1_s,
            min,
            max,
        }
    }
}

/// One panel of the timeline.
#[derive(Clone, Copy, Debug)]
pub struct Track<'a> {
    /// What it shows (`|a|`).
    pub label: &'a str,
    /// The unit of its values.
    pub unit: &'a str,
    /// The values.
    pub envelope: &'a Envelope,
}

/// What a shaded span is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum SpanKind {
    /// A still pose the fits used.
    Pose,
    /// A pose the user gave (drawn as a dashed outline, its label inside at the top: the
    /// part of it the fits used is a [`SpanKind::Pose`]).
    GivenPose,
    /// A still stretch the detector found where the poses were given (a strip along the
    /// top, so the given and the detected stand side by side).
    Detected,
    /// A still pose a fit left out.
    LeftOut,
    /// A stretch kept out of the calibration (its reason in the label).
    Excluded,
}

impl SpanKind {
    /// The span's class in the SVG.
    pub fn class(self) -> &'static str {
        match self {
            Self::Pose => "pose",
            Self::GivenPose => "given-pose",
            Self::Detected => "detected",
            Self::LeftOut => "left-out",
            Self::Excluded => "excluded",
        }
    }

    fn style(self) -> (&'static str, f64) {
        match self {
            Self::Pose => ("#2b8a3e", 0.22),
            Self::GivenPose => ("#1864ab", 0.0),
            Self::Detected => ("#5f3dc4", 0.55),
            Self::LeftOut => ("#868e96", 0.25),
            Self::Excluded => ("#e03131", 0.28),
        }
    }
}

/// A shaded stretch of the timeline.
#[derive(Clone, Copy, Debug)]
pub struct Span<'a> {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// What it is.
    pub kind: SpanKind,
    /// The short label drawn at its top (a pose's number, an exclusion's reason).
    pub label: &'a str,
    /// The longer text shown on hover.
    pub title: &'a str,
    /// Its element id, for links into the figure.
    pub id: Option<&'a str>,
}

/// The escaped text of an XML text node or attribute.
pub(crate) fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// About `n` round tick values covering `[lo, hi]` (steps of 1, 2 or 5 times a power of
/// ten).
fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) {
        return vec![lo];
    }
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn tick_text(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

const WIDTH: f64 = 1000.0;
const LEFT: f64 = 70.0;
const RIGHT: f64 = 15.0;
const TOP: f64 = 42.0;
const PANEL: f64 = 150.0;
const GAP: f64 = 18.0;
const BOTTOM: f64 = 40.0;

/// The timeline as an SVG document: one panel per track, the spans shaded over all of them,
/// time since `origin_s` in seconds (minutes for a recording over 20 minutes) along the
/// bottom. The envelopes and the spans share one clock (a log's own, perhaps Unix time).
///
/// ```
/// use imu_plot::{timeline, Envelope, Span, SpanKind, Track};
/// let e = Envelope::of((0..1000).map(|i| (i as f64 * 0.01, 9.8 + (i % 7) as f64 * 0.01)), 0.0, 10.0, 200);
/// let svg = timeline("recording", 0.0, &[Track { label: "|a|", unit: "m/s^2", envelope: &e }], &[
///     Span { start_s: 1.0, end_s: 4.0, kind: SpanKind::Pose, label: "1", title: "pose 1", id: Some("pose-1") },
/// ]).unwrap();
/// assert!(svg.contains(r#"id="pose-1""#) && svg.contains(r#"data-start-s="1""#));
/// ```
pub fn timeline(
    title: &str,
    origin_s: f64,
    tracks: &[Track<'_>],
    spans: &[Span<'_>],
) -> Result<String, PlotError> {
    let first = tracks
        .first()
        .ok_or_else(|| PlotError("a timeline needs a track".into()))?;
    let (t0, t1) = (first.envelope.t0_s, first.envelope.t1_s);
    if !(t1 > t0 && t0.is_finite() && t1.is_finite()) {
        return Err(PlotError("a timeline needs a time range".into()));
    }
    let minutes = t1 - t0 > 1200.0;
    let height = TOP + tracks.len() as f64 * (PANEL + GAP) - GAP + BOTTOM;
    let plot_w = WIDTH - LEFT - RIGHT;
    let x = |t: f64| LEFT + (t - t0) / (t1 - t0) * plot_w;
    let mut s = String::new();
    let w = &mut s;
    let fmt_err = |e: std::fmt::Error| PlotError(e.to_string());
    write!(
        w,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {WIDTH} {height}" width="100%" role="img" aria-label="{}" font-family="sans-serif" font-size="12">"#,
        xml_escape(title)
    )
    .map_err(fmt_err)?;
    write!(
        w,
        r#"<rect x="0" y="0" width="{WIDTH}" height="{height}" fill="white"/>"#
    )
    .map_err(fmt_err)?;
    write!(
        w,
        r#"<text x="{}" y="20" font-size="15" text-anchor="middle">{}</text>"#,
        WIDTH / 2.0,
        xml_escape(title)
    )
    .map_err(fmt_err)?;
    let bottom = TOP + tracks.len() as f64 * (PANEL + GAP) - GAP;
    // The spans, behind the curves, over every panel.
    for sp in spans {
        let (a, b) = (sp.start_s.max(t0), sp.end_s.min(t1));
        if a.is_nan() || b.is_nan() || b <= a {
            continue;
        }
        let (colour, opacity) = sp.kind.style();
        let id = sp
            .id
            .map(|i| format!(r#" id="{}""#, xml_escape(i)))
            .unwrap_or_default();
        // The shape of each kind: poses, left-out poses and excluded stretches shade every
        // panel; a given pose is an outline; a detected stretch a strip along the top.
        let (y0, h, extra) = match sp.kind {
            SpanKind::GivenPose => (
                TOP,
                bottom - TOP,
                format!(r#" stroke="{colour}" stroke-width="1.2" stroke-dasharray="4 3""#),
            ),
            SpanKind::Detected => (TOP, 6.0, String::new()),
            _ => (TOP, bottom - TOP, String::new()),
        };
        write!(
            w,
            r#"<g class="span {}"{id} data-start-s="{}" data-end-s="{}"><title>{}</title><rect x="{:.2}" y="{y0}" width="{:.2}" height="{h:.2}" fill="{colour}" fill-opacity="{opacity}"{extra}/>"#,
            sp.kind.class(),
            sp.start_s,
            sp.end_s,
            xml_escape(sp.title),
            x(a),
            (x(b) - x(a)).max(0.5),
        )
        .map_err(fmt_err)?;
        // A label wider than its span would run into its neighbours': the title says it.
        let fits = (x(b) - x(a)).max(10.0) >= 6.5 * sp.label.chars().count() as f64;
        let label = if fits { sp.label } else { "" };
        let label_y = match sp.kind {
            SpanKind::Excluded => bottom - 4.0,
            SpanKind::GivenPose => TOP + 18.0,
            _ => TOP - 4.0,
        };
        write!(
            w,
            r#"<text x="{:.2}" y="{label_y}" text-anchor="middle" font-size="10" fill="{colour}">{}</text></g>"#,
            (x(a) + x(b)) / 2.0,
            xml_escape(label)
        )
        .map_err(fmt_err)?;
    }
    for (k, tr) in tracks.iter().enumerate() {
        let top = TOP + k as f64 * (PANEL + GAP);
        let e = tr.envelope;
        let finite = || {
            e.min
                .iter()
                .chain(&e.max)
                .copied()
                .filter(|v| v.is_finite())
        };
        let lo = finite().fold(f64::INFINITY, f64::min);
        let hi = finite().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo < hi {
            let pad = (hi - lo) * 0.05;
            (lo - pad, hi + pad)
        } else if lo.is_finite() {
            (lo - 1.0, lo + 1.0)
        } else {
            (0.0, 1.0)
        };
        let y = |v: f64| top + PANEL - (v - lo) / (hi - lo) * PANEL;
        write!(
            w,
            r##"<g class="track"><rect x="{LEFT}" y="{top}" width="{plot_w}" height="{PANEL}" fill="none" stroke="#adb5bd"/>"##
        )
        .map_err(fmt_err)?;
        for v in ticks(lo, hi, 4) {
            write!(
                w,
                r##"<line x1="{}" x2="{LEFT}" y1="{:.2}" y2="{:.2}" stroke="#495057"/><text x="{}" y="{:.2}" text-anchor="end" dominant-baseline="middle">{}</text>"##,
                LEFT - 4.0,
                y(v),
                y(v),
                LEFT - 6.0,
                y(v),
                tick_text(v)
            )
            .map_err(fmt_err)?;
        }
        write!(
            w,
            r#"<text transform="translate(14 {:.2}) rotate(-90)" text-anchor="middle">{} ({})</text>"#,
            top + PANEL / 2.0,
            xml_escape(tr.label),
            xml_escape(tr.unit)
        )
        .map_err(fmt_err)?;
        // Each run of columns with samples as one band: the maxima left to right, the
        // minima back (a still stretch is a thin band, motion a wide one).
        let n = e.min.len();
        let col_x = |i: usize| LEFT + (i as f64 + 0.5) / n as f64 * plot_w;
        let mut i = 0;
        while i < n {
            if !e.min[i].is_finite() {
                i += 1;
                continue;
            }
            let start = i;
            while i < n && e.min[i].is_finite() {
                i += 1;
            }
            let mut d = String::new();
            for j in start..i {
                let _ = write!(
                    d,
                    "{}{:.2},{:.2}",
                    if j == start { "M" } else { "L" },
                    col_x(j),
                    y(e.max[j])
                );
            }
            for j in (start..i).rev() {
                // At least a hairline, so that a perfectly still stretch still shows.
                let _ = write!(
                    d,
                    "L{:.2},{:.2}",
                    col_x(j),
                    y(e.min[j]).max(y(e.max[j]) + 0.6)
                );
            }
            write!(
                w,
                r##"<path d="{d}Z" fill="#343a40" stroke="#343a40" stroke-width="0.6"/>"##
            )
            .map_err(fmt_err)?;
        }
        w.push_str("</g>");
    }
    let (scale, unit) = if minutes { (60.0, "min") } else { (1.0, "s") };
    for v in ticks((t0 - origin_s) / scale, (t1 - origin_s) / scale, 10) {
        let xv = x(v * scale + origin_s);
        write!(
            w,
            r##"<line x1="{xv:.2}" x2="{xv:.2}" y1="{bottom}" y2="{}" stroke="#495057"/><text x="{xv:.2}" y="{}" text-anchor="middle">{}</text>"##,
            bottom + 4.0,
            bottom + 16.0,
            tick_text(v)
        )
        .map_err(fmt_err)?;
    }
    write!(
        w,
        r#"<text x="{}" y="{}" text-anchor="middle">time ({unit})</text></svg>"#,
        LEFT + plot_w / 2.0,
        bottom + 33.0
    )
    .map_err(fmt_err)?;
    Ok(s)
}

#[cfg(test)]
#[allow(clippy::float_cmp, reason = "an envelope keeps input values exactly")]
mod tests {
    use super::*;

    /// A spike one sample wide survives in its column: the envelope keeps extremes, where
    /// decimation would drop them.
    #[test]
    fn a_one_sample_spike_stays_in_its_column() {
        let pts = (0..1_000_000).map(|i| {
            let t = i as f64 * 1e-3;
            (t, if i == 654_321 { 50.0 } else { 9.8 })
        });
        let e = Envelope::of(pts, 0.0, 1000.0, 800);
        let col = (654.321 / 1000.0 * 800.0) as usize;
        assert_eq!(e.max[col], 50.0);
        assert_eq!(e.max.iter().filter(|m| **m == 50.0).count(), 1);
        assert!(e.min.iter().all(|m| *m == 9.8));
    }

    /// A column without samples (a gap) is NaN, and the band breaks there.
    #[test]
    fn a_gap_breaks_the_band() {
        let pts = (0..100)
            .filter(|i| !(40..60).contains(i))
            .map(|i| (i as f64, 1.0 + (i % 3) as f64));
        let e = Envelope::of(pts, 0.0, 100.0, 10);
        assert!(e.min[4].is_nan() && e.max[5].is_nan());
        let svg = timeline(
            "t",
            0.0,
            &[Track {
                label: "x",
                unit: "u",
                envelope: &e,
            }],
            &[],
        )
        .unwrap();
        assert_eq!(svg.matches("<path").count(), 2);
        roxmltree::Document::parse(&svg).unwrap();
    }

    /// Every span is one group with its times and kind, its label escaped, and the document
    /// is well-formed XML.
    #[test]
    fn spans_carry_their_times() {
        let e = Envelope::of((0..10).map(|i| (i as f64, i as f64)), 0.0, 10.0, 10);
        let spans = [
            Span {
                start_s: 1.25,
                end_s: 3.5,
                kind: SpanKind::Pose,
                label: "1",
                title: "pose <1> & \"face\"",
                id: Some("pose-1"),
            },
            Span {
                start_s: 6.0,
                end_s: 7.0,
                kind: SpanKind::Excluded,
                label: "gap",
                title: "gap",
                id: None,
            },
        ];
        let svg = timeline(
            "t",
            0.0,
            &[Track {
                label: "|a|",
                unit: "m/s^2",
                envelope: &e,
            }],
            &spans,
        )
        .unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let groups: Vec<_> = doc
            .descendants()
            .filter(|n| n.attribute("class").is_some_and(|c| c.starts_with("span ")))
            .collect();
        assert_eq!(groups.len(), 2);
        assert_eq!(groups[0].attribute("data-start-s"), Some("1.25"));
        assert_eq!(groups[0].attribute("data-end-s"), Some("3.5"));
        assert_eq!(groups[0].attribute("id"), Some("pose-1"));
        assert_eq!(groups[1].attribute("class"), Some("span excluded"));
        let title = groups[0]
            .children()
            .find(|n| n.has_tag_name("title"))
            .unwrap();
        assert_eq!(title.text(), Some("pose <1> & \"face\""));
    }

    #[test]
    fn ticks_are_round() {
        let near = |a: Vec<f64>, b: &[f64]| {
            assert_eq!(a.len(), b.len(), "{a:?}");
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() < 1e-12, "{a:?}");
            }
        };
        near(ticks(0.0, 10.0, 5), &[0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        near(ticks(9.7, 9.9, 4), &[9.7, 9.75, 9.8, 9.85, 9.9]);
        assert_eq!(tick_text(9.700000000000001), "9.7");
    }
}
