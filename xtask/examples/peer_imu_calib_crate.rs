//! Peer: the crates.io `imu-calib` crate (0.3, a Kalibr-style intrinsic calibration; a
//! dev-dependency of xtask only) against our MP on the same poses, in one process.
//!
//! Both fit `|T (m - b)| = g` with `T = M^-1` lower-triangular (9 parameters) to pose means:
//! theirs by Levenberg-Marquardt with unit weights from the identity, ours by the
//! Gauss-Helmert adjustment of the MD input (weights from each mean's covariance). Timed
//! from the samples for both (their `StaticPose::from_samples`, our pose statistics).
//!
//! Run: `cargo run --release -p xtask --example peer_imu_calib_crate -- POSES.json REPEATS`
//! (POSES.json as written by `cargo xtask peers`). Prints one JSON object.

use std::time::Instant;

use imu_calib::estimate::{
    AccelParametrization, Sample, StaticPose as TheirPose, estimate_accel_intrinsics,
};
use imu_lsq::{InputKind, MpOptions, Setup};
use imu_model::nalgebra::{Matrix3, Vector3};
use imu_model::{Calibration, ErrorModel, SensorKind, StaticPose};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .ok_or_else(|| anyhow::anyhow!("usage: POSES.json [REPEATS]"))?;
    let reps: usize = args.get(2).map_or(Ok(7), |s| s.parse())?;
    let d: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path)?)?;
    let g = d["gravity"]
        .as_f64()
        .ok_or_else(|| anyhow::anyhow!("gravity"))?;
    let raw: Vec<Vec<[f64; 3]>> = serde_json::from_value(d["poses"].clone())?;
    let ours_poses: Vec<StaticPose> = raw
        .iter()
        .enumerate()
        .map(|(k, p)| {
            StaticPose::new(
                format!("pose {k}"),
                p.iter().map(|s| Vector3::from(*s)).collect(),
            )
        })
        .collect();
    let their_samples: Vec<Vec<Sample>> = raw
        .iter()
        .map(|p| {
            p.iter()
                .enumerate()
                .map(|(i, s)| (i as f64 * 0.01, *s, [0.0; 3]))
                .collect()
        })
        .collect();

    let mut times = Vec::new();
    let mut theirs = None;
    for _ in 0..reps {
        let t0 = Instant::now();
        let poses = their_samples
            .iter()
            .map(|s| TheirPose::from_samples(s))
            .collect::<anyhow::Result<Vec<_>>>()?;
        theirs = Some(estimate_accel_intrinsics(
            &poses,
            g,
            AccelParametrization::ScaleMisalignmentBias,
        )?);
        times.push(t0.elapsed().as_secs_f64());
    }
    let theirs = theirs.ok_or_else(|| anyhow::anyhow!("no repeats"))?;
    let their_median = median(times);
    let m = Matrix3::from_fn(|r, c| theirs.accel_m[r][c]);
    let their_params = Calibration {
        m,
        b: Vector3::from(theirs.accel_bias),
    }
    .params(ErrorModel::NineParam)?;

    let mut setup = Setup::new(SensorKind::Accelerometer, g);
    setup.input = InputKind::Mean;
    let mut times = Vec::new();
    let mut ours = None;
    for _ in 0..reps {
        let t0 = Instant::now();
        ours = Some(imu_lsq::mp(&ours_poses, &setup, &MpOptions::default())?);
        times.push(t0.elapsed().as_secs_f64());
    }
    let ours_median = median(times);
    let ours = ours.ok_or_else(|| anyhow::anyhow!("no repeats"))?;
    // The floor: one pass over the same samples (a sum of every component), what any method
    // that reads them all must pay.
    let mut times = Vec::new();
    let mut total = 0.0;
    for _ in 0..reps.max(5) {
        let t0 = Instant::now();
        let mut acc = [0.0f64; 4];
        for p in &ours_poses {
            for s in &p.samples {
                acc[0] += s.x;
                acc[1] += s.y;
                acc[2] += s.z;
            }
        }
        total += std::hint::black_box(acc).iter().sum::<f64>();
        times.push(t0.elapsed().as_secs_f64());
    }
    std::hint::black_box(total);
    let one_pass = median(times);
    println!(
        "{}",
        serde_json::json!({
            "theirs": {"params": their_params, "median_s": their_median, "rms_residual": theirs.rms_residual},
            "ours": {"params": ours.params, "std": ours.std, "median_s": ours_median, "rmse_fit": ours.rmse_fit},
            "one_pass_s": one_pass,
        })
    );
    Ok(())
}
