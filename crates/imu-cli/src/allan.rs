//! `imu-calib allan`: noise characterisation of a still recording (Allan deviation).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use imu_allan::{AllanDeviation, NoiseFit, Taus, fit_noise, overlapping_adev};
use imu_calibrate::kalibr::{KalibrImu, SensorNoise};
use imu_io_oars::stream_stats;
use imu_model::SensorKind;
use plotters::prelude::*;
use serde_json::json;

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

fn units(sensor: SensorKind) -> (&'static str, &'static str, &'static str, &'static str) {
    // (sample, white-noise density, bias instability, rate random walk)
    match sensor {
        SensorKind::Accelerometer => (
            "m/s^2",
            "m/s^2/sqrt(Hz) (= m/s/sqrt(s), velocity random walk)",
            "m/s^2",
            "m/s^3/sqrt(Hz)",
        ),
        SensorKind::Gyroscope => (
            "rad/s",
            "rad/s/sqrt(Hz) (= rad/sqrt(s), angle random walk)",
            "rad/s",
            "rad/s^2/sqrt(Hz)",
        ),
    }
}

fn plot(path: &Path, sensor: SensorKind, curves: &[(AllanDeviation, NoiseFit)]) -> Result<()> {
    fn e<E: std::fmt::Display>(x: E) -> anyhow::Error {
        anyhow::anyhow!("plot: {x}")
    }
    let (u, ..) = units(sensor);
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

/// Allan curves and noise fits of a sensor's three axes, with its stream's sample count
/// and rate.
type Curves = (Vec<(AllanDeviation, NoiseFit)>, usize, f64);

fn curves_of(
    log: &imu_io_oars::Log,
    path: &Path,
    sensor: SensorKind,
    taus: Taus,
) -> Result<Curves> {
    let Some(s) = log.stream_for(sensor) else {
        bail!("{}: the log has no {sensor} stream", path.display())
    };
    let st = stream_stats(s).context("the stream has fewer than two samples")?;
    let mut curves = Vec::new();
    for axis in 0..3 {
        let y: Vec<f64> = s.samples.iter().map(|v| v[axis]).collect();
        let a = overlapping_adev(&y, st.rate_hz, taus)?;
        let f = fit_noise(&a);
        curves.push((a, f));
    }
    Ok((curves, s.len(), st.rate_hz))
}

/// Runs `allan`.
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
    let (curves, samples, rate_hz) = curves_of(&log, &args.log, sensor, taus)?;
    let (u, nu, bu, ku) = units(sensor);
    let kalibr_figures = SensorNoise::from_curves(&curves);
    let (kn, kk) = match sensor {
        SensorKind::Accelerometer => ("accelerometer_noise_density", "accelerometer_random_walk"),
        SensorKind::Gyroscope => ("gyroscope_noise_density", "gyroscope_random_walk"),
    };
    if guard.stdout_taken() {
        // `--plot -` or `--kalibr -`: that file is what standard output carries.
    } else if args.json {
        let mut axes = serde_json::Map::new();
        for (name, (a, f)) in ["x", "y", "z"].iter().zip(&curves) {
            axes.insert(name.to_string(), json!({"tau": a.tau_s, "adev": a.adev, "terms": a.terms,
                "white_noise_density": f.white_noise_density, "bias_instability": f.bias_instability,
                "bias_instability_tau": f.bias_instability_tau_s, "bias_instability_is_upper_bound": !f.minimum_reached,
                "rate_random_walk": f.rate_random_walk}));
        }
        let mut v = serde_json::Value::Object(axes);
        v["sensor"] = json!(sensor);
        v["samples"] = json!(samples);
        v["rate_hz"] = json!(rate_hz);
        v["units"] = json!({"adev": u, "white_noise_density": nu, "bias_instability": bu, "rate_random_walk": ku});
        v["kalibr"] = match &kalibr_figures {
            Ok(k) => json!({kn: k.white_noise_density, kk: k.random_walk,
                "random_walk_is_upper_bound": k.random_walk_is_bound, "update_rate": rate_hz}),
            Err(_) => serde_json::Value::Null,
        };
        outln!("{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        outln!(
            "{sensor}: {samples} samples at {rate_hz:.3} Hz ({:.1} s), overlapping Allan deviation",
            samples as f64 / rate_hz
        )?;
        for (name, (a, f)) in ["x", "y", "z"].iter().zip(&curves) {
            outln!("\naxis {name}:")?;
            outln!("  white-noise density  {:.4e} {nu}", f.white_noise_density)?;
            if f.minimum_reached {
                outln!(
                    "  bias instability     {:.4e} {bu} (minimum at tau {:.3} s)",
                    f.bias_instability,
                    f.bias_instability_tau_s
                )?;
            } else {
                outln!(
                    "  bias instability     < {:.4e} {bu} (upper bound: the curve still falls at the longest tau, {:.1} s; record longer)",
                    f.bias_instability,
                    f.bias_instability_tau_s
                )?;
            }
            match f.rate_random_walk {
                Some(k) => outln!("  rate random walk     {k:.4e} {ku}")?,
                None => outln!(
                    "  rate random walk     not visible (the curve does not rise after its minimum)"
                )?,
            }
            outln!("  tau (s)      adev ({u})")?;
            for (t, d) in a.tau_s.iter().zip(&a.adev) {
                outln!("  {t:>10.3}   {d:.4e}")?;
            }
        }
        match &kalibr_figures {
            Ok(k) => outln!(
                "\nKalibr: {kn}: {:.4e}, {kk}: {:.4e}{} (worst axis)",
                k.white_noise_density,
                k.random_walk,
                if k.random_walk_is_bound {
                    " (upper bound at 95 % confidence: not visible)"
                } else {
                    ""
                }
            )?,
            Err(e) => outln!("\nKalibr: no figures ({e})")?,
        }
    }
    if let Some(p) = &args.plot {
        guard
            .write(p, |tmp| plot(tmp, sensor, &curves))
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &args.kalibr {
        let other = match sensor {
            SensorKind::Accelerometer => SensorKind::Gyroscope,
            SensorKind::Gyroscope => SensorKind::Accelerometer,
        };
        let (other_curves, ..) = curves_of(&log, &args.log, other, taus).with_context(|| {
            format!(
                "{}: Kalibr's imu.yaml holds both sensors' figures",
                p.display()
            )
        })?;
        let accel_rate = match sensor {
            SensorKind::Accelerometer => rate_hz,
            SensorKind::Gyroscope => log
                .stream_for(SensorKind::Accelerometer)
                .and_then(stream_stats)
                .map_or(rate_hz, |s| s.rate_hz),
        };
        let mut imu = KalibrImu::new(
            args.rostopic.clone(),
            args.update_rate.unwrap_or(accel_rate),
        );
        let mut notes = vec![format!(
            "from `imu-calib allan` on {} ({samples} {sensor} samples at {rate_hz:.3} Hz); each figure the worst of the three axes",
            args.log.display()
        )];
        for (s, c) in [(sensor, &curves), (other, &other_curves)] {
            let k = SensorNoise::from_curves(c)
                .with_context(|| format!("the {s}'s figures for {}", p.display()))?;
            if k.random_walk_is_bound {
                notes.push(format!(
                    "the {s}'s random walk is an upper bound (95 % confidence): no axis shows one in this recording; record longer to measure it"
                ));
            }
            imu.set(s, &k);
        }
        notes.push(
            "units: noise densities m/s^2/sqrt(Hz) and rad/s/sqrt(Hz); random walks m/s^3/sqrt(Hz) and rad/s^2/sqrt(Hz)".into(),
        );
        guard.write_bytes(p, imu.to_yaml(&notes.join("\n")).as_bytes())?;
    }
    Ok(())
}
