//! `calibrate --sensor gyro --method rotations`: the data plumbing for
//! `imu_lsq::gyro_rotations` (accelerometer frame, bias, the motions between poses).

use anyhow::{Context, Result, bail};
use imu_io_oars::{Analysis, Log, poses_for};
use imu_lsq::{InputKind, Method, MpOptions, RotationOptions, RotationPair, Setup};
use imu_model::nalgebra::{Matrix3, Vector3};
use imu_model::{ErrorModel, SensorCalibration, SensorKind};

use crate::calibrate::CalibrateArgs;
use crate::report::Outcome;

/// Runs the rotation method; the outcome carries the result or why it failed.
pub fn run(
    args: &CalibrateArgs,
    log: &Log,
    analysis: &Analysis,
    model: ErrorModel,
    warnings: &mut Vec<String>,
    quiet: bool,
) -> Result<Outcome> {
    if args.sensor.kind() != SensorKind::Gyroscope {
        bail!("--method rotations calibrates the gyroscope: use --sensor gyro");
    }
    let segs = &analysis.segmentation.segments;
    let accel_poses = poses_for(log, segs, SensorKind::Accelerometer);
    if accel_poses.len() != segs.len() {
        bail!("some static segments hold no accelerometer samples");
    }
    let accel = match &args.accel_calib {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            let c: SensorCalibration = serde_json::from_str(&text)
                .with_context(|| format!("{}: not a calibration file", p.display()))?;
            if c.sensor != SensorKind::Accelerometer {
                bail!(
                    "{}: a {} calibration; --accel-calib needs the accelerometer's",
                    p.display(),
                    c.sensor
                );
            }
            c.calibration
        }
        None => {
            let g = imu_io_oars::local_gravity(&log.location)?
                .map(|g| g.value_mps2)
                .unwrap_or(imu_model::STANDARD_GRAVITY_MPS2);
            let mut setup = Setup::new(SensorKind::Accelerometer, g);
            setup.input = InputKind::Mean;
            let r = imu_lsq::mp(&accel_poses, &setup, &MpOptions::default())
                .context("calibrating the accelerometer first (MP, MD)")?;
            warnings.push(format!("accelerometer calibrated first by mp/md on this log (RMSE fit {:.3e}); give --accel-calib to use another", r.rmse_fit));
            r.calibration
        }
    };
    let c = accel.corrector()?;
    let dirs: Vec<Vector3<f64>> = accel_poses
        .iter()
        .map(|p| {
            c.correct(&(p.samples.iter().sum::<Vector3<f64>>() / p.len() as f64))
                .normalize()
        })
        .collect();
    let Some(gyro) = log.stream_for(SensorKind::Gyroscope) else {
        bail!("the log has no gyroscope stream")
    };
    let first = gyro.range(segs[0].start_ns, segs[0].end_ns);
    let n = first.len();
    if n < 2 {
        bail!("the first static segment holds {n} gyroscope samples: too few for the bias");
    }
    let g0 = &gyro.samples[first];
    let bias = g0.iter().sum::<Vector3<f64>>() / n as f64;
    let mut cov = Matrix3::zeros();
    for s in g0 {
        let d = s - bias;
        cov += d * d.transpose();
    }
    let (bias, bias_cov) = match args.gyro_bias {
        crate::calibrate::GyroBiasArg::First => {
            warnings.push(format!("gyroscope bias from the first static segment ({n} samples; it holds that pose's share of Earth rate)"));
            (bias, cov / ((n - 1) * n) as f64)
        }
        crate::calibrate::GyroBiasArg::Mp => {
            let gyro_poses = poses_for(log, segs, SensorKind::Gyroscope);
            let mut setup = Setup::new(SensorKind::Gyroscope, imu_model::EARTH_RATE_RADPS);
            setup.input = InputKind::Mean;
            let earth = crate::calibrate::earth_knowledge(args, log, segs, &gyro_poses)?;
            let r = imu_lsq::gyro_bias(
                &gyro_poses,
                &setup,
                &earth,
                &imu_lsq::GyroBiasOptions::default(),
            )
            .context(
                "the gyroscope bias from the still poses (bias only, MD); try --gyro-bias first",
            )?;
            warnings.push(format!(
                "gyroscope bias from the {} still poses (bias only, MD)",
                r.poses_used
            ));
            warnings.extend(r.warnings.iter().map(|w| w.to_string()));
            let cov = Matrix3::from_fn(|i, j| r.covariance[(i, j)]);
            (r.calibration.b, cov)
        }
    };
    // A motion that crosses a stretch excluded for the gyroscope (screen off, a pause, or a
    // gap, burst or rate drop of the gyroscope's own stream) would integrate bad samples, or
    // none: it is left out, and said so. Stretches of another stream (the accelerometer's
    // sample-to-sample noise while the device turns) do not touch the integration.
    let mut pairs: Vec<RotationPair> = Vec::new();
    for (k, (s, d)) in segs.windows(2).zip(dirs.windows(2)).enumerate() {
        let (t0, t1) = (s[0].end_ns, s[1].start_ns);
        if let Some(e) = analysis
            .excluded
            .iter()
            .find(|e| e.start_ns < t1 && e.end_ns > t0 && e.stream.is_none_or(|k| k == gyro.kind))
        {
            warnings.push(format!(
                "motion {} (segments {} to {}, {:.1}-{:.1} s) left out: it crosses an excluded stretch ({:?}, {:.1}-{:.1} s)",
                k + 1,
                k + 1,
                k + 2,
                t0 as f64 * 1e-9,
                t1 as f64 * 1e-9,
                e.reason,
                e.start_ns as f64 * 1e-9,
                e.end_ns as f64 * 1e-9
            ));
            continue;
        }
        let r = gyro.range(t0, t1);
        pairs.push(RotationPair {
            before: d[0],
            after: d[1],
            timestamps_ns: gyro.timestamps_ns[r.clone()].to_vec(),
            samples: gyro.samples[r].to_vec(),
        });
    }
    let spin = crate::progress::spinner(quiet, "gyroscope from rotations");
    let result = imu_lsq::gyro_rotations(
        &pairs,
        model,
        bias,
        bias_cov,
        Matrix3::identity() * args.gyro_scale_guess,
        &RotationOptions::default(),
    );
    if let Some(s) = spin {
        s.finish_and_clear();
    }
    Ok(Outcome {
        method: Method::Rotations,
        input: InputKind::Raw,
        result: result.map_err(|e| format!("{e:#}")),
    })
}
