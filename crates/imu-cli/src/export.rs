//! `imu-calib export`: a calibration in the files other tools read (OpenVINS's
//! `kalibr_imu_chain.yaml`, Kalibr's `imu.yaml`, imucal's JSON).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use imu_calibrate::export::{ExportOptions, ExportTarget, export};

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
impl ExportFormat {
    /// The library's target.
    fn target(self) -> ExportTarget {
        match self {
            Self::Openvins => ExportTarget::OpenVins,
            Self::Kalibr => ExportTarget::Kalibr,
            Self::Imucal => ExportTarget::Imucal,
        }
    }
}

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
    /// The noise figures for openvins and kalibr, as `calibrate --noise-from` takes them: a
    /// Kalibr `imu.yaml` (`allan --kalibr`), or a still log of both sensors (each sensor's
    /// worst axis); default: the figures in the device file (`calibrate --noise-from`).
    #[arg(long)]
    pub noise_from: Option<PathBuf>,
    /// The IMU's ROS topic (openvins, kalibr; default: the --noise-from file's, else /imu0).
    #[arg(long)]
    pub rostopic: Option<String>,
    /// The IMU's message rate, Hz (openvins, kalibr; default: the --noise-from file's).
    #[arg(long, value_parser = crate::input::positive_up_to(1e6))]
    pub update_rate: Option<f64>,
}

/// Runs `export`.
pub fn run(args: &ExportArgs, quiet: bool, guard: &mut Guard) -> Result<()> {
    guard
        .input(&args.calibration)
        .maybe_input(args.noise_from.as_deref());
    guard.check(&args.out)?;
    let dev = crate::apply::read_calibration(&args.calibration)?;
    let mut o = ExportOptions::new(format!(
        "from `imu-calib export` of {} (imu-calib {})",
        args.calibration.display(),
        env!("CARGO_PKG_VERSION")
    ));
    if let Some(p) = &args.noise_from {
        o = o.noise_from(p, &dev)?;
    }
    o.rostopic = args.rostopic.clone();
    o.update_rate_hz = args.update_rate;
    let exported = export(&dev, args.to.target(), &o)
        .with_context(|| format!("{}", args.calibration.display()))?;
    crate::output::write_bytes(guard, &args.out, exported.text.as_bytes())?;
    if !quiet {
        for w in &exported.warnings {
            errln!("note: {}", crate::hint::warning_line(w));
        }
        errln!("wrote {}", args.out.display());
    }
    Ok(())
}
