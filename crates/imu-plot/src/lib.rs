//! # imu-plot
//!
//! The figures of a calibration report, drawn from plain data as SVG text (plotters):
//! residual histograms (the study's fig. 9 and 13), every parameter across methods with its
//! error bar (fig. 10-12), the parameters' correlation matrix as a heat map (fig. 8), a still
//! recording's Allan deviation curves, line charts, and a recording's timeline (its
//! magnitude as min/max per pixel column, the poses and exclusions shaded). Each function returns the SVG as a
//! `String`: the caller decides where it goes (a file written atomically with a command's
//! other outputs, an HTML page, a notebook cell). `imu-calibrate` draws its figures with it.
//!
//! ```
//! use imu_lsq::{mp, MpOptions, Setup};
//! use imu_model::{Calibration, ErrorModel, SensorKind, StaticPose};
//! use nalgebra::Vector3;
//! let truth = Calibration::from_params(ErrorModel::NineParam,
//!     &[0.07, 0.03, 0.008, 0.982, 0.979, 0.992, 0.0014, 0.015, -0.024]).unwrap();
//! let dirs = [[1.,0.,0.],[-1.,0.,0.],[0.,1.,0.],[0.,-1.,0.],[0.,0.,1.],[0.,0.,-1.],
//!             [1.,1.,0.],[1.,0.,1.],[0.,1.,1.],[-1.,-1.,1.],[1.,-1.,-1.],[-1.,1.,-1.]];
//! let poses: Vec<StaticPose> = dirs.iter().enumerate().map(|(i, d)| {
//!     let l = truth.forward(&(Vector3::from(*d).normalize() * 9.8));
//!     let e = Vector3::new(0.0, 0.0, 2e-3);
//!     StaticPose::new(format!("pose {i}"), vec![l + e, l, l - e])
//! }).collect();
//! let r = mp(&poses, &Setup::new(SensorKind::Accelerometer, 9.8), &MpOptions::default()).unwrap();
//! let heat = imu_plot::heatmap("correlation", &r).unwrap();
//! let params = imu_plot::parameters("m/s^2", &[("mp/md".to_string(), &r)]).unwrap();
//! let hist = imu_plot::histogram("residuals", "m/s^2", &imu_plot::fit_residuals(&r, &poses)).unwrap();
//! let (tau, adev) = ([0.01, 0.1, 1.0, 10.0], [1e-2, 3.2e-3, 1e-3, 4e-4]);
//! let curve = imu_plot::AllanCurve { label: "x", tau_s: &tau, adev: &adev,
//!     white_noise_density: 1e-3, bias_instability: 3e-4, rate_random_walk: None };
//! let allan = imu_plot::allan_deviation("Allan deviation", "rad/s", &[curve]).unwrap();
//! for svg in [heat, params, hist, allan] {
//!     assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
//! }
//! ```

mod timeline;

pub use timeline::{Envelope, Span, SpanKind, Track, timeline};

use imu_lsq::CalibrationResult;
use imu_model::StaticPose;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A figure that could not be drawn or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
#[error("plot: {0}")]
pub struct PlotError(pub String);

fn err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
}

/// Residuals `|corrected| - r` of every sample of `poses` under a fit's calibration (empty
/// when the calibration cannot be inverted).
pub fn fit_residuals(r: &CalibrationResult, poses: &[StaticPose]) -> Vec<f64> {
    let Ok(c) = r.calibration.corrector() else {
        return Vec::new();
    };
    let mut out = Vec::with_capacity(poses.iter().map(StaticPose::len).sum());
    for p in poses {
        out.extend(
            p.samples
                .iter()
                .map(|s| c.correct(s).norm() - r.reference_magnitude),
        );
    }
    out
}

/// A histogram of `values` (40 bins; non-finite values left out), as the study's fig. 9 and
/// 13 show residuals.
///
/// ```
/// let svg = imu_plot::histogram("residuals", "m/s^2", &[0.1, -0.2, 0.05, 0.0]).unwrap();
/// assert!(svg.contains("<rect"));
/// ```
pub fn histogram(title: &str, xlabel: &str, v: &[f64]) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        // Two passes over the values, no copy of them (a fit's residuals are one a sample).
        let finite = || v.iter().filter(|x| x.is_finite());
        let (lo, hi) = finite().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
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
        for x in finite() {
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
    }
    Ok(svg)
}

/// Every parameter of `runs` (labelled fits of one model) with its 1-sigma error bar, one
/// panel a parameter, as the study's fig. 10-12 compare methods; `bias_unit` labels the
/// biases (scale factors are dimensionless, misalignments in rad).
pub fn parameters(
    bias_unit: &str,
    runs: &[(String, &CalibrationResult)],
) -> Result<String, PlotError> {
    let Some((_, first)) = runs.first() else {
        return Err(PlotError("no fits to plot".into()));
    };
    let model = first.model;
    let names = model.param_names();
    let cols = 3usize;
    let rows = names.len().div_ceil(cols);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 330 * rows as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(
                &format!(
                    "{} model: estimates with 1-sigma error bars, by method/input",
                    model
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
                bias_unit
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
            let labels: Vec<String> = runs.iter().map(|(label, _)| label.clone()).collect();
            chart
                .configure_mesh()
                .x_labels(runs.len())
                .x_label_formatter(&|x| labels.get(x.round() as usize).cloned().unwrap_or_default())
                .draw()
                .map_err(err)?;
            chart
                .draw_series(pts.iter().map(|(x, y, s)| {
                    ErrorBar::new_vertical(*x, y - s, *y, y + s, RED.filled(), 10)
                }))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The correlation matrix of a fit as a heat map with its values, as the study's fig. 8.
pub fn heatmap(title: &str, r: &CalibrationResult) -> Result<String, PlotError> {
    let names = r.model.param_names();
    let n = names.len();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 680)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d((0..n - 1).into_segmented(), (0..n - 1).into_segmented())
            .map_err(err)?;
        let name_at = |v: &SegmentValue<usize>, flip: bool| match v {
            SegmentValue::CenterOf(i) if *i < n => {
                names[if flip { n - 1 - i } else { *i }].to_string()
            }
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
    }
    Ok(svg)
}

/// One axis's Allan curve and the noise terms read off it, for [`allan_deviation`].
#[derive(Clone, Copy, Debug)]
pub struct AllanCurve<'a> {
    /// The legend's name (`x`).
    pub label: &'a str,
    /// Cluster times, s.
    pub tau_s: &'a [f64],
    /// The Allan deviation at each.
    pub adev: &'a [f64],
    /// White-noise density `N` (drawn as `N / sqrt(tau)`).
    pub white_noise_density: f64,
    /// Bias instability (in the legend).
    pub bias_instability: f64,
    /// Rate random walk `K` (drawn as `K sqrt(tau / 3)`), where the curve shows one.
    pub rate_random_walk: Option<f64>,
}

/// Allan deviation curves on log-log axes with each one's white-noise and random-walk
/// lines, as SVG text; `unit` is the deviation's.
pub fn allan_deviation(
    title: &str,
    unit: &str,
    curves: &[AllanCurve<'_>],
) -> Result<String, PlotError> {
    let points = || curves.iter().flat_map(|c| c.tau_s.iter().zip(c.adev));
    let tmin = points().map(|(t, _)| *t).fold(f64::INFINITY, f64::min);
    let tmax = points().map(|(t, _)| *t).fold(0.0, f64::max);
    let amin = points().map(|(_, a)| *a).fold(f64::INFINITY, f64::min) * 0.5;
    let amax = points().map(|(_, a)| *a).fold(0.0, f64::max) * 2.0;
    if !(tmin < tmax && amin > 0.0 && amin < amax) {
        return Err(PlotError("no Allan deviation to plot".into()));
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (860, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d((tmin..tmax).log_scale(), (amin..amax).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("cluster time tau (s)")
            .y_desc(format!("Allan deviation ({unit})"))
            .y_label_formatter(&|v| format!("{v:.1e}"))
            .draw()
            .map_err(err)?;
        for (c, color) in curves.iter().zip([RED, GREEN, BLUE].into_iter().cycle()) {
            chart
                .draw_series(LineSeries::new(
                    c.tau_s.iter().copied().zip(c.adev.iter().copied()),
                    color.stroke_width(2),
                ))
                .map_err(err)?
                .label(format!(
                    "{}: N {:.2e}, B {:.2e}",
                    c.label, c.white_noise_density, c.bias_instability
                ))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            let n = c.white_noise_density;
            chart
                .draw_series(LineSeries::new(
                    c.tau_s.iter().map(|t| (*t, n / t.sqrt())),
                    color.mix(0.4),
                ))
                .map_err(err)?;
            if let Some(k) = c.rate_random_walk {
                chart
                    .draw_series(LineSeries::new(
                        c.tau_s.iter().map(|t| (*t, k * (t / 3.0).sqrt())),
                        color.mix(0.4),
                    ))
                    .map_err(err)?;
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE)
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// One named series of a line chart: its points `(x, y)`, in order of x.
#[derive(Clone, Copy, Debug)]
pub struct Series<'a> {
    /// The name in the legend.
    pub label: &'a str,
    /// The points.
    pub points: &'a [(f64, f64)],
}

/// Series as lines through marked points on linear axes from 0 (x to 1.05 times the
/// largest x, y to 1.1 times the largest y), with a legend, as SVG.
///
/// ```
/// let (a, b) = ([(0.0, 1.0), (1.0, 2.0)], [(0.0, 0.5), (1.0, 0.7)]);
/// let svg = imu_plot::lines("error against tilt", "tilt, deg", "error", &[
///     imu_plot::Series { label: "SPS", points: &a },
///     imu_plot::Series { label: "MP", points: &b },
/// ]).unwrap();
/// assert!(svg.contains("SPS"));
/// ```
pub fn lines(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series<'_>],
) -> Result<String, PlotError> {
    let points = || series.iter().flat_map(|s| s.points.iter());
    let right = points().map(|p| p.0).fold(0.0, f64::max) * 1.05;
    let top = points().map(|p| p.1).fold(0.0, f64::max) * 1.1;
    if !(right > 0.0 && top > 0.0 && right.is_finite() && top.is_finite()) {
        return Err(PlotError("no points to plot".into()));
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..right, 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc(ylabel)
            .draw()
            .map_err(err)?;
        for (s, color) in series.iter().zip([RED, GREEN, BLUE].into_iter().cycle()) {
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(err)?
                .label(s.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            chart
                .draw_series(s.points.iter().map(|p| Circle::new(*p, 4, color.filled())))
                .map_err(err)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE)
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}
