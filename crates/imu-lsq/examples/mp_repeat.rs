//! MP on 23 synthetic poses, repeated: the median time of one fit, and a program to count
//! a fit's instructions with callgrind (deterministic whatever the machine's load).
//!
//! `cargo run --release -p imu-lsq --example mp_repeat -- SAMPLES_PER_POSE REPEATS md|rd`
//! (`rd`: raw samples on one thread). Under callgrind:
//! `valgrind --tool=callgrind target/release/examples/mp_repeat 100 300 md`, the total
//! divided by the repeats.

use imu_lsq::{InputKind, MpOptions, Setup, mp};
use imu_model::SensorKind;

// The poses of the `mp_md_23_poses` bench.
#[path = "../benches/poses/mod.rs"]
mod poses;

use poses::{G, Lcg, mp_directions};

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
    let mut rng = Lcg(2);
    let poses = poses::poses(&mp_directions(&mut rng), per_pose, &mut rng);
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
