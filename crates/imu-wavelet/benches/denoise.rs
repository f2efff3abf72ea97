//! Criterion benchmarks of wavelet denoising (db4, 6 levels, soft) at 1e5, 1e6 and 1e7
//! samples, on the default threads and on one, each with fresh memory per call and with a
//! [`Denoiser`] that keeps its memory; and a 3-axis stream of 1e6 samples
//! (`denoise_xyz`).
//!
//! `cargo bench -p imu-wavelet --bench denoise`; the allocator is the `imu-calib` binary's
//! (`imu_alloc`: large blocks on transparent huge pages), `IMU_CALIB_HUGE_PAGES=0` the
//! system's alone.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use imu_wavelet::{DenoiseOptions, Denoiser, denoise};
use std::hint::black_box;

#[global_allocator]
static ALLOCATOR: imu_alloc::HugePageAlloc = imu_alloc::HugePageAlloc;

fn signal(n: usize) -> Vec<f64> {
    let mut s = 1u64;
    (0..n)
        .map(|i| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            9.8 + (i as f64 * 1e-3).sin() * 0.1
                + ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.05
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("denoise_db4_level6");
    group.sample_size(10);
    for n in [100_000usize, 1_000_000, 10_000_000] {
        let x = signal(n);
        let opts = DenoiseOptions {
            level: Some(6),
            ..Default::default()
        };
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &x, |b, x| {
            b.iter(|| denoise(black_box(x), &opts).unwrap())
        });
        // On one thread: the transform's own speed, without the second core.
        let one = DenoiseOptions { threads: 1, ..opts };
        group.bench_with_input(BenchmarkId::new("1-thread", n), &x, |b, x| {
            b.iter(|| denoise(black_box(x), &one).unwrap())
        });
        // With the working memory kept between calls (no fresh pages per call).
        for (name, o) in [("reused", &opts), ("1-thread-reused", &one)] {
            let (mut denoiser, mut y) = (Denoiser::new(), Vec::new());
            group.bench_with_input(BenchmarkId::new(name, n), &x, |b, x| {
                b.iter(|| denoiser.denoise_into(black_box(x), o, &mut y).unwrap())
            });
        }
    }
    group.finish();
}

/// A 3-axis stream of 1e6 samples, as `denoise` and the DD fits denoise a log's streams:
/// on the cores and on one thread.
fn bench_xyz(c: &mut Criterion) {
    use imu_model::nalgebra::Vector3;
    let mut group = c.benchmark_group("denoise_xyz_db4");
    group.sample_size(10);
    let n = 1_000_000usize;
    let x = signal(3 * n);
    let xyz: Vec<Vector3<f64>> = x.chunks_exact(3).map(Vector3::from_column_slice).collect();
    group.throughput(Throughput::Elements(n as u64));
    for (name, threads) in [("cores", 0), ("1-thread", 1)] {
        let opts = DenoiseOptions {
            threads,
            ..Default::default()
        };
        group.bench_with_input(BenchmarkId::new(name, n), &xyz, |b, xyz| {
            b.iter(|| imu_wavelet::denoise_xyz(black_box(xyz), &opts).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench, bench_xyz);
criterion_main!(benches);
