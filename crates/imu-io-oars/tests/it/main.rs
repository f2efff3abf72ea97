//! Crate-level behaviour: round trips, real files, segmentation against known poses, and
//! clear errors (never a panic) for bad input. One test binary, a module a subject.

#![allow(
    clippy::float_cmp,
    reason = "a parsed decimal must be exactly the f64 of its literal"
)]

use std::path::{Path, PathBuf};

use imu_io_oars::*;
use imu_model::nalgebra::Vector3;

mod cleaning;
mod grow;
mod loggers;
mod ros;
mod segmentation;
mod sqlite;
mod text;
// The unit tests' generator, the same file.
#[path = "../../src/testing.rs"]
mod testing;
mod threads;

pub(crate) fn fixture(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(rel)
}

/// A synthetic phone log: `poses` still attitudes of `still_s` seconds with 2 s smooth turns
/// between, 100 Hz accelerometer and 104 Hz gyroscope (own clocks, offset by 3 ms), white
/// noise, 1 Hz fixes.
pub(crate) fn synthetic(poses: &[Vector3<f64>], still_s: f64) -> (Log, Vec<(i64, i64)>) {
    let mut s = 99u64;
    let mut noise = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.035 // ~0.01 std
    };
    let turn_s = 2.0;
    let total = poses.len() as f64 * (still_s + turn_s);
    let dir_at = |t: f64| -> (Vector3<f64>, bool) {
        let k = (t / (still_s + turn_s)) as usize;
        let local = t - k as f64 * (still_s + turn_s);
        let a = poses[k.min(poses.len() - 1)].normalize();
        if local < still_s || k + 1 >= poses.len() {
            (a, true)
        } else {
            let b = poses[k + 1].normalize();
            let u = (local - still_s) / turn_s;
            let w = 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
            // Rotate a onto b about their common normal (any normal for opposite faces).
            let mut axis = a.cross(&b);
            if axis.norm() < 1e-9 {
                axis = a.cross(&Vector3::new(a.z, a.x, a.y));
            }
            let angle = a.dot(&b).clamp(-1.0, 1.0).acos();
            let rot = imu_model::nalgebra::Rotation3::from_axis_angle(
                &imu_model::nalgebra::Unit::new_normalize(axis),
                w * angle,
            );
            (rot * a, false)
        }
    };
    let mut log = Log::default();
    let mut truth = Vec::new();
    for (kind, rate, offset) in [
        (StreamKind::Accelerometer, 100.0, 0i64),
        (StreamKind::Gyroscope, 104.0, 3_000_000),
    ] {
        let n = (total * rate) as i64;
        let mut ts = Vec::new();
        let mut v = Vec::new();
        for i in 0..n {
            let t = i as f64 / rate;
            ts.push(offset + (t * 1e9) as i64);
            let (d, _) = dir_at(t);
            let (d2, _) = dir_at(t + 0.01);
            let val = match kind {
                StreamKind::Accelerometer => d * 9.8,
                _ => d.cross(&d2) * 100.0, // turning rate while moving, 0 when still
            };
            v.push(
                val + Vector3::new(noise(), noise(), noise())
                    * if kind == StreamKind::Gyroscope {
                        0.1
                    } else {
                        1.0
                    },
            );
        }
        log.streams.insert(kind, Stream::new(kind, ts, v));
    }
    for k in 0..poses.len() {
        let a = k as f64 * (still_s + turn_s);
        let end = if k + 1 == poses.len() {
            total
        } else {
            a + still_s
        }; // the last stays still
        truth.push(((a * 1e9) as i64, (end * 1e9) as i64));
    }
    for i in 0..total as i64 {
        log.location.push(LocationFix {
            timestamp_ns: i * 1_000_000_000,
            latitude_deg: 35.7025 + 1e-5 * (i % 3) as f64,
            longitude_deg: 51.4,
            altitude_m: Some(1190.0 + (i % 5) as f64),
            horizontal_accuracy_m: Some(4.0),
        });
    }
    (log, truth)
}

pub(crate) fn faces() -> Vec<Vector3<f64>> {
    vec![
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::z(),
        -Vector3::z(),
        Vector3::new(1.0, 1.0, 1.0),
    ]
}

pub(crate) fn expect_err(p: &Path, fmt: Format) -> IoError {
    read_log(p, fmt, &ReadOptions::default()).unwrap_err()
}
