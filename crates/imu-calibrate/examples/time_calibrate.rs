//! Times [`imu_calibrate::calibrate`] (MP on raw samples) on a recording written by
//! `crates/imu-py/bench/bench.py`, so that the Python call and the Rust call are timed on
//! the same data in the same run. Prints `{"median_ms": ..., "runs": ...}`.
//!
//! ```sh
//! cargo run --release -p imu-calibrate --example time_calibrate -- DATA.bin RUNS
//! ```
//!
//! `DATA.bin`: `n` (u64), then `n` timestamps (i64, ns), then `3 n` readings (f64, m/s^2),
//! all little-endian.

use imu_calibrate::{InputKind, Recording, SensorKind, Settings, calibrate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: time_calibrate DATA.bin RUNS")?;
    let runs: usize = args.next().map_or(Ok(5), |r| r.parse())?;
    let bytes = std::fs::read(&path)?;
    let word = |i: usize| -> Result<[u8; 8], Box<dyn std::error::Error>> {
        Ok(bytes
            .get(8 * i..8 * i + 8)
            .ok_or("the file is shorter than its header says")?
            .try_into()?)
    };
    let n = usize::try_from(u64::from_le_bytes(word(0)?))?;
    let t: Vec<i64> = (0..n)
        .map(|i| word(1 + i).map(i64::from_le_bytes))
        .collect::<Result<_, _>>()?;
    let v: Vec<[f64; 3]> = (0..n)
        .map(|i| -> Result<[f64; 3], Box<dyn std::error::Error>> {
            let at = 1 + n + 3 * i;
            Ok([
                f64::from_le_bytes(word(at)?),
                f64::from_le_bytes(word(at + 1)?),
                f64::from_le_bytes(word(at + 2)?),
            ])
        })
        .collect::<Result<_, _>>()?;
    let mut settings = Settings::new(SensorKind::Accelerometer);
    settings.inputs = vec![InputKind::Raw];
    settings.gravity = imu_calibrate::Gravity::Given(9.80665);
    let mut times = Vec::with_capacity(runs);
    let mut check = 0.0;
    for _ in 0..runs.max(1) {
        // The whole call a user makes: the recording (copy, clean, segment) and the fit,
        // as the Python call does.
        let start = std::time::Instant::now();
        let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
        let report = calibrate(&rec, &settings)?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
        check = report.fits[0]
            .estimate
            .as_ref()
            .map_or(f64::NAN, |e| e.sigma0);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{{\"median_ms\": {}, \"runs\": {}, \"samples\": {n}, \"sigma0\": {check}}}",
        times[times.len() / 2],
        times.len()
    );
    Ok(())
}
