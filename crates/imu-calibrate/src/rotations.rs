//! The gyroscope's scale and misalignment from the motions between still poses: the data
//! plumbing for [`imu_lsq::gyro_rotations`] (accelerometer frame, bias, the motions) and
//! [`imu_lsq::gyro_turns`] (the same motions as whole turns of known angle).

use imu_lsq::{
    CalibrationResult, InputKind, Method, MpOptions, RotationOptions, RotationPair, Setup,
    TurnsOptions,
};
use imu_model::nalgebra::{Matrix3, Vector3};
use imu_model::{Calibration, ErrorModel, GyroModel, SensorKind};

use crate::{
    CalibrateError, ErrorRecord, GyroBiasSource, Hint, Recording, Setting, Settings, Warning,
    WarningCode,
};

/// Runs the rotation method; the error is the reason it could not.
pub(crate) fn run(
    s: &Settings,
    rec: &Recording,
    accel_calibration: Option<&Calibration>,
    method: Method,
    model: ErrorModel,
    warnings: &mut Vec<Warning>,
) -> Result<CalibrationResult, ErrorRecord> {
    let invalid = |s: String| ErrorRecord::of(CalibrateError::InvalidInput(s));
    if s.sensor != SensorKind::Gyroscope {
        return Err(ErrorRecord::of(CalibrateError::NeedsSetting {
            detail: format!(
                "the {method} method calibrates the gyroscope: calibrate the gyroscope"
            ),
            hint: Hint::with_value(Setting::Sensor, "gyro"),
        }));
    }
    if method == Method::Turns && model != ErrorModel::TwelveParam {
        return Err(ErrorRecord::of(CalibrateError::NeedsSetting {
            detail: "whole turns give the gyroscope's full M (a column a turn): the turn method estimates the 12-parameter model".into(),
            hint: Hint::with_value(Setting::Model, "12"),
        }));
    }
    let segs = &rec.analysis.segmentation.segments;
    let log = &rec.log;
    // The calibrated accelerometer: the rotation method's gravity directions, and the
    // specific force of a g-sensitivity; whole turns need neither.
    let needs_accel = method == Method::Rotations || s.gyro_model == GyroModel::BiasG;
    let (c, dirs) = if needs_accel {
        let (c, dirs) = accelerometer_frame(rec, accel_calibration, warnings)?;
        (Some(c), dirs)
    } else {
        (None, vec![Vector3::z(); segs.len()])
    };
    let Some(gyro) = log.stream_for(SensorKind::Gyroscope) else {
        return Err(invalid("the log has no gyroscope stream".into()));
    };
    let first = gyro.range(segs[0].start_ns, segs[0].end_ns);
    let n = first.len();
    if n < 2 {
        return Err(invalid(format!(
            "the first static segment holds {n} gyroscope samples: too few for the bias"
        )));
    }
    let g0 = &gyro.samples[first];
    let mean = g0.iter().sum::<Vector3<f64>>() / n as f64;
    let mut cov = Matrix3::zeros();
    for v in g0 {
        let d = v - mean;
        cov += d * d.transpose();
    }
    let (bias, bias_cov, g_sensitivity) = match s.gyro_bias {
        GyroBiasSource::First if s.gyro_model == GyroModel::BiasG => {
            return Err(ErrorRecord::of(CalibrateError::NeedsSetting {
                detail: "the g-sensitivity comes from the still poses' means, and the first segment's mean holds that pose's G a: take the bias from the still poses too".into(),
                hint: Hint::with_value(Setting::GyroBias, "mp"),
            }));
        }
        GyroBiasSource::First => {
            warnings.push(Warning::new(
                WarningCode::GyroBiasSource,
                format!(
                    "gyroscope bias from the first static segment ({n} samples; it holds that pose's share of Earth rate)"
                ),
            ));
            (mean, cov / ((n - 1) * n) as f64, None)
        }
        GyroBiasSource::Mp => {
            let gyro_poses = imu_io_oars::poses_for(log, segs, SensorKind::Gyroscope);
            let mut setup = Setup::new(SensorKind::Gyroscope, imu_model::EARTH_RATE_RADPS);
            setup.input = InputKind::Mean;
            let mut earth =
                crate::pipeline::earth_knowledge(s, rec, &gyro_poses).map_err(ErrorRecord::of)?;
            // With the accelerometer calibrated, each pose's "up" is its calibrated gravity
            // direction (for G a, a raw direction is off by the accelerometer's errors).
            if c.is_some() && dirs.len() == gyro_poses.len() {
                earth.up = dirs.iter().map(|d| Some(*d)).collect();
            }
            let mut o = imu_lsq::GyroBiasOptions::default();
            o.model = s.gyro_model;
            let r = imu_lsq::gyro_bias(&gyro_poses, &setup, &earth, &o).map_err(|e| {
                let mut rec = ErrorRecord::of(e).prefixed(&format!(
                    "the gyroscope bias from the still poses ({}, MD)",
                    s.gyro_model
                ));
                rec.message
                    .push_str("; try the first static segment's mean as the bias");
                rec.hint = Some(Hint::with_value(Setting::GyroBias, "first"));
                rec
            })?;
            warnings.push(Warning::new(
                WarningCode::GyroBiasSource,
                format!(
                    "gyroscope bias from the {} still poses ({}, MD){}",
                    r.poses_used,
                    s.gyro_model,
                    if r.g_sensitivity.is_some() {
                        "; during each turn the bias is B + G a(t), with a(t) the calibrated accelerometer"
                    } else {
                        ""
                    }
                ),
            ));
            warnings.extend(r.warnings.iter().map(Warning::from));
            let cov = Matrix3::from_fn(|i, j| r.covariance[(i, j)]);
            let g = r
                .g_sensitivity
                .map(|g| (g, r.covariance.view((3, 3), (9, 9)).into_owned()));
            (r.calibration.b, cov, g)
        }
    };
    // With a g-sensitivity, each turn's readings lose G a(t) before they are integrated.
    let force = match &g_sensitivity {
        Some(_) => {
            let a = log
                .stream_for(SensorKind::Accelerometer)
                .ok_or_else(|| invalid("the log has no accelerometer stream".into()))?;
            Some(
                crate::SpecificForce::new(
                    a.timestamps_ns.clone(),
                    a.samples
                        .iter()
                        .map(|v| c.as_ref().map_or(*v, |c| c.correct(v)))
                        .collect(),
                )
                .map_err(ErrorRecord::of)?,
            )
        }
        None => None,
    };
    // A motion that crosses a stretch excluded for the gyroscope (screen off, a pause, or a
    // gap, burst or rate drop of the gyroscope's own stream) would integrate bad samples, or
    // none: it is left out, and said so. Stretches of another stream (the accelerometer's
    // sample-to-sample noise while the device turns) do not touch the integration.
    let mut pairs: Vec<RotationPair> = Vec::new();
    for (k, (sg, d)) in segs.windows(2).zip(dirs.windows(2)).enumerate() {
        let (t0, t1) = (sg[0].end_ns, sg[1].start_ns);
        if let Some(e) =
            rec.analysis.excluded.iter().find(|e| {
                e.start_ns < t1 && e.end_ns > t0 && e.stream.is_none_or(|k| k == gyro.kind)
            })
        {
            warnings.push(Warning::new(WarningCode::MotionLeftOut, format!(
                "motion {} (segments {} to {}, {:.1}-{:.1} s) left out: it crosses an excluded stretch ({}, {:.1}-{:.1} s)",
                k + 1,
                k + 1,
                k + 2,
                t0 as f64 * 1e-9,
                t1 as f64 * 1e-9,
                e.reason,
                e.start_ns as f64 * 1e-9,
                e.end_ns as f64 * 1e-9
            )));
            continue;
        }
        let r = gyro.range(t0, t1);
        let timestamps_ns = gyro.timestamps_ns[r.clone()].to_vec();
        let samples = match (&force, &g_sensitivity) {
            (Some(f), Some((g, _))) => gyro.samples[r]
                .iter()
                .zip(&timestamps_ns)
                .map(|(l, t)| l - g * f.at(*t))
                .collect(),
            _ => gyro.samples[r].to_vec(),
        };
        pairs.push(RotationPair {
            before: d[0],
            after: d[1],
            timestamps_ns,
            samples,
        });
    }
    let r = match method {
        Method::Turns => imu_lsq::gyro_turns(
            &pairs,
            bias,
            bias_cov,
            cov / (n - 1) as f64,
            s.gyro_scale_guess,
            &TurnsOptions::default(),
        ),
        _ => imu_lsq::gyro_rotations(
            &pairs,
            model,
            bias,
            bias_cov,
            Matrix3::identity() * s.gyro_scale_guess,
            &RotationOptions::default(),
        ),
    }
    .map_err(ErrorRecord::of)?;
    match g_sensitivity {
        Some((g, cov)) => r.with_g_sensitivity(g, &cov).map_err(ErrorRecord::of),
        None => Ok(r),
    }
}

/// The accelerometer's corrector (given, or MP on this log's pose means, said so) and the
/// gravity direction of each static segment.
fn accelerometer_frame(
    rec: &Recording,
    accel_calibration: Option<&Calibration>,
    warnings: &mut Vec<Warning>,
) -> Result<(imu_model::Corrector, Vec<Vector3<f64>>), ErrorRecord> {
    let invalid = |s: String| ErrorRecord::of(CalibrateError::InvalidInput(s));
    let segs = &rec.analysis.segmentation.segments;
    let log = &rec.log;
    let accel_poses = imu_io_oars::poses_for(log, segs, SensorKind::Accelerometer);
    if accel_poses.len() != segs.len() {
        return Err(invalid(
            "some static segments hold no accelerometer samples".into(),
        ));
    }
    let accel = match accel_calibration {
        Some(c) => *c,
        None => {
            let g = imu_io_oars::local_gravity(&log.location)
                .map_err(ErrorRecord::of)?
                .map(|g| g.value_mps2)
                .unwrap_or(imu_model::STANDARD_GRAVITY_MPS2);
            let mut setup = Setup::new(SensorKind::Accelerometer, g);
            setup.input = InputKind::Mean;
            // MP where the attitudes allow it; a six-face session (Ferraris's) by SPS.
            let (r, how) = match imu_lsq::mp(&accel_poses, &setup, &MpOptions::default()) {
                Ok(r) => (r, "mp/md"),
                Err(imu_lsq::LsqError::TooFewPoses { .. }) => (
                    imu_lsq::sps(&accel_poses, &setup, &imu_lsq::SpsOptions::default())
                        .map_err(|e| {
                            ErrorRecord::of(e).prefixed(
                                "calibrating the accelerometer first (too few attitudes for MP; SPS, MD)",
                            )
                        })?,
                    "sps/md (too few attitudes for mp)",
                ),
                Err(e) => {
                    return Err(
                        ErrorRecord::of(e).prefixed("calibrating the accelerometer first (MP, MD)")
                    );
                }
            };
            warnings.push(
                Warning::new(
                    WarningCode::AccelerometerCalibratedHere,
                    format!(
                        "accelerometer calibrated first by {how} on this log (RMSE fit {:.3e}); give an accelerometer calibration to use another",
                        r.rmse_fit
                    ),
                )
                .with_hint(Hint::new(Setting::AccelCalibration)),
            );
            r.calibration
        }
    };
    let c = accel.corrector().map_err(ErrorRecord::of)?;
    let dirs: Vec<Vector3<f64>> = accel_poses
        .iter()
        .map(|p| {
            c.correct(&(p.samples.iter().sum::<Vector3<f64>>() / p.len() as f64))
                .normalize()
        })
        .collect();
    Ok((c, dirs))
}
