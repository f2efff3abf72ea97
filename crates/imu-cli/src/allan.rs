//! `imu-calib allan`: noise characterisation of a still recording (Allan deviation).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use imu_calibrate::still::{StillRecording, Taus};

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
    pub sensor: imu_calibrate::SensorKind,
    /// Cluster times per octave (1: 1, 2, 4, 8, ... samples; at most 64).
    #[arg(long, default_value_t = 1, value_parser = count_in(1, 64))]
    pub per_octave: usize,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write a log-log SVG plot with the fitted lines.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write one self-contained HTML page: the timeline, the Allan deviation with its
    /// fitted lines, the noise figures and Kalibr's.
    #[arg(long, value_name = "FILE.html")]
    pub report: Option<PathBuf>,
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
    for p in [&args.plot, &args.kalibr, &args.report]
        .into_iter()
        .flatten()
    {
        guard.check(p)?;
    }
    let sensor = args.sensor;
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
    let noise = still.noise(sensor, taus.clone())?;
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
    if guard.stdout_taken() {
        // `--plot -`, `--kalibr -` or `--report -`: that file is what standard output carries.
    } else if args.json {
        outln!("{}", serde_json::to_string_pretty(&noise)?)?;
    } else {
        outln!("{noise}")?;
    }
    if let Some(p) = &args.plot {
        crate::output::write_bytes(guard, p, noise.figure()?.svg.as_bytes())?;
    }
    if let Some(p) = &args.report {
        let page = noise.html(&still, &crate::output::provenance(&args.log)?)?;
        crate::output::write_bytes(guard, p, page.as_bytes())?;
    }
    if let (Some(p), Some((imu, comment))) = (&args.kalibr, &kalibr) {
        crate::output::write_bytes(guard, p, imu.to_yaml(comment).as_bytes())?;
    }
    Ok(())
}
