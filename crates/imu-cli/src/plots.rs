//! The `--plots DIR` figures of `calibrate`, drawn by imu-plot, written through the
//! output guard (every file checked before the first is staged; all committed with the
//! command's other outputs).

use std::path::Path;

use anyhow::Result;
use imu_calibrate::CalibrationResult;
use imu_calibrate::{Calibrated, Fit};

/// Writes every figure into `dir`.
pub fn write_all(guard: &mut crate::output::Guard, dir: &Path, run: &Calibrated) -> Result<()> {
    let poses = &run.poses;
    let mut files = Vec::new();
    let runs: Vec<(&Fit, &CalibrationResult)> = run
        .report
        .fits
        .iter()
        .zip(&run.results)
        .filter_map(|(o, r)| r.as_ref().map(|r| (o, r)))
        .collect();
    for (o, _) in &runs {
        let tag = format!("{}_{}", o.method, o.input);
        files.push(dir.join(format!("residuals_{tag}.svg")));
        files.push(dir.join(format!("correlation_{tag}.svg")));
    }
    if !runs.is_empty() {
        files.push(dir.join("parameters.svg"));
    }
    // Every file is checked before the first is written.
    for f in &files {
        guard.check(f)?;
    }
    for (o, r) in &runs {
        let tag = format!("{}_{}", o.method, o.input);
        let (res, what) = if r.check_residuals.is_empty() {
            (imu_calibrate::plot::fit_residuals(r, poses), "fit samples")
        } else {
            (r.check_residuals.clone(), "check samples")
        };
        crate::output::write(guard, &dir.join(format!("residuals_{tag}.svg")), |p| {
            Ok(imu_calibrate::plot::histogram(
                p,
                &format!(
                    "{}/{}: |corrected| - reference over the {what}",
                    o.method, o.input
                ),
                &format!(
                    "residual ({})",
                    match run.report.sensor {
                        imu_calibrate::SensorKind::Accelerometer => "m/s^2",
                        imu_calibrate::SensorKind::Gyroscope => "rad/s",
                    }
                ),
                &res,
            )?)
        })?;
        crate::output::write(guard, &dir.join(format!("correlation_{tag}.svg")), |p| {
            Ok(imu_calibrate::plot::heatmap(
                p,
                &format!("{}/{}: parameter correlation", o.method, o.input),
                r,
            )?)
        })?;
    }
    if !runs.is_empty() {
        let labelled: Vec<(String, &CalibrationResult)> = runs
            .iter()
            .map(|(o, r)| (format!("{}/{}", o.method, o.input), *r))
            .collect();
        crate::output::write(guard, &dir.join("parameters.svg"), |p| {
            Ok(imu_calibrate::plot::parameters(
                p,
                run.report.units.symbol(),
                &labelled,
            )?)
        })?;
    }
    Ok(())
}
