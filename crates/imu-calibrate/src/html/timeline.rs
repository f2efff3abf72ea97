//! The recording's timeline: each sensor's magnitude as min/max per pixel column, the
//! poses of the report shaded and numbered, the stretches kept out marked with their
//! reasons.

use imu_model::{InputUnit, SensorKind};

use crate::plot::{Envelope, Span, SpanKind, Track, timeline};
use imu_io_oars::Log;

use crate::{CalibrateError, CalibrationReport, GivenPoses};

/// Pixel columns of the timeline: every feature a column wide or more stays visible.
const COLUMNS: usize = 900;

/// A pose's element id on the page (`pose-3`), for links from the tables.
pub(crate) fn pose_id(index: usize) -> String {
    format!("pose-{}", index + 1)
}

/// The face SPS matched each pose to, by the pose's label (empty where none did).
pub(crate) fn faces(report: &CalibrationReport) -> Vec<String> {
    report
        .poses
        .iter()
        .map(|p| {
            report
                .fits
                .iter()
                .filter_map(|f| f.estimate.as_ref())
                .flat_map(|e| &e.faces)
                .find(|f| f.pose == p.label)
                .map(|f| f.face.clone())
                .unwrap_or_default()
        })
        .collect()
}

/// The fits (`sps/md`) that left each pose out.
pub(crate) fn left_out_by(report: &CalibrationReport) -> Vec<Vec<String>> {
    report
        .poses
        .iter()
        .map(|p| {
            report
                .fits
                .iter()
                .filter(|f| {
                    f.estimate
                        .as_ref()
                        .is_some_and(|e| e.poses_left_out.contains(&p.label))
                })
                .map(|f| format!("{}/{}", f.method, f.input))
                .collect()
        })
        .collect()
}

/// A pose on the timeline: its span (s, on the recording's clock) and what hovering it says.
pub(crate) struct PoseMark {
    pub start_s: f64,
    pub end_s: f64,
    pub title: String,
    /// Whether the preferred fit left it out (drawn grey).
    pub left_out: bool,
}

/// A stretch kept out: its span and reason.
pub(crate) struct ExclusionMark<'a> {
    pub start_s: f64,
    pub end_s: f64,
    pub reason: &'a str,
    pub stream: Option<&'a str>,
}

/// A calibration's poses as marks: each with its label, face and the fits that left it out.
pub(crate) fn report_poses(report: &CalibrationReport) -> Vec<PoseMark> {
    let faces = faces(report);
    let left = left_out_by(report);
    let best_left_out: &[String] = report
        .best()
        .and_then(|f| f.estimate.as_ref())
        .map_or(&[], |e| &e.poses_left_out);
    report
        .poses
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let mut title = format!(
                "pose {}: {}, {:.1} s, {} samples",
                i + 1,
                p.label,
                p.end_s - p.start_s,
                p.samples
            );
            if !faces[i].is_empty() {
                title += &format!(", face {}", faces[i]);
            }
            if !left[i].is_empty() {
                title += &format!(
                    "; left out by {} (it matches no face of the six-position test)",
                    left[i].join(", ")
                );
            }
            PoseMark {
                start_s: p.start_s,
                end_s: p.end_s,
                title,
                left_out: best_left_out.contains(&p.label),
            }
        })
        .collect()
}

/// A calibration's excluded stretches as marks.
pub(crate) fn report_exclusions(report: &CalibrationReport) -> Vec<ExclusionMark<'_>> {
    report
        .exclusions
        .iter()
        .map(|e| ExclusionMark {
            start_s: e.start_s,
            end_s: e.end_s,
            reason: &e.reason,
            stream: e.stream.as_deref(),
        })
        .collect()
}

/// The timeline of a recording as SVG: both sensors' magnitudes, the poses numbered from 1
/// (ids `pose-1`, ...), the excluded stretches, and the poses the user gave with what the
/// detector found beside them.
pub(crate) fn svg(
    name: &str,
    log: &Log,
    units: [InputUnit; 2],
    poses: &[PoseMark],
    exclusions: &[ExclusionMark<'_>],
    given: Option<&GivenPoses>,
) -> Result<String, CalibrateError> {
    let streams: Vec<(SensorKind, &imu_io_oars::Stream)> =
        [SensorKind::Accelerometer, SensorKind::Gyroscope]
            .into_iter()
            .filter_map(|k| log.stream_for(k).map(|s| (k, s)))
            .filter(|(_, s)| !s.timestamps_ns.is_empty())
            .collect();
    let span_ns = streams
        .iter()
        .filter_map(|(_, s)| Some((*s.timestamps_ns.first()?, *s.timestamps_ns.last()?)))
        .fold(None, |acc: Option<(i64, i64)>, (a, b)| {
            Some(acc.map_or((a, b), |(x, y)| (x.min(a), y.max(b))))
        })
        .ok_or_else(|| CalibrateError::InvalidInput("the recording has no samples".into()))?;
    let (t0, t1) = (span_ns.0 as f64 * 1e-9, span_ns.1 as f64 * 1e-9);
    let envelopes: Vec<(SensorKind, Envelope)> = streams
        .iter()
        .map(|(k, s)| {
            let points = s
                .timestamps_ns
                .iter()
                .zip(&s.samples)
                .map(|(t, v)| (*t as f64 * 1e-9, v.norm()));
            (*k, Envelope::of(points, t0, t1.max(t0 + 1e-9), COLUMNS))
        })
        .collect();
    let units: Vec<String> = envelopes
        .iter()
        .map(|(k, _)| match crate::units::of_sensor(units, *k) {
            InputUnit::Counts => "counts".to_string(),
            _ => k.si_unit().to_string(),
        })
        .collect();
    let tracks: Vec<Track<'_>> = envelopes
        .iter()
        .zip(&units)
        .map(|((k, e), u)| Track {
            label: match k {
                SensorKind::Accelerometer => "|a|",
                SensorKind::Gyroscope => "|w|",
            },
            unit: u,
            envelope: e,
        })
        .collect();
    let labels: Vec<(String, String)> = (0..poses.len())
        .map(|i| ((i + 1).to_string(), pose_id(i)))
        .collect();
    let excl_text: Vec<String> = exclusions
        .iter()
        .map(|e| {
            format!(
                "excluded: {}{}, {:.1} s",
                e.reason,
                e.stream.map(|s| format!(" ({s})")).unwrap_or_default(),
                e.end_s - e.start_s
            )
        })
        .collect();
    let mut spans: Vec<Span<'_>> = poses
        .iter()
        .zip(&labels)
        .map(|(p, (label, id))| Span {
            start_s: p.start_s,
            end_s: p.end_s,
            kind: if p.left_out {
                SpanKind::LeftOut
            } else {
                SpanKind::Pose
            },
            label,
            title: &p.title,
            id: Some(id),
        })
        .collect();
    spans.extend(exclusions.iter().zip(&excl_text).map(|(e, title)| Span {
        start_s: e.start_s,
        end_s: e.end_s,
        kind: SpanKind::Excluded,
        label: e.reason,
        title,
        id: None,
    }));
    let ns = |t: i64| t as f64 * 1e-9;
    let given_text: Vec<String> = given
        .map(|g| {
            g.spans
                .iter()
                .map(|p| {
                    format!(
                        "given pose `{}` ({}): {:.1} s, still in {:.0} % of it",
                        p.label,
                        g.source,
                        ns(p.end_ns - p.start_ns),
                        p.still_fraction * 100.0
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    if let Some(g) = given {
        spans.extend(g.spans.iter().zip(&given_text).map(|(p, title)| Span {
            start_s: ns(p.start_ns),
            end_s: ns(p.end_ns),
            kind: SpanKind::GivenPose,
            label: &p.label,
            title,
            id: None,
        }));
        spans.extend(g.detected_ns.iter().map(|(a, b)| Span {
            start_s: ns(*a),
            end_s: ns(*b),
            kind: SpanKind::Detected,
            label: "",
            title: "still, as the detector found",
            id: None,
        }));
    }
    let origin = crate::recording::time_origin_ns(log) as f64 * 1e-9;
    Ok(timeline(
        &format!("{name}: the recording"),
        origin,
        &tracks,
        &spans,
    )?)
}
