//! The plain-text summaries a terminal or a notebook shows: a calibration report's
//! comparison table and its notes, and a still recording's noise figures.

use std::fmt;

use crate::still::{KalibrFigures, StillNoise};
use crate::{CalibrationReport, Estimate, Hint, SensorKind, Units};

pub(crate) fn unit_of(name: &str, units: Units) -> String {
    if crate::G_SENSITIVITY_NAMES.contains(&name) {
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

pub(crate) fn sig(v: f64) -> String {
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

impl CalibrationReport {
    /// The comparison table as fixed-width text (the shape of the study's tables 3 and 4):
    /// every parameter with its std for each fit, then the fit's figures (check and fit
    /// RMSE, sigma0 and its chi-square test, the largest w-test, redundancy, poses and
    /// samples, iterations). A fit that failed shows `—`.
    ///
    /// ```
    /// use imu_calibrate::{calibrate, Recording, SensorKind, Settings};
    /// # let (t, v) = imu_calibrate::doc_support::attitudes();
    /// let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
    /// let report = calibrate(&rec, &Settings::new(SensorKind::Accelerometer))?;
    /// let table = report.table();
    /// assert!(table.lines().any(|l| l.starts_with("sigma0")));
    /// # Ok::<(), imu_calibrate::CalibrateError>(())
    /// ```
    pub fn table(&self) -> String {
        table(self)
    }

    /// What the table's reader should know, each said once with the fits it concerns: why
    /// a fit could not run, the poses SPS and RLS leave out, every warning.
    pub fn notes(&self) -> Vec<Note> {
        notes(self)
    }
}

/// A note under the comparison table.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Note {
    /// What was found, in the domain's words.
    pub message: String,
    /// The setting that would address it, for a front end to word.
    pub hint: Option<Hint>,
    /// The fits it concerns (`mp/md`).
    pub fits: Vec<String>,
    /// How much it matters.
    pub severity: NoteSeverity,
}

/// How much a note matters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum NoteSeverity {
    /// A fit could not run.
    Error,
    /// A fit ran, but its result needs care (a warning of the fit).
    Warning,
    /// What a fit did by design (the poses it left out).
    Info,
}

impl NoteSeverity {
    /// Its name in lower case (`error`, `warning`, `info`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Error => "error",
            Self::Warning => "warning",
            Self::Info => "info",
        }
    }
}

/// A summary row of the comparison table: its label, a fit's value (`None` where the fit
/// has none), and what the text table prints then.
pub(crate) type SummaryRow = (&'static str, fn(&Estimate) -> Option<String>, &'static str);

/// The rows under the parameters, in the text table and the HTML page alike.
pub(crate) const SUMMARY_ROWS: [SummaryRow; 8] = [
    ("RMSE check", |r| r.rmse_check.map(sig), "(no check poses)"),
    ("RMSE fit", |r| Some(sig(r.rmse_fit)), ""),
    ("sigma0", |r| Some(sig(r.sigma0)), ""),
    (
        "chi-square p (sigma0=1)",
        |r| r.variance_test.map(|t| format!("{:.2e}", t.p_value)),
        "(unit weights)",
    ),
    (
        "max |w-test| (crit. 3.29)",
        |r| {
            r.reliability
                .iter()
                .map(|p| p.w.abs())
                .reduce(f64::max)
                .map(|w| format!("{w:.2}"))
        },
        "-",
    ),
    ("redundancy", |r| Some(r.redundancy.to_string()), ""),
    (
        "poses / samples",
        |r| Some(format!("{} / {}", r.poses_used, r.samples_used)),
        "",
    ),
    ("iterations", |r| Some(r.iterations.to_string()), ""),
];

fn table(report: &CalibrationReport) -> String {
    let outcomes = &report.fits;
    let mut s = String::new();
    let what = match report.sensor {
        SensorKind::Accelerometer => "accelerometer",
        SensorKind::Gyroscope => "gyroscope",
    };
    let readings = match report.input_units {
        crate::InputUnit::Counts => ", readings in raw counts".to_string(),
        u if u == crate::InputUnit::si(report.sensor) => String::new(),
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
        names.extend(crate::G_SENSITIVITY_NAMES);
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
    s += "\n";
    for (label, f, absent) in SUMMARY_ROWS {
        s += &format!("{label:<w0$}");
        for o in outcomes {
            let cell = match &o.estimate {
                Some(e) => f(e).unwrap_or_else(|| absent.into()),
                None => "—".into(),
            };
            s += &format!("{cell:>w$}");
        }
        s += "\n";
    }
    s
}

fn notes(report: &CalibrationReport) -> Vec<Note> {
    let mut notes: Vec<Note> = Vec::new();
    let mut add = |message: String, hint: Option<Hint>, fit: String, severity| match notes
        .iter_mut()
        .find(|n| n.message == message && n.hint == hint)
    {
        Some(n) => n.fits.push(fit),
        None => notes.push(Note {
            message,
            hint,
            fits: vec![fit],
            severity,
        }),
    };
    for o in &report.fits {
        let tag = format!("{}/{}", o.method, o.input);
        match (&o.estimate, &o.error) {
            (None, e) => add(
                format!(
                    "could not run: {}",
                    e.as_ref().map_or("?", |e| e.message.as_str())
                ),
                None,
                tag,
                NoteSeverity::Error,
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
                        None,
                        tag.clone(),
                        NoteSeverity::Info,
                    );
                }
                for wn in &r.warnings {
                    add(
                        wn.message.clone(),
                        wn.hint.clone(),
                        tag.clone(),
                        NoteSeverity::Warning,
                    );
                }
            }
        }
    }
    notes
}

impl fmt::Display for StillNoise {
    /// The figures of each axis (white-noise density, bias instability, rate random walk)
    /// with its curve, and Kalibr's figures.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let u = &self.units;
        let (nu, bu, ku) = (
            u.white_noise_density,
            u.bias_instability,
            u.rate_random_walk,
        );
        writeln!(
            f,
            "{}: {} samples at {:.3} Hz ({:.1} s), overlapping Allan deviation",
            self.sensor,
            self.samples,
            self.rate_hz,
            self.samples as f64 / self.rate_hz
        )?;
        for (name, a) in ["x", "y", "z"].iter().zip(self.axes()) {
            writeln!(f, "\naxis {name}:")?;
            writeln!(
                f,
                "  white-noise density  {:.4e} {nu}",
                a.white_noise_density
            )?;
            if !a.bias_instability_is_upper_bound {
                writeln!(
                    f,
                    "  bias instability     {:.4e} {bu} (minimum at tau {:.3} s)",
                    a.bias_instability, a.bias_instability_tau
                )?;
            } else {
                writeln!(
                    f,
                    "  bias instability     < {:.4e} {bu} (upper bound: the curve still falls at the longest tau, {:.1} s; record longer)",
                    a.bias_instability, a.bias_instability_tau
                )?;
            }
            match a.rate_random_walk {
                Some(k) => writeln!(f, "  rate random walk     {k:.4e} {ku}")?,
                None => writeln!(
                    f,
                    "  rate random walk     not visible (the curve does not rise after its minimum)"
                )?,
            }
            writeln!(f, "  tau (s)      adev ({})", u.adev)?;
            for (t, d) in a.tau.iter().zip(&a.adev) {
                writeln!(f, "  {t:>10.3}   {d:.4e}")?;
            }
        }
        let (kn, kk) = KalibrFigures::keys(self.sensor);
        match (&self.kalibr, &self.kalibr_error) {
            (Some(k), _) => write!(
                f,
                "\nKalibr: {kn}: {:.4e}, {kk}: {:.4e}{} (worst axis)",
                k.noise.white_noise_density,
                k.noise.random_walk,
                if k.noise.random_walk_is_bound {
                    " (upper bound at 95 % confidence: not visible)"
                } else {
                    ""
                }
            ),
            (None, e) => write!(f, "\nKalibr: no figures ({})", e.as_deref().unwrap_or("?")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every row's cells end in the same columns: a label never pushes its row's cells right.
    #[test]
    fn every_row_lines_up() {
        let (t, v) = crate::doc_support::attitudes();
        let rec =
            crate::Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())
                .unwrap();
        let mut settings = crate::Settings::new(SensorKind::Accelerometer);
        settings.methods = vec![crate::Method::Sps, crate::Method::Mp];
        settings.inputs = vec![crate::InputKind::Mean];
        let report = crate::calibrate(&rec, &settings).unwrap();
        let text = report.table();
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
