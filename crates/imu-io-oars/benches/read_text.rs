//! Criterion benchmark: reading a text log of 1,000,000 `t,ax,ay,az` lines (a still
//! accelerometer at 100 Hz, the file of the pandas row of docs/benchmarks.md at a fifth of
//! its length): the header told, every line parsed and checked, the stream cleaned; on the
//! machine's cores and on one thread.
//!
//! `cargo bench -p imu-io-oars --bench read_text`. The file is written once to
//! `target/bench-text-1e6.csv`. The allocator is the `imu-calib` binary's (`imu_alloc`: large
//! blocks on transparent huge pages), `IMU_CALIB_HUGE_PAGES=0` the system's alone.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use imu_io_oars::{Format, ReadOptions, StreamKind, read_log};
use std::hint::black_box;
use std::io::Write as _;
use std::path::PathBuf;

#[global_allocator]
static ALLOCATOR: imu_alloc::HugePageAlloc = imu_alloc::HugePageAlloc;

const LINES: usize = 1_000_000;

fn text_path() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/bench-text-1e6.csv");
    if !p.exists() {
        let mut s = 7u64;
        let mut noise = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.04
        };
        let partial = p.with_extension("partial");
        let mut w = std::io::BufWriter::new(std::fs::File::create(&partial).expect("a file"));
        writeln!(w, "t,ax,ay,az").expect("written");
        for i in 0..LINES {
            writeln!(
                w,
                "{:.2},{:.6},{:.6},{:.6}",
                i as f64 * 0.01,
                0.05 + noise(),
                -0.02 + noise(),
                9.81 + noise()
            )
            .expect("written");
        }
        w.flush().expect("written");
        drop(w);
        std::fs::rename(&partial, &p).expect("renamed");
    }
    p
}

fn bench(c: &mut Criterion) {
    let p = text_path();
    let mut g = c.benchmark_group("text_1e6");
    g.sample_size(10);
    g.throughput(Throughput::Elements(LINES as u64));
    // On the machine's cores (the default), and on one thread: its peer.
    for (name, threads) in [("read_log", None), ("read_log/1-thread", Some(1))] {
        let opts = ReadOptions {
            threads,
            ..ReadOptions::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| {
                let log = read_log(black_box(&p), Format::Auto, &opts).expect("read");
                assert_eq!(log.streams[&StreamKind::Accelerometer].len(), LINES);
                log
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
