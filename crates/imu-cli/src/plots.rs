//! SVG figures (plotters): residual histograms (the paper's fig. 9/13), parameters with
//! error bars across methods (fig. 10-12), and correlation heat maps (fig. 8).

use std::path::Path;

use anyhow::{Result, anyhow};
use imu_lsq::CalibrationResult;
use imu_model::StaticPose;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::report::{Context, Outcome};

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plot: {e}")
}

fn unit(ctx: &Context) -> &'static str {
    ctx.units.symbol()
}

/// Residuals `|corrected| - r` of the samples used in the fit.
fn fit_residuals(r: &CalibrationResult, poses: &[StaticPose]) -> Vec<f64> {
    let Ok(c) = r.calibration.corrector() else {
        return Vec::new();
    };
    poses
        .iter()
        .flat_map(|p| {
            p.samples
                .iter()
                .map(|s| c.correct(s).norm() - r.reference_magnitude)
        })
        .collect()
}

fn histogram(path: &Path, title: &str, xlabel: &str, v: &[f64]) -> Result<()> {
    let root = SVGBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let (lo, hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    let (lo, hi) = if lo < hi {
        (lo, hi)
    } else {
        (lo - 1.0, lo + 1.0)
    };
    let bins = 40usize;
    let w = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for x in &finite {
        counts[(((x - lo) / w) as usize).min(bins - 1)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc("samples")
        .draw()
        .map_err(err)?;
    chart
        .draw_series(counts.iter().enumerate().map(|(i, c)| {
            let x0 = lo + i as f64 * w;
            Rectangle::new([(x0, 0.0), (x0 + w, *c as f64)], BLUE.mix(0.6).filled())
        }))
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

fn parameters(path: &Path, ctx: &Context, runs: &[(&Outcome, &CalibrationResult)]) -> Result<()> {
    let names = ctx.model.param_names();
    let cols = 3usize;
    let rows = names.len().div_ceil(cols);
    let root = SVGBackend::new(path, (1200, 330 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let root = root
        .titled(
            &format!(
                "{} model: estimates with 1-sigma error bars, by method/input",
                ctx.model
            ),
            ("sans-serif", 22),
        )
        .map_err(err)?;
    let panels = root.split_evenly((rows, cols));
    for (i, (name, area)) in names.iter().zip(panels.iter()).enumerate() {
        let pts: Vec<(f64, f64, f64)> = runs
            .iter()
            .enumerate()
            .map(|(k, (_, r))| (k as f64, r.params[i], r.std[i]))
            .collect();
        let lo = pts.iter().map(|p| p.1 - p.2).fold(f64::INFINITY, f64::min);
        let hi = pts
            .iter()
            .map(|p| p.1 + p.2)
            .fold(f64::NEG_INFINITY, f64::max);
        let pad = ((hi - lo) * 0.15).max(1e-12 * (1.0 + hi.abs()));
        let unit = if name.starts_with('b') {
            unit(ctx)
        } else if name.starts_with('s') {
            "-"
        } else {
            "rad"
        };
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{name} ({unit})"), ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(80)
            .build_cartesian_2d(-0.5..(runs.len() as f64 - 0.5), (lo - pad)..(hi + pad))
            .map_err(err)?;
        let labels: Vec<String> = runs
            .iter()
            .map(|(o, _)| format!("{}/{}", o.method, o.input))
            .collect();
        chart
            .configure_mesh()
            .x_labels(runs.len())
            .x_label_formatter(&|x| labels.get(x.round() as usize).cloned().unwrap_or_default())
            .draw()
            .map_err(err)?;
        chart
            .draw_series(
                pts.iter().map(|(x, y, s)| {
                    ErrorBar::new_vertical(*x, y - s, *y, y + s, RED.filled(), 10)
                }),
            )
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

fn heatmap(path: &Path, title: &str, r: &CalibrationResult) -> Result<()> {
    let names = r.model.param_names();
    let n = names.len();
    let root = SVGBackend::new(path, (720, 680)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d((0..n - 1).into_segmented(), (0..n - 1).into_segmented())
        .map_err(err)?;
    let name_at = |v: &SegmentValue<usize>, flip: bool| match v {
        SegmentValue::CenterOf(i) if *i < n => names[if flip { n - 1 - i } else { *i }].to_string(),
        _ => String::new(),
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(n)
        .y_labels(n)
        .x_desc("parameter")
        .y_desc("parameter")
        .x_label_formatter(&|v| name_at(v, false))
        .y_label_formatter(&|v| name_at(v, true))
        .draw()
        .map_err(err)?;
    let cells = (0..n).flat_map(|i| (0..n).map(move |j| (i, j)));
    chart
        .draw_series(cells.clone().map(|(i, j)| {
            let rho = r.correlation[(i, j)].clamp(-1.0, 1.0);
            let c = if rho >= 0.0 {
                RGBColor(
                    255,
                    (255.0 * (1.0 - rho)) as u8,
                    (255.0 * (1.0 - rho)) as u8,
                )
            } else {
                RGBColor(
                    (255.0 * (1.0 + rho)) as u8,
                    (255.0 * (1.0 + rho)) as u8,
                    255,
                )
            };
            let y = n - 1 - i;
            Rectangle::new(
                [
                    (SegmentValue::Exact(j), SegmentValue::Exact(y)),
                    (SegmentValue::Exact(j + 1), SegmentValue::Exact(y + 1)),
                ],
                c.filled(),
            )
        }))
        .map_err(err)?;
    chart
        .draw_series(cells.map(|(i, j)| {
            Text::new(
                format!("{:.2}", r.correlation[(i, j)]),
                (SegmentValue::CenterOf(j), SegmentValue::CenterOf(n - 1 - i)),
                ("sans-serif", 11)
                    .into_font()
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            )
        }))
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Writes every figure into `dir`.
pub fn write_all(
    guard: &mut crate::output::Guard,
    dir: &Path,
    ctx: &Context,
    outcomes: &[Outcome],
    poses: &[StaticPose],
) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut files = Vec::new();
    let runs: Vec<(&Outcome, &CalibrationResult)> = outcomes
        .iter()
        .filter_map(|o| o.result.as_ref().ok().map(|r| (o, r)))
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
        guard.output(f)?;
    }
    for (o, r) in &runs {
        let tag = format!("{}_{}", o.method, o.input);
        let (res, what) = if r.check_residuals.is_empty() {
            (fit_residuals(r, poses), "fit samples")
        } else {
            (r.check_residuals.clone(), "check samples")
        };
        guard.write(&dir.join(format!("residuals_{tag}.svg")), |p| {
            histogram(
                p,
                &format!(
                    "{}/{}: |corrected| - reference over the {what}",
                    o.method, o.input
                ),
                &format!(
                    "residual ({})",
                    match ctx.sensor {
                        imu_model::SensorKind::Accelerometer => "m/s^2",
                        imu_model::SensorKind::Gyroscope => "rad/s",
                    }
                ),
                &res,
            )
        })?;
        guard.write(&dir.join(format!("correlation_{tag}.svg")), |p| {
            heatmap(
                p,
                &format!("{}/{}: parameter correlation", o.method, o.input),
                r,
            )
        })?;
    }
    if !runs.is_empty() {
        guard.write(&dir.join("parameters.svg"), |p| parameters(p, ctx, &runs))?;
    }
    Ok(())
}
