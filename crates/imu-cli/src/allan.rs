//! `imu-calib allan`: noise characterisation of a still recording (Allan deviation).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use imu_allan::{AllanDeviation, NoiseFit};
use imu_calibrate::still::{KalibrFigures, NoiseUnits, StillNoise, Taus, kalibr_file};
use imu_model::SensorKind;
use plotters::prelude::*;

use crate::calibrate::SensorArg;
use crate::input::{LogArgs, count_in};
use crate::outln;
use crate::output::Guard;

/// Arguments of `allan`.
#[derive(Args, Debug)]
pub struct AllanArgs {
    /// A log recorded still throughout (every sample of the stream is used).
    pub log: PathBuf,
    /// The sensor.
    #[arg(long, value_enum)]
    pub sensor: SensorArg,
    /// Cluster times per octave (1: 1, 2, 4, 8, ... samples; at most 64).
    #[arg(long, default_value_t = 1, value_parser = count_in(1, 64))]
    pub per_octave: usize,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write a log-log SVG plot with the fitted lines.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write Kalibr's `imu.yaml`: both sensors' noise figures (the worst axis of each; a
    /// random walk the recording does not show is written as its upper bound, never NaN),
    /// with `rostopic` and `update_rate`. The log must hold both sensors.
    #[arg(long)]
    pub kalibr: Option<PathBuf>,
    /// With --kalibr: the IMU's ROS topic.
    #[arg(long, default_value = "/imu0", requires = "kalibr")]
    pub rostopic: String,
    /// With --kalibr: the IMU's message rate, Hz (default: the accelerometer's measured rate).
    #[arg(long, requires = "kalibr", value_parser = crate::input::positive_up_to(1e6))]
    pub update_rate: Option<f64>,
    #[command(flatten)]
    pub read: LogArgs,
}

/// The three axes' Allan curves with their white-noise and random-walk lines, as SVG.
fn plot(path: &Path, sensor: SensorKind, curves: &[(AllanDeviation, NoiseFit)]) -> Result<()> {
    fn e<E: std::fmt::Display>(x: E) -> anyhow::Error {
        anyhow::anyhow!("plot: {x}")
    }
    let u = NoiseUnits::of(sensor).adev;
    let root = SVGBackend::new(path, (860, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let tmin = curves
        .iter()
        .map(|c| c.0.tau_s[0])
        .fold(f64::INFINITY, f64::min);
    let tmax = curves
        .iter()
        .map(|c| *c.0.tau_s.last().unwrap_or(&1.0))
        .fold(0.0, f64::max);
    let amin = curves
        .iter()
        .flat_map(|c| c.0.adev.iter().copied())
        .fold(f64::INFINITY, f64::min)
        * 0.5;
    let amax = curves
        .iter()
        .flat_map(|c| c.0.adev.iter().copied())
        .fold(0.0, f64::max)
        * 2.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Overlapping Allan deviation, {sensor}"),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d((tmin..tmax).log_scale(), (amin..amax).log_scale())
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("cluster time tau (s)")
        .y_desc(format!("Allan deviation ({u})"))
        .y_label_formatter(&|v| format!("{v:.1e}"))
        .draw()
        .map_err(e)?;
    for ((a, f), (name, color)) in curves.iter().zip([("x", RED), ("y", GREEN), ("z", BLUE)]) {
        chart
            .draw_series(LineSeries::new(
                a.tau_s.iter().copied().zip(a.adev.iter().copied()),
                color.stroke_width(2),
            ))
            .map_err(e)?
            .label(format!(
                "{name}: N {:.2e}, B {:.2e}",
                f.white_noise_density, f.bias_instability
            ))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        let n = f.white_noise_density;
        chart
            .draw_series(LineSeries::new(
                a.tau_s.iter().map(|t| (*t, n / t.sqrt())),
                color.mix(0.4),
            ))
            .map_err(e)?;
        if let Some(k) = f.rate_random_walk {
            chart
                .draw_series(LineSeries::new(
                    a.tau_s.iter().map(|t| (*t, k * (t / 3.0).sqrt())),
                    color.mix(0.4),
                ))
                .map_err(e)?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE)
        .border_style(BLACK)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Runs `allan`: the noise of a still log (printed, or as JSON), its plot and Kalibr's file.
pub fn run(args: &AllanArgs, quiet: bool, force: bool) -> Result<()> {
    let mut guard = Guard::new(force);
    args.read.inputs(&args.log, &mut guard);
    for p in [&args.plot, &args.kalibr].into_iter().flatten() {
        guard.output(p)?;
    }
    let sensor = args.sensor.kind();
    let log = args.read.read(&args.log, quiet)?;
    let taus = if args.per_octave <= 1 {
        Taus::Octave
    } else {
        Taus::PerOctave(args.per_octave)
    };
    let name = args.log.display().to_string();
    let noise = StillNoise::of(&log, &name, sensor, taus)?;
    let (samples, rate_hz) = (noise.samples, noise.rate_hz);
    let u = &noise.units;
    let (nu, bu, ku) = (
        u.white_noise_density,
        u.bias_instability,
        u.rate_random_walk,
    );
    let (kn, kk) = KalibrFigures::keys(sensor);
    if guard.stdout_taken() {
        // `--plot -` or `--kalibr -`: that file is what standard output carries.
    } else if args.json {
        outln!("{}", serde_json::to_string_pretty(&noise)?)?;
    } else {
        outln!(
            "{sensor}: {samples} samples at {rate_hz:.3} Hz ({:.1} s), overlapping Allan deviation",
            samples as f64 / rate_hz
        )?;
        for (name, f) in ["x", "y", "z"].iter().zip(noise.axes()) {
            outln!("\naxis {name}:")?;
            outln!("  white-noise density  {:.4e} {nu}", f.white_noise_density)?;
            if !f.bias_instability_is_upper_bound {
                outln!(
                    "  bias instability     {:.4e} {bu} (minimum at tau {:.3} s)",
                    f.bias_instability,
                    f.bias_instability_tau
                )?;
            } else {
                outln!(
                    "  bias instability     < {:.4e} {bu} (upper bound: the curve still falls at the longest tau, {:.1} s; record longer)",
                    f.bias_instability,
                    f.bias_instability_tau
                )?;
            }
            match f.rate_random_walk {
                Some(k) => outln!("  rate random walk     {k:.4e} {ku}")?,
                None => outln!(
                    "  rate random walk     not visible (the curve does not rise after its minimum)"
                )?,
            }
            outln!("  tau (s)      adev ({})", u.adev)?;
            for (t, d) in f.tau.iter().zip(&f.adev) {
                outln!("  {t:>10.3}   {d:.4e}")?;
            }
        }
        match (&noise.kalibr, &noise.kalibr_error) {
            (Some(k), _) => outln!(
                "\nKalibr: {kn}: {:.4e}, {kk}: {:.4e}{} (worst axis)",
                k.noise.white_noise_density,
                k.noise.random_walk,
                if k.noise.random_walk_is_bound {
                    " (upper bound at 95 % confidence: not visible)"
                } else {
                    ""
                }
            )?,
            (None, e) => outln!("\nKalibr: no figures ({})", e.as_deref().unwrap_or("?"))?,
        }
    }
    if let Some(p) = &args.plot {
        guard
            .write(p, |tmp| plot(tmp, sensor, &noise.curves))
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &args.kalibr {
        let (imu, comment) = kalibr_file(&log, &name, taus, &args.rostopic, args.update_rate)
            .with_context(|| {
                format!(
                    "{}: Kalibr's imu.yaml holds both sensors' figures",
                    p.display()
                )
            })?;
        guard.write_bytes(p, imu.to_yaml(&comment).as_bytes())?;
    }
    Ok(())
}
