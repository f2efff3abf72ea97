//! `imu-calib apply`: correct a log with a calibration.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use imu_io_oars::{Correction, Log, Stream, write_corrected_copy, write_oars};
use imu_model::SensorCalibration;
use imu_model::nalgebra::Vector3;

use crate::input::LogArgs;

/// Arguments of `apply`.
#[derive(Args, Debug)]
pub struct ApplyArgs {
    /// The calibration JSON (`calibrate --out`).
    pub calibration: PathBuf,
    /// The log to correct.
    pub log: PathBuf,
    /// Output: `.csv` for the corrected stream as text, anything else for an OARS SQLite copy
    /// with the stream corrected and everything else as it was.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub read: LogArgs,
}

/// Writes `timestamp_ns,x,y,z` at full precision.
pub fn write_csv(path: &Path, s: &Stream, values: &[Vector3<f64>]) -> Result<()> {
    if path.exists() {
        bail!(
            "{}: exists already; choose another output or remove it first",
            path.display()
        );
    }
    let mut out = String::with_capacity(values.len() * 64);
    out.push_str("timestamp_ns,x,y,z\n");
    for (t, v) in s.timestamps_ns.iter().zip(values) {
        out.push_str(&format!("{t},{},{},{}\n", v.x, v.y, v.z));
    }
    std::fs::write(path, out).with_context(|| format!("writing {}", path.display()))
}

/// Writes corrected values of some streams, as a CSV (one stream) or a log.
pub fn write_corrected(
    src: &Path,
    log: &Log,
    out: &Path,
    updates: &[(&Stream, Vec<Vector3<f64>>)],
) -> Result<()> {
    let is_csv = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    if is_csv {
        let [(s, v)] = updates else {
            bail!(
                "a CSV output holds one stream; {} were corrected",
                updates.len()
            )
        };
        return write_csv(out, s, v);
    }
    let have_rows = updates.iter().all(|(s, _)| s.row_ids.len() == s.len());
    if have_rows {
        let corr: Vec<Correction<'_>> = updates
            .iter()
            .map(|(s, v)| Correction {
                stream: s.kind,
                row_ids: &s.row_ids,
                values: v,
            })
            .collect();
        write_corrected_copy(src, out, &corr)?;
    } else {
        // A text log: write a new OARS log holding the corrected streams.
        let mut copy = log.clone();
        for (s, v) in updates {
            if let Some(t) = copy.streams.get_mut(&s.kind) {
                t.samples = v.clone();
            }
        }
        write_oars(out, &copy)?;
    }
    Ok(())
}

/// Runs `apply`.
pub fn run(args: &ApplyArgs, quiet: bool) -> Result<()> {
    let text = std::fs::read_to_string(&args.calibration)
        .with_context(|| format!("reading {}", args.calibration.display()))?;
    let cal: SensorCalibration = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: not a calibration file (write one with `calibrate --out`)",
            args.calibration.display()
        )
    })?;
    let log = args.read.read(&args.log, quiet)?;
    let Some(stream) = log.stream_for(cal.sensor) else {
        bail!(
            "{}: the log has no {} stream to correct",
            args.log.display(),
            cal.sensor
        );
    };
    let c = cal.calibration.corrector()?;
    let corrected: Vec<Vector3<f64>> = stream.samples.iter().map(|s| c.correct(s)).collect();
    write_corrected(&args.log, &log, &args.out, &[(stream, corrected)])?;
    if !quiet {
        eprintln!(
            "corrected {} {} samples ({} model) into {}",
            stream.len(),
            stream.kind,
            cal.model,
            args.out.display()
        );
    }
    Ok(())
}
