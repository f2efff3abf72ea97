//! `imu-calib allan`: noise characterisation of a still recording (Allan deviation).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use imu_calibrate::plot::{AllanCurve, allan_deviation};
use imu_calibrate::still::{KalibrFigures, StillRecording, Taus};

use crate::calibrate::SensorArg;
use crate::input::{LogArgs, count_in};
use crate::output::Guard;
use crate::{errln, outln};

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
    /// With --kalibr: the IMU's ROS topic (default: a ROS bag's Imu topic, else /imu0).
    #[arg(long, requires = "kalibr")]
    pub rostopic: Option<String>,
    /// With --kalibr: the IMU's message rate, Hz (default: the accelerometer's measured rate).
    #[arg(long, requires = "kalibr", value_parser = crate::input::positive_up_to(1e6))]
    pub update_rate: Option<f64>,
    /// A calibration of the sensors' raw counts (a device file, `calibrate --out`): readings
    /// in counts are corrected by it first, so the figures are SI. Without it, figures of
    /// counts are given in counts, and Kalibr's file (SI) is refused.
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    #[command(flatten)]
    pub read: LogArgs,
}

/// Runs `allan`: the noise of a still log (printed, or as JSON), its plot and Kalibr's file.
pub fn run(args: &AllanArgs, quiet: bool, guard: &mut Guard) -> Result<()> {
    args.read.inputs(&args.log, guard);
    guard.maybe_input(args.calibration.as_deref());
    for p in [&args.plot, &args.kalibr].into_iter().flatten() {
        guard.check(p)?;
    }
    let sensor = args.sensor.kind();
    let calibration = args
        .calibration
        .as_deref()
        .map(crate::apply::read_calibration)
        .transpose()?;
    let (log, units) = args.read.read(&args.log, quiet)?;
    // Only the calibration can make this fail (its units against the log's): name it.
    let still = StillRecording::new(
        args.log.display().to_string(),
        log,
        units,
        calibration.as_ref(),
    )
    .with_context(|| {
        args.calibration
            .as_deref()
            .map(|p| p.display().to_string())
            .unwrap_or_default()
    })?;
    let taus = if args.per_octave <= 1 {
        Taus::Octave
    } else {
        Taus::PerOctave(args.per_octave)
    };
    let noise = still.noise(sensor, taus)?;
    if !quiet {
        for w in &noise.warnings {
            errln!("warning: {}", crate::hint::warning_line(w));
        }
    }
    // Kalibr's file before any output, so that a refusal leaves none.
    let kalibr = match &args.kalibr {
        Some(p) => Some(
            still
                .kalibr_file(
                    taus,
                    args.rostopic.as_deref(),
                    args.update_rate,
                    Some(&noise),
                )
                .with_context(|| {
                    format!(
                        "{}: Kalibr's imu.yaml holds both sensors' figures",
                        p.display()
                    )
                })?,
        ),
        None => None,
    };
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
        crate::output::write(guard, p, |tmp| {
            let curves: Vec<AllanCurve<'_>> = ["x", "y", "z"]
                .iter()
                .zip(noise.axes())
                .map(|(label, a)| AllanCurve {
                    label,
                    tau_s: &a.tau,
                    adev: &a.adev,
                    white_noise_density: a.white_noise_density,
                    bias_instability: a.bias_instability,
                    rate_random_walk: a.rate_random_walk,
                })
                .collect();
            let title = format!("Overlapping Allan deviation, {sensor}");
            Ok(allan_deviation(tmp, &title, noise.units.adev, &curves)?)
        })
        .with_context(|| format!("writing {}", p.display()))?;
    }
    if let (Some(p), Some((imu, comment))) = (&args.kalibr, &kalibr) {
        crate::output::write_bytes(guard, p, imu.to_yaml(comment).as_bytes())?;
    }
    Ok(())
}
