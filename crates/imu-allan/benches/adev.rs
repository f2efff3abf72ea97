//! Criterion benchmark: overlapping Allan deviation of 10 hours at 100 Hz (3.6e6 samples),
//! one axis, octave taus. `cargo bench -p imu-allan --bench adev`

use criterion::{Criterion, criterion_group, criterion_main};
use imu_allan::{Taus, overlapping_adev};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut s = 1u64;
    let y: Vec<f64> = (0..3_600_000)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect();
    let mut g = c.benchmark_group("oadev_10h_100hz");
    g.sample_size(10);
    g.bench_function("one_axis_octave", |b| {
        b.iter(|| overlapping_adev(black_box(&y), 100.0, Taus::Octave).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
