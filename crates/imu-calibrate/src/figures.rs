//! The figures of a calibration and of a still recording's noise, as SVG text drawn by
//! `imu-plot` (feature `plot`). Each [`Figure`] carries the file name it is written under,
//! so every front end writes the same set under the same names, and an HTML page or a
//! notebook can inline the text instead.
//!
//! ```
//! use imu_calibrate::{Calibrator, Recording, SensorKind, Settings};
//! # let (t, v) = imu_calibrate::doc_support::attitudes();
//! let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
//! let run = Calibrator::new(&Settings::all(SensorKind::Accelerometer)).run(&rec)?;
//! let figures = run.figures()?;
//! assert!(figures.iter().any(|f| f.file_name == "parameters.svg"));
//! assert!(figures.iter().all(|f| f.svg.starts_with("<svg")));
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use crate::plot::{self, AllanCurve};
use crate::still::StillNoise;
use crate::{CalibrateError, Calibrated, CalibrationResult, Fit, SensorKind};

/// One figure: where it goes and what it shows.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Figure {
    /// The file name it is written under (`residuals_mp_md.svg`).
    pub file_name: String,
    /// Its title.
    pub title: String,
    /// The SVG document.
    pub svg: String,
}

impl Calibrated {
    /// The figures of every fit that ran: the residual histogram of each (over the check
    /// samples where there are check poses, else over the fit samples), its parameters'
    /// correlation as a heat map, and every parameter across the fits with its error bar
    /// (`parameters.svg`). Empty when no fit ran.
    pub fn figures(&self) -> Result<Vec<Figure>, CalibrateError> {
        let runs: Vec<(&Fit, &CalibrationResult)> = self
            .report
            .fits
            .iter()
            .zip(&self.results)
            .filter_map(|(o, r)| r.as_ref().map(|r| (o, r)))
            .collect();
        let residual_unit = match self.report.sensor {
            SensorKind::Accelerometer => "m/s^2",
            SensorKind::Gyroscope => "rad/s",
        };
        let mut out = Vec::new();
        for (o, r) in &runs {
            let tag = format!("{}_{}", o.method, o.input);
            let (res, what): (std::borrow::Cow<'_, [f64]>, _) = if r.check_residuals.is_empty() {
                (plot::fit_residuals(r, &self.poses).into(), "fit samples")
            } else {
                (r.check_residuals.as_slice().into(), "check samples")
            };
            let title = format!(
                "{}/{}: |corrected| - reference over the {what}",
                o.method, o.input
            );
            let svg = plot::histogram(&title, &format!("residual ({residual_unit})"), &res)?;
            out.push(Figure {
                file_name: format!("residuals_{tag}.svg"),
                title,
                svg,
            });
            let title = format!("{}/{}: parameter correlation", o.method, o.input);
            let svg = plot::heatmap(&title, r)?;
            out.push(Figure {
                file_name: format!("correlation_{tag}.svg"),
                title,
                svg,
            });
        }
        if !runs.is_empty() {
            let labelled: Vec<(String, &CalibrationResult)> = runs
                .iter()
                .map(|(o, r)| (format!("{}/{}", o.method, o.input), *r))
                .collect();
            out.push(Figure {
                file_name: "parameters.svg".into(),
                title: "every parameter with its 1-sigma error bar".into(),
                svg: plot::parameters(self.report.units.symbol(), &labelled)?,
            });
        }
        Ok(out)
    }
}

impl StillNoise {
    /// The overlapping Allan deviation of each axis on log-log axes, with the fitted
    /// white-noise and rate-random-walk lines.
    pub fn figure(&self) -> Result<Figure, CalibrateError> {
        let curves: Vec<AllanCurve<'_>> = ["x", "y", "z"]
            .iter()
            .zip(self.axes())
            .map(|(label, a)| AllanCurve {
                label,
                tau_s: &a.tau,
                adev: &a.adev,
                white_noise_density: a.white_noise_density,
                bias_instability: a.bias_instability,
                rate_random_walk: a.rate_random_walk,
            })
            .collect();
        let title = format!("Overlapping Allan deviation, {}", self.sensor);
        let svg = plot::allan_deviation(&title, self.units.adev, &curves)?;
        Ok(Figure {
            file_name: format!("allan_{}.svg", self.sensor),
            title,
            svg,
        })
    }
}
