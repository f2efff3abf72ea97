//! From a recording to a report: the reference, the weights, the inputs, every fit.

use imu_io_oars::local_gravity;
use imu_lsq::{
    CalibrationResult, EarthRateKnowledge, InputKind, Method, MpOptions, RlsOptions, Setup,
    SpsOptions,
};
use imu_model::nalgebra::{Matrix3, Vector3};
use imu_model::{
    Calibration, EARTH_RATE_RADPS, ErrorModel, InputUnit, Moments, ReferenceSource,
    STANDARD_GRAVITY_MPS2, SensorKind, StaticPose, moments,
};

use crate::report::{CalibrationReport, ReportContext};
use crate::{
    CalibrateError, ErrorRecord, Gravity, Hint, NoiseSource, Recording, Setting, Settings, Warning,
    WarningCode,
};

/// Earth's normal gravity lies in 9.780-9.832 m/s^2 at sea level; heights and anomalies
/// widen it a little.
const EARTH_GRAVITY_MPS2: std::ops::RangeInclusive<f64> = 9.76..=9.84;

/// A calibration run with what it may draw on besides the recording: check poses, the
/// sensor's noise, the accelerometer's calibration (for the gyroscope's rotation method).
///
/// ```
/// use imu_calibrate::{Calibrator, Recording, SensorKind, Settings};
/// # let (t, v) = imu_calibrate::doc_support::attitudes();
/// let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
/// let run = Calibrator::new(&Settings::new(SensorKind::Accelerometer)).run(&rec)?;
/// let fit = run.report.best().unwrap();
/// assert_eq!(fit.method, imu_calibrate::Method::Mp);
/// assert_eq!(run.results.len(), 1); // the estimators' own results beside the report
/// # Ok::<(), imu_calibrate::CalibrateError>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Calibrator<'a> {
    settings: &'a Settings,
    check: Option<&'a Recording>,
    noise: Option<&'a NoiseSource>,
    accelerometer: Option<&'a Calibration>,
}

/// A finished run: the report, and beside it what a front end may want to draw (the
/// estimators' results with their check residuals, the poses the fits used).
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct Calibrated {
    /// The report (serialisable).
    pub report: CalibrationReport,
    /// The estimators' results, one per fit of the report (`None` where it failed).
    pub results: Vec<Option<CalibrationResult>>,
    /// The poses of the sensor (raw samples, with the weights' covariances set).
    pub poses: Vec<StaticPose>,
}

/// Calibrates a sensor of a recording: every method of `settings` on every input, one
/// report. Fails when no fit could run (the report would hold only reasons).
///
/// ```
/// use imu_calibrate::{calibrate, Recording, SensorKind, Settings};
/// # let (t, v) = imu_calibrate::doc_support::attitudes();
/// let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
/// let report = calibrate(&rec, &Settings::all(SensorKind::Accelerometer))?;
/// assert_eq!(report.fits.len(), 9);
/// let json = serde_json::to_string(&report).unwrap();
/// let back: imu_calibrate::CalibrationReport = serde_json::from_str(&json).unwrap();
/// assert_eq!(back, report);
/// # Ok::<(), imu_calibrate::CalibrateError>(())
/// ```
pub fn calibrate(
    recording: &Recording,
    settings: &Settings,
) -> Result<CalibrationReport, CalibrateError> {
    let run = Calibrator::new(settings).run(recording)?;
    run.report.preferred()?;
    Ok(run.report)
}

impl<'a> Calibrator<'a> {
    /// A run with these settings and nothing else.
    pub fn new(settings: &'a Settings) -> Self {
        Self {
            settings,
            check: None,
            noise: None,
            accelerometer: None,
        }
    }

    /// Judges every fit on the still poses of another recording (RMSE on check data).
    pub fn check(mut self, check: &'a Recording) -> Self {
        self.check = Some(check);
        self
    }

    /// Weighs by the sensor's noise (absolute weights: sigma0 near 1 when the model fits).
    pub fn noise(mut self, noise: &'a NoiseSource) -> Self {
        self.noise = Some(noise);
        self
    }

    /// The accelerometer calibration that defines the frame of the gyroscope's rotation
    /// method (default: MP on this recording's pose means).
    pub fn accelerometer(mut self, calibration: &'a Calibration) -> Self {
        self.accelerometer = Some(calibration);
        self
    }

    /// Runs every fit. A fit that fails is in the report with its reason; the run fails
    /// only when the recording or the settings cannot be used at all.
    pub fn run(&self, rec: &Recording) -> Result<Calibrated, CalibrateError> {
        let s = self.settings;
        s.validate()?;
        let sensor = s.sensor;
        let model = s.model();
        let Some(stream) = rec.log.stream_for(sensor) else {
            return Err(CalibrateError::NoStream {
                source_name: rec.name.clone(),
                sensor,
            });
        };
        let mut warnings = rec.warnings.clone();
        let input_unit = rec.input_unit(sensor);
        let mut poses = rec.poses(sensor);
        if poses.is_empty() {
            return Err(CalibrateError::NoPoses {
                source_name: rec.name.clone(),
                sensor,
                samples: stream.len(),
                duration_s: stream.span_ns().map_or(0.0, |(a, b)| (b - a) as f64 * 1e-9),
                min_duration_s: rec.analysis_options.segment.min_duration_s,
            });
        }
        let check_poses = match self.check {
            Some(c) => {
                let cp = c.poses(sensor);
                if cp.is_empty() {
                    return Err(CalibrateError::InvalidInput(format!(
                        "{}: the check recording has no static segments",
                        c.name
                    )));
                }
                cp
            }
            None => Vec::new(),
        };
        if let [method] = s.methods[..]
            && method.from_motions()
        {
            let result =
                crate::rotations::run(s, rec, self.accelerometer, method, model, &mut warnings);
            let source = match method {
                Method::Turns => ReferenceSource::KnownTurns,
                _ => ReferenceSource::AccelerometerDirections,
            };
            let ctx = ReportContext {
                recording: rec,
                settings: s,
                model: result.as_ref().map(|r| r.model).unwrap_or(model),
                input_unit,
                reference: None,
                source: source.to_string(),
                noise: None,
                warnings,
            };
            let outcome = vec![(method, InputKind::Raw, result)];
            return Ok(finish(&ctx, outcome, poses));
        }
        let (r, source) = reference(s, rec, &mut warnings)?;
        // The sensor's actual rate, from the analysis (no second pass over the samples).
        let rate = rec
            .log
            .stream_for(sensor)
            .and_then(|st| rec.analysis.stats.get(&st.kind))
            .map_or(f64::NAN, |st| st.rate_hz);
        let sample_noise = match (s.sample_noise, self.noise) {
            (Some(v), _) => Some(Vector3::from(v)),
            (None, Some(n)) => {
                let sigma = n.sample_std(rate);
                warnings.push(Warning::new(
                    WarningCode::SampleNoiseFromDensity,
                    format!(
                        "sample noise from the white-noise density of {}: {:.3e} / {:.3e} / {:.3e} per sample",
                        n.name(),
                        sigma.x,
                        sigma.y,
                        sigma.z
                    ),
                ));
                Some(sigma)
            }
            (None, None) => None,
        };
        if let Some(n) = self.noise {
            let beyond = weigh_means(&mut poses, n, rate);
            if s.inputs.contains(&InputKind::Mean) {
                warnings.push(Warning::new(
                    WarningCode::MeanWeightsFromAllan,
                    format!(
                        "MD weights: each pose mean's variance is {} at the pose's length (instead of the sample covariance over n)",
                        n.describe()
                    ),
                ));
                if beyond {
                    warnings.push(Warning::new(
                        WarningCode::PosesBeyondStillLog,
                        "some poses are longer than the still log's longest cluster time: their variance is the last point's (record the still log longer)",
                    ));
                }
            }
        }
        let robust = s.robust.robust();
        let mut dd_opts = s.denoise.options()?;
        // The poses are denoised in parallel already (one job each).
        dd_opts.threads = 1;
        let earth = (sensor == SensorKind::Gyroscope && model == ErrorModel::BiasOnly)
            .then(|| earth_knowledge(s, rec, &poses))
            .transpose()?;
        let jobs: Vec<(Method, InputKind)> = s
            .methods
            .iter()
            .flat_map(|m| s.inputs.iter().map(move |i| (*m, *i)))
            .collect();
        let fit_one = |&(method, input): &(Method, InputKind),
                       fit: Result<&[StaticPose], &ErrorRecord>,
                       undenoised: Option<&[Moments]>|
         -> Result<CalibrationResult, ErrorRecord> {
            if sensor == SensorKind::Gyroscope && method != Method::Mp {
                return Err(ErrorRecord::of(CalibrateError::NeedsSetting {
                    detail: format!(
                        "{method} for the gyroscope needs known rates (a rate table); a static log has only Earth rate: use mp"
                    ),
                    hint: Hint::with_value(Setting::Method, "mp"),
                }));
            }
            let fit = fit.map_err(ErrorRecord::clone)?;
            let mut setup = Setup::new(sensor, r);
            setup.model = model;
            setup.input = input;
            setup.check_poses = &check_poses;
            setup.sample_noise = sample_noise;
            setup.robust = robust;
            setup.undenoised = undenoised;
            match method {
                Method::Sps => imu_lsq::sps(fit, &setup, &SpsOptions::default()),
                Method::Rls => imu_lsq::rls(fit, &setup, &RlsOptions::default()),
                _ => {
                    let mut o = MpOptions::default();
                    o.iteration.threads = s.threads.unwrap_or(0);
                    match &earth {
                        // The gyroscope bias: the estimate the data support.
                        Some(k) => {
                            let mut g = imu_lsq::GyroBiasOptions::default();
                            g.mp = o;
                            g.model = s.gyro_model;
                            imu_lsq::gyro_bias(fit, &setup, k, &g)
                        }
                        None => imu_lsq::mp(fit, &setup, &o),
                    }
                }
            }
            .map_err(ErrorRecord::of)
        };
        // Rough relative costs, so that the long fits start first: MP > RLS > SPS, samples
        // > means.
        let cost = |&(m, i): &(Method, InputKind)| {
            let m = match m {
                Method::Mp => 3,
                Method::Rls => 2,
                _ => 1,
            };
            m * if i == InputKind::Mean { 1 } else { 10 }
        };
        // MP on samples holds a correction per sample (24 bytes each) while it iterates:
        // two at once would add up on a long recording.
        let large = |&(m, i): &(Method, InputKind)| m == Method::Mp && i != InputKind::Mean;
        // The fits on raw samples and on pose means first, then those on the denoised
        // samples: the poses' samples are denoised in place and set back after, so that a
        // long recording's pose samples are held once, not twice, while MP on samples holds
        // its corrections.
        let (dd_jobs, raw_jobs): (Vec<usize>, Vec<usize>) =
            (0..jobs.len()).partition(|&i| jobs[i].1 == InputKind::Denoised);
        let mut results: Vec<Option<Result<CalibrationResult, ErrorRecord>>> =
            (0..jobs.len()).map(|_| None).collect();
        let done = crate::jobs::run(
            &raw_jobs,
            s.threads,
            |&i| cost(&jobs[i]),
            |&i| large(&jobs[i]),
            |&i| fit_one(&jobs[i], Ok(&poses), None),
        );
        for (i, r) in raw_jobs.into_iter().zip(done) {
            results[i] = Some(r);
        }
        if !dd_jobs.is_empty() {
            // Each pose's samples are denoised in place (the DD poses carry no mean
            // covariance), fitted, then set back from the recording.
            let covariances: Vec<Option<Matrix3<f64>>> =
                poses.iter_mut().map(|p| p.mean_covariance.take()).collect();
            // The noise the denoising takes out of the samples stays in the estimate: the
            // fits' variance factors take each pose's scatter from before (Setup::undenoised).
            let undenoised: Vec<Moments> = poses.iter().map(|p| moments(&p.samples)).collect();
            let denoised: Result<(), ErrorRecord> = crate::jobs::run_mut(
                &mut poses,
                s.threads,
                |p| p.len(),
                |p| {
                    imu_wavelet::denoise_xyz_in_place(&mut p.samples, &dd_opts)
                        .map(|_| ())
                        .map_err(|e| {
                            ErrorRecord::of(e).prefixed(&format!("denoising pose `{}`", p.label))
                        })
                },
            )
            .into_iter()
            .collect();
            let dd = denoised.as_ref().map(|()| poses.as_slice());
            let done = crate::jobs::run(
                &dd_jobs,
                s.threads,
                |&i| cost(&jobs[i]),
                |&i| large(&jobs[i]),
                |&i| fit_one(&jobs[i], dd, Some(&undenoised)),
            );
            for (i, r) in dd_jobs.into_iter().zip(done) {
                results[i] = Some(r);
            }
            for ((p, (_, r)), c) in poses
                .iter_mut()
                .zip(imu_io_oars::pose_ranges(stream, rec.segments(sensor)))
                .zip(covariances)
            {
                p.samples.copy_from_slice(&stream.samples[r]);
                p.mean_covariance = c;
            }
        }
        let results = results.into_iter().flatten();
        let ctx = ReportContext {
            recording: rec,
            settings: s,
            model,
            input_unit,
            reference: Some(r),
            source: source.to_string(),
            noise: self.noise.map(|n| n.name().to_string()),
            warnings,
        };
        let outcomes = jobs
            .into_iter()
            .zip(results)
            .map(|((m, i), r)| (m, i, r))
            .collect();
        Ok(finish(&ctx, outcomes, poses))
    }
}

/// With the sensor's noise, each pose mean's variance is its Allan variance at the pose's
/// length, which holds the serial correlation (bias instability): MD weighs by it. Set on
/// the poses themselves, no copy. Returns whether a pose is longer than the noise's
/// longest cluster time (its variance is then the last point's).
fn weigh_means(poses: &mut [StaticPose], noise: &NoiseSource, rate_hz: f64) -> bool {
    let mut beyond = false;
    for p in poses {
        let (var, clamped) = noise.mean_variance(p.len() as f64 / rate_hz);
        beyond |= clamped;
        p.mean_covariance = Some(Matrix3::from_diagonal(&var));
    }
    beyond
}

fn finish(
    ctx: &ReportContext<'_>,
    outcomes: Vec<(Method, InputKind, Result<CalibrationResult, ErrorRecord>)>,
    poses: Vec<StaticPose>,
) -> Calibrated {
    let report = CalibrationReport::new(ctx, &outcomes);
    Calibrated {
        report,
        results: outcomes.into_iter().map(|(_, _, r)| r.ok()).collect(),
        poses,
    }
}

/// What the recording says about Earth's rotation in each gyroscope pose: the site's
/// latitude (the settings', else the location fixes') and each pose's "up" from the
/// accelerometer.
pub(crate) fn earth_knowledge(
    s: &Settings,
    rec: &Recording,
    gyro_poses: &[StaticPose],
) -> Result<EarthRateKnowledge, CalibrateError> {
    let latitude = match s.latitude_deg {
        Some(l) => Some(l),
        None => local_gravity(&rec.log.location)?.and_then(|g| match g.source {
            ReferenceSource::Location { latitude_deg, .. } => Some(latitude_deg),
            _ => None,
        }),
    };
    // The accelerometer's pose means, from the stream itself (no copy of its samples).
    let segments = &rec.analysis.segmentation.segments;
    let accel: Vec<(String, Vector3<f64>)> = rec
        .log
        .stream_for(SensorKind::Accelerometer)
        .map(|a| {
            imu_io_oars::pose_ranges(a, segments)
                .map(|(i, r)| {
                    let n = r.len() as f64;
                    (
                        segments[i].pose_label(i),
                        a.samples[r].iter().sum::<Vector3<f64>>() / n,
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let means: Vec<Option<Vector3<f64>>> = gyro_poses
        .iter()
        .map(|g| {
            accel
                .iter()
                .find(|(label, _)| *label == g.label)
                .map(|(_, mean)| *mean)
        })
        .collect();
    let mut k = EarthRateKnowledge::from_accelerometer(latitude, &means);
    // The specific force of a pose, for the g-sensitivity: within 0.3 % of local gravity
    // anywhere on Earth, far below what G a can resolve.
    if let Gravity::Given(g) = s.gravity {
        k.gravity_mps2 = g;
    }
    if rec.input_unit(SensorKind::Gyroscope) == InputUnit::Counts {
        k.readings_in_counts = true;
        k.units_per_radps = s.gyro_scale_guess.abs();
    }
    Ok(k)
}

/// The reference magnitude and where it came from.
fn reference(
    s: &Settings,
    rec: &Recording,
    warnings: &mut Vec<Warning>,
) -> Result<(f64, ReferenceSource), CalibrateError> {
    if s.sensor == SensorKind::Gyroscope {
        return Ok((EARTH_RATE_RADPS, ReferenceSource::EarthRate));
    }
    if let Gravity::Given(g) = s.gravity {
        if !EARTH_GRAVITY_MPS2.contains(&g) {
            warnings.push(Warning::new(
                WarningCode::GravityImplausible,
                format!(
                    "gravity {g} m/s^2 is outside what Earth's surface allows (about 9.76-9.84 m/s^2); check the value and its unit"
                ),
            ));
        }
        return Ok((g, ReferenceSource::Given));
    }
    match local_gravity(&rec.log.location)? {
        Some(g) => {
            let ReferenceSource::Location { latitude_deg, .. } = g.source else {
                return Ok((g.value_mps2, g.source));
            };
            if let Some(h) = s.height_m {
                let v = imu_model::normal_gravity_mps2(latitude_deg, h)?;
                return Ok((
                    v,
                    ReferenceSource::Location {
                        fixes: rec.log.location.len(),
                        latitude_deg,
                        height_m: h,
                    },
                ));
            }
            if g.fixes_with_height == 0 {
                warnings.push(Warning::new(
                    WarningCode::NoHeight,
                    format!(
                        "the location fixes carry no heights: gravity {:.6} m/s^2 is computed at 0 m (each 100 m of height lowers it by about 3.1e-4 m/s^2, and the scale factors with it); give the site's height",
                        g.value_mps2
                    ),
                ).with_hint(Hint::new(Setting::Height)));
            }
            Ok((g.value_mps2, g.source))
        }
        None => match s.latitude_deg {
            Some(lat) => {
                let h = s.height_m.unwrap_or(0.0);
                if s.height_m.is_none() {
                    warnings.push(Warning::new(
                        WarningCode::NoHeight,
                        "no location fixes and no height: gravity at the given latitude is computed at 0 m; give the site's height",
                    ).with_hint(Hint::new(Setting::Height)));
                }
                Ok((
                    imu_model::normal_gravity_mps2(lat, h)?,
                    ReferenceSource::Position {
                        latitude_deg: lat,
                        height_m: h,
                    },
                ))
            }
            None => {
                warnings.push(Warning::new(
                    WarningCode::StandardGravity,
                    format!(
                        "no location fixes in the log: using standard gravity {STANDARD_GRAVITY_MPS2} m/s^2; give local gravity (or the site's latitude)"
                    ),
                ).with_hint(Hint::new(Setting::Gravity)));
                Ok((STANDARD_GRAVITY_MPS2, ReferenceSource::StandardGravity))
            }
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recording() -> Recording {
        let (t, v) = crate::doc_support::attitudes();
        Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default()).unwrap()
    }

    fn settings(inputs: &[InputKind]) -> Settings {
        let mut s = Settings::new(SensorKind::Accelerometer);
        s.methods = vec![Method::Sps, Method::Mp];
        s.inputs = inputs.to_vec();
        s.gravity = Gravity::Given(STANDARD_GRAVITY_MPS2);
        s
    }

    /// The fits on denoised samples are those of imu-lsq on each pose's raw samples
    /// denoised apart (`denoise_xyz`), bit for bit, with the other inputs fitted beside
    /// them or not.
    #[test]
    fn denoised_fits_are_those_on_the_poses_denoised_apart() {
        let rec = recording();
        let s = settings(&InputKind::ALL);
        let mut opts = s.denoise.options().unwrap();
        opts.threads = 1;
        let raw = rec.poses(SensorKind::Accelerometer);
        let undenoised: Vec<imu_model::Moments> =
            raw.iter().map(|p| imu_model::moments(&p.samples)).collect();
        let dd: Vec<StaticPose> = raw
            .iter()
            .map(|p| {
                let (d, _) = imu_wavelet::denoise_xyz(&p.samples, &opts).unwrap();
                StaticPose::new(p.label.clone(), d)
            })
            .collect();
        let mut setup = Setup::new(SensorKind::Accelerometer, STANDARD_GRAVITY_MPS2);
        setup.model = s.model();
        setup.input = InputKind::Denoised;
        setup.robust = s.robust.robust();
        setup.undenoised = Some(&undenoised);
        let mp = imu_lsq::mp(&dd, &setup, &MpOptions::default()).unwrap();
        let sps = imu_lsq::sps(&dd, &setup, &SpsOptions::default()).unwrap();
        for inputs in [&InputKind::ALL[..], &[InputKind::Denoised]] {
            let s = settings(inputs);
            let run = Calibrator::new(&s).run(&rec).unwrap();
            for want in [&mp, &sps] {
                let got = run
                    .results
                    .iter()
                    .flatten()
                    .find(|r| r.method == want.method && r.input == InputKind::Denoised)
                    .unwrap();
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got.params), bits(&want.params), "{:?}", want.method);
                assert_eq!(bits(&got.std), bits(&want.std), "{:?}", want.method);
            }
        }
    }

    /// After a run with denoised fits, the poses it gives back are the recording's raw
    /// samples with the weights the sensor's noise set, as after a run without them.
    #[test]
    fn a_run_gives_back_the_raw_poses_whatever_it_fitted() {
        let rec = recording();
        let noise = NoiseSource::from_figures("figures", [2e-3; 3], [3e-4; 3]);
        let raw = rec.poses(SensorKind::Accelerometer);
        let mean_only = Calibrator::new(&settings(&[InputKind::Mean]))
            .noise(&noise)
            .run(&rec)
            .unwrap();
        assert!(mean_only.poses.iter().all(|p| p.mean_covariance.is_some()));
        for inputs in [&InputKind::ALL[..], &[InputKind::Denoised]] {
            let run = Calibrator::new(&settings(inputs))
                .noise(&noise)
                .run(&rec)
                .unwrap();
            assert_eq!(run.poses, mean_only.poses);
            assert!(
                run.poses
                    .iter()
                    .zip(&raw)
                    .all(|(p, r)| p.samples == r.samples)
            );
        }
    }
}
