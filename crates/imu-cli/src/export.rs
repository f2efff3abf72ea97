//! `imu-calib export`: a calibration in the files other tools read (OpenVINS's
//! `kalibr_imu_chain.yaml`, Kalibr's `imu.yaml`, imucal's JSON).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use imu_calibrate::SensorKind;
use imu_calibrate::device::DeviceCalibration;
use imu_calibrate::imucal::ImucalFerraris;
use imu_calibrate::kalibr::{KalibrImu, OpenVinsChain};

use crate::errln;
use crate::output::Guard;

/// The file to write.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExportFormat {
    /// OpenVINS's `kalibr_imu_chain.yaml`: noise figures and the intrinsics (Tw,
    /// R_IMUtoGYRO, Ta, R_IMUtoACC, Tg) in its `kalibr` model.
    Openvins,
    /// Kalibr's `imu.yaml`: the noise figures of both sensors.
    Kalibr,
    /// imucal's Ferraris calibration JSON (K_a, R_a, b_a, K_g, R_g, K_ga, b_g).
    Imucal,
}

/// Arguments of `export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// The calibration: a device file (`calibrate --out`, any format version) or imucal's
    /// JSON.
    pub calibration: PathBuf,
    /// The file to write.
    #[arg(long, value_enum)]
    pub to: ExportFormat,
    /// The output file.
    #[arg(long)]
    pub out: PathBuf,
    /// The noise figures for openvins and kalibr: a Kalibr `imu.yaml` (`allan --kalibr`);
    /// default: the figures in the device file (`calibrate --noise-from`).
    #[arg(long)]
    pub noise: Option<PathBuf>,
    /// The IMU's ROS topic (openvins, kalibr; default: the --noise file's, else /imu0).
    #[arg(long)]
    pub rostopic: Option<String>,
    /// The IMU's message rate, Hz (openvins, kalibr; default: the --noise file's).
    #[arg(long, value_parser = crate::input::positive_up_to(1e6))]
    pub update_rate: Option<f64>,
}

/// The noise figures: the --noise file's, else the device file's (the worst axis).
fn noise(args: &ExportArgs, dev: &DeviceCalibration) -> Result<KalibrImu> {
    let mut imu = match &args.noise {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            KalibrImu::from_yaml(&text).with_context(|| format!("{}", p.display()))?
        }
        None => {
            let rate = args.update_rate.with_context(|| {
                "give --update-rate HZ (or --noise imu.yaml, which has it)".to_string()
            })?;
            let mut imu = KalibrImu::new("/imu0", rate);
            for sensor in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
                let missing = || {
                    anyhow::anyhow!(
                        "{}: no {sensor} noise figures (white noise and random walk) in the file; give --noise imu.yaml (from `imu-calib allan --kalibr`) or calibrate with --noise-from",
                        args.calibration.display()
                    )
                };
                let f = dev
                    .sensor(sensor)
                    .and_then(|e| e.noise.as_ref())
                    .ok_or_else(missing)?;
                let rw = f.random_walk.ok_or_else(missing)?;
                let worst = |v: [f64; 3]| v.into_iter().fold(0.0, f64::max);
                let n = imu_calibrate::kalibr::SensorNoise::from_figures(
                    worst(f.white_noise_density),
                    worst(rw),
                );
                imu.set(sensor, &n);
            }
            imu
        }
    };
    if let Some(t) = &args.rostopic {
        imu.rostopic = t.clone();
    }
    if let Some(r) = args.update_rate {
        imu.update_rate = r;
    }
    Ok(imu)
}

/// Runs `export`.
pub fn run(args: &ExportArgs, quiet: bool, force: bool) -> Result<()> {
    let mut guard = Guard::new(force);
    guard
        .input(&args.calibration)
        .maybe_input(args.noise.as_deref());
    guard.output(&args.out)?;
    let dev = crate::apply::read_calibration(&args.calibration)?;
    let source = format!(
        "from `imu-calib export` of {} (imu-calib {})",
        args.calibration.display(),
        env!("CARGO_PKG_VERSION")
    );
    let text = match args.to {
        ExportFormat::Imucal => ImucalFerraris::from_device(&dev)?.to_json(),
        ExportFormat::Kalibr => noise(args, &dev)?.to_yaml(&source),
        ExportFormat::Openvins => {
            let imu = noise(args, &dev)?;
            let chain = OpenVinsChain::from_device(&dev, &imu)?;
            let mut comment = vec![source];
            for sensor in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
                match dev.sensor_calibration(sensor) {
                    Ok(c) => {
                        let b = c.calibration.b;
                        comment.push(format!(
                            "{sensor} bias (not a key of this file; OpenVINS estimates it online): [{:e}, {:e}, {:e}] {}",
                            b.x, b.y, b.z, c.units
                        ));
                    }
                    Err(_) => comment.push(format!("no {sensor} calibration: identity written")),
                }
            }
            chain.to_yaml(&comment.join("\n"))
        }
    };
    if dev.accelerometer.is_none() && dev.gyroscope.is_none() {
        bail!("{}: holds no calibration", args.calibration.display());
    }
    guard.write_bytes(&args.out, text.as_bytes())?;
    if !quiet {
        errln!("wrote {}", args.out.display());
    }
    Ok(())
}
