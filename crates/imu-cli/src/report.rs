//! Presenting results: the comparison table (the shape of the paper's tables 3 and 4) and
//! the stable JSON.

use anyhow::Result;
use imu_io_oars::Finding;
use imu_lsq::{CalibrationResult, InputKind, Method};
use imu_model::{ErrorModel, ReferenceSource, SensorKind, Units};
use serde::Serialize;
use serde::ser::SerializeMap;
use serde_json::Value;

/// What every result of one `calibrate` run shares.
pub struct Context {
    pub sensor: SensorKind,
    pub model: ErrorModel,
    pub units: Units,
    /// The unit the log's readings were declared or found in (before conversion to SI).
    pub input_unit: imu_model::InputUnit,
    pub reference: f64,
    pub source: ReferenceSource,
    pub warnings: Vec<String>,
}

/// One method on one input: a result, or why it could not run.
pub struct Outcome {
    pub method: Method,
    pub input: InputKind,
    pub result: std::result::Result<CalibrationResult, String>,
}

struct Named<'a>(Vec<(&'a str, f64)>);

impl Serialize for Named<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

#[derive(Serialize)]
struct Correlation<'a> {
    names: &'a [&'static str],
    matrix: Vec<Vec<f64>>,
}

#[derive(Serialize)]
struct CalibrationJson<'a> {
    sensor: SensorKind,
    method: &'static str,
    input: &'static str,
    model: ErrorModel,
    units: Units,
    input_units: imu_model::InputUnit,
    reference_magnitude: f64,
    reference_source: String,
    parameters: Named<'a>,
    std: Named<'a>,
    correlation: Correlation<'a>,
    sigma0: f64,
    redundancy: usize,
    iterations: usize,
    converged: bool,
    condition_number: f64,
    poses_used: usize,
    samples_used: usize,
    rmse_fit: f64,
    rmse_check: Option<f64>,
    variance_test: Option<Value>,
    robust: String,
    faces: Vec<(String, String)>,
    reliability: Vec<Value>,
    warnings: Vec<String>,
}

#[derive(Serialize)]
struct FailedJson<'a> {
    sensor: SensorKind,
    method: &'static str,
    input: &'static str,
    model: ErrorModel,
    error: &'a str,
}

/// The JSON of one outcome.
pub fn outcome_json(ctx: &Context, o: &Outcome) -> Result<Value> {
    Ok(match &o.result {
        Err(e) => serde_json::to_value(FailedJson {
            sensor: ctx.sensor,
            method: o.method.short_name(),
            input: o.input.short_name(),
            model: ctx.model,
            error: e,
        })?,
        Ok(r) => {
            let names = r.model.param_names();
            let mut warnings = ctx.warnings.clone();
            warnings.extend(r.warnings.iter().map(|w| w.to_string()));
            let n = names.len();
            serde_json::to_value(CalibrationJson {
                sensor: r.sensor,
                method: o.method.short_name(),
                input: o.input.short_name(),
                model: r.model,
                units: ctx.units,
                input_units: ctx.input_unit,
                reference_magnitude: r.reference_magnitude,
                reference_source: ctx.source.to_string(),
                parameters: Named(
                    names
                        .iter()
                        .copied()
                        .zip(r.params.iter().copied())
                        .collect(),
                ),
                std: Named(names.iter().copied().zip(r.std.iter().copied()).collect()),
                correlation: Correlation {
                    names,
                    matrix: (0..n)
                        .map(|i| (0..n).map(|j| r.correlation[(i, j)]).collect())
                        .collect(),
                },
                sigma0: r.sigma0,
                redundancy: r.redundancy,
                iterations: r.iterations,
                converged: r.converged,
                condition_number: r.condition_number,
                poses_used: r.poses_used,
                samples_used: r.samples_used,
                rmse_fit: r.rmse_fit,
                rmse_check: r.rmse_check,
                variance_test: r.variance_test.map(|t| serde_json::json!({"statistic": t.statistic, "dof": t.dof, "p_value": t.p_value, "p_value_lower": t.p_value_lower})),
                robust: r.robust.to_string(),
                faces: r
                    .faces
                    .iter()
                    .map(|(f, l)| (f.to_string(), l.clone()))
                    .collect(),
                reliability: r
                    .reliability
                    .iter()
                    .map(|p| {
                        serde_json::json!({"pose": p.label, "redundancy": p.redundancy, "w": p.w,
                        "mdb": p.mdb.is_finite().then_some(p.mdb)})
                    })
                    .collect(),
                warnings,
            })?
        }
    })
}

/// One object for one outcome, an array for several.
pub fn json(ctx: &Context, outcomes: &[Outcome]) -> Result<String> {
    let values = outcomes
        .iter()
        .map(|o| outcome_json(ctx, o))
        .collect::<Result<Vec<_>>>()?;
    Ok(if values.len() == 1 {
        serde_json::to_string_pretty(&values[0])?
    } else {
        serde_json::to_string_pretty(&values)?
    })
}

fn unit_of(name: &str, units: Units) -> String {
    if name.starts_with('b') {
        units.symbol().to_string()
    } else if name.starts_with('s') {
        if units == Units::Counts {
            "counts per SI unit".into()
        } else {
            "-".into()
        }
    } else if units == Units::Counts {
        "counts per SI unit".into()
    } else {
        "rad".into()
    }
}

fn sig(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-4..1e5).contains(&a) {
        format!("{v:.4e}")
    } else {
        format!("{v:.6}")
    }
}

/// The comparison table.
/// The comparison table; `notes` adds the warnings under it (not with `-q`).
pub fn table(ctx: &Context, outcomes: &[Outcome], notes_too: bool) -> String {
    let mut s = String::new();
    let what = match ctx.sensor {
        SensorKind::Accelerometer => "accelerometer",
        SensorKind::Gyroscope => "gyroscope",
    };
    let readings = match ctx.input_unit {
        imu_model::InputUnit::Counts => ", readings in raw counts".to_string(),
        u if u == imu_model::InputUnit::si(ctx.sensor) => String::new(),
        u => format!(", readings in {u} converted to {}", ctx.units),
    };
    let what = format!("{what}{readings}");
    if !ctx.reference.is_finite() {
        s += &format!(
            "{what}, {} model, from the rotations between still poses (reference: the calibrated accelerometer's gravity directions)\n\n",
            ctx.model
        );
    } else {
        s += &format!(
            "{what}, {} model, reference {} {} ({})\n\n",
            ctx.model,
            sig(ctx.reference),
            match ctx.sensor {
                SensorKind::Accelerometer => "m/s^2",
                SensorKind::Gyroscope => "rad/s",
            },
            ctx.source
        );
    }
    if let Some(r) = outcomes
        .iter()
        .filter_map(|o| o.result.as_ref().ok())
        .map(|r| r.robust)
        .find(|r| *r != imu_lsq::Robust::None)
    {
        s.insert_str(s.len() - 2, &format!("; robust weights: {r}"));
    }
    let w0 = 22;
    let w = 26;
    s += &format!("{:<w0$}", "parameter");
    for o in outcomes {
        s += &format!("{:>w$}", format!("{}/{}", o.method, o.input));
    }
    s += "\n";
    for (i, name) in ctx.model.param_names().iter().enumerate() {
        s += &format!("{:<w0$}", format!("{name} ({})", unit_of(name, ctx.units)));
        for o in outcomes {
            let cell = match &o.result {
                Ok(r) => format!("{} ± {}", sig(r.params[i]), sig(r.std[i])),
                Err(_) => "—".into(),
            };
            s += &format!("{cell:>w$}");
        }
        s += "\n";
    }
    type Row = (&'static str, fn(&CalibrationResult) -> String);
    let rows: [Row; 8] = [
        ("RMSE check", |r| {
            r.rmse_check
                .map(sig)
                .unwrap_or_else(|| "(no --check)".into())
        }),
        ("RMSE fit", |r| sig(r.rmse_fit)),
        ("sigma0", |r| sig(r.sigma0)),
        ("chi-square p (sigma0=1)", |r| {
            r.variance_test
                .map(|t| format!("{:.2e}", t.p_value))
                .unwrap_or_else(|| "(unit weights)".into())
        }),
        ("max |w-test| (crit. 3.29)", |r| {
            r.reliability
                .iter()
                .map(|p| p.w.abs())
                .fold(None, |m: Option<f64>, w| Some(m.map_or(w, |m| m.max(w))))
                .map(|w| format!("{w:.2}"))
                .unwrap_or_else(|| "-".into())
        }),
        ("redundancy", |r| r.redundancy.to_string()),
        ("poses / samples", |r| {
            format!("{} / {}", r.poses_used, r.samples_used)
        }),
        ("iterations", |r| r.iterations.to_string()),
    ];
    s += "\n";
    for (label, f) in rows {
        s += &format!("{label:<w0$}");
        for o in outcomes {
            let cell = match &o.result {
                Ok(r) => f(r),
                Err(_) => "—".into(),
            };
            s += &format!("{cell:>w$}");
        }
        s += "\n";
    }
    // Notes, each said once with the columns it concerns; the poses SPS and RLS leave out
    // (edges and corners) summarised.
    let mut notes: Vec<(String, Vec<String>)> = Vec::new();
    let mut add = |text: String, tag: String| match notes.iter_mut().find(|(t, _)| *t == text) {
        Some((_, tags)) => tags.push(tag),
        None => notes.push((text, vec![tag])),
    };
    for o in outcomes {
        let tag = format!("{}/{}", o.method, o.input);
        match &o.result {
            Err(e) => add(format!("could not run: {e}"), tag),
            Ok(r) => {
                let left: Vec<&str> = r
                    .warnings
                    .iter()
                    .filter_map(|w| match w {
                        imu_lsq::Warning::PoseLeftOut { label, .. } => Some(label.as_str()),
                        _ => None,
                    })
                    .collect();
                if !left.is_empty() {
                    add(
                        format!(
                            "{} poses match no table-2 face within 15 deg (edges, corners) and are left out: {}",
                            left.len(),
                            left.join(", ")
                        ),
                        tag.clone(),
                    );
                }
                for wn in r
                    .warnings
                    .iter()
                    .filter(|w| !matches!(w, imu_lsq::Warning::PoseLeftOut { .. }))
                {
                    add(wn.to_string(), tag.clone());
                }
            }
        }
    }
    if notes_too && !notes.is_empty() {
        s += "\n";
        for (text, tags) in notes {
            s += &format!("note ({}): {text}\n", tags.join(", "));
        }
    }
    s
}

/// One line for a finding.
pub fn finding_text(f: &Finding) -> String {
    match f {
        Finding::NonFiniteRows {
            stream,
            count,
            first_ns,
        } => {
            format!(
                "{stream}: {count} rows with NaN/inf/NULL values dropped (first at {first_ns} ns)"
            )
        }
        Finding::OutOfRangeRows {
            stream,
            count,
            first_ns,
            largest,
        } => {
            format!(
                "{stream}: {count} rows with values beyond any sensor's range (up to {largest:.3e}) dropped (first at {first_ns} ns)"
            )
        }
        Finding::DuplicateTimestamps {
            stream,
            count,
            first_ns,
        } => {
            format!("{stream}: {count} rows repeating a timestamp dropped (first at {first_ns} ns)")
        }
        Finding::BackwardTimestamps {
            stream,
            count,
            first_ns,
        } => {
            format!("{stream}: {count} rows stepping back in time dropped (first at {first_ns} ns)")
        }
        Finding::UnreadableRecords {
            record,
            count,
            first_line,
            detail,
        } => format!(
            "{count} `{record}` records could not be read and were left out (first at line {first_line}: {detail})"
        ),
        Finding::Gap {
            stream,
            start_ns,
            end_ns,
        } => {
            format!(
                "{stream}: gap of {:.3} s at {:.3} s",
                (end_ns - start_ns) as f64 * 1e-9,
                *start_ns as f64 * 1e-9
            )
        }
        _ => format!("{f:?}"),
    }
}

/// `(kind, stream, time_ns, count)` of a finding for the inspect JSON.
pub fn finding_json(f: &Finding) -> Value {
    let (kind, stream, t, count, end) = match f {
        Finding::NonFiniteRows {
            stream,
            count,
            first_ns,
        } => ("non_finite_rows", stream, *first_ns, *count, None),
        Finding::OutOfRangeRows {
            stream,
            count,
            first_ns,
            ..
        } => ("out_of_range_rows", stream, *first_ns, *count, None),
        Finding::DuplicateTimestamps {
            stream,
            count,
            first_ns,
        } => ("duplicate_timestamps", stream, *first_ns, *count, None),
        Finding::BackwardTimestamps {
            stream,
            count,
            first_ns,
        } => ("backward_timestamps", stream, *first_ns, *count, None),
        Finding::Gap {
            stream,
            start_ns,
            end_ns,
        } => ("gap", stream, *start_ns, 1, Some(*end_ns)),
        _ => return serde_json::to_value(f).unwrap_or(Value::Null),
    };
    let mut v =
        serde_json::json!({"kind": kind, "stream": stream.table(), "time_ns": t, "count": count});
    if let Some(e) = end {
        v["end_ns"] = e.into();
    }
    v
}
