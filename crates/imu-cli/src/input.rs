//! Reading a log and turning it into poses: the options every command shares.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::output::Guard;
use clap::{Args, ValueEnum};
use imu_io_oars::{
    Analysis, AnalysisOptions, ColumnSpec, Format, Log, ReadOptions, SegmentOptions, analyse,
    read_log,
};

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
            .maybe_input(self.mapping.as_deref());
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

    /// Reads the log (and the --with file), with a progress bar on a terminal.
    pub fn read(&self, path: &Path, quiet: bool) -> Result<Log> {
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
