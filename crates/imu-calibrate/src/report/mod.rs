//! The calibration report: everything a run found, serialisable (the CLI's `--json` is this
//! report), and readable back.

use imu_io_oars::Finding;
use imu_lsq::{CalibrationResult, InputKind, Method};
use imu_model::{ErrorModel, InputUnit, SensorCalibration, SensorKind, Units};
use serde::{Deserialize, Serialize};

use crate::WarningCode;
use crate::{CalibrateError, ErrorRecord, Recording, Settings, Warning};

mod records;

pub use records::{
    FaceRecord, GSensitivityTestRecord, NamedMatrix, NamedValues, PoseReliabilityRecord, Tool,
    VarianceTestRecord,
};

/// The version of the report's layout. 3: warnings and errors are `{code, message, hint}`
/// objects, faces `{face, pose}` and findings `{kind, ..., message}` records (2 held their messages; it reads
/// back, with codes `other` and `invalid_input` and kind `other`); 1 was a list of per-fit
/// objects.
pub const REPORT_FORMAT_VERSION: u32 = 3;

/// What one fit estimated and how well.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct Estimate {
    /// Parameters by name (`raw = M true + B`; a gyroscope's g-sensitivity `gxx .. gzz`
    /// too where estimated: `raw = M true + G a + B`).
    pub parameters: NamedValues,
    /// Their standard deviations (scaled by sigma0).
    pub std: NamedValues,
    /// Their covariance.
    pub covariance: NamedMatrix,
    /// Their correlations.
    pub correlation: NamedMatrix,
    /// A-posteriori standard deviation of unit weight.
    #[serde(deserialize_with = "records::f64_or_nan")]
    pub sigma0: f64,
    /// Observations minus determined unknowns.
    pub redundancy: usize,
    /// Iterations (RLS: updates).
    pub iterations: usize,
    /// Whether the iteration converged.
    pub converged: bool,
    /// Condition number of the unit-diagonal-scaled normal matrix (`None` if infinite).
    pub condition_number: Option<f64>,
    /// Poses in the estimate.
    pub poses_used: usize,
    /// Samples behind it (MD: behind the means).
    pub samples_used: usize,
    /// RMS of `|corrected| - r` over the samples of the poses used.
    #[serde(deserialize_with = "records::f64_or_nan")]
    pub rmse_fit: f64,
    /// The same over the check poses.
    pub rmse_check: Option<f64>,
    /// The chi-square test of `sigma0 = 1` where the weights are absolute.
    pub variance_test: Option<VarianceTestRecord>,
    /// A gyroscope's g-sensitivity test, where it could run.
    #[serde(default)]
    pub g_test: Option<GSensitivityTestRecord>,
    /// A gyroscope's bias from pose means: each parameter's std whatever the poses'
    /// headings (`std` assumes headings that differ between poses).
    #[serde(default)]
    pub heading_free_std: Option<NamedValues>,
    /// `none`, `huber (k = 2.5)` or `tukey (c = 4.685)`.
    pub robust: String,
    /// SPS/RLS: which pose matched which table-2 face.
    pub faces: Vec<FaceRecord>,
    /// Per pose reliability (MP and SPS on pose means; empty elsewhere).
    pub reliability: Vec<PoseReliabilityRecord>,
    /// Poses this method left out (SPS/RLS: edges and corners), by label.
    pub poses_left_out: Vec<String>,
    /// What the user should know about this fit.
    pub warnings: Vec<Warning>,
}

/// One method on one input: its estimate, or why it could not run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct Fit {
    /// The sensor.
    pub sensor: SensorKind,
    /// The method.
    pub method: Method,
    /// The input.
    pub input: InputKind,
    /// The error model.
    pub model: ErrorModel,
    /// Units of the biases (and of the readings the fit used).
    pub units: Units,
    /// The unit the readings were read in, before conversion to SI.
    pub input_units: InputUnit,
    /// `r`: local gravity or Earth rate (`None` for the rotation method).
    pub reference_magnitude: Option<f64>,
    /// Where `r` came from.
    pub reference_source: String,
    /// Why the fit could not run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<ErrorRecord>,
    /// What it estimated.
    #[serde(default, flatten, skip_serializing_if = "Option::is_none")]
    pub estimate: Option<Estimate>,
}

impl Fit {
    /// The calibration this fit estimated, with its sensor, model and units.
    pub fn sensor_calibration(&self) -> Result<SensorCalibration, CalibrateError> {
        let e = self.estimate.as_ref().ok_or_else(|| {
            CalibrateError::Format(format!(
                "{}/{} has no estimate: {}",
                self.method,
                self.input,
                self.error
                    .as_ref()
                    .map_or("it did not run", |e| e.message.as_str())
            ))
        })?;
        let cal = imu_model::calibration_from_named(self.model, &e.parameters.to_map())?;
        Ok(SensorCalibration::new(
            self.sensor,
            self.model,
            self.units,
            cal,
        )?)
    }
}

/// A still pose the fits used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct PoseRecord {
    /// Its label.
    pub label: String,
    /// Start, s, on the recording's clock.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// The sensor's samples in it.
    pub samples: usize,
}

/// A stretch kept out of the calibration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct ExclusionRecord {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// Why (`screen_off`, `paused`, `gap`, `noise_burst`, `rate_drop`).
    pub reason: String,
    /// The stream that showed it (`None` for events).
    pub stream: Option<String>,
}

/// How the still segments came about: what the detector found and what it removed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct SegmentationRecord {
    /// Still spans of the accelerometer before any test.
    pub still_spans: usize,
    /// Spans lost to excluded stretches.
    pub removed_by_exclusions: usize,
    /// Spans shorter than the minimum duration after trimming.
    pub removed_too_short: usize,
    /// Accelerometer segments in which the gyroscope moved.
    pub gyroscope_moving: usize,
    /// Accelerometer segments.
    pub accelerometer_segments: usize,
    /// Segments with both sensors still.
    pub both_still_segments: usize,
}

/// Everything a calibration run found.
///
/// ```
/// use imu_calibrate::{calibrate, CalibrationReport, Recording, SensorKind, Settings};
/// # let (t, v) = imu_calibrate::doc_support::attitudes();
/// let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
/// let report = calibrate(&rec, &Settings::new(SensorKind::Accelerometer))?;
/// let fit = report.best().unwrap();
/// let e = fit.estimate.as_ref().unwrap();
/// assert_eq!(e.parameters.0.len(), 9);
/// assert!(e.std.values().iter().all(|s| *s > 0.0));
/// assert_eq!(report.poses.len(), 14);
/// # Ok::<(), imu_calibrate::CalibrateError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct CalibrationReport {
    /// `imu-calib report`.
    pub format: String,
    /// [`REPORT_FORMAT_VERSION`].
    pub format_version: u32,
    /// The program that made it.
    pub tool: Tool,
    /// The recording's name (its path).
    pub recording: String,
    /// The sensor.
    pub sensor: SensorKind,
    /// The error model.
    pub model: ErrorModel,
    /// Units of the biases.
    pub units: Units,
    /// The unit the readings were read in.
    pub input_units: InputUnit,
    /// `r` (`None` for the rotation method).
    pub reference_magnitude: Option<f64>,
    /// Where `r` came from.
    pub reference_source: String,
    /// The settings that produced it.
    pub settings: Settings,
    /// Where the noise figures of the weights came from, if given.
    pub noise_from: Option<String>,
    /// The still poses of the sensor.
    pub poses: Vec<PoseRecord>,
    /// How they came about.
    pub segmentation: SegmentationRecord,
    /// Stretches kept out.
    pub exclusions: Vec<ExclusionRecord>,
    /// What reading the recording found (dropped rows, gaps).
    pub findings: Vec<crate::inspect::FindingRecord>,
    /// What the user should know about the whole run.
    pub warnings: Vec<Warning>,
    /// One per method and input, in the settings' order.
    pub fits: Vec<Fit>,
}

/// What every fit of a run shares.
pub(crate) struct ReportContext<'a> {
    pub recording: &'a Recording,
    pub settings: &'a Settings,
    pub model: ErrorModel,
    pub input_unit: InputUnit,
    pub reference: Option<f64>,
    pub source: String,
    pub noise: Option<String>,
    pub warnings: Vec<Warning>,
}

fn estimate(r: &CalibrationResult) -> Estimate {
    let names = r.param_names();
    let names = names.as_slice();
    let mut left = Vec::new();
    let mut warnings = Vec::new();
    for w in &r.warnings {
        match w {
            imu_lsq::Warning::PoseLeftOut { label, .. } => left.push(label.clone()),
            w => warnings.push(Warning::from(w)),
        }
    }
    Estimate {
        parameters: NamedValues::new(names, &r.params),
        std: NamedValues::new(names, &r.std),
        covariance: NamedMatrix::new(names, &r.covariance),
        correlation: NamedMatrix::new(names, &r.correlation),
        sigma0: r.sigma0,
        redundancy: r.redundancy,
        iterations: r.iterations,
        converged: r.converged,
        condition_number: r.condition_number.is_finite().then_some(r.condition_number),
        poses_used: r.poses_used,
        samples_used: r.samples_used,
        rmse_fit: r.rmse_fit,
        rmse_check: r.rmse_check,
        variance_test: r.variance_test.map(|t| VarianceTestRecord {
            statistic: t.statistic,
            dof: t.dof,
            p_value: t.p_value,
            p_value_lower: t.p_value_lower,
        }),
        g_test: r.g_test.map(|t| GSensitivityTestRecord {
            f: t.f,
            dof: [t.dof.0, t.dof.1],
            p_value: t.p_value,
            significant: t.significant(),
            sigma0_bias: t.sigma0_bias,
            sigma0_bias_g: t.sigma0_bias_g,
            heading_free_z: t.heading_free_z,
        }),
        heading_free_std: (!r.heading_free_std.is_empty())
            .then(|| NamedValues::new(names, &r.heading_free_std)),
        robust: r.robust.to_string(),
        faces: r
            .faces
            .iter()
            .map(|(f, l)| FaceRecord {
                face: f.to_string(),
                pose: l.clone(),
            })
            .collect(),
        reliability: r
            .reliability
            .iter()
            .map(|p| PoseReliabilityRecord {
                pose: p.label.clone(),
                redundancy: p.redundancy,
                w: p.w,
                mdb: p.mdb.is_finite().then_some(p.mdb),
            })
            .collect(),
        poses_left_out: left,
        warnings,
    }
}

/// How many of its own stds a fit on the samples may lie from the same method's fit on the
/// pose means before it is said. Both estimate the same parameters from the same poses, so
/// with a model that fits they differ by a small part of a std.
pub const INPUTS_DISAGREE_STDS: f64 = 3.0;

/// Adds a warning to each RD or DD fit whose parameters lie more than
/// [`INPUTS_DISAGREE_STDS`] of its own stds from the MD fit of the same method and model:
/// the samples' stds see the noise within the poses, not how well the poses fit together.
fn note_inputs_disagreeing(fits: &mut [Fit]) {
    let means: Vec<(Method, ErrorModel, NamedValues, f64)> = fits
        .iter()
        .filter(|f| f.input == InputKind::Mean)
        .filter_map(|f| {
            let e = f.estimate.as_ref()?;
            Some((f.method, f.model, e.parameters.clone(), e.sigma0))
        })
        .collect();
    for f in fits.iter_mut().filter(|f| f.input != InputKind::Mean) {
        let Some((_, _, md, md_sigma0)) = means
            .iter()
            .find(|(m, model, ..)| *m == f.method && *model == f.model)
        else {
            continue;
        };
        let (method, input) = (f.method, f.input);
        let Some(e) = f.estimate.as_mut() else {
            continue;
        };
        let worst = e
            .parameters
            .0
            .iter()
            .filter_map(|(name, v)| {
                let (m, sd) = (md.get(name)?, e.std.get(name)?);
                let z = (v - m).abs() / sd;
                (z.is_finite()).then_some((name.clone(), z))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((name, z)) = worst.filter(|(_, z)| *z > INPUTS_DISAGREE_STDS) {
            e.warnings.push(Warning::new(
                WarningCode::InputsDisagree,
                format!(
                    "{method}/{input} lies up to {z:.1} of its stds from {method}/md ({name}): its stds come from the noise within the poses and do not see how well the poses fit together (sigma0 of {method}/md: {md_sigma0:.2}); take {method}/md's stds as the honest ones"
                ),
            ));
        }
    }
}

impl CalibrationReport {
    pub(crate) fn new(
        ctx: &ReportContext<'_>,
        outcomes: &[(Method, InputKind, Result<CalibrationResult, ErrorRecord>)],
    ) -> Self {
        let rec = ctx.recording;
        let sensor = ctx.settings.sensor;
        let units = ctx.input_unit.calibration_units(sensor);
        let mut fits: Vec<Fit> = outcomes
            .iter()
            .map(|(method, input, result)| Fit {
                sensor,
                method: *method,
                input: *input,
                model: result.as_ref().map_or(ctx.model, |r| r.model),
                units,
                input_units: ctx.input_unit,
                reference_magnitude: ctx.reference,
                reference_source: ctx.source.clone(),
                error: result.as_ref().err().cloned(),
                estimate: result.as_ref().ok().map(estimate),
            })
            .collect();
        note_inputs_disagreeing(&mut fits);
        let stream = rec.log.stream_for(sensor);
        let poses = rec
            .segments(sensor)
            .iter()
            .enumerate()
            .filter_map(|(i, seg)| {
                let n = stream.map_or(0, |s| s.range(seg.start_ns, seg.end_ns).len());
                (n > 0).then(|| PoseRecord {
                    label: seg.label.clone().unwrap_or_else(|| {
                        format!(
                            "segment {} ({:.1}-{:.1} s)",
                            i + 1,
                            seg.start_ns as f64 * 1e-9,
                            seg.end_ns as f64 * 1e-9
                        )
                    }),
                    start_s: seg.start_ns as f64 * 1e-9,
                    end_s: seg.end_ns as f64 * 1e-9,
                    samples: n,
                })
            })
            .collect();
        let seg = &rec.analysis.segmentation;
        Self {
            format: "imu-calib report".into(),
            format_version: REPORT_FORMAT_VERSION,
            tool: Tool::this(),
            recording: rec.name.clone(),
            sensor,
            model: ctx.model,
            units,
            input_units: ctx.input_unit,
            reference_magnitude: ctx.reference,
            reference_source: ctx.source.clone(),
            settings: ctx.settings.clone(),
            noise_from: ctx.noise.clone(),
            poses,
            segmentation: SegmentationRecord {
                still_spans: seg.removed.still_spans,
                removed_by_exclusions: seg.removed.by_exclusions,
                removed_too_short: seg.removed.too_short,
                gyroscope_moving: seg.removed.gyroscope_moving,
                accelerometer_segments: seg.accel_segments.len(),
                both_still_segments: seg.segments.len(),
            },
            exclusions: rec
                .analysis
                .excluded
                .iter()
                .map(|e| ExclusionRecord {
                    start_s: e.start_ns as f64 * 1e-9,
                    end_s: e.end_ns as f64 * 1e-9,
                    reason: e.reason.to_string(),
                    stream: e.stream.map(|s| s.table().to_string()),
                })
                .collect(),
            findings: rec
                .analysis
                .findings
                .iter()
                .map(crate::inspect::FindingRecord::from)
                .collect(),
            warnings: ctx.warnings.clone(),
            fits,
        }
    }

    /// The fit to use when one is wanted: MP before SPS before RLS, MD before DD before
    /// RD, among those that ran.
    pub fn best(&self) -> Option<&Fit> {
        let rank = |f: &Fit| {
            let m = match f.method {
                Method::Mp | Method::Rotations | Method::Turns => 0,
                Method::Sps => 1,
                Method::Rls => 2,
            };
            let i = match f.input {
                InputKind::Mean => 0,
                InputKind::Denoised => 1,
                InputKind::Raw => 2,
            };
            m * 3 + i
        };
        self.fits
            .iter()
            .filter(|f| f.estimate.is_some())
            .min_by_key(|f| rank(f))
    }

    /// The fit to use ([`CalibrationReport::best`]), or, when none ran, the error that says
    /// why each could not: the one place a front end learns that a run gave no result.
    pub fn preferred(&self) -> Result<&Fit, CalibrateError> {
        self.best()
            .ok_or_else(|| CalibrateError::NoFit(self.failures()))
    }

    /// Why each fit that could not run did not, its message prefixed `method/input: `.
    pub fn failures(&self) -> Vec<ErrorRecord> {
        self.fits
            .iter()
            .filter_map(|f| {
                f.error
                    .clone()
                    .map(|e| e.prefixed(&format!("{}/{}", f.method, f.input)))
            })
            .collect()
    }

    /// The fit of a method on an input.
    pub fn fit(&self, method: Method, input: InputKind) -> Option<&Fit> {
        self.fits
            .iter()
            .find(|f| f.method == method && f.input == input)
    }
}

/// One line for a finding of the reader.
pub fn finding_text(f: &Finding) -> String {
    match f {
        Finding::NonFiniteRows {
            stream,
            count,
            first_ns,
        } => {
            format!(
                "{stream}: {count} rows with NaN/inf/NULL values dropped (first at {first_ns} ns)"
            )
        }
        Finding::OutOfRangeRows {
            stream,
            count,
            first_ns,
            largest,
        } => {
            format!(
                "{stream}: {count} rows with values beyond any sensor's range (up to {largest:.3e}) dropped (first at {first_ns} ns)"
            )
        }
        Finding::DuplicateTimestamps {
            stream,
            count,
            first_ns,
        } => {
            format!("{stream}: {count} rows repeating a timestamp dropped (first at {first_ns} ns)")
        }
        Finding::BackwardTimestamps {
            stream,
            count,
            first_ns,
        } => {
            format!("{stream}: {count} rows stepping back in time dropped (first at {first_ns} ns)")
        }
        Finding::UnreadableRecords {
            record,
            count,
            first_line,
            detail,
        } => format!(
            "{count} `{record}` records could not be read and were left out (first at line {first_line}: {detail})"
        ),
        Finding::Gap {
            stream,
            start_ns,
            end_ns,
        } => {
            format!(
                "{stream}: gap of {:.3} s at {:.3} s",
                (end_ns - start_ns) as f64 * 1e-9,
                *start_ns as f64 * 1e-9
            )
        }
        Finding::RecordTimesUsed {
            topic,
            zero_stamps,
            messages,
        } => format!(
            "{topic}: {zero_stamps} of {messages} messages have a zero header stamp: the bag's record times are used for the whole topic"
        ),
        Finding::ReorderedByStamp { topic, late } => format!(
            "{topic}: {late} messages were recorded after one with a later header stamp (less than a second late): the samples are in stamp order"
        ),
        Finding::UndecodableMessages { topic, count } => format!(
            "{topic}: {count} messages do not decode as sensor_msgs/Imu and were left out"
        ),
        Finding::UnclosedBag => "the bag was not closed by its recorder (no index): the messages up to where it stopped are read".into(),
        Finding::DamagedChunks {
            count,
            first_offset,
            detail,
        } => format!(
            "{count} damaged chunk(s) left out, the first at byte {first_offset} ({detail}): the messages of the other chunks are read"
        ),
        Finding::McapWithoutFooter { file, bytes } => format!(
            "{file} ends without its MCAP footer after {bytes} bytes (still being written, or cut short): the messages of its complete records are read"
        ),
        _ => format!("{f:?}"),
    }
}
