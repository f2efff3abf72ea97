//! `imu-calib apply`: correct a log with a calibration.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use imu_calibrate::device::DeviceCalibration;
use imu_calibrate::io::StreamKind;
use imu_calibrate::rewrite::OutputKind;

use crate::errln;
use crate::input::LogArgs;
use crate::output::Guard;

/// Arguments of `apply`.
#[derive(Args, Debug)]
pub struct ApplyArgs {
    /// The calibration: a device file (`calibrate --out`, any format version) or imucal's
    /// Ferraris JSON.
    pub calibration: PathBuf,
    /// The log to correct.
    pub log: PathBuf,
    /// Output: `.csv` (or `-`, standard output) for the corrected stream as text, anything
    /// else for an OARS SQLite copy with the streams corrected and everything else as it was.
    #[arg(long)]
    pub out: PathBuf,
    /// Correct only this sensor (default: every sensor the file calibrates).
    #[arg(long, value_enum)]
    pub sensor: Option<imu_calibrate::SensorKind>,
    #[command(flatten)]
    pub read: LogArgs,
}

/// The kind of file `out` is written as: CSV for `.csv` and standard output, else OARS.
pub fn output_kind(out: &Path) -> OutputKind {
    if crate::output::is_stdout(out) {
        OutputKind::Csv
    } else {
        OutputKind::for_path(out)
    }
}

/// Notes the streams a CSV output left out.
pub fn note_left_out(out: &Path, left_out: &[StreamKind], quiet: bool) {
    if !left_out.is_empty() && !quiet {
        let names: Vec<&str> = left_out.iter().map(|k| k.table()).collect();
        errln!(
            "note: {} holds one stream; left out: {}",
            out.display(),
            names.join(", ")
        );
    }
}

/// Reads a calibration file: a device calibration (any version, `calibrate --out`) or
/// imucal's Ferraris JSON.
pub fn read_calibration(path: &Path) -> Result<DeviceCalibration> {
    Ok(DeviceCalibration::read(path)?)
}

/// Runs `apply`.
pub fn run(args: &ApplyArgs, quiet: bool, guard: &mut Guard) -> Result<()> {
    if crate::output::is_stdout(&args.calibration) && crate::output::is_stdout(&args.log) {
        bail!("the calibration and the log cannot both be standard input (`-`)");
    }
    guard.input(&args.calibration);
    args.read.inputs(&args.log, guard);
    guard.check(&args.out)?;
    let dev = read_calibration(&args.calibration)?;
    let sensor = args.sensor;
    // A file that cannot be used fails before the log is read.
    dev.sensors_to_apply(sensor)
        .with_context(|| format!("{}", args.calibration.display()))?;
    let settings = args.read.source.settings()?;
    let bar = crate::progress::bar(quiet);
    let cb =
        |table: &str, done: u64, total: u64| crate::progress::advance(&bar, table, done, total);
    let mut applied = None;
    crate::output::write(guard, &args.out, |tmp| {
        applied = Some(dev.apply_to_file(
            &args.log,
            &settings,
            tmp,
            output_kind(&args.out),
            sensor,
            Some(&cb),
        )?);
        Ok(())
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let Some(applied) = applied else {
        return Ok(());
    };
    if quiet {
        return Ok(());
    }
    for s in &applied.missing {
        errln!("note: the log has no {s} stream; its calibration is not used");
    }
    if applied.rows_left > 0 {
        errln!(
            "note: {} rows with NaN, NULL or non-numeric values were left as they were",
            applied.rows_left
        );
    }
    note_left_out(&args.out, &applied.left_out, quiet);
    for s in &applied.streams {
        let c = &s.corrector;
        errln!(
            "corrected {} {} samples ({} model; readings in {}, written in {}) into {}",
            s.values,
            c.sensor(),
            c.model(),
            c.readings_unit(),
            imu_calibrate::Units::si(c.sensor()),
            args.out.display()
        );
    }
    Ok(())
}
