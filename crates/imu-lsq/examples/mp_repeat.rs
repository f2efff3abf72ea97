//! MP on 23 synthetic poses, repeated: the median time of one fit, and a program to count
//! a fit's instructions with callgrind (deterministic whatever the machine's load).
//!
//! `cargo run --release -p imu-lsq --example mp_repeat -- SAMPLES_PER_POSE REPEATS md|rd`
//! (`rd`: raw samples on one thread). Under callgrind:
//! `valgrind --tool=callgrind target/release/examples/mp_repeat 100 300 md`, the total
//! divided by the repeats.

use imu_lsq::{InputKind, MpOptions, Setup, mp};
use imu_model::{Calibration, ErrorModel, SensorKind, StaticPose};
use nalgebra::Vector3;

const G: f64 = 9.794263;

/// Deterministic pseudo-noise (a 64-bit LCG) in [-0.5, 0.5).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: SAMPLES_PER_POSE REPEATS md|rd";
    let per_pose: usize = args.get(1).ok_or(usage)?.parse()?;
    let repeats: usize = args.get(2).ok_or(usage)?.parse()?;
    let raw = match args.get(3).map(String::as_str) {
        Some("md") => false,
        Some("rd") => true,
        _ => return Err(usage.into()),
    };
    let truth = Calibration::from_params(
        ErrorModel::NineParam,
        &[
            0.0957, -0.0638, 0.1122, 0.9816, 0.9722, 1.0074, 0.0114, 0.0298, -0.0239,
        ],
    )?;
    let mut rng = Lcg(2);
    let dirs: Vec<Vector3<f64>> = (0..23)
        .map(|_| Vector3::new(rng.next(), rng.next(), rng.next()))
        .collect();
    let poses: Vec<StaticPose> = dirs
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let l = truth.forward(&(d.normalize() * G));
            let samples = (0..per_pose)
                .map(|_| l + Vector3::new(rng.next(), rng.next(), rng.next()) * 0.035)
                .collect();
            StaticPose::new(format!("pose {i}"), samples)
        })
        .collect();
    let mut setup = Setup::new(SensorKind::Accelerometer, G);
    let mut options = MpOptions::default();
    if raw {
        setup.input = InputKind::Raw;
        options.iteration.threads = 1;
    }
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats.max(1) {
        let t0 = std::time::Instant::now();
        std::hint::black_box(mp(std::hint::black_box(&poses), &setup, &options)?);
        times.push(t0.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    println!("median {:.1} us", times[times.len() / 2] * 1e6);
    Ok(())
}
