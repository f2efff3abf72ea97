//! A recording ready to calibrate from: streams in SI units (or counts), checked, cleaned,
//! analysed, with its still segments.

use std::path::{Path, PathBuf};

use imu_io_oars::{
    Analysis, AnalysisOptions, Format, Log, ReadOptions, Stream, StreamKind, analyse, sanitize,
};
use imu_model::nalgebra::Vector3;
use imu_model::{InputUnit, SensorKind};

use crate::units::{DeclaredUnits, convert_and_check};
use crate::{CalibrateError, Hint, Setting, Warning, WarningCode};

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
    /// The sample rate of a text table whose header names its columns but no time column
    /// (read with [`Format::Auto`]), Hz.
    pub text_rate_hz: Option<f64>,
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

/// A named still pose given by the user: `(label, start, end)` in ns on the
/// accelerometer's clock.
pub type PoseSpan = (String, i64, i64);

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
        Ok(Self {
            name,
            log,
            analysis,
            analysis_options,
            input_units,
            warnings: Vec::new(),
        })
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
        if let Some(file) = &settings.poses {
            let accel = rec
                .log
                .stream_for(SensorKind::Accelerometer)
                .ok_or_else(|| CalibrateError::NoStream {
                    source_name: rec.name.clone(),
                    sensor: SensorKind::Accelerometer,
                })?;
            let spans = read_pose_file(file, accel, rec.time_origin_ns())?;
            let name = file.display().to_string();
            rec.set_poses(&spans, &name)?;
        }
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
        let epoch = self
            .log
            .meta
            .get("time_base")
            .is_some_and(|t| t == "unix_epoch_ns");
        if !epoch {
            return 0;
        }
        self.log
            .streams
            .values()
            .filter_map(|s| s.span_ns())
            .map(|s| s.0)
            .min()
            .unwrap_or(0)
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

/// The poses of imucal's section list, in any of the layouts pandas writes it: label ->
/// `[start, end]`, label -> `{start, end}`, or `{"start": {label: ..}, "end": {label: ..}}`.
fn imucal_section_list(v: &serde_json::Value) -> Option<Vec<(String, f64, f64, SpanUnit)>> {
    let obj = v.as_object()?;
    let unit = SpanUnit::SamplesEndExclusive;
    if let (Some(starts), Some(ends)) = (
        obj.get("start").and_then(|s| s.as_object()),
        obj.get("end").and_then(|e| e.as_object()),
    ) {
        return starts
            .iter()
            .map(|(label, s)| Some((label.clone(), s.as_f64()?, ends.get(label)?.as_f64()?, unit)))
            .collect();
    }
    obj.iter()
        .map(|(label, span)| {
            let (s, e) = match span {
                serde_json::Value::Array(a) if a.len() == 2 => (a[0].as_f64()?, a[1].as_f64()?),
                serde_json::Value::Object(o) => {
                    (o.get("start")?.as_f64()?, o.get("end")?.as_f64()?)
                }
                _ => return None,
            };
            Some((label.clone(), s, e, unit))
        })
        .collect()
}

/// How a pose file gives its spans.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SpanUnit {
    /// Seconds from the time origin, both ends in the pose.
    Seconds,
    /// Accelerometer sample indices, the end the first sample after the pose (half-open, as
    /// Python's ranges, numpy's slices and imucal's session lists).
    SamplesEndExclusive,
    /// Accelerometer sample indices, the end the pose's last sample.
    SamplesEndInclusive,
}

/// The words for a sample end that does not say whether it is in the pose.
const AMBIGUOUS_END: &str = "`end_sample` does not say whether that sample is in the pose: name it `end_sample_exclusive` (the first sample after the pose, as Python's ranges, numpy's slices and imucal's session lists) or `end_sample_inclusive` (the pose's last sample)";

/// Reads a file of named still poses: a CSV (`label,start_s,end_s`, times in seconds from
/// `origin_ns` as `inspect` prints them, both ends in the pose; or indices of the
/// accelerometer's samples, `label,start_sample,end_sample_exclusive` (half-open, as Python
/// and imucal) or `label,start_sample,end_sample_inclusive`; a bare `end_sample` is refused
/// as ambiguous) or JSON (`[{"label": ..., "start_s": ..., "end_s": ...}]`, or the same
/// sample keys), or imucal's section list (`{"x_p": [start, end], ...}` as pandas writes
/// it, half-open sample ranges). Returns the spans in ns on the accelerometer's clock,
/// both ends included.
pub fn read_pose_file(
    file: &Path,
    accel: &Stream,
    origin_ns: i64,
) -> Result<Vec<PoseSpan>, CalibrateError> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| CalibrateError::file(file, format!("cannot be read ({e})")))?;
    let bad = |what: String| CalibrateError::file(file, what);
    let mut rows: Vec<(String, f64, f64, SpanUnit)> = Vec::new();
    if text.trim_start().starts_with('{') {
        // imucal's section list (a pandas frame of `start`, `end` by label, as JSON): half-open
        // sample ranges, as imucal slices them (`data.iloc[start:end]`).
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(format!("not JSON ({e})")))?;
        rows = imucal_section_list(&v).ok_or_else(|| {
            bad("a JSON object that is no imucal section list (label -> [start, end], or pandas' {\"start\": {label: ..}, \"end\": {label: ..}})".into())
        })?;
    } else if text.trim_start().starts_with('[') {
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(format!("not JSON ({e})")))?;
        for (i, p) in v.as_array().into_iter().flatten().enumerate() {
            let label = p["label"]
                .as_str()
                .map(str::to_string)
                .ok_or_else(|| bad(format!("pose {}: no `label`", i + 1)))?;
            let (s, e, unit) = match (
                p.get("start_s"),
                p.get("end_s"),
                p.get("start_sample"),
                p.get("end_sample_exclusive"),
                p.get("end_sample_inclusive"),
            ) {
                (Some(s), Some(e), ..) => (s.as_f64(), e.as_f64(), SpanUnit::Seconds),
                (_, _, Some(s), Some(e), None) => {
                    (s.as_f64(), e.as_f64(), SpanUnit::SamplesEndExclusive)
                }
                (_, _, Some(s), None, Some(e)) => {
                    (s.as_f64(), e.as_f64(), SpanUnit::SamplesEndInclusive)
                }
                _ if p.get("end_sample").is_some() => {
                    return Err(bad(format!("pose `{label}`: {AMBIGUOUS_END}")));
                }
                _ => {
                    return Err(bad(format!(
                        "pose `{label}`: give start_s and end_s, or start_sample and end_sample_exclusive (or end_sample_inclusive)"
                    )));
                }
            };
            let (Some(s), Some(e)) = (s, e) else {
                return Err(bad(format!(
                    "pose `{label}`: the start and end must be numbers"
                )));
            };
            rows.push((label, s, e, unit));
        }
    } else {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .flexible(true)
            .from_reader(text.as_bytes());
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| bad(format!("not CSV ({e})")))?
            .iter()
            .map(|h| h.to_ascii_lowercase())
            .collect();
        if header.iter().all(String::is_empty) {
            return Err(bad("empty".into()));
        }
        let col = |names: &[&str]| header.iter().position(|h| names.contains(&h.as_str()));
        let label_c = col(&["label", "name", "pose"])
            .ok_or_else(|| bad("the header has no `label` column".into()))?;
        let (sc, ec, unit) = match (
            col(&["start_s", "start", "t0"]),
            col(&["end_s", "end", "t1"]),
        ) {
            (Some(s), Some(e)) => (s, e, SpanUnit::Seconds),
            _ => match (
                col(&["start_sample"]),
                col(&["end_sample_exclusive"]),
                col(&["end_sample_inclusive"]),
            ) {
                (Some(s), Some(e), None) => (s, e, SpanUnit::SamplesEndExclusive),
                (Some(s), None, Some(e)) => (s, e, SpanUnit::SamplesEndInclusive),
                _ if col(&["end_sample"]).is_some() => return Err(bad(AMBIGUOUS_END.into())),
                _ => {
                    return Err(bad(
                        "the header needs start_s,end_s or start_sample,end_sample_exclusive (or end_sample_inclusive)".into(),
                    ));
                }
            },
        };
        let mut lines = imu_io_oars::CsvLines::default();
        for record in reader.records() {
            let record = record.map_err(|e| bad(format!("not CSV ({e})")))?;
            if record.iter().all(str::is_empty) {
                continue;
            }
            let row = lines.line(&text, record.position().map_or(0, |p| p.byte() as usize));
            let line = record.iter().collect::<Vec<_>>().join(",");
            let get = |c: usize| -> Result<f64, CalibrateError> {
                record
                    .get(c)
                    .and_then(|v| v.parse::<f64>().ok())
                    .ok_or_else(|| {
                        bad(format!(
                            "line {row}: `{line}`: not a number in column {}",
                            c + 1
                        ))
                    })
            };
            let label = record.get(label_c).unwrap_or_default().to_string();
            rows.push((label, get(sc)?, get(ec)?, unit));
        }
    }
    if rows.is_empty() {
        return Err(bad("no poses".into()));
    }
    rows.into_iter()
        .map(|(label, s, e, unit)| {
            let (a, b) = if unit != SpanUnit::Seconds {
                let idx = |x: f64| -> Result<i64, CalibrateError> {
                    let i = x as usize;
                    if x < 0.0 || x.fract() != 0.0 || i >= accel.len() {
                        return Err(bad(format!(
                            "pose `{label}`: sample {x} is not one of the accelerometer's 0..{}",
                            accel.len()
                        )));
                    }
                    Ok(accel.timestamps_ns[i])
                };
                // The pose's last sample.
                let last = match unit {
                    SpanUnit::SamplesEndExclusive if e >= 1.0 => e - 1.0,
                    SpanUnit::SamplesEndExclusive => {
                        return Err(bad(format!("pose `{label}`: it ends before it starts")));
                    }
                    _ => e,
                };
                (idx(s)?, idx(last)?)
            } else {
                if !(s.is_finite() && e.is_finite() && s.abs() < 1e10 && e.abs() < 1e10) {
                    return Err(bad(format!("pose `{label}`: times must be finite seconds")));
                }
                (
                    origin_ns + (s * 1e9).round() as i64,
                    origin_ns + (e * 1e9).round() as i64,
                )
            };
            if b <= a {
                return Err(bad(format!(
                    "pose `{label}`: it ends before it starts (or holds one sample)"
                )));
            }
            Ok((label, a, b))
        })
        .collect()
}
