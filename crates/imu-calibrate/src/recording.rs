//! A recording ready to calibrate from: streams in SI units (or counts), checked, cleaned,
//! analysed, with its still segments.

use std::path::{Path, PathBuf};

use imu_io_oars::{
    Analysis, AnalysisOptions, Format, Log, ReadOptions, Stream, StreamKind, analyse, sanitize,
};
use imu_model::nalgebra::Vector3;
use imu_model::{InputUnit, SensorKind};

use crate::poses::{pose_spans_from_column, read_pose_file};
use crate::units::{DeclaredUnits, convert_and_check};
use crate::{CalibrateError, Hint, PoseSpan, Setting, Warning, WarningCode};

/// How to read a log file into a [`Recording`].
#[derive(Clone, Debug, Default)]
#[non_exhaustive]
pub struct ReadSettings {
    /// The reader (default: decided from the file).
    pub format: Format,
    /// Another file of the same recording, on the same clock, whose streams join the log's
    /// (for sets that write each sensor to its own file), with its reader.
    pub with: Option<(PathBuf, Format)>,
    /// The units of the readings.
    pub units: DeclaredUnits,
    /// Cleaning and segmentation.
    pub analysis: AnalysisOptions,
    /// The still poses, given instead of detected ([`read_pose_file`]).
    pub poses: Option<PathBuf>,
    /// The name of a column of the (text) log that labels its rows with the pose they belong
    /// to, as imucal's annotated sessions do (`part`): each run of one label is a given
    /// pose ([`crate::pose_spans_from_column`]); rows with an empty label are in none.
    pub poses_from_column: Option<String>,
    /// The sample rate of a text table whose header names its columns but no time column
    /// (read with [`Format::Auto`]), Hz.
    pub text_rate_hz: Option<f64>,
    /// A ROS bag's topics to read (default: its one `sensor_msgs/Imu` topic).
    pub ros_topics: RosTopicNames,
    /// Threads a long text log's lines are parsed on (default or 0: the available cores; a
    /// [`crate::request::CalibrationRequest`] gives its fits' number). The log read is the same
    /// whatever their number.
    pub threads: Option<usize>,
}

/// The topics of a ROS bag to read, by name (all `None`: the bag's one `sensor_msgs/Imu`
/// topic).
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct RosTopicNames {
    /// The `sensor_msgs/Imu` topic that gives both sensors.
    pub imu: Option<String>,
    /// A topic whose messages' `linear_acceleration` is the accelerometer (a device that
    /// publishes its sensors separately).
    pub accel: Option<String>,
    /// A topic whose messages' `angular_velocity` is the gyroscope.
    pub gyro: Option<String>,
}

impl RosTopicNames {
    /// The names as the reader takes them.
    pub fn as_topics(&self) -> imu_io_oars::RosTopics<'_> {
        imu_io_oars::RosTopics {
            imu: self.imu.as_deref(),
            accel: self.accel.as_deref(),
            gyro: self.gyro.as_deref(),
        }
    }
}

impl ReadSettings {
    /// Settings with this reader and everything else by default.
    pub fn with_format(format: Format) -> Self {
        Self {
            format,
            ..Self::default()
        }
    }

    /// Reads the log at `path` and the `with` file joined to it, readings in g or deg/s
    /// converted to SI and every sensor's unit checked against its data (not analysed);
    /// with the unit each sensor was read in.
    pub fn read_log(
        &self,
        path: &Path,
        progress: Option<imu_io_oars::Progress<'_>>,
    ) -> Result<(Log, [InputUnit; 2]), CalibrateError> {
        let mut log = self.read_joined(path, progress)?;
        let units = convert_and_check(&path.display().to_string(), &mut log, &self.units)?;
        Ok((log, units))
    }

    /// The log at `path` with the `with` file's streams joined, as read.
    fn read_joined(
        &self,
        path: &Path,
        progress: Option<imu_io_oars::Progress<'_>>,
    ) -> Result<Log, CalibrateError> {
        let opts = ReadOptions {
            progress,
            text_rate_hz: self.text_rate_hz,
            ros_topics: self.ros_topics.as_topics(),
            threads: self.threads,
            ..Default::default()
        };
        let mut log = imu_io_oars::read_log(path, self.format.clone(), &opts)?;
        if let Some((with, format)) = &self.with {
            let other = imu_io_oars::read_log(with, format.clone(), &opts)?;
            log.merge(other)?;
        }
        Ok(log)
    }
}

/// Streams ready to calibrate from: readings in SI units (m/s^2, rad/s) or raw counts,
/// their units checked against the data, bad rows dropped and reported, the log analysed
/// (rates, gaps, excluded stretches, still segments).
///
/// ```
/// use imu_calibrate::{Recording, SensorKind};
/// use imu_calibrate::units::DeclaredUnits;
/// // 4 s still at 100 Hz, in g.
/// let t: Vec<i64> = (0..400).map(|i| i * 10_000_000).collect();
/// let v: Vec<[f64; 3]> = (0..400).map(|i| [0.0, 1e-3 * (i % 3) as f64, 1.0]).collect();
/// let units = DeclaredUnits::default().with(SensorKind::Accelerometer, imu_calibrate::InputUnit::StandardGravity);
/// let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, units)?;
/// assert_eq!(rec.segments(SensorKind::Accelerometer).len(), 1);
/// let a = rec.log.stream_for(SensorKind::Accelerometer).unwrap();
/// assert!((a.samples[0].z - 9.80665).abs() < 1e-12); // converted to m/s^2
/// # Ok::<(), imu_calibrate::CalibrateError>(())
/// ```
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct Recording {
    /// A name for messages (the file's path, or `samples`).
    pub name: String,
    /// The streams, in SI units (or counts).
    pub log: Log,
    /// Rates, findings, excluded stretches and still segments.
    pub analysis: Analysis,
    /// The options the analysis was made with.
    pub analysis_options: AnalysisOptions,
    /// The unit each sensor was read in, before conversion: accelerometer, gyroscope.
    pub input_units: [InputUnit; 2],
    /// What the reading found that the user should know (poses the detector did not find
    /// still).
    pub warnings: Vec<Warning>,
    /// The poses the user gave, where they replaced the detector's, with what the detector
    /// had found ([`Recording::set_poses`]).
    pub given_poses: Option<GivenPoses>,
}

/// Poses a user gave instead of the detector's, beside what the detector found, so that a
/// report can show both.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct GivenPoses {
    /// Where they came from, for messages (a pose file, a column of the log).
    pub source: String,
    /// Each pose as given.
    pub spans: Vec<GivenSpan>,
    /// The still segments the detector had found, `(start_ns, end_ns)` on the log's clock.
    pub detected_ns: Vec<(i64, i64)>,
}

/// One pose as the user gave it.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct GivenSpan {
    /// Its label.
    pub label: String,
    /// Its start, ns on the log's clock.
    pub start_ns: i64,
    /// Its end, ns on the log's clock.
    pub end_ns: i64,
    /// The fraction of it the detector found still (and not excluded).
    pub still_fraction: f64,
}

impl Recording {
    /// A recording of one sensor from plain slices: `timestamps_ns[i]` (any clock, in ns)
    /// and `values[i]` (x, y, z in the declared unit). Rows with NaN, repeated or backward
    /// timestamps are dropped and reported as findings.
    pub fn from_samples(
        sensor: SensorKind,
        timestamps_ns: &[i64],
        values: &[[f64; 3]],
        units: DeclaredUnits,
    ) -> Result<Self, CalibrateError> {
        let mut log = Log::default();
        add_stream(&mut log, sensor, timestamps_ns, values)?;
        Self::from_log("samples", log, &units, &AnalysisOptions::default())
    }

    /// A recording of both sensors from plain slices, each on its own clock.
    pub fn from_imu(
        accelerometer: (&[i64], &[[f64; 3]]),
        gyroscope: (&[i64], &[[f64; 3]]),
        units: DeclaredUnits,
    ) -> Result<Self, CalibrateError> {
        let mut log = Log::default();
        add_stream(
            &mut log,
            SensorKind::Accelerometer,
            accelerometer.0,
            accelerometer.1,
        )?;
        add_stream(&mut log, SensorKind::Gyroscope, gyroscope.0, gyroscope.1)?;
        Self::from_log("samples", log, &units, &AnalysisOptions::default())
    }

    /// A recording from a log already in memory: units converted and checked, analysed.
    pub fn from_log(
        name: impl Into<String>,
        mut log: Log,
        units: &DeclaredUnits,
        analysis: &AnalysisOptions,
    ) -> Result<Self, CalibrateError> {
        let name = name.into();
        let input_units = convert_and_check(&name, &mut log, units)?;
        let analysis_options = *analysis;
        let analysis = analyse(&log, analysis);
        crate::turn_units::check_gyro_turns(&name, &log, &analysis, input_units[1])?;
        Ok(Self {
            name,
            log,
            analysis,
            analysis_options,
            input_units,
            warnings: Vec::new(),
            given_poses: None,
        })
    }

    /// Analyses the log again (after it grew, [`crate::live::LiveRecording`]), its units
    /// checked again against all its readings.
    pub(crate) fn reanalyse(&mut self) -> Result<(), CalibrateError> {
        crate::units::check_units(&self.name, &self.log, &self.input_units)?;
        self.analysis = analyse(&self.log, &self.analysis_options);
        crate::turn_units::check_gyro_turns(
            &self.name,
            &self.log,
            &self.analysis,
            self.input_units[1],
        )
    }

    /// Reads a log file (and its `with` file), converts and checks its units, analyses it
    /// and, with `settings.poses`, takes the user's poses instead of the detector's.
    pub fn read(path: impl AsRef<Path>, settings: &ReadSettings) -> Result<Self, CalibrateError> {
        Self::read_with_progress(path, settings, None)
    }

    /// [`Recording::read`], calling `progress(table, rows read, rows in all)` during long
    /// reads.
    pub fn read_with_progress(
        path: impl AsRef<Path>,
        settings: &ReadSettings,
        progress: Option<imu_io_oars::Progress<'_>>,
    ) -> Result<Self, CalibrateError> {
        let path = path.as_ref();
        let log = settings.read_joined(path, progress)?;
        if let (Some(init), Some((t0, t1))) = (
            settings.analysis.segment.initial_still_s,
            log.stream_for(SensorKind::Accelerometer)
                .and_then(|s| s.span_ns()),
        ) {
            let span_s = (t1 - t0) as f64 * 1e-9;
            if init > span_s {
                return Err(CalibrateError::NeedsSetting {
                    detail: format!(
                        "{}: an initial still period of {init} s is longer than the accelerometer's recording ({span_s:.1} s); give the length of the still period at its start",
                        path.display()
                    ),
                    hint: Hint::new(Setting::InitStill),
                });
            }
        }
        let mut rec = Self::from_log(
            path.display().to_string(),
            log,
            &settings.units,
            &settings.analysis,
        )?;
        if settings.poses.is_none() && settings.poses_from_column.is_none() {
            return Ok(rec);
        }
        let accel = rec
            .log
            .stream_for(SensorKind::Accelerometer)
            .ok_or_else(|| CalibrateError::NoStream {
                source_name: rec.name.clone(),
                sensor: SensorKind::Accelerometer,
            })?;
        let (spans, name) = match (&settings.poses, &settings.poses_from_column) {
            (Some(file), None) => (
                read_pose_file(file, accel, rec.time_origin_ns())?,
                file.display().to_string(),
            ),
            (None, Some(column)) => (
                pose_spans_from_column(path, column, accel)?,
                format!("column `{column}`"),
            ),
            _ => {
                return Err(CalibrateError::InvalidInput(
                    "the poses are given twice, in a pose file and in a column of the log: give one"
                        .into(),
                ));
            }
        };
        let (spans, rotations) = crate::poses::without_rotation_sections(spans);
        if !rotations.is_empty() {
            rec.warnings.push(Warning::new(
                WarningCode::RotationSectionLeftOut,
                format!(
                    "{} ({name}): imucal's rotation sections are turns, not still poses, and are not used as poses (the turns method finds the turns between the poses itself)",
                    rotations.join(", ")
                ),
            ));
        }
        rec.set_poses(&spans, &name)?;
        Ok(rec)
    }

    /// The unit a sensor's readings were read in (before conversion to SI).
    pub fn input_unit(&self, sensor: SensorKind) -> InputUnit {
        crate::units::of_sensor(self.input_units, sensor)
    }

    /// The still segments a sensor's poses come from: for the gyroscope those where both
    /// sensors were still, for the accelerometer every accelerometer segment.
    pub fn segments(&self, sensor: SensorKind) -> &[imu_io_oars::StaticSegment] {
        self.analysis.segmentation.for_sensor(sensor)
    }

    /// The poses of a sensor: its samples inside each still segment.
    pub fn poses(&self, sensor: SensorKind) -> Vec<imu_model::StaticPose> {
        imu_io_oars::poses_for(&self.log, self.segments(sensor), sensor)
    }

    /// Where a pose file's seconds count from: the earliest sample for logs on the Unix
    /// epoch (as `inspect` prints them), else 0.
    pub fn time_origin_ns(&self) -> i64 {
        time_origin_ns(&self.log)
    }

    /// Replaces the detected still segments by the user's spans (`source`: where they came
    /// from, for messages). Each span's pose is its longest stretch the detector found still
    /// (trimmed where motion borders it, at least the detector's minimum duration); a span
    /// with more than a fifth left out is named in [`Recording::warnings`] with the part used,
    /// and a span with no such stretch is refused.
    pub fn set_poses(&mut self, spans: &[PoseSpan], source: &str) -> Result<(), CalibrateError> {
        let Some(accel) = self.log.stream_for(SensorKind::Accelerometer) else {
            return Err(CalibrateError::NoStream {
                source_name: self.name.clone(),
                sensor: SensorKind::Accelerometer,
            });
        };
        let opts = &self.analysis_options.segment;
        let (seg, given) = imu_io_oars::segments_from_spans(
            accel,
            self.log.stream_for(SensorKind::Gyroscope),
            spans,
            &self.analysis.segmentation,
            &imu_io_oars::merged_spans(&self.analysis.excluded),
            opts,
        );
        let t0 = self.time_origin_ns();
        let s = |t: i64| (t - t0) as f64 * 1e-9;
        let mut warnings = Vec::new();
        for ((label, a, b), g) in spans.iter().zip(&given) {
            let Some((c, d)) = g.used else {
                return Err(CalibrateError::InvalidInput(format!(
                    "pose `{label}` ({source}, {:.2}-{:.2} s): the detector found no still stretch of {} s or more in it (still in {:.0} % of it): check that the device was not moved then, or give the times it was still",
                    s(*a),
                    s(*b),
                    opts.min_duration_s,
                    g.still_fraction * 100.0
                )));
            };
            let dropped = (b - a) - (d - c);
            if dropped as f64 > 0.2 * (b - a) as f64 {
                warnings.push(Warning::new(
                    WarningCode::PoseNotStill,
                    format!(
                        "pose `{label}` ({source}, {:.2}-{:.2} s): the detector found the device still in only {:.0} % of it; its longest still stretch, {:.2}-{:.2} s, is the pose and {:.2} s are left out",
                        s(*a),
                        s(*b),
                        g.still_fraction * 100.0,
                        s(c),
                        s(d),
                        dropped as f64 * 1e-9
                    ),
                ));
            }
        }
        self.warnings.extend(warnings);
        let detected_ns = self
            .analysis
            .segmentation
            .accel_segments
            .iter()
            .map(|g| (g.start_ns, g.end_ns))
            .collect();
        self.given_poses = Some(GivenPoses {
            source: source.to_string(),
            spans: spans
                .iter()
                .zip(&given)
                .map(|((label, a, b), g)| GivenSpan {
                    label: label.clone(),
                    start_ns: *a,
                    end_ns: *b,
                    still_fraction: g.still_fraction,
                })
                .collect(),
            detected_ns,
        });
        self.analysis.segmentation = seg;
        Ok(())
    }
}

fn add_stream(
    log: &mut Log,
    sensor: SensorKind,
    timestamps_ns: &[i64],
    values: &[[f64; 3]],
) -> Result<(), CalibrateError> {
    if timestamps_ns.len() != values.len() {
        return Err(CalibrateError::InvalidInput(format!(
            "the {sensor}: {} timestamps but {} readings; give one timestamp per reading",
            timestamps_ns.len(),
            values.len()
        )));
    }
    if values.len() < 2 {
        return Err(CalibrateError::InvalidInput(format!(
            "the {sensor}: {} readings; a calibration needs still poses of many samples each",
            values.len()
        )));
    }
    let kind = match sensor {
        SensorKind::Accelerometer => StreamKind::Accelerometer,
        SensorKind::Gyroscope => StreamKind::Gyroscope,
    };
    let samples: Vec<Vector3<f64>> = values.iter().map(|v| Vector3::from(*v)).collect();
    let (stream, findings): (Stream, _) =
        sanitize(kind, timestamps_ns.to_vec(), samples, Vec::new());
    if stream.len() < 2 {
        return Err(CalibrateError::InvalidInput(format!(
            "the {sensor}: fewer than two usable readings (NaN values, repeated or backward timestamps)"
        )));
    }
    log.findings.extend(findings);
    log.streams.insert(kind, stream);
    Ok(())
}

/// Where a log's seconds count from: the earliest sample for logs on the Unix epoch, else 0.
pub(crate) fn time_origin_ns(log: &Log) -> i64 {
    let epoch = log
        .meta
        .get("time_base")
        .is_some_and(|t| t == "unix_epoch_ns");
    if !epoch {
        return 0;
    }
    log.streams
        .values()
        .filter_map(|s| s.span_ns())
        .map(|s| s.0)
        .min()
        .unwrap_or(0)
}
