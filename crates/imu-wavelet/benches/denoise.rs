//! Criterion benchmarks of wavelet denoising (db4, 6 levels, soft) at 1e5, 1e6 and 1e7
//! samples, on the default threads and on one, each with fresh memory per call and with a
//! [`Denoiser`] that keeps its memory.
//!
//! `cargo bench -p imu-wavelet --bench denoise`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use imu_wavelet::{DenoiseOptions, Denoiser, denoise};
use std::hint::black_box;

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

criterion_group!(benches, bench);
criterion_main!(benches);
