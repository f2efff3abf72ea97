//! A log written again with new values for some of its streams: a calibration applied
//! ([`DeviceCalibration::apply_to_file`]) or the readings denoised ([`rewrite_log`]).
//!
//! The output is one stream as CSV text (`timestamp_ns,x,y,z`), or an OARS SQLite log. An
//! OARS source is read and copied from one snapshot (a logger may still be writing it), with
//! every other table, column and row as it was; any other source becomes a new OARS log of
//! its streams. Every function writes to a path that must not exist yet: the caller's
//! staging file, which it moves into place once the whole output is written.
//!
//! ```
//! use imu_calibrate::device::DeviceCalibration;
//! use imu_calibrate::rewrite::OutputKind;
//! use imu_calibrate::{calibrate, Recording, ReadSettings, SensorKind, Settings};
//! # let (t, v) = imu_calibrate::doc_support::attitudes();
//! let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
//! let dev = DeviceCalibration::from_report(&calibrate(&rec, &Settings::new(SensorKind::Accelerometer))?)?;
//! let dir = tempfile::tempdir().unwrap();
//! let log = dir.path().join("log.csv");
//! let mut text = String::from("t,ax,ay,az\n");
//! for (t, v) in t.iter().zip(&v) {
//!     text += &format!("{},{},{},{}\n", *t as f64 * 1e-9, v[0], v[1], v[2]); // t in s
//! }
//! std::fs::write(&log, text).unwrap();
//! let settings = ReadSettings::with_format(imu_calibrate::Format::Text {
//!     spec: "t,ax,ay,az".parse()?,
//!     rate_hz: None,
//! });
//! let out = dir.path().join("corrected.csv");
//! let applied = dev.apply_to_file(&log, &settings, &out, OutputKind::Csv, None, None)?;
//! assert_eq!(applied.streams[0].values, t.len());
//! let written = std::fs::read_to_string(&out).unwrap();
//! let mut lines = written.lines();
//! assert_eq!(lines.next(), Some("timestamp_ns,x,y,z"));
//! // The corrected readings of a still device measure gravity.
//! let row: Vec<f64> = lines.next().unwrap().split(',').map(|f| f.parse().unwrap()).collect();
//! assert!((row[1..].iter().map(|x| x * x).sum::<f64>().sqrt() - 9.80665).abs() < 0.03);
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use std::path::Path;

use imu_io_oars::{Log, StreamKind};
use imu_model::nalgebra::Vector3;
use imu_model::{InputUnit, SensorKind};

use crate::apply::{ReadingCorrector, SpecificForce};
use crate::device::DeviceCalibration;
use crate::recording::ReadSettings;
use crate::{CalibrateError, Hint, Setting};

/// The file a rewritten log is written as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum OutputKind {
    /// One stream as `timestamp_ns,x,y,z` text, at full precision.
    Csv,
    /// An OARS SQLite log (feature `sqlite`).
    Oars,
}

impl OutputKind {
    /// CSV for a name ending in `.csv` (any case), else OARS.
    pub fn for_path(path: &Path) -> Self {
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
        {
            Self::Csv
        } else {
            Self::Oars
        }
    }
}

/// What [`rewrite_log`] wrote.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct Rewritten {
    /// Values written, over all streams.
    pub values: usize,
    /// The log's streams a CSV output does not hold.
    pub left_out: Vec<StreamKind>,
}

/// The greatest time between a gyroscope reading and the nearest accelerometer reading for
/// which a g-sensitivity correction interpolates the specific force, ns.
pub const MAX_SPECIFIC_FORCE_GAP_NS: i64 = 1_000_000_000;

/// Reads the log at `src` (its readings in g or deg/s converted to SI, units checked), lets
/// `update` give some of its streams new values in place (one per reading: a stream keeps
/// its length) and name them, and writes the log with them to `dest` (which must not
/// exist): one stream as CSV, or an OARS log.
pub fn rewrite_log(
    src: &Path,
    settings: &ReadSettings,
    dest: &Path,
    kind: OutputKind,
    progress: Option<imu_io_oars::Progress<'_>>,
    update: impl FnOnce(&mut Log, [InputUnit; 2]) -> Result<Vec<StreamKind>, CalibrateError>,
) -> Result<Rewritten, CalibrateError> {
    #[cfg(feature = "sqlite")]
    if copies_snapshot(src, settings, kind)? {
        let (mut log, units) = read_snapshot(src, settings, dest, progress)?;
        let updated = updated_streams(&mut log, units, update)?;
        let corr: Vec<_> = updated
            .iter()
            .map(|k| imu_io_oars::Correction {
                stream: *k,
                row_ids: &log.streams[k].row_ids,
                values: &log.streams[k].samples,
            })
            .collect();
        imu_io_oars::update_rows(dest, &corr)?;
        return Ok(Rewritten {
            values: updated.iter().map(|k| log.streams[k].len()).sum(),
            left_out: Vec::new(),
        });
    }
    let (mut log, units) = settings.read_log(src, progress)?;
    let updated = updated_streams(&mut log, units, update)?;
    write_new(&log, &updated, dest, kind)
}

/// Runs `update` on the log; the streams it names, each once, every one in the log with as
/// many values as before.
fn updated_streams(
    log: &mut Log,
    units: [InputUnit; 2],
    update: impl FnOnce(&mut Log, [InputUnit; 2]) -> Result<Vec<StreamKind>, CalibrateError>,
) -> Result<Vec<StreamKind>, CalibrateError> {
    let lengths: Vec<(StreamKind, usize, usize)> = log
        .streams
        .iter()
        .map(|(k, s)| (*k, s.timestamps_ns.len(), s.samples.len()))
        .collect();
    let mut updated = update(log, units)?;
    updated.sort();
    updated.dedup();
    for (k, t, n) in lengths {
        let s = log.streams.get(&k);
        if s.map(|s| (s.timestamps_ns.len(), s.samples.len())) != Some((t, n)) {
            return Err(CalibrateError::InvalidInput(format!(
                "the {k} stream changed its length or went away while its values were replaced"
            )));
        }
    }
    if let Some(k) = updated.iter().find(|k| !log.streams.contains_key(k)) {
        return Err(CalibrateError::InvalidInput(format!(
            "new values for a {k} stream the log does not hold"
        )));
    }
    Ok(updated)
}

/// Writes `log`, whose `updated` streams hold new values, as a new file.
fn write_new(
    log: &Log,
    updated: &[StreamKind],
    dest: &Path,
    kind: OutputKind,
) -> Result<Rewritten, CalibrateError> {
    match kind {
        OutputKind::Csv => {
            let [u] = updated else {
                return Err(CalibrateError::InvalidInput(format!(
                    "a CSV output holds one stream and {} are written: write an SQLite log instead",
                    updated.len()
                )));
            };
            let s = &log.streams[u];
            write_csv(dest, &s.timestamps_ns, &s.samples)?;
            Ok(Rewritten {
                values: s.len(),
                left_out: log.streams.keys().filter(|k| *k != u).copied().collect(),
            })
        }
        #[cfg(feature = "sqlite")]
        OutputKind::Oars => {
            let values = updated.iter().map(|k| log.streams[k].len()).sum();
            imu_io_oars::write_oars(dest, log)?;
            Ok(Rewritten {
                values,
                left_out: Vec::new(),
            })
        }
        #[cfg(not(feature = "sqlite"))]
        OutputKind::Oars => Err(CalibrateError::InvalidInput(
            "writing an SQLite log needs imu-calibrate's `sqlite` feature: write CSV instead"
                .into(),
        )),
    }
}

/// Writes `timestamp_ns,x,y,z` at full precision (the shortest form that reads back the
/// same number).
fn write_csv(
    path: &Path,
    timestamps_ns: &[i64],
    values: &[Vector3<f64>],
) -> Result<(), CalibrateError> {
    let failed = |source: std::io::Error| {
        CalibrateError::Io(imu_io_oars::IoError::Write {
            path: path.to_path_buf(),
            source,
        })
    };
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(failed)?;
    let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file));
    let csv_failed = |e: csv::Error| failed(e.into());
    w.write_record(["timestamp_ns", "x", "y", "z"])
        .map_err(csv_failed)?;
    for (t, v) in timestamps_ns.iter().zip(values) {
        w.write_record([
            t.to_string(),
            v.x.to_string(),
            v.y.to_string(),
            v.z.to_string(),
        ])
        .map_err(csv_failed)?;
    }
    w.flush().map_err(failed)
}

/// Whether an output of `kind` is a copy of an OARS source's snapshot: the source is an
/// SQLite file read as OARS, with no other file joined to it.
#[cfg(feature = "sqlite")]
fn copies_snapshot(
    src: &Path,
    settings: &ReadSettings,
    kind: OutputKind,
) -> Result<bool, CalibrateError> {
    Ok(kind == OutputKind::Oars
        && settings.with.is_none()
        && matches!(
            settings.format,
            imu_io_oars::Format::Oars | imu_io_oars::Format::Auto
        )
        && imu_io_oars::is_sqlite(src)?)
}

/// Copies the OARS source's snapshot to `dest` and reads it, converted and checked.
#[cfg(feature = "sqlite")]
fn read_snapshot(
    src: &Path,
    settings: &ReadSettings,
    dest: &Path,
    progress: Option<imu_io_oars::Progress<'_>>,
) -> Result<(Log, [InputUnit; 2]), CalibrateError> {
    let opts = imu_io_oars::ReadOptions {
        progress,
        ..Default::default()
    };
    let mut log = imu_io_oars::read_snapshot(src, dest, &opts)?;
    let units =
        crate::units::convert_and_check(&src.display().to_string(), &mut log, &settings.units)?;
    Ok((log, units))
}

/// One stream a calibration corrected.
#[derive(Clone, Copy, Debug)]
#[non_exhaustive]
pub struct AppliedStream {
    /// The corrector used (sensor, model, the readings' unit, the output's units).
    pub corrector: ReadingCorrector,
    /// Readings corrected.
    pub values: usize,
}

/// What [`DeviceCalibration::apply_to_file`] did.
#[derive(Clone, Debug, Default)]
#[non_exhaustive]
pub struct Applied {
    /// The streams corrected.
    pub streams: Vec<AppliedStream>,
    /// Sensors the file calibrates that the log has no stream of (their calibration unused).
    pub missing: Vec<SensorKind>,
    /// Rows of an OARS copy left as they were: NaN, NULL or not numbers.
    pub rows_left: usize,
    /// The log's streams a CSV output does not hold.
    pub left_out: Vec<StreamKind>,
}

/// One stream to correct: its corrector and, for a g-sensitivity, the specific force.
struct Target {
    corrector: ReadingCorrector,
    kind: StreamKind,
    force: Option<SpecificForce>,
}

impl DeviceCalibration {
    /// The sensors `apply_to_file` corrects: `sensor`, else every sensor the file
    /// calibrates; each one's calibration checked usable.
    pub fn sensors_to_apply(
        &self,
        sensor: Option<SensorKind>,
    ) -> Result<Vec<SensorKind>, CalibrateError> {
        let sensors: Vec<SensorKind> = match sensor {
            Some(s) => vec![s],
            None => [SensorKind::Accelerometer, SensorKind::Gyroscope]
                .into_iter()
                .filter(|s| self.sensor(*s).is_some())
                .collect(),
        };
        if sensors.is_empty() {
            return Err(CalibrateError::InvalidInput(
                "the calibration file holds no sensor's calibration".into(),
            ));
        }
        for s in &sensors {
            self.corrector(*s, None)?;
        }
        Ok(sensors)
    }

    /// Corrects the log at `src` (read with `settings`: its format, joined file and units)
    /// with this calibration (`progress(table, rows read, rows in all)` during long reads), written to `dest` (which must not exist) as `kind`: `sensor`'s
    /// stream, else every stream this file calibrates. Each sensor's readings must be in a
    /// unit its calibration was made in (SI, or counts); a gyroscope calibration with a
    /// g-sensitivity takes each reading's specific force from the log's accelerometer
    /// (corrected by this file's accelerometer calibration), which must have a reading
    /// within [`MAX_SPECIFIC_FORCE_GAP_NS`]. An OARS copy corrects every reading of a
    /// stream's table, those the reader drops as duplicates or out of order too: a corrected
    /// log never mixes raw and corrected rows.
    pub fn apply_to_file(
        &self,
        src: &Path,
        settings: &ReadSettings,
        dest: &Path,
        kind: OutputKind,
        sensor: Option<SensorKind>,
        progress: Option<imu_io_oars::Progress<'_>>,
    ) -> Result<Applied, CalibrateError> {
        let sensors = self.sensors_to_apply(sensor)?;
        if kind == OutputKind::Csv && sensors.len() > 1 {
            return Err(CalibrateError::NeedsSetting {
                detail: "the file holds both sensors' calibrations and a CSV output holds one stream: name the sensor to correct, or write an SQLite log".into(),
                hint: Hint::new(Setting::Sensor),
            });
        }
        let name = src.display().to_string();
        let explicit = sensor.is_some() || sensors.len() == 1;
        let mut applied = Applied::default();
        #[cfg(feature = "sqlite")]
        if copies_snapshot(src, settings, kind)? {
            let (log, units) = read_snapshot(src, settings, dest, progress)?;
            for t in self.targets(&log, units, &sensors, explicit, &name, &mut applied)? {
                let (c, force) = (t.corrector, &t.force);
                // The first implausible correction stops the copy (the closure cannot).
                let bad: std::cell::Cell<Option<(Option<i64>, Vector3<f64>)>> =
                    std::cell::Cell::new(None);
                let mapped = imu_io_oars::map_rows(dest, t.kind, |time, v| {
                    let out = match force {
                        None => Some(c.correct(&v)),
                        Some(f) => time.map(|time| c.correct_with_specific_force(&v, &f.at(time))),
                    }?;
                    if bad.get().is_none() && !c.plausible(&out) {
                        bad.set(Some((time, out)));
                    }
                    bad.get().is_none().then_some(out)
                });
                if let Some((time, v)) = bad.get() {
                    let _ = std::fs::remove_file(dest);
                    let at = time.map_or(format!("{name}: a row"), |t| {
                        format!("{name}: the reading at {t} ns")
                    });
                    return Err(c.implausible(&at, &v));
                }
                let (n, left) = mapped?;
                applied.rows_left += left;
                applied.streams.push(AppliedStream {
                    corrector: c,
                    values: n,
                });
            }
            return Ok(applied);
        }
        let (log, units) = settings.read_log(src, progress)?;
        let mut updates = Vec::new();
        for t in self.targets(&log, units, &sensors, explicit, &name, &mut applied)? {
            let s = &log.streams[&t.kind];
            let c = t.corrector;
            let values: Vec<Vector3<f64>> = match &t.force {
                None => s.samples.iter().map(|v| c.correct_converted(v)).collect(),
                Some(f) => s
                    .samples
                    .iter()
                    .zip(&s.timestamps_ns)
                    .map(|(v, time)| c.correct_converted_with_specific_force(v, &f.at(*time)))
                    .collect(),
            };
            if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !c.plausible(v)) {
                return Err(c.implausible(
                    &format!("{name}: the reading at {} ns", s.timestamps_ns[i]),
                    v,
                ));
            }
            applied.streams.push(AppliedStream {
                corrector: c,
                values: values.len(),
            });
            updates.push((t.kind, values));
        }
        let mut log = log;
        let mut kinds = Vec::with_capacity(updates.len());
        for (k, values) in updates {
            if let Some(s) = log.streams.get_mut(&k) {
                s.samples = values;
                kinds.push(k);
            }
        }
        applied.left_out = write_new(&log, &kinds, dest, kind)?.left_out;
        Ok(applied)
    }

    /// The corrector and stream of each sensor for the log's units; a sensor the log lacks
    /// is an error when it was asked for, else noted in `applied.missing`.
    fn targets(
        &self,
        log: &Log,
        units: [InputUnit; 2],
        sensors: &[SensorKind],
        explicit: bool,
        name: &str,
        applied: &mut Applied,
    ) -> Result<Vec<Target>, CalibrateError> {
        let unit = |s: SensorKind| crate::units::of_sensor(units, s);
        let mut out = Vec::new();
        for &sensor in sensors {
            let Some(stream) = log.stream_for(sensor) else {
                if explicit {
                    return Err(CalibrateError::NoStream {
                        source_name: name.to_string(),
                        sensor,
                    });
                }
                applied.missing.push(sensor);
                continue;
            };
            let corrector = self.corrector(sensor, Some(unit(sensor)))?;
            let force = match corrector.g_sensitivity() {
                None => None,
                Some(_) => {
                    let f = self.specific_force(log, unit(SensorKind::Accelerometer))?;
                    if let Some(t) = stream
                        .timestamps_ns
                        .iter()
                        .find(|t| f.gap_ns(**t) > MAX_SPECIFIC_FORCE_GAP_NS)
                    {
                        return Err(CalibrateError::InvalidInput(format!(
                            "{name}: the gyroscope reading at {t} ns is {:.1} s from the nearest accelerometer reading, and its calibration's g-sensitivity needs the specific force of that moment",
                            f.gap_ns(*t) as f64 * 1e-9
                        )));
                    }
                    Some(f)
                }
            };
            out.push(Target {
                corrector,
                kind: stream.kind,
                force,
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A text log and a settings to read it with.
    fn text_log(dir: &Path) -> (std::path::PathBuf, ReadSettings) {
        let (t, v) = crate::doc_support::attitudes();
        let mut text = String::from("t,ax,ay,az\n");
        for (t, v) in t.iter().zip(&v) {
            text += &format!("{},{},{},{}\n", *t as f64 * 1e-9, v[0], v[1], v[2]);
        }
        let path = dir.join("log.csv");
        std::fs::write(&path, text).unwrap();
        let settings = ReadSettings::with_format(imu_io_oars::Format::Text {
            spec: "t,ax,ay,az".parse().unwrap(),
            rate_hz: None,
        });
        (path, settings)
    }

    /// New values in place are what is written; a stream whose length changes, or one the
    /// log does not hold, is an error and nothing is written.
    #[test]
    fn new_values_are_written_and_a_changed_length_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (src, settings) = text_log(dir.path());
        let out = dir.path().join("out.csv");
        let written = rewrite_log(&src, &settings, &out, OutputKind::Csv, None, |log, _| {
            let s = log.streams.get_mut(&StreamKind::Accelerometer).unwrap();
            s.samples.iter_mut().for_each(|v| *v *= 2.0);
            Ok(vec![StreamKind::Accelerometer])
        })
        .unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        assert_eq!(text.lines().count(), written.values + 1);
        let (_, v) = crate::doc_support::attitudes();
        let row: Vec<f64> = text
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .map(|f| f.parse().unwrap())
            .collect();
        assert_eq!(
            row[1].to_bits(),
            (2.0 * v[0][0]).to_bits(),
            "written exactly"
        );
        type Change = fn(&mut Log) -> Vec<StreamKind>;
        let changes: [(&str, Change); 3] = [
            ("shorter", |log| {
                log.streams
                    .get_mut(&StreamKind::Accelerometer)
                    .unwrap()
                    .samples
                    .pop();
                vec![StreamKind::Accelerometer]
            }),
            ("longer times", |log| {
                log.streams
                    .get_mut(&StreamKind::Accelerometer)
                    .unwrap()
                    .timestamps_ns
                    .push(0);
                vec![StreamKind::Accelerometer]
            }),
            ("absent", |_| vec![StreamKind::Gyroscope]),
        ];
        for (what, change) in changes {
            let out = dir.path().join(format!("{what}.csv"));
            let r = rewrite_log(&src, &settings, &out, OutputKind::Csv, None, |log, _| {
                Ok(change(log))
            });
            assert!(
                matches!(r, Err(CalibrateError::InvalidInput(_))),
                "{what}: {r:?}"
            );
            assert!(!out.exists(), "{what}: written");
        }
    }
}
