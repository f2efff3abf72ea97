//! `imu-calib apply`: correct a log with a calibration.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use imu_calibrate::SensorKind;
use imu_calibrate::device::DeviceCalibration;
use imu_calibrate::io::{Correction, StreamKind, write_oars};
use imu_calibrate::nalgebra::Vector3;
use imu_calibrate::{Log, ReadOptions};
use imu_calibrate::{ReadingCorrector, SpecificForce};

use crate::errln;
use crate::input::{FormatArg, LogArgs};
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
    pub sensor: Option<crate::calibrate::SensorArg>,
    #[command(flatten)]
    pub read: LogArgs,
}

/// New values for some streams of a log.
pub type Updates = Vec<(StreamKind, Vec<Vector3<f64>>)>;

/// Writes `timestamp_ns,x,y,z` at full precision (shortest round-trip form), through the
/// `csv` crate.
fn write_csv(path: &Path, timestamps_ns: &[i64], values: &[Vector3<f64>]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
    w.write_record(["timestamp_ns", "x", "y", "z"])?;
    for (t, v) in timestamps_ns.iter().zip(values) {
        w.write_record([
            t.to_string(),
            v.x.to_string(),
            v.y.to_string(),
            v.z.to_string(),
        ])?;
    }
    w.flush()?;
    Ok(())
}

/// Reads the log (readings in g or deg/s converted to SI, units checked), computes new
/// values for some of its streams with `update`, and writes them to `out` (checked by
/// `guard` already): a `.csv` file for one stream, else an OARS
/// log. An OARS source is read and copied from one snapshot (a logger may still be writing
/// it), with every other table, column and row as it was; any other source becomes a new
/// OARS log. Returns the number of values written.
pub fn write_updated_log(
    guard: &mut Guard,
    read: &LogArgs,
    src: &Path,
    out: &Path,
    quiet: bool,
    update: impl FnOnce(&Log) -> Result<Updates>,
) -> Result<usize> {
    let is_csv = is_csv(out);
    let mut written = 0;
    if copies_snapshot(read, src, out)? {
        guard.write(out, |tmp| {
            let mut log = imu_calibrate::io::read_snapshot(src, tmp, &ReadOptions::default())
                .with_context(|| format!("reading {}", src.display()))?;
            read.convert_and_check(src, &mut log)?;
            let updates = update(&log)?;
            let mut corr = Vec::new();
            for (kind, values) in &updates {
                let s = &log.streams[kind];
                written += values.len();
                corr.push(Correction {
                    stream: *kind,
                    row_ids: &s.row_ids,
                    values,
                });
            }
            imu_calibrate::io::update_rows(tmp, &corr)
                .with_context(|| format!("writing {}", out.display()))
        })?;
        return Ok(written);
    }
    let log = read.read(src, quiet)?;
    let updates = update(&log)?;
    if is_csv {
        let [(kind, values)] = updates.as_slice() else {
            bail!(
                "a CSV output holds one stream; {} were corrected: write an SQLite log instead (an output name not ending in .csv)",
                updates.len()
            )
        };
        let others: Vec<&str> = log
            .streams
            .keys()
            .filter(|k| *k != kind)
            .map(|k| k.table())
            .collect();
        if !others.is_empty() && !quiet {
            errln!(
                "note: {} holds only the {kind} stream; left out: {}",
                out.display(),
                others.join(", ")
            );
        }
        let ts = &log.streams[kind].timestamps_ns;
        guard.write(out, |tmp| write_csv(tmp, ts, values))?;
        return Ok(values.len());
    }
    // A text log: a new OARS log holding the corrected streams.
    let mut copy = log;
    for (kind, values) in updates {
        if let Some(t) = copy.streams.get_mut(&kind) {
            written += values.len();
            t.samples = values;
        }
    }
    guard.write(out, |tmp| {
        write_oars(tmp, &copy).with_context(|| format!("writing {}", out.display()))
    })?;
    Ok(written)
}

/// A `.csv` output, or standard output (`-`), which gets the CSV text.
fn is_csv(out: &Path) -> bool {
    crate::output::is_stdout(out)
        || out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

/// Whether `out` is written as a copy of an OARS source's snapshot (else as a new log or a
/// CSV file).
fn copies_snapshot(read: &LogArgs, src: &Path, out: &Path) -> Result<bool> {
    Ok(!is_csv(out)
        && read.source.with.is_none()
        && matches!(read.source.format, FormatArg::Oars | FormatArg::Auto)
        && read.source.columns.is_none()
        && imu_calibrate::io::is_sqlite(src)
            .with_context(|| format!("reading {}", src.display()))?)
}

/// Reads a calibration file: a device calibration (any version, `calibrate --out`) or
/// imucal's Ferraris JSON.
pub fn read_calibration(path: &Path) -> Result<DeviceCalibration> {
    let text = crate::output::read_input_text(path)?;
    DeviceCalibration::from_any_json(&text).with_context(|| format!("{}", path.display()))
}

/// The specific force over the log for a gyroscope calibration with a g-sensitivity; the
/// gyroscope's readings must lie within a second of the accelerometer's.
fn specific_force(
    dev: &DeviceCalibration,
    log: &Log,
    gyro: &imu_calibrate::io::Stream,
    args: &ApplyArgs,
) -> Result<SpecificForce> {
    let f = dev
        .specific_force(log, args.read.unit(SensorKind::Accelerometer, log))
        .with_context(|| format!("{}", args.calibration.display()))?;
    const MAX_GAP_NS: i64 = 1_000_000_000;
    if let Some(t) = gyro
        .timestamps_ns
        .iter()
        .find(|t| f.gap_ns(**t) > MAX_GAP_NS)
    {
        bail!(
            "{}: the gyroscope reading at {t} ns is {:.1} s from the nearest accelerometer reading, and its calibration's g-sensitivity needs the specific force of that moment",
            args.log.display(),
            f.gap_ns(*t) as f64 * 1e-9
        );
    }
    Ok(f)
}

/// Runs `apply`.
pub fn run(args: &ApplyArgs, quiet: bool, force: bool) -> Result<()> {
    if crate::output::is_stdout(&args.calibration) && crate::output::is_stdout(&args.log) {
        bail!("the calibration and the log cannot both be standard input (`-`)");
    }
    let mut guard = Guard::new(force);
    guard.input(&args.calibration);
    args.read.inputs(&args.log, &mut guard);
    guard.output(&args.out)?;
    let dev = read_calibration(&args.calibration)?;
    let sensors: Vec<SensorKind> = match args.sensor {
        Some(s) => vec![s.kind()],
        None => [SensorKind::Accelerometer, SensorKind::Gyroscope]
            .into_iter()
            .filter(|s| dev.sensor(*s).is_some())
            .collect(),
    };
    // Each sensor's calibration, checked now (a file that cannot be used fails before the
    // log is read); its corrector is made for the log's unit once the log is read.
    for s in &sensors {
        dev.corrector(*s, None)
            .with_context(|| format!("{}", args.calibration.display()))?;
    }
    if sensors.is_empty() {
        bail!("{}: holds no calibration", args.calibration.display());
    }
    // The corrector of each sensor for the log's unit (refused where it is not the
    // calibration's) and the stream to correct; a sensor the log lacks is an error when
    // asked for, else skipped with a note.
    // A gyroscope calibration with a g-sensitivity takes each reading's specific force from
    // the log's accelerometer (corrected by the file's accelerometer calibration).
    let targets =
        |log: &Log| -> Result<Vec<(ReadingCorrector, StreamKind, Option<SpecificForce>)>> {
            let mut out = Vec::new();
            for sensor in &sensors {
                let Some(stream) = log.stream_for(*sensor) else {
                    if args.sensor.is_some() || sensors.len() == 1 {
                        bail!(
                            "{}: the log has no {sensor} stream to correct",
                            args.log.display(),
                        );
                    }
                    if !quiet {
                        errln!("note: the log has no {sensor} stream; its calibration is not used");
                    }
                    continue;
                };
                let c = dev
                    .corrector(*sensor, Some(args.read.unit(*sensor, log)))
                    .with_context(|| format!("{}", args.calibration.display()))?;
                let force = match c.g_sensitivity() {
                    Some(_) => Some(specific_force(&dev, log, stream, args)?),
                    None => None,
                };
                out.push((c, stream.kind, force));
            }
            Ok(out)
        };
    let mut done: Vec<(ReadingCorrector, usize)> = Vec::new();
    if copies_snapshot(&args.read, &args.log, &args.out)? {
        // Every reading of the stream's table is corrected, those the reader drops as
        // duplicates or out of order too: a corrected log never mixes raw and corrected rows.
        let mut left = 0;
        guard.write(&args.out, |tmp| {
            let mut log = imu_calibrate::io::read_snapshot(&args.log, tmp, &ReadOptions::default())
                .with_context(|| format!("reading {}", args.log.display()))?;
            args.read.convert_and_check(&args.log, &mut log)?;
            for (c, kind, force) in targets(&log)? {
                let (n, l) = imu_calibrate::io::map_rows(tmp, kind, |t, v| match &force {
                    None => Some(c.correct(&v)),
                    Some(f) => t.map(|t| c.correct_with_specific_force(&v, &f.at(t))),
                })
                .with_context(|| format!("writing {}", args.out.display()))?;
                left += l;
                done.push((c, n));
            }
            Ok(())
        })?;
        if left > 0 && !quiet {
            errln!("note: {left} rows with NaN, NULL or non-numeric values were left as they were");
        }
    } else {
        if is_csv(&args.out) && sensors.len() > 1 {
            bail!(
                "{}: holds both sensors' calibrations and a CSV output holds one stream: pass --sensor accel or --sensor gyro (or write an SQLite log)",
                args.calibration.display()
            );
        }
        write_updated_log(&mut guard, &args.read, &args.log, &args.out, quiet, |log| {
            let mut updates = Vec::new();
            for (c, kind, force) in targets(log)? {
                let stream = &log.streams[&kind];
                let corrected = match &force {
                    None => stream
                        .samples
                        .iter()
                        .map(|s| c.correct_converted(s))
                        .collect(),
                    Some(f) => stream
                        .samples
                        .iter()
                        .zip(&stream.timestamps_ns)
                        .map(|(s, t)| c.correct_converted_with_specific_force(s, &f.at(*t)))
                        .collect(),
                };
                done.push((c, stream.len()));
                updates.push((stream.kind, corrected));
            }
            Ok(updates)
        })?;
    }
    if !quiet {
        for (c, n) in done {
            errln!(
                "corrected {n} {} samples ({} model; readings in {}, written in {}) into {}",
                c.sensor(),
                c.model(),
                c.readings_unit(),
                imu_calibrate::Units::si(c.sensor()),
                args.out.display()
            );
        }
    }
    Ok(())
}
