//! Reading a log and turning it into poses: the options every command shares.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::output::Guard;
use clap::{Args, ValueEnum};
use imu_io_oars::{
    Analysis, AnalysisOptions, ColumnSpec, Format, Log, ReadOptions, SegmentOptions, StreamKind,
    analyse, read_log,
};
use imu_model::{InputUnit, SensorKind};

/// The formats `--format` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// SQLite files are read as OARS.
    Auto,
    /// The OARS SQLite layout.
    Oars,
    /// Text columns (give --columns, and --rate without a time column).
    Text,
    /// The Sensor Logger app's CSV export folder.
    SensorLogger,
    /// Google's GnssLogger text file.
    Gnsslogger,
    /// An SQLite log with other names, described by --mapping FILE.toml.
    Mapping,
}

/// `--units`: both sensors at once.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UnitsArg {
    /// m/s^2 and rad/s (unless --accel-units / --gyro-units say otherwise).
    Si,
    /// Raw ADC counts for both sensors.
    Counts,
}

fn unit_arg(s: &str) -> Result<InputUnit, String> {
    s.parse::<InputUnit>().map_err(|e| e.to_string())
}

/// How to read a log and find its poses.
#[derive(Args, Clone, Debug)]
pub struct LogArgs {
    /// Log format.
    #[arg(long, value_enum, default_value_t = FormatArg::Auto)]
    pub format: FormatArg,
    /// Text columns, e.g. `t,ax,ay,az` or `ax,ay,az,gx,gy,gz` (t in s; t_ms, t_ns; _ skips).
    #[arg(long)]
    pub columns: Option<String>,
    /// The TOML mapping of tables and columns, for --format mapping.
    #[arg(long)]
    pub mapping: Option<PathBuf>,
    /// Sample rate of a text file without a time column, Hz (0.001 to 1e6).
    #[arg(long, value_parser = in_range(imu_io_oars::MIN_RATE_HZ, imu_io_oars::MAX_RATE_HZ))]
    pub rate: Option<f64>,
    /// Moving-variance window of the static detector, s (above 0, at most 600).
    #[arg(long, default_value_t = 1.0, value_parser = positive_up_to(600.0))]
    pub window: f64,
    /// Still when the moving variance is below this many times the still-noise level
    /// (above 0, at most 1e6).
    #[arg(long, default_value_t = 6.0, value_parser = positive_up_to(1e6))]
    pub threshold_factor: f64,
    /// Take the still-noise level from an initial still period of this many seconds (above
    /// 0, at most 1e6).
    #[arg(long, value_parser = positive_up_to(1e6))]
    pub init_still: Option<f64>,
    /// Shortest static segment kept, s (above 0, at most 1e6).
    #[arg(long, default_value_t = 2.0, value_parser = positive_up_to(1e6))]
    pub min_duration: f64,
    /// Another file of the same recording, on the same clock, whose streams join the log's
    /// (for sets that write each sensor to its own file, e.g. the accelerometer in the log
    /// and the gyroscope here). Read with --with-columns when given, else like the log.
    #[arg(long)]
    pub with: Option<PathBuf>,
    /// Text columns of the --with file, e.g. `t,gx,gy,gz`.
    #[arg(long, requires = "with")]
    pub with_columns: Option<String>,
    /// Units of both sensors' readings at once: `si` or `counts` (--accel-units and
    /// --gyro-units override it per sensor).
    #[arg(long, value_enum)]
    pub units: Option<UnitsArg>,
    /// The accelerometer's unit: m/s^2, g (converted to m/s^2 on reading) or counts.
    /// Default: the logger's convention (Sensor Logger on iOS writes g), else m/s^2; always
    /// checked against the data.
    #[arg(long, value_parser = unit_arg)]
    pub accel_units: Option<InputUnit>,
    /// The still poses, given instead of detected: a CSV (`label,start_s,end_s`, times in
    /// seconds as `inspect` prints them; or `label,start_sample,end_sample`, indices of the
    /// accelerometer's samples) or JSON (`[{"label": ..., "start_s": ..., "end_s": ...}]`).
    /// Labels such as `x_p`/`x_a` or `z up` name the six-position faces. The detector
    /// checks them: a pose it did not find still is named.
    #[arg(long)]
    pub poses: Option<PathBuf>,
    /// The gyroscope's unit: rad/s, deg/s (converted to rad/s on reading) or counts.
    /// Default: rad/s; always checked against the data.
    #[arg(long, value_parser = unit_arg)]
    pub gyro_units: Option<InputUnit>,
}

/// A number parsed from a flag: finite, with the flag's own range checked by the callers.
fn number(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("`{s}` is not a finite number"))
    }
}

/// A flag value `lo <= v <= hi`.
pub fn in_range(lo: f64, hi: f64) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync {
    move |s| {
        let v = number(s)?;
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(format!(
                "{v} is out of range: give a value from {lo} to {hi}"
            ))
        }
    }
}

/// A flag value `0 < v <= hi`.
pub fn positive_up_to(hi: f64) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync {
    move |s| {
        let v = number(s)?;
        if v > 0.0 && v <= hi {
            Ok(v)
        } else {
            Err(format!(
                "{v} is out of range: give a value above 0 and at most {hi}"
            ))
        }
    }
}

/// An integer flag value `lo <= v <= hi`.
pub fn count_in(
    lo: usize,
    hi: usize,
) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync {
    move |s| {
        let v: usize = s
            .trim()
            .parse()
            .map_err(|_| format!("`{s}` is not a whole number"))?;
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(format!(
                "{v} is out of range: give a whole number from {lo} to {hi}"
            ))
        }
    }
}

impl LogArgs {
    /// Registers the files this reads (the log, --with, --mapping) as inputs of `guard`.
    pub fn inputs(&self, log: &Path, guard: &mut Guard) {
        guard
            .input(log)
            .maybe_input(self.with.as_deref())
            .maybe_input(self.mapping.as_deref())
            .maybe_input(self.poses.as_deref());
    }

    /// The reader the flags name.
    pub fn format(&self) -> Result<Format> {
        Ok(match (self.format, &self.columns) {
            (FormatArg::Text, None) => {
                bail!("--format text needs --columns (e.g. --columns t,ax,ay,az)")
            }
            (FormatArg::Text, Some(c)) | (FormatArg::Auto, Some(c)) => Format::Text {
                spec: c.parse::<ColumnSpec>()?,
                rate_hz: self.rate,
            },
            (FormatArg::Oars, _) => Format::Oars,
            (FormatArg::SensorLogger, _) => Format::SensorLogger,
            (FormatArg::Gnsslogger, _) => Format::GnssLogger,
            (FormatArg::Mapping, _) => match &self.mapping {
                Some(m) => Format::Mapping(m.clone()),
                None => bail!(
                    "--format mapping needs --mapping FILE.toml (see the imu-io-oars docs for its keys)"
                ),
            },
            (FormatArg::Auto, None) => Format::Auto,
        })
    }

    /// The unit of a sensor's readings as read: the flag, else `--units counts`, else the
    /// logger's convention (Sensor Logger on iOS: the accelerometer in g), else SI.
    pub fn unit(&self, sensor: SensorKind, log: &Log) -> InputUnit {
        let flag = match sensor {
            SensorKind::Accelerometer => self.accel_units,
            SensorKind::Gyroscope => self.gyro_units,
        };
        if let Some(u) = flag {
            return u;
        }
        if self.units == Some(UnitsArg::Counts) {
            return InputUnit::Counts;
        }
        let ios = log
            .meta
            .get("platform")
            .is_some_and(|p| p.eq_ignore_ascii_case("ios"));
        if ios && sensor == SensorKind::Accelerometer && self.units.is_none() {
            return InputUnit::StandardGravity;
        }
        InputUnit::si(sensor)
    }

    /// Converts the streams read in g or deg/s to SI, then checks every sensor's unit
    /// against its data.
    pub fn convert_and_check(&self, path: &Path, log: &mut Log) -> Result<()> {
        for sensor in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
            let unit = self.unit(sensor, log);
            unit.check_sensor(sensor)
                .map_err(|e| anyhow::anyhow!("--{}-units: {e}", sensor))?;
            let kinds: &[StreamKind] = match sensor {
                SensorKind::Accelerometer => &[
                    StreamKind::Accelerometer,
                    StreamKind::AccelerometerUncalibrated,
                ],
                SensorKind::Gyroscope => {
                    &[StreamKind::Gyroscope, StreamKind::GyroscopeUncalibrated]
                }
            };
            if let Some(k) = unit.to_si_factor().filter(|k| (k - 1.0).abs() > 0.0) {
                for kind in kinds {
                    if let Some(s) = log.streams.get_mut(kind) {
                        for v in &mut s.samples {
                            *v *= k;
                        }
                    }
                }
            }
            if let Some(s) = log.stream_for(sensor) {
                check_unit(path, sensor, unit, s)?;
            }
        }
        Ok(())
    }

    /// Reads the log (and the --with file), with a progress bar on a terminal; readings in
    /// g or deg/s come back in SI units, and every sensor's unit is checked against its data.
    pub fn read(&self, path: &Path, quiet: bool) -> Result<Log> {
        let mut log = self.read_raw(path, quiet)?;
        self.convert_and_check(path, &mut log)?;
        Ok(log)
    }

    /// Reads the log as stored, without unit conversion.
    fn read_raw(&self, path: &Path, quiet: bool) -> Result<Log> {
        let mut log = self.read_one(path, self.format()?, quiet)?;
        if let Some(with) = &self.with {
            let format = match &self.with_columns {
                Some(c) => Format::Text {
                    spec: c.parse::<ColumnSpec>()?,
                    rate_hz: self.rate,
                },
                None => self.format()?,
            };
            let other = self.read_one(with, format, quiet)?;
            log.merge(other)
                .with_context(|| format!("adding {} to {}", with.display(), path.display()))?;
        }
        Ok(log)
    }

    fn read_one(&self, path: &Path, format: Format, quiet: bool) -> Result<Log> {
        let bar = crate::progress::bar(quiet);
        let cb = |table: &str, done: u64, total: u64| {
            if let Some(b) = &bar {
                b.set_length(total);
                b.set_position(done);
                b.set_message(table.to_string());
            }
        };
        let opts = ReadOptions {
            progress: Some(&cb),
            ..Default::default()
        };
        let log =
            read_log(path, format, &opts).with_context(|| format!("reading {}", path.display()))?;
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        Ok(log)
    }

    /// Analysis options from the flags.
    pub fn analysis(&self) -> AnalysisOptions {
        AnalysisOptions {
            segment: SegmentOptions {
                window_s: self.window,
                threshold_factor: self.threshold_factor,
                initial_still_s: self.init_still,
                min_duration_s: self.min_duration,
                ..Default::default()
            },
            ..Default::default()
        }
    }

    /// Reads and analyses; with `--poses`, the user's segments replace the detector's, and
    /// the warnings name poses the detector did not find still.
    pub fn load_checked(&self, path: &Path, quiet: bool) -> Result<(Log, Analysis, Vec<String>)> {
        let (log, mut a) = self.load(path, quiet)?;
        let mut warnings = Vec::new();
        if let Some(file) = &self.poses {
            let accel = log
                .stream_for(SensorKind::Accelerometer)
                .with_context(|| format!("{}: no accelerometer stream", path.display()))?;
            let epoch = log
                .meta
                .get("time_base")
                .is_some_and(|t| t == "unix_epoch_ns");
            let origin = if epoch {
                log.streams
                    .values()
                    .filter_map(|s| s.span_ns())
                    .map(|s| s.0)
                    .min()
                    .unwrap_or(0)
            } else {
                0
            };
            let spans = read_pose_file(file, accel, origin)?;
            let excluded = imu_io_oars::merged_spans(&a.excluded);
            let (seg, still) = imu_io_oars::segments_from_spans(
                accel,
                log.stream_for(SensorKind::Gyroscope),
                &spans,
                &excluded,
                &a.segmentation,
            );
            for ((label, ..), f) in spans.iter().zip(&still) {
                if *f < 0.8 {
                    warnings.push(format!(
                        "pose `{label}` ({}): the detector found the device still in only {:.0} % of it; check that it was not moved",
                        file.display(),
                        f * 100.0
                    ));
                }
            }
            a.segmentation = seg;
        }
        Ok((log, a, warnings))
    }

    /// Reads and analyses.
    pub fn load(&self, path: &Path, quiet: bool) -> Result<(Log, Analysis)> {
        let log = self.read(path, quiet)?;
        if let (Some(init), Some((t0, t1))) = (
            self.init_still,
            log.stream_for(imu_model::SensorKind::Accelerometer)
                .and_then(|s| s.span_ns()),
        ) {
            let span_s = (t1 - t0) as f64 * 1e-9;
            if init > span_s {
                bail!(
                    "{}: --init-still {init} s is longer than the accelerometer's recording ({span_s:.1} s); give the length of the still period at its start",
                    path.display()
                );
            }
        }
        let a = analyse(&log, &self.analysis());
        Ok((log, a))
    }
}

/// The median of a slice (sorted in place); NaN when empty.
fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Checks a sensor's declared (or assumed) unit against what its readings look like, and
/// refuses to go on when they contradict it, naming the likely unit and the flag.
///
/// The accelerometer: the median magnitude over all samples (a calibration log is mostly
/// still) is about 9.8 in m/s^2, about 1 in g, and hundreds to tens of thousands in counts.
/// The gyroscope: in rad/s no gyroscope reads beyond 40 rad/s (the largest ranges are
/// 2000 deg/s = 35 rad/s), and a log whose median reading is above 2 rad/s (115 deg/s, all
/// the time) is not a recording in rad/s; deg/s data with any hand turn break the first,
/// counts usually both. (Deg/s data of a device that never turns fast can pass: declare
/// them.)
fn check_unit(
    path: &Path,
    sensor: SensorKind,
    unit: InputUnit,
    s: &imu_io_oars::Stream,
) -> Result<()> {
    let mut mags: Vec<f64> = s.samples.iter().map(|v| v.norm()).collect();
    if mags.is_empty() {
        return Ok(());
    }
    let med = median(&mut mags);
    let p999 = mags[((mags.len() - 1) as f64 * 0.999) as usize];
    let flag = format!("--{sensor}-units");
    match (sensor, unit) {
        (SensorKind::Accelerometer, InputUnit::Counts) => {
            if (7.0..13.0).contains(&med) || (0.7..1.3).contains(&med) {
                bail!(
                    "{}: the accelerometer was declared in counts but reads {med:.3} at rest, like {}; pass {flag} {}",
                    path.display(),
                    if med > 5.0 { "m/s^2" } else { "g" },
                    if med > 5.0 { "m/s^2" } else { "g" }
                );
            }
        }
        (SensorKind::Accelerometer, u) => {
            if !(7.0..13.0).contains(&med) {
                let declared = if u == InputUnit::StandardGravity {
                    "g (converted to m/s^2)"
                } else {
                    "m/s^2"
                };
                let likely = if (0.7..1.3).contains(&(med / u.to_si_factor().unwrap_or(1.0))) {
                    "g: pass --accel-units g".to_string()
                } else if med > 50.0 {
                    "raw counts: pass --accel-units counts (or --units counts)".to_string()
                } else if (7.0..13.0).contains(&(med / u.to_si_factor().unwrap_or(1.0))) {
                    "m/s^2: pass --accel-units m/s^2".to_string()
                } else {
                    "none of m/s^2, g or counts: check the log and its columns".to_string()
                };
                bail!(
                    "{}: the accelerometer reads {med:.4} at rest in {declared}, not about 9.8 m/s^2; the data look like {likely}",
                    path.display()
                );
            }
        }
        (SensorKind::Gyroscope, InputUnit::Counts) => {}
        (SensorKind::Gyroscope, _) => {
            if med > 2.0 || p999 > 40.0 {
                let likely = if p999 > 40.0 * 57.3 || med > 2.0 * 57.3 {
                    "raw counts: pass --gyro-units counts (or --units counts)"
                } else {
                    "deg/s: pass --gyro-units deg/s"
                };
                bail!(
                    "{}: the gyroscope reads {med:.3} rad/s when still (median) and {p999:.1} rad/s at its fastest (99.9th percentile): no phone gyroscope does that in rad/s; the data look like {likely}",
                    path.display()
                );
            }
        }
    }
    Ok(())
}

/// The named spans of a `--poses` file, in ns on the accelerometer's clock.
fn read_pose_file(
    file: &Path,
    accel: &imu_io_oars::Stream,
    origin_ns: i64,
) -> Result<Vec<(String, i64, i64)>> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let bad = |what: String| anyhow::anyhow!("{}: {what}", file.display());
    // Rows of (label, start, end, in samples?).
    let mut rows: Vec<(String, f64, f64, bool)> = Vec::new();
    if text.trim_start().starts_with('[') {
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(format!("not JSON ({e})")))?;
        for (i, p) in v.as_array().into_iter().flatten().enumerate() {
            let label = p["label"]
                .as_str()
                .map(str::to_string)
                .ok_or_else(|| bad(format!("pose {}: no `label`", i + 1)))?;
            let (s, e, samples) = match (
                p.get("start_s"),
                p.get("end_s"),
                p.get("start_sample"),
                p.get("end_sample"),
            ) {
                (Some(s), Some(e), _, _) => (s.as_f64(), e.as_f64(), false),
                (_, _, Some(s), Some(e)) => (s.as_f64(), e.as_f64(), true),
                _ => {
                    return Err(bad(format!(
                        "pose `{label}`: give start_s/end_s or start_sample/end_sample"
                    )));
                }
            };
            let (Some(s), Some(e)) = (s, e) else {
                return Err(bad(format!(
                    "pose `{label}`: the start and end must be numbers"
                )));
            };
            rows.push((label, s, e, samples));
        }
    } else {
        let mut lines = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'));
        let header: Vec<String> = lines
            .next()
            .ok_or_else(|| bad("empty".into()))?
            .split(',')
            .map(|h| h.trim().to_ascii_lowercase())
            .collect();
        let col = |names: &[&str]| header.iter().position(|h| names.contains(&h.as_str()));
        let label_c = col(&["label", "name", "pose"])
            .ok_or_else(|| bad("the header has no `label` column".into()))?;
        let (sc, ec, samples) = match (
            col(&["start_s", "start", "t0"]),
            col(&["end_s", "end", "t1"]),
        ) {
            (Some(s), Some(e)) => (s, e, false),
            _ => match (col(&["start_sample"]), col(&["end_sample"])) {
                (Some(s), Some(e)) => (s, e, true),
                _ => {
                    return Err(bad(
                        "the header needs start_s,end_s or start_sample,end_sample".into(),
                    ));
                }
            },
        };
        for (i, line) in lines.enumerate() {
            let f: Vec<&str> = line.split(',').map(str::trim).collect();
            let get = |c: usize| -> Result<f64> {
                f.get(c).and_then(|v| v.parse::<f64>().ok()).ok_or_else(|| {
                    bad(format!(
                        "row {}: `{line}`: not a number in column {}",
                        i + 2,
                        c + 1
                    ))
                })
            };
            let label = f.get(label_c).map(|s| s.to_string()).unwrap_or_default();
            rows.push((label, get(sc)?, get(ec)?, samples));
        }
    }
    if rows.is_empty() {
        return Err(bad("no poses".into()));
    }
    rows.into_iter()
        .map(|(label, s, e, samples)| {
            let (a, b) = if samples {
                let idx = |x: f64| -> Result<i64> {
                    let i = x as usize;
                    if x < 0.0 || x.fract() != 0.0 || i >= accel.len() {
                        return Err(bad(format!(
                            "pose `{label}`: sample {x} is not one of the accelerometer's 0..{}",
                            accel.len()
                        )));
                    }
                    Ok(accel.timestamps_ns[i])
                };
                (idx(s)?, idx(e)?)
            } else {
                if !(s.is_finite() && e.is_finite()) {
                    return Err(bad(format!("pose `{label}`: times must be finite")));
                }
                (
                    origin_ns + (s * 1e9).round() as i64,
                    origin_ns + (e * 1e9).round() as i64,
                )
            };
            if b <= a {
                return Err(bad(format!("pose `{label}`: it ends before it starts")));
            }
            Ok((label, a, b))
        })
        .collect()
}
