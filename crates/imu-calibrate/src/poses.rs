//! The still poses a user gives instead of the detector's: a pose file (CSV, JSON, imucal's
//! section list) or a label column of the log itself.

use std::path::Path;

use imu_io_oars::Stream;

use crate::CalibrateError;

/// The poses of imucal's section list, in any of the layouts pandas writes it: label ->
/// `[start, end]`, label -> `{start, end}`, or `{"start": {label: ..}, "end": {label: ..}}`.
fn imucal_section_list(v: &serde_json::Value) -> Option<Vec<(String, f64, f64, SpanUnit)>> {
    let obj = v.as_object()?;
    let unit = SpanUnit::SamplesEndExclusive;
    if let (Some(starts), Some(ends)) = (
        obj.get("start").and_then(|s| s.as_object()),
        obj.get("end").and_then(|e| e.as_object()),
    ) {
        return starts
            .iter()
            .map(|(label, s)| Some((label.clone(), s.as_f64()?, ends.get(label)?.as_f64()?, unit)))
            .collect();
    }
    obj.iter()
        .map(|(label, span)| {
            let (s, e) = match span {
                serde_json::Value::Array(a) if a.len() == 2 => (a[0].as_f64()?, a[1].as_f64()?),
                serde_json::Value::Object(o) => {
                    (o.get("start")?.as_f64()?, o.get("end")?.as_f64()?)
                }
                _ => return None,
            };
            Some((label.clone(), s, e, unit))
        })
        .collect()
}

/// How a pose file gives its spans.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SpanUnit {
    /// Seconds from the time origin, both ends in the pose.
    Seconds,
    /// Accelerometer sample indices, the end the first sample after the pose (half-open, as
    /// Python's ranges, numpy's slices and imucal's session lists).
    SamplesEndExclusive,
    /// Accelerometer sample indices, the end the pose's last sample.
    SamplesEndInclusive,
}

/// The words for a sample end that does not say whether it is in the pose.
const AMBIGUOUS_END: &str = "`end_sample` does not say whether that sample is in the pose: name it `end_sample_exclusive` (the first sample after the pose, as Python's ranges, numpy's slices and imucal's session lists) or `end_sample_inclusive` (the pose's last sample)";

/// Reads a file of named still poses (`-`: standard input): a CSV (`label,start_s,end_s`, times in seconds from
/// `origin_ns` as `inspect` prints them, both ends in the pose; or indices of the
/// accelerometer's samples, `label,start_sample,end_sample_exclusive` (half-open, as Python
/// and imucal) or `label,start_sample,end_sample_inclusive`; a bare `end_sample` is refused
/// as ambiguous) or JSON (`[{"label": ..., "start_s": ..., "end_s": ...}]`, or the same
/// sample keys), or imucal's section list (`{"x_p": [start, end], ...}` as pandas writes
/// it, half-open sample ranges). Returns the spans in ns on the accelerometer's clock,
/// both ends included.
pub fn read_pose_file(
    file: &Path,
    accel: &Stream,
    origin_ns: i64,
) -> Result<Vec<PoseSpan>, CalibrateError> {
    let text = if file.as_os_str() == "-" {
        // Standard input, as the text readers take it.
        let mut t = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin().lock(), &mut t)
            .map_err(|e| CalibrateError::file(file, format!("cannot be read ({e})")))?;
        t
    } else {
        std::fs::read_to_string(file)
            .map_err(|e| CalibrateError::file(file, format!("cannot be read ({e})")))?
    };
    let bad = |what: String| CalibrateError::file(file, what);
    let mut rows: Vec<(String, f64, f64, SpanUnit)> = Vec::new();
    if text.trim_start().starts_with('{') {
        // imucal's section list (a pandas frame of `start`, `end` by label, as JSON): half-open
        // sample ranges, as imucal slices them (`data.iloc[start:end]`).
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(format!("not JSON ({e})")))?;
        crate::strict_json::check_unique_keys(&text)
            .map_err(|e| bad(format!("not a pose list: {e}")))?;
        rows = imucal_section_list(&v).ok_or_else(|| {
            bad("a JSON object that is no imucal section list (label -> [start, end], or pandas' {\"start\": {label: ..}, \"end\": {label: ..}})".into())
        })?;
    } else if text.trim_start().starts_with('[') {
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(format!("not JSON ({e})")))?;
        crate::strict_json::check_unique_keys(&text)
            .map_err(|e| bad(format!("not a pose list: {e}")))?;
        for (i, p) in v.as_array().into_iter().flatten().enumerate() {
            let label = p["label"]
                .as_str()
                .map(str::to_string)
                .ok_or_else(|| bad(format!("pose {}: no `label`", i + 1)))?;
            let (s, e, unit) = match (
                p.get("start_s"),
                p.get("end_s"),
                p.get("start_sample"),
                p.get("end_sample_exclusive"),
                p.get("end_sample_inclusive"),
            ) {
                (Some(s), Some(e), ..) => (s.as_f64(), e.as_f64(), SpanUnit::Seconds),
                (_, _, Some(s), Some(e), None) => {
                    (s.as_f64(), e.as_f64(), SpanUnit::SamplesEndExclusive)
                }
                (_, _, Some(s), None, Some(e)) => {
                    (s.as_f64(), e.as_f64(), SpanUnit::SamplesEndInclusive)
                }
                _ if p.get("end_sample").is_some() => {
                    return Err(bad(format!("pose `{label}`: {AMBIGUOUS_END}")));
                }
                _ => {
                    return Err(bad(format!(
                        "pose `{label}`: give start_s and end_s, or start_sample and end_sample_exclusive (or end_sample_inclusive)"
                    )));
                }
            };
            let (Some(s), Some(e)) = (s, e) else {
                return Err(bad(format!(
                    "pose `{label}`: the start and end must be numbers"
                )));
            };
            rows.push((label, s, e, unit));
        }
    } else {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .flexible(true)
            .from_reader(text.as_bytes());
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| bad(format!("not CSV ({e})")))?
            .iter()
            .map(|h| h.to_ascii_lowercase())
            .collect();
        if header.iter().all(String::is_empty) {
            return Err(bad("empty".into()));
        }
        let col = |names: &[&str]| header.iter().position(|h| names.contains(&h.as_str()));
        let label_c = col(&["label", "name", "pose"])
            .ok_or_else(|| bad("the header has no `label` column".into()))?;
        let (sc, ec, unit) = match (
            col(&["start_s", "start", "t0"]),
            col(&["end_s", "end", "t1"]),
        ) {
            (Some(s), Some(e)) => (s, e, SpanUnit::Seconds),
            _ => match (
                col(&["start_sample"]),
                col(&["end_sample_exclusive"]),
                col(&["end_sample_inclusive"]),
            ) {
                (Some(s), Some(e), None) => (s, e, SpanUnit::SamplesEndExclusive),
                (Some(s), None, Some(e)) => (s, e, SpanUnit::SamplesEndInclusive),
                _ if col(&["end_sample"]).is_some() => return Err(bad(AMBIGUOUS_END.into())),
                _ => {
                    return Err(bad(
                        "the header needs start_s,end_s or start_sample,end_sample_exclusive (or end_sample_inclusive)".into(),
                    ));
                }
            },
        };
        let mut lines = imu_io_oars::CsvLines::default();
        for record in reader.records() {
            let record = record.map_err(|e| bad(format!("not CSV ({e})")))?;
            if record.iter().all(str::is_empty) {
                continue;
            }
            let row = lines.line(&text, record.position().map_or(0, |p| p.byte() as usize));
            let line = record.iter().collect::<Vec<_>>().join(",");
            let get = |c: usize| -> Result<f64, CalibrateError> {
                record
                    .get(c)
                    .and_then(|v| v.parse::<f64>().ok())
                    .ok_or_else(|| {
                        bad(format!(
                            "line {row}: `{line}`: not a number in column {}",
                            c + 1
                        ))
                    })
            };
            let label = record.get(label_c).unwrap_or_default().to_string();
            rows.push((label, get(sc)?, get(ec)?, unit));
        }
    }
    if rows.is_empty() {
        return Err(bad("no poses".into()));
    }
    rows.into_iter()
        .map(|(label, s, e, unit)| {
            let (a, b) = if unit != SpanUnit::Seconds {
                let idx = |x: f64| -> Result<i64, CalibrateError> {
                    let i = x as usize;
                    if x < 0.0 || x.fract() != 0.0 || i >= accel.len() {
                        return Err(bad(format!(
                            "pose `{label}`: sample {x} is not one of the accelerometer's 0..{}",
                            accel.len()
                        )));
                    }
                    Ok(accel.timestamps_ns[i])
                };
                // The pose's last sample.
                let last = match unit {
                    SpanUnit::SamplesEndExclusive if e >= 1.0 => e - 1.0,
                    SpanUnit::SamplesEndExclusive => {
                        return Err(bad(format!("pose `{label}`: it ends before it starts")));
                    }
                    _ => e,
                };
                (idx(s)?, idx(last)?)
            } else {
                // Within 30 years of the origin: nanoseconds from any origin fit an i64.
                let ns = |x: f64| {
                    (x.is_finite() && x.abs() <= 1e9)
                        .then(|| origin_ns.checked_add((x * 1e9).round() as i64))
                        .flatten()
                };
                let (Some(a), Some(b)) = (ns(s), ns(e)) else {
                    return Err(bad(format!(
                        "pose `{label}`: times must be finite seconds within 1e9 s (30 years) of the recording's start"
                    )));
                };
                (a, b)
            };
            if b <= a {
                return Err(bad(format!(
                    "pose `{label}`: it ends before it starts (or holds one sample)"
                )));
            }
            Ok((label, a, b))
        })
        .collect()
}

/// A named still pose given by the user: `(label, start, end)` in ns on the
/// accelerometer's clock.
pub type PoseSpan = (String, i64, i64);

/// The labels of imucal's rotation sections (its `FERRARIS_SECTIONS`): turns of the
/// device about one axis, recorded between the still faces.
const IMUCAL_ROTATIONS: [&str; 3] = ["x_rot", "y_rot", "z_rot"];

/// The spans that are not imucal's rotation sections, and the labels of those that are.
pub(crate) fn without_rotation_sections(spans: Vec<PoseSpan>) -> (Vec<PoseSpan>, Vec<String>) {
    let (turns, poses): (Vec<PoseSpan>, Vec<PoseSpan>) = spans
        .into_iter()
        .partition(|(label, ..)| IMUCAL_ROTATIONS.contains(&label.as_str()));
    (poses, turns.into_iter().map(|t| t.0).collect())
}

/// The poses a text log labels itself: each run of rows with one label in its column
/// `column` ([`imu_io_oars::label_column`]) is a pose, from the accelerometer reading of its
/// first row to that of its last. The rows are matched to the accelerometer's readings one
/// for one, so a log whose reading dropped rows (repeated or backward times, non-numbers)
/// is refused rather than matched wrongly.
pub fn pose_spans_from_column(
    path: &Path,
    column: &str,
    accel: &Stream,
) -> Result<Vec<PoseSpan>, CalibrateError> {
    let labels = imu_io_oars::label_column(path, column)?;
    if labels.rows != accel.len() {
        return Err(CalibrateError::file(
            path,
            format!(
                "its label column `{column}` labels {} rows, but the accelerometer holds {} readings (rows were dropped or the sensors are on rows of their own), so the labels cannot be matched to the readings: give the poses by time in a pose file",
                labels.rows,
                accel.len()
            ),
        ));
    }
    if labels.runs.is_empty() {
        return Err(CalibrateError::file(
            path,
            format!("its column `{column}` labels no row"),
        ));
    }
    Ok(labels
        .runs
        .into_iter()
        .map(|r| {
            (
                r.label,
                accel.timestamps_ns[r.start_row],
                accel.timestamps_ns[r.end_row - 1],
            )
        })
        .collect())
}
