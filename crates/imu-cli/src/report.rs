//! Presenting a calibration report: the comparison table (the shape of the paper's tables
//! 3 and 4). The JSON is the library's report, serialised.

use imu_calibrate::{CalibrationReport, Estimate};
use imu_calibrate::{SensorKind, Units};

fn unit_of(name: &str, units: Units) -> String {
    if imu_calibrate::G_SENSITIVITY_NAMES.contains(&name) {
        format!("{} per m/s^2", units.symbol())
    } else if name.starts_with('b') {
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

/// The label column: the longest label ("max |w-test| (crit. 3.29)") and two spaces.
const ROW_LABEL_WIDTH: usize = 27;

/// The comparison table; `notes_too` adds the warnings under it (not with `-q`).
pub fn table(report: &CalibrationReport, notes_too: bool) -> String {
    let outcomes = &report.fits;
    let mut s = String::new();
    let what = match report.sensor {
        SensorKind::Accelerometer => "accelerometer",
        SensorKind::Gyroscope => "gyroscope",
    };
    let readings = match report.input_units {
        imu_calibrate::InputUnit::Counts => ", readings in raw counts".to_string(),
        u if u == imu_calibrate::InputUnit::si(report.sensor) => String::new(),
        u => format!(", readings in {u} converted to {}", report.units),
    };
    let what = format!("{what}{readings}");
    let with_g = outcomes.iter().any(|o| {
        o.estimate
            .as_ref()
            .is_some_and(|e| e.parameters.get("gxx").is_some())
    });
    let model = if with_g {
        format!("{} model with g-sensitivity", report.model)
    } else {
        format!("{} model", report.model)
    };
    let reference = report.reference_magnitude.unwrap_or(f64::NAN);
    if !reference.is_finite() {
        s += &format!(
            "{what}, {model}, from the motions between still poses (reference: {})\n\n",
            report.reference_source
        );
    } else {
        s += &format!(
            "{what}, {model}, reference {} {} ({})\n\n",
            sig(reference),
            match report.sensor {
                SensorKind::Accelerometer => "m/s^2",
                SensorKind::Gyroscope => "rad/s",
            },
            report.reference_source
        );
    }
    if let Some(r) = outcomes
        .iter()
        .filter_map(|o| o.estimate.as_ref())
        .map(|e| e.robust.clone())
        .find(|r| r != "none")
    {
        s.insert_str(s.len() - 2, &format!("; robust weights: {r}"));
    }
    // Wide enough for the longest row label, so that every row's cells line up.
    let w0 = ROW_LABEL_WIDTH;
    let w = 26;
    s += &format!("{:<w0$}", "parameter");
    for o in outcomes {
        s += &format!("{:>w$}", format!("{}/{}", o.method, o.input));
    }
    s += "\n";
    // The model's parameters, then a gyroscope's g-sensitivity where a fit has one.
    let mut names: Vec<&str> = report.model.param_names().to_vec();
    if with_g {
        names.extend(imu_calibrate::G_SENSITIVITY_NAMES);
    }
    for name in names {
        s += &format!(
            "{:<w0$}",
            format!("{name} ({})", unit_of(name, report.units))
        );
        for o in outcomes {
            let cell = match &o.estimate {
                Some(e) => match (e.parameters.get(name), e.std.get(name)) {
                    (Some(p), Some(sd)) => format!("{} ± {}", sig(p), sig(sd)),
                    _ => "-".into(),
                },
                None => "—".into(),
            };
            s += &format!("{cell:>w$}");
        }
        s += "\n";
    }
    if outcomes.iter().any(|o| {
        o.estimate
            .as_ref()
            .is_some_and(|e| e.heading_free_std.is_some())
    }) {
        s += &format!("{:<w0$}", "b heading-free std");
        for o in outcomes {
            let cell = o
                .estimate
                .as_ref()
                .and_then(|e| e.heading_free_std.as_ref())
                .map_or("-".to_string(), |h| {
                    ["bx", "by", "bz"]
                        .map(|n| h.get(n).map_or("-".into(), sig))
                        .join(" / ")
                });
            s += &format!("{cell:>w$}");
        }
        s += "\n";
    }
    type Row = (&'static str, fn(&Estimate) -> String);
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
            let cell = match &o.estimate {
                Some(e) => f(e),
                None => "—".into(),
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
        match (&o.estimate, &o.error) {
            (None, e) => add(
                format!(
                    "could not run: {}",
                    e.as_ref().map_or("?", |e| e.message.as_str())
                ),
                tag,
            ),
            (Some(r), _) => {
                let left: Vec<&str> = r.poses_left_out.iter().map(String::as_str).collect();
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
                for wn in &r.warnings {
                    add(crate::hint::warning_line(wn), tag.clone());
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every row's cells end in the same columns: a label never pushes its row's cells right.
    #[test]
    fn every_row_lines_up() {
        let (t, v) = imu_calibrate::doc_support::attitudes();
        let rec = imu_calibrate::Recording::from_samples(
            SensorKind::Accelerometer,
            &t,
            &v,
            Default::default(),
        )
        .unwrap();
        let mut settings = imu_calibrate::Settings::new(SensorKind::Accelerometer);
        settings.methods = vec![imu_calibrate::Method::Sps, imu_calibrate::Method::Mp];
        settings.inputs = vec![imu_calibrate::InputKind::Mean];
        let report = imu_calibrate::calibrate(&rec, &settings).unwrap();
        let text = table(&report, false);
        let lines: Vec<&str> = text
            .lines()
            .skip_while(|l| !l.starts_with("parameter"))
            .filter(|l| !l.trim().is_empty())
            .collect();
        assert!(lines.len() > 15, "{text}");
        // In characters, as a terminal shows them ("±" is two bytes).
        let width = |l: &str| l.trim_end().chars().count();
        for l in &lines {
            assert_eq!(width(l), width(lines[0]), "{l:?} in\n{text}");
        }
    }
}
