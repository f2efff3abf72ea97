//! Reading a log and turning it into poses: the options every command shares.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

use crate::output::Guard;
use clap::{Args, ValueEnum};
use imu_calibrate::units::DeclaredUnits;
use imu_calibrate::{AnalysisOptions, ColumnSpec, Format, Log, SegmentOptions};
use imu_calibrate::{InputUnit, SensorKind};
use imu_calibrate::{ReadSettings, Recording};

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
    #[command(flatten)]
    pub source: SourceArgs,
    #[command(flatten)]
    pub detect: DetectArgs,
    /// The still poses, given instead of detected: a CSV (`label,start_s,end_s`, times in
    /// seconds as `inspect` prints them; or accelerometer sample indices,
    /// `label,start_sample,end_sample_exclusive` or `...,end_sample_inclusive`) or JSON
    /// (`[{"label": ..., "start_s": ..., "end_s": ...}]`). Labels such as `x_p`/`x_a` or
    /// `z up` name the six-position faces. Each pose is its longest still stretch (the part
    /// left out is named); a pose with none is refused.
    #[arg(long)]
    pub poses: Option<PathBuf>,
    /// The still poses, from a column of the (text) log that labels each row with its pose,
    /// as imucal's annotated sessions do (`--poses-from-column part`): each run of rows with
    /// one label is a pose, checked as --poses are; rows with an empty label are in none, and
    /// imucal's rotation sections (`x_rot`, `y_rot`, `z_rot`) are turns, not poses.
    #[arg(long, value_name = "COLUMN", conflicts_with = "poses")]
    pub poses_from_column: Option<String>,
}

/// How to read a log: its reader and its units.
#[derive(Args, Clone, Debug)]
pub struct SourceArgs {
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
    #[arg(long, value_parser = in_range(imu_calibrate::io::MIN_RATE_HZ, imu_calibrate::io::MAX_RATE_HZ))]
    pub rate: Option<f64>,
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
    /// The gyroscope's unit: rad/s, deg/s (converted to rad/s on reading) or counts.
    /// Default: rad/s; always checked against the data.
    #[arg(long, value_parser = unit_arg)]
    pub gyro_units: Option<InputUnit>,
    /// A ROS bag's sensor_msgs/Imu topic (default: the bag's only one; `inspect` lists them).
    #[arg(long, value_name = "TOPIC", conflicts_with_all = ["accel_topic", "gyro_topic"])]
    pub topic: Option<String>,
    /// A ROS bag's topic whose messages carry the accelerometer alone (a device that
    /// publishes its sensors separately, as RealSense cameras do).
    #[arg(long, value_name = "TOPIC")]
    pub accel_topic: Option<String>,
    /// A ROS bag's topic whose messages carry the gyroscope alone.
    #[arg(long, value_name = "TOPIC")]
    pub gyro_topic: Option<String>,
}

/// How the static detector finds the still poses.
#[derive(Args, Clone, Debug)]
pub struct DetectArgs {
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
                "{} is out of range: give a value from {lo} to {hi}",
                s.trim()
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
                "{} is out of range: give a value above 0 and at most {hi}",
                s.trim()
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

impl SourceArgs {
    /// Registers the files this reads besides the log (--with, --mapping) as inputs of `guard`.
    pub fn inputs(&self, guard: &mut Guard) {
        guard
            .maybe_input(self.with.as_deref())
            .maybe_input(self.mapping.as_deref());
    }

    /// The reading settings (reader, --with file, units); analysis and poses by default.
    pub fn settings(&self) -> Result<ReadSettings> {
        let mut s = ReadSettings::with_format(self.format()?);
        if let Some(w) = &self.with {
            s.with = Some((w.clone(), self.with_format()?));
        }
        s.units = self.declared();
        s.text_rate_hz = self.rate;
        s.ros_topics.imu = self.topic.clone();
        s.ros_topics.accel = self.accel_topic.clone();
        s.ros_topics.gyro = self.gyro_topic.clone();
        Ok(s)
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

    /// The reader of the --with file.
    fn with_format(&self) -> Result<Format> {
        Ok(match &self.with_columns {
            Some(c) => Format::Text {
                spec: c.parse::<ColumnSpec>()?,
                rate_hz: self.rate,
            },
            None => self.format()?,
        })
    }

    /// The units the flags declare.
    pub fn declared(&self) -> DeclaredUnits {
        let mut u = match self.units {
            None => DeclaredUnits::default(),
            Some(UnitsArg::Si) => DeclaredUnits::si(),
            Some(UnitsArg::Counts) => DeclaredUnits::counts(),
        };
        if let Some(a) = self.accel_units {
            u = u.with(SensorKind::Accelerometer, a);
        }
        if let Some(g) = self.gyro_units {
            u = u.with(SensorKind::Gyroscope, g);
        }
        u
    }

    /// Reads the log (and the --with file), with a progress bar on a terminal; readings in
    /// g or deg/s come back in SI units, and every sensor's unit is checked against its data
    /// (returned: the unit each was read in).
    pub fn read(&self, path: &Path, quiet: bool) -> Result<(Log, [InputUnit; 2])> {
        let settings = self.settings()?;
        let bar = crate::progress::bar(quiet);
        let cb =
            |table: &str, done: u64, total: u64| crate::progress::advance(&bar, table, done, total);
        let read = settings
            .read_log(path, Some(&cb))
            .map_err(|e| reading(e, path))?;
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        Ok(read)
    }
}

/// A library error, with the file named where the error is the reader's.
pub fn reading(e: imu_calibrate::CalibrateError, path: &Path) -> anyhow::Error {
    match e {
        imu_calibrate::CalibrateError::Io(_) => {
            anyhow::Error::from(e).context(format!("reading {}", path.display()))
        }
        e => e.into(),
    }
}

impl DetectArgs {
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
}

impl LogArgs {
    /// Registers the files this reads (the log, --with, --mapping, --poses) as inputs of
    /// `guard`.
    pub fn inputs(&self, log: &Path, guard: &mut Guard) {
        guard.input(log).maybe_input(self.poses.as_deref());
        self.source.inputs(guard);
    }

    /// Everything the library needs to read a recording.
    pub fn settings(&self) -> Result<ReadSettings> {
        let mut s = self.source.settings()?;
        s.analysis = self.detect.analysis();
        s.poses = self.poses.clone();
        s.poses_from_column = self.poses_from_column.clone();
        Ok(s)
    }

    /// [`SourceArgs::read`].
    pub fn read(&self, path: &Path, quiet: bool) -> Result<(Log, [InputUnit; 2])> {
        self.source.read(path, quiet)
    }

    /// Reads, converts, checks and analyses a recording (with `--poses`, the user's poses
    /// replace the detector's), with a progress bar on a terminal.
    pub fn recording(&self, path: &Path, quiet: bool) -> Result<Recording> {
        self.recording_with(path, quiet, self.settings()?)
    }

    fn recording_with(
        &self,
        path: &Path,
        quiet: bool,
        settings: ReadSettings,
    ) -> Result<Recording> {
        let bar = crate::progress::bar(quiet);
        let cb =
            |table: &str, done: u64, total: u64| crate::progress::advance(&bar, table, done, total);
        let rec = Recording::read_with_progress(path, &settings, Some(&cb))
            .map_err(|e| reading(e, path))?;
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        Ok(rec)
    }
}
