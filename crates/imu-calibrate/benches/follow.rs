//! Criterion benchmark: the cost of one update of a guided recording (`plan --follow`)
//! after 1 minute, 30 minutes and 3 hours of a 100 Hz recording (accelerometer and
//! gyroscope, a new attitude every 13 s). One update is what the feed does with a quarter
//! of a second of new lines ([`imu_calibrate::feed::LINE_BATCH`]): the lines read
//! ([`imu_io_oars::TextFollower`]), appended to the recording, and the session told
//! ([`GuidedSession::update_live`]).
//!
//! - `follow_update`: the updates within a hold, timed over the first 8 s of a 10 s hold.
//!   Goal (issue 35): the same cost within 20 % at the three lengths.
//! - `follow_pose_end`: the update that reports a pose kept, which analyses the whole
//!   recording again and plans on it (once a pose, time that grows with the recording).
//!
//! `cargo bench -p imu-calibrate --bench follow`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use imu_calibrate::follow::{FollowOptions, PoseEvent};
use imu_calibrate::io::{Growth, Stream, StreamKind, TextFollower};
use imu_calibrate::live::LiveRecording;
use imu_calibrate::nalgebra::Vector3;
use imu_calibrate::plan::PlanRequest;
use imu_calibrate::session::{GuidedSession, SessionEvent};
use imu_calibrate::units::DeclaredUnits;
use imu_calibrate::{AnalysisOptions, ErrorModel, Format, Log};

const RATE_HZ: f64 = 100.0;
/// 10 s still, then 3 s turning to the next attitude.
const CYCLE_S: f64 = 13.0;

/// Sample `i`: time, accelerometer (m/s^2), gyroscope (rad/s).
fn sample(i: usize, noise: &mut impl FnMut() -> f64) -> (i64, Vector3<f64>, Vector3<f64>) {
    let faces = [
        Vector3::z(),
        Vector3::y(),
        Vector3::new(1.0, 0.0, 1.0).normalize(),
        -Vector3::x(),
        Vector3::new(0.0, -1.0, 1.0).normalize(),
    ];
    let t = i as f64 / RATE_HZ;
    let k = (t / CYCLE_S) as usize;
    let local = t - k as f64 * CYCLE_S;
    let (a, b) = (faces[k % faces.len()], faces[(k + 1) % faces.len()]);
    let (up, rate) = if local < 10.0 {
        (a, 0.0)
    } else {
        let f = (local - 10.0) / 3.0;
        ((a * (1.0 - f) + b * f).normalize(), 0.6)
    };
    let n = |noise: &mut dyn FnMut() -> f64| Vector3::new(noise(), noise(), noise());
    let acc = up * 9.81 + n(noise) * 0.02;
    let gyro = Vector3::new(rate, 0.0, 0.0) + n(noise) * 0.002;
    ((t * 1e9).round() as i64, acc, gyro)
}

fn noise_source() -> impl FnMut() -> f64 {
    let mut s = 11u64;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// The recording's first `n` samples as a log.
fn log_of(n: usize) -> Log {
    let mut noise = noise_source();
    let (mut t, mut a, mut g) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..n {
        let (ti, ai, gi) = sample(i, &mut noise);
        t.push(ti);
        a.push(ai);
        g.push(gi);
    }
    let mut log = Log::default();
    log.streams.insert(
        StreamKind::Gyroscope,
        Stream::new(StreamKind::Gyroscope, t.clone(), g),
    );
    log.streams.insert(
        StreamKind::Accelerometer,
        Stream::new(StreamKind::Accelerometer, t, a),
    );
    log
}

/// The lines a logger prints for samples `from..to`.
fn lines(from: usize, to: usize) -> Vec<String> {
    let mut noise = noise_source();
    // The same noise as `log_of` at these samples.
    for i in 0..from {
        let _ = sample(i, &mut noise);
    }
    (from..to)
        .map(|i| {
            let (t, a, g) = sample(i, &mut noise);
            format!(
                "{:.2},{:.5},{:.5},{:.5},{:.6},{:.6},{:.6}",
                t as f64 * 1e-9,
                a.x,
                a.y,
                a.z,
                g.x,
                g.y,
                g.z
            )
        })
        .collect()
}

/// Quarter seconds of lines per update.
const BATCH: usize = (RATE_HZ / 4.0) as usize;
/// Updates timed from one start (8 s of a 10 s hold), the first after one untimed.
const RUN: usize = 32;

/// A recording followed up to `at_s` into a hold after `minutes`, the session caught up,
/// and the lines of the `batches` quarter seconds that follow.
struct Start {
    live: LiveRecording,
    session: GuidedSession,
    lines: Vec<String>,
    follower: TextFollower,
}

impl Start {
    fn new(minutes: f64, at_s: f64, batches: usize) -> Self {
        let cycles = (minutes * 60.0 / CYCLE_S).floor();
        let n = ((cycles * CYCLE_S + at_s) * RATE_HZ) as usize;
        let opts = AnalysisOptions::default();
        let mut live = LiveRecording::new("bench", log_of(n), &DeclaredUnits::si(), &opts)
            .expect("a recording");
        // Targets no recording meets: the session goes on for as long as the bench runs.
        let mut req = PlanRequest::new(ErrorModel::NineParam);
        req.targets = Some(vec![1e-12; 9]);
        let (mut session, _) = GuidedSession::new(req, FollowOptions::default()).expect("a plan");
        session.update_live(&mut live).expect("caught up");
        let spec = "t,ax,ay,az,gx,gy,gz".parse().expect("a spec");
        let mut follower = TextFollower::new(
            "bench",
            Format::Text {
                spec,
                rate_hz: None,
            },
            None,
        )
        .expect("a text format");
        for l in lines(0, 10) {
            follower.push_line(&l).expect("a line");
        }
        let _ = follower.take();
        Self {
            live,
            session,
            lines: lines(n, n + batches * BATCH),
            follower,
        }
    }

    /// Batch `k` read, appended and told: the update's events.
    fn update(
        &mut self,
        live: &mut LiveRecording,
        session: &mut GuidedSession,
        k: usize,
    ) -> Vec<SessionEvent> {
        for l in &self.lines[k * BATCH..(k + 1) * BATCH] {
            self.follower.push_line(l).expect("a line");
        }
        if let Some(Growth::More(piece)) = self.follower.take().expect("rows") {
            live.append(piece);
        }
        session.update_live(live).expect("an update")
    }
}

const LENGTHS: [(&str, f64); 3] = [("1_min", 1.0), ("30_min", 30.0), ("3_h", 180.0)];

fn follow_update(c: &mut Criterion) {
    let mut group = c.benchmark_group("follow_update");
    group.sample_size(20);
    for (label, minutes) in LENGTHS {
        // One second into a pose held still.
        let mut start = Start::new(minutes, 1.0, RUN + 1);
        // Each run starts again from the start, untimed, with one update (whose append
        // grows the clone's storage, as appending does once in a while); then `RUN` updates
        // timed, all within the hold.
        group.bench_function(label, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                let mut done = 0;
                while done < iters {
                    let (mut live, mut session) = (start.live.clone(), start.session.clone());
                    start.update(&mut live, &mut session, 0);
                    for k in 1..=RUN {
                        if done == iters {
                            break;
                        }
                        let t = Instant::now();
                        let events = start.update(&mut live, &mut session, k);
                        total += t.elapsed();
                        assert!(events.is_empty(), "an event mid-hold: {events:?}");
                        black_box(events);
                        done += 1;
                    }
                }
                total
            });
        });
    }
    group.finish();
}

/// The update that reports a pose kept: the whole recording analysed again and planned on
/// (time that grows with the recording, once a pose).
fn follow_pose_end(c: &mut Criterion) {
    let mut group = c.benchmark_group("follow_pose_end");
    group.sample_size(10);
    for (label, minutes) in LENGTHS {
        // Nine seconds into a 10 s hold; the turn is seen within the 4 s that follow.
        let mut start = Start::new(minutes, 9.0, 16);
        group.bench_function(label, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let (mut live, mut session) = (start.live.clone(), start.session.clone());
                    let kept = (0..16).find_map(|k| {
                        let t = Instant::now();
                        let events = start.update(&mut live, &mut session, k);
                        let took = t.elapsed();
                        events
                            .iter()
                            .any(|e| matches!(e, SessionEvent::Pose(PoseEvent::Kept { .. })))
                            .then_some(took)
                    });
                    total += kept.expect("the pose kept within 4 s of its end");
                }
                total
            });
        });
    }
    group.finish();
}

criterion_group!(benches, follow_update, follow_pose_end);
criterion_main!(benches);
