//! Criterion benchmarks of the calibration methods: MP, SPS and RLS on raw data at
//! 1e4, 1e5 and 1e6 samples, and MP on 23 pose means.
//!
//! `cargo bench -p imu-lsq --bench estimators`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use imu_lsq::{InputKind, MpOptions, RlsOptions, Setup, SpsOptions, mp, rls, sps};
use imu_model::{SensorKind, SpsFace};
use nalgebra::Vector3;
use std::hint::black_box;

mod poses;

use poses::{G, Lcg, mp_directions, poses};

fn bench_mp(c: &mut Criterion) {
    let mut group = c.benchmark_group("mp_rd");
    group.sample_size(10);
    for n in [10_000usize, 100_000, 1_000_000] {
        let mut rng = Lcg(1);
        let dirs = mp_directions(&mut rng);
        let p = poses(&dirs, n / 23, &mut rng);
        let mut setup = Setup::new(SensorKind::Accelerometer, G);
        setup.input = InputKind::Raw;
        group.throughput(Throughput::Elements((n / 23 * 23) as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &p, |b, p| {
            b.iter(|| mp(black_box(p), &setup, &MpOptions::default()).unwrap())
        });
        if n != 100_000 {
            // The same on one thread: the peer for the threaded figure above, and (at 1e4,
            // in cache) the passes' own speed.
            let mut one = MpOptions::default();
            one.iteration.threads = 1;
            group.bench_with_input(BenchmarkId::new("1-thread", n), &p, |b, p| {
                b.iter(|| mp(black_box(p), &setup, &one).unwrap())
            });
        }
    }
    group.finish();
    // MP on the 23 pose means, timed from the samples (pose statistics included), at the
    // sizes of the peer table in docs/benchmarks.md (the crates.io `imu-calib` crate's row).
    let mut group = c.benchmark_group("mp_md_23_poses");
    let setup = Setup::new(SensorKind::Accelerometer, G);
    for per_pose in [100usize, 1000, 10_000] {
        let mut rng = Lcg(2);
        let dirs = mp_directions(&mut rng);
        let p = poses(&dirs, per_pose, &mut rng);
        group.throughput(Throughput::Elements((per_pose * 23) as u64));
        group.bench_with_input(BenchmarkId::from_parameter(per_pose), &p, |b, p| {
            b.iter(|| mp(black_box(p), &setup, &MpOptions::default()).unwrap())
        });
    }
    group.finish();
}

fn bench_linear(c: &mut Criterion) {
    let faces: Vec<Vector3<f64>> = SpsFace::ALL.iter().map(|f| f.direction()).collect();
    for (name, is_rls) in [("sps_rd", false), ("rls_rd", true)] {
        let mut group = c.benchmark_group(name);
        group.sample_size(10);
        for n in [10_000usize, 100_000, 1_000_000] {
            let mut rng = Lcg(3);
            let p = poses(&faces, n / 6, &mut rng);
            let mut setup = Setup::new(SensorKind::Accelerometer, G);
            setup.input = InputKind::Raw;
            group.throughput(Throughput::Elements((n / 6 * 6) as u64));
            group.bench_with_input(BenchmarkId::from_parameter(n), &p, |b, p| {
                b.iter(|| {
                    if is_rls {
                        rls(black_box(p), &setup, &RlsOptions::default()).unwrap()
                    } else {
                        sps(black_box(p), &setup, &SpsOptions::default()).unwrap()
                    }
                })
            });
        }
        group.finish();
    }
    // MD: the six face means of 1000 samples each.
    let mut rng = Lcg(4);
    let p = poses(&faces, 1000, &mut rng);
    let setup = Setup::new(SensorKind::Accelerometer, G);
    c.bench_function("sps_md_6_poses", |b| {
        b.iter(|| sps(black_box(&p), &setup, &SpsOptions::default()).unwrap())
    });
    c.bench_function("rls_md_6_poses", |b| {
        b.iter(|| rls(black_box(&p), &setup, &RlsOptions::default()).unwrap())
    });
}

criterion_group!(benches, bench_mp, bench_linear);
criterion_main!(benches);
