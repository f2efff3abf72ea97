//! Criterion benchmarks: reading an OARS accelerometer table of 1,000,000 rows, and the
//! analysis (gaps, bursts, segmentation) of it.
//!
//! `cargo bench -p imu-io-oars --bench read`. The log is written once to
//! `target/bench-oars-1e6.sqlite` (also used by the `sqlite3` comparison in
//! docs/benchmarks.md).

use criterion::{Criterion, criterion_group, criterion_main};
use imu_io_oars::{
    AnalysisOptions, Format, Log, ReadOptions, Stream, StreamKind, analyse, read_log, write_oars,
};
use imu_model::nalgebra::Vector3;
use std::hint::black_box;
use std::path::PathBuf;

fn log_path() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/bench-oars-1e6.sqlite");
    if !p.exists() {
        let n = 1_000_000i64;
        let mut s = 7u64;
        let mut noise = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.03
        };
        let t: Vec<i64> = (0..n).map(|i| 1_000_000_000 + i * 10_000_000).collect();
        let v: Vec<Vector3<f64>> = (0..n)
            .map(|i| {
                // A new face every 20 s.
                let face = (i / 2000) % 6;
                let mut g = Vector3::zeros();
                g[(face / 2) as usize] = if face % 2 == 0 { 9.8 } else { -9.8 };
                g + Vector3::new(noise(), noise(), noise())
            })
            .collect();
        let mut log = Log::default();
        log.streams.insert(
            StreamKind::Accelerometer,
            Stream::new(StreamKind::Accelerometer, t, v),
        );
        write_oars(&p, &log).unwrap();
    }
    p
}

fn bench(c: &mut Criterion) {
    let p = log_path();
    let mut g = c.benchmark_group("oars_1e6");
    g.sample_size(10);
    let opts = ReadOptions {
        streams: &[StreamKind::Accelerometer],
        ..Default::default()
    };
    g.bench_function("read_accelerometer", |b| {
        b.iter(|| read_log(black_box(&p), Format::Oars, &opts).unwrap())
    });
    let log = read_log(&p, Format::Oars, &opts).unwrap();
    g.bench_function("analyse", |b| {
        b.iter(|| analyse(black_box(&log), &AnalysisOptions::default()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
