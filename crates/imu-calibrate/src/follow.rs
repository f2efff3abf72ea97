//! Following a recording while it is made: each still pose reported as it finishes, a
//! disturbed pose (a tap, a burst) as soon as the device is still again.
//!
//! The poses are those `calibrate` finds: [`PoseWatcher::update`] analyses the whole
//! recording so far with the same detector ([`Recording::from_log`],
//! [`imu_io_oars::analyse`]), so the segments a guided session announces are the ones the
//! calibration will use. [`PoseWatcher::update_live`] gives the same events in time that
//! follows the pose in progress, not the recording: it analyses only the part after the last
//! finished hold, with the whole recording's detector levels, and the whole again when a
//! pose ends.
//!
//! On top of the detector's still spans (excluded stretches cut out, before trimming), a
//! *hold* is what the user did for one pose: still spans at the same attitude (within
//! [`FollowOptions::same_attitude_deg`]) separated by less than
//! [`FollowOptions::settle_s`]. A hold of more than one span was disturbed: the device moved
//! (or a noise burst was excluded) and settled at the same attitude. A hold is finished
//! when a hold at another attitude has begun or the device has not been still at its
//! attitude for `settle_s`; it is then *kept* when the detector found at least one segment
//! in it (long enough after trimming), else it was too short.
//!
//! ```
//! use imu_calibrate::follow::{FollowOptions, PoseEvent, PoseWatcher};
//! use imu_calibrate::{AnalysisOptions, Recording, SensorKind};
//! use imu_calibrate::units::DeclaredUnits;
//! // Two poses of 6 s at 100 Hz, 4 s of turning between them and after the second.
//! let (mut t, mut v) = (Vec::new(), Vec::new());
//! for i in 0..2000i64 {
//!     let s = i as f64 / 100.0;
//!     let still = (s < 6.0) || (10.0..16.0).contains(&s);
//!     let angle = if s < 6.0 { 0.0 } else if s < 10.0 { (s - 6.0) / 4.0 * 1.5 } else if still { 1.5 } else { 1.5 - (s - 16.0) / 4.0 };
//!     let noise = 1e-3 * ((i * 7919 % 13) as f64 - 6.0);
//!     t.push(i * 10_000_000);
//!     v.push([0.0, 9.81 * angle.sin() + noise, 9.81 * angle.cos() - noise]);
//! }
//! let units = DeclaredUnits::si();
//! let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, units)?;
//! let mut w = PoseWatcher::new(FollowOptions::default());
//! let events = w.update(&rec);
//! assert!(matches!(events[0], PoseEvent::Kept { pose: 1, .. }));
//! assert!(matches!(events[1], PoseEvent::Kept { pose: 2, .. }));
//! assert!(w.update(&rec).is_empty()); // each event once
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use imu_io_oars::ExclusionReason;
use imu_model::SensorKind;
use imu_model::nalgebra::Vector3;

use crate::live::LiveRecording;
use crate::{AnalysisOptions, CalibrateError, Recording};

/// How a [`PoseWatcher`] groups still spans into poses.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct FollowOptions {
    /// Still again at the same attitude within this many seconds: the pose was disturbed,
    /// not left. The moving-variance window and the trimming make even a short tap a pause of
    /// about a second and a half.
    pub settle_s: f64,
    /// Two still spans whose mean directions are within this angle are the same attitude.
    pub same_attitude_deg: f64,
    /// Still spans shorter than this are pauses of a moving hand, not poses.
    pub min_span_s: f64,
}

impl Default for FollowOptions {
    fn default() -> Self {
        Self {
            settle_s: 3.0,
            same_attitude_deg: 3.0,
            min_span_s: 1.0,
        }
    }
}

/// What a [`PoseWatcher`] reports.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
#[non_exhaustive]
pub enum PoseEvent {
    /// A pose finished and calibration will use it.
    Kept {
        /// Its number (1, 2, ...: the kept poses of the session).
        pose: usize,
        /// Seconds of still samples that calibration uses (after trimming).
        still_s: f64,
        /// The up axis (unit; the accelerometer's mean direction) in the device frame.
        up: [f64; 3],
        /// The detector's segments in it (more than one when it was disturbed).
        segments: usize,
        /// Its end, s (on the recording's time origin, as `inspect` prints times).
        end_s: f64,
        /// Its end, ns on the accelerometer's clock: the segments up to it are the
        /// session's poses so far (a planner should not count the pose in progress).
        end_ns: i64,
    },
    /// A pose finished without a segment long enough to use: record it again.
    TooShort {
        /// The number it would have had.
        pose: usize,
        /// Seconds of still samples calibration could use of its longest still span (after
        /// trimming), measured as [`PoseEvent::Kept`]'s `still_s` is.
        still_s: f64,
        /// The least a pose must have, s, in the same measure (the detector's minimum
        /// duration, after trimming).
        needed_s: f64,
    },
    /// The device moved, or a burst was excluded, and settled at the same attitude: the
    /// pose in progress was disturbed.
    Disturbed {
        /// The pose in progress.
        pose: usize,
        /// When the disturbance began, s.
        at_s: f64,
        /// Seconds still before it.
        still_before_s: f64,
        /// What happened, in words.
        cause: String,
    },
}

/// Watches a growing recording and reports each pose once, in time order.
#[derive(Clone, Debug)]
pub struct PoseWatcher {
    options: FollowOptions,
    /// End of the last hold reported finished: a hold that starts before it is that hold.
    finished_until_ns: i64,
    /// Start of the last disturbance reported.
    disturbed_until_ns: i64,
    /// Where a hold the next update could report can begin at the earliest: the first
    /// unfinished hold's start, or the start of a still span too short to be a hold yet.
    needed_from_ns: i64,
    kept: usize,
}

struct HoldSpans {
    spans: Vec<(i64, i64)>,
    up: Vector3<f64>,
}

impl PoseWatcher {
    /// A watcher that has reported nothing yet.
    pub fn new(options: FollowOptions) -> Self {
        Self {
            options,
            finished_until_ns: i64::MIN,
            disturbed_until_ns: i64::MIN,
            needed_from_ns: i64::MIN,
            kept: 0,
        }
    }

    /// Poses kept so far.
    pub fn kept(&self) -> usize {
        self.kept
    }

    /// The events since the last update, from `rec`: the whole recording so far, analysed
    /// (a new [`Recording`] each time, as it grows).
    pub fn update(&mut self, rec: &Recording) -> Vec<PoseEvent> {
        let Some(accel) = rec.log.stream_for(SensorKind::Accelerometer) else {
            return Vec::new();
        };
        self.events(
            accel,
            rec.time_origin_ns(),
            &rec.analysis,
            &rec.analysis_options,
            i64::MIN,
        )
    }

    /// The events since the last update, from a recording being made, in time that follows
    /// the pose in progress rather than the recording: the part from shortly before where
    /// the next pose can begin is analysed with the levels of the last whole analysis
    /// ([`LiveRecording::part_from`]). When that part shows a pose finished, or the
    /// recording has doubled since its last whole analysis, the whole recording is
    /// analysed again ([`LiveRecording::whole`]) and the events are those of
    /// [`PoseWatcher::update`] on it: the poses reported are those `calibrate` finds.
    pub fn update_live(
        &mut self,
        live: &mut LiveRecording,
    ) -> Result<Vec<PoseEvent>, CalibrateError> {
        if live.samples_since_whole() > live.samples_at_whole() {
            return Ok(self.update(live.whole()?));
        }
        let Some(accel) = live.log().stream_for(SensorKind::Accelerometer) else {
            return Ok(Vec::new());
        };
        let opts = *live.analysis_options();
        // A second before where the next pose can begin, for the span starts to settle,
        // and the part's margin before that.
        let margin_ns = (opts.part_margin_s() * 1e9) as i64;
        let from = self
            .needed_from_ns
            .saturating_sub(1_000_000_000)
            .saturating_sub(margin_ns);
        let part = live.part_from(from);
        let mut trial = self.clone();
        let events = trial.events(
            accel,
            live.time_origin_ns(),
            &part,
            &opts,
            from.saturating_add(margin_ns),
        );
        let finished = events
            .iter()
            .any(|e| matches!(e, PoseEvent::Kept { .. } | PoseEvent::TooShort { .. }));
        if finished {
            return Ok(self.update(live.whole()?));
        }
        *self = trial;
        Ok(events)
    }

    /// The events of an analysis (of the whole recording, or of its part from `from_ns`
    /// on: holds that begin before are not looked at); `accel` is the whole stream.
    fn events(
        &mut self,
        accel: &imu_io_oars::Stream,
        origin: i64,
        analysis: &imu_io_oars::Analysis,
        opts: &AnalysisOptions,
        from_ns: i64,
    ) -> Vec<PoseEvent> {
        let Some((_, t_end)) = accel.span_ns() else {
            return Vec::new();
        };
        let o = &self.options;
        let s_ns = |s: f64| (s * 1e9) as i64;
        let secs = |t: i64| (t - origin) as f64 * 1e-9;
        let seg = &analysis.segmentation;
        let excluded = &analysis.excluded;
        let cos_tol = o.same_attitude_deg.to_radians().cos();
        let mut holds: Vec<HoldSpans> = Vec::new();
        // A still span at the end shorter than a hold's least may grow into one: as it may
        // begin up to a moving window before where it seems to now.
        self.needed_from_ns = t_end - s_ns(o.min_span_s + opts.segment.window_s);
        for &(a, b) in &seg.accel_still_spans {
            if b - a < s_ns(o.min_span_s) || a < from_ns {
                continue;
            }
            let r = accel.range(a, b);
            if r.is_empty() {
                continue;
            }
            let mean = accel.samples[r.clone()].iter().sum::<Vector3<f64>>() / r.len() as f64;
            let Some(up) = mean.try_normalize(f64::MIN_POSITIVE) else {
                continue;
            };
            match holds.last_mut() {
                Some(h)
                    if a - h.spans.last().map_or(i64::MIN, |s| s.1) <= s_ns(o.settle_s)
                        && h.up.dot(&up) >= cos_tol =>
                {
                    h.spans.push((a, b));
                }
                _ => holds.push(HoldSpans {
                    spans: vec![(a, b)],
                    up,
                }),
            }
        }
        let trim = opts.segment.trim_s;
        // Kept and too short in one measure: the still seconds left after trimming.
        let needed_s = opts.segment.min_duration_s;
        let mut events = Vec::new();
        let count = holds.len();
        for (i, h) in holds.iter().enumerate() {
            let start = h.spans[0].0;
            let end = h.spans[h.spans.len() - 1].1;
            // The last hold reported finished, or a piece of it.
            if start <= self.finished_until_ns {
                continue;
            }
            for w in h.spans.windows(2) {
                let (gap_start, gap_end) = (w[0].1, w[1].0);
                if gap_start <= self.disturbed_until_ns {
                    continue;
                }
                let burst = excluded
                    .iter()
                    .filter(|e| e.start_ns <= gap_end && e.end_ns >= gap_start)
                    .map(|e| match e.reason {
                        ExclusionReason::NoiseBurst => "a noise burst (excluded)",
                        ExclusionReason::Gap => "a gap in the samples (excluded)",
                        ExclusionReason::RateDrop => "the sample rate dropped (excluded)",
                        ExclusionReason::ScreenOff => "the screen was off (excluded)",
                        ExclusionReason::Paused => "the logger paused (excluded)",
                        _ => "an excluded stretch",
                    })
                    .next();
                let cause = burst.map(str::to_string).unwrap_or_else(|| {
                    format!(
                        "it moved and was still again after {:.1} s",
                        (gap_end - gap_start) as f64 * 1e-9
                    )
                });
                events.push(PoseEvent::Disturbed {
                    pose: self.kept + 1,
                    at_s: secs(gap_start),
                    still_before_s: (gap_start - start) as f64 * 1e-9,
                    cause,
                });
                self.disturbed_until_ns = gap_start;
            }
            let finished = i + 1 < count || t_end - end > s_ns(o.settle_s);
            if !finished {
                self.needed_from_ns = self.needed_from_ns.min(start);
                break;
            }
            self.finished_until_ns = end;
            let segments: Vec<_> = seg
                .accel_segments
                .iter()
                // The detector has cut the excluded stretches out of its segments already.
                .filter(|s| s.start_ns <= end && s.end_ns >= start)
                .collect();
            if segments.is_empty() {
                let longest = h.spans.iter().map(|(a, b)| b - a).max().unwrap_or(0);
                events.push(PoseEvent::TooShort {
                    pose: self.kept + 1,
                    still_s: (longest as f64 * 1e-9 - 2.0 * trim).max(0.0),
                    needed_s,
                });
            } else {
                self.kept += 1;
                events.push(PoseEvent::Kept {
                    pose: self.kept,
                    still_s: segments
                        .iter()
                        .map(|s| (s.end_ns - s.start_ns) as f64 * 1e-9)
                        .sum(),
                    up: [h.up.x, h.up.y, h.up.z],
                    segments: segments.len(),
                    end_s: secs(end),
                    end_ns: end,
                });
            }
        }
        events
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::DeclaredUnits;

    /// What the simulated user does, at 100 Hz.
    enum Step {
        /// Still along this up axis for this many seconds.
        Still([f64; 3], f64),
        /// Turning from the last up axis to this one over this many seconds.
        Turn([f64; 3], f64),
        /// A tap: a 0.1 s knock of this many m/s^2, then still at the same attitude.
        Tap(f64),
        /// White noise of this std on top of the still reading for this many seconds.
        Burst(f64, f64),
    }

    fn session(steps: &[Step]) -> (Vec<i64>, Vec<[f64; 3]>) {
        let g = 9.81;
        let mut rng = 12345u64;
        let mut noise = move |s: f64| {
            // Sum of uniforms: roughly Gaussian, reproducible.
            let mut acc = 0.0;
            for _ in 0..4 {
                rng = rng
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                acc += (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            }
            acc * s * 3f64.sqrt()
        };
        let (mut t, mut v) = (Vec::new(), Vec::new());
        let mut up = Vector3::new(0.0, 0.0, 1.0);
        let mut push = |u: &Vector3<f64>, extra: Vector3<f64>, n: &mut dyn FnMut(f64) -> f64| {
            let k = t.len() as i64;
            t.push(k * 10_000_000);
            let r = u * g + extra;
            v.push([r.x + n(0.01), r.y + n(0.01), r.z + n(0.01)]);
        };
        for s in steps {
            match s {
                Step::Still(u, secs) => {
                    up = Vector3::from(*u).normalize();
                    for _ in 0..(secs * 100.0) as usize {
                        push(&up, Vector3::zeros(), &mut noise);
                    }
                }
                Step::Turn(to, secs) => {
                    let to = Vector3::from(*to).normalize();
                    let n = (secs * 100.0) as usize;
                    for i in 0..n {
                        let f = (i as f64 + 0.5) / n as f64;
                        let u = (up * (1.0 - f) + to * f).normalize();
                        // A hand's wobble on top of the turn.
                        let wobble = Vector3::new(1.0, -0.5, 0.3) * (f * 20.0).sin() * 0.5;
                        push(&u, wobble, &mut noise);
                    }
                    up = to;
                }
                Step::Tap(a) => {
                    for i in 0..10 {
                        let knock = Vector3::new(*a, -*a, *a) * (i as f64 * 0.6).sin();
                        push(&up, knock, &mut noise);
                    }
                }
                Step::Burst(std, secs) => {
                    for _ in 0..(secs * 100.0) as usize {
                        let b = Vector3::new(noise(*std), noise(*std), noise(*std));
                        push(&up, b, &mut noise);
                    }
                }
            }
        }
        (t, v)
    }

    fn recording(t: &[i64], v: &[[f64; 3]]) -> Recording {
        Recording::from_samples(SensorKind::Accelerometer, t, v, DeclaredUnits::si()).unwrap()
    }

    /// Every event of `steps`, the recording fed in pieces of `piece_s` seconds.
    fn follow(steps: &[Step], piece_s: f64) -> Vec<(f64, PoseEvent)> {
        let (t, v) = session(steps);
        let mut w = PoseWatcher::new(FollowOptions::default());
        let mut out = Vec::new();
        let piece = (piece_s * 100.0) as usize;
        let mut n = piece.min(t.len());
        loop {
            if n >= 300 {
                let rec = recording(&t[..n], &v[..n]);
                for e in w.update(&rec) {
                    out.push((n as f64 / 100.0, e));
                }
            }
            if n == t.len() {
                break;
            }
            n = (n + piece).min(t.len());
        }
        out
    }

    /// [`follow`], the recording grown in place and followed by
    /// [`PoseWatcher::update_live`].
    fn follow_live(steps: &[Step], piece_s: f64) -> Vec<(f64, PoseEvent)> {
        let (t, v) = session(steps);
        let log_of = |a: usize, b: usize| {
            let mut log = imu_io_oars::Log::default();
            let stream = imu_io_oars::Stream::new(
                imu_io_oars::StreamKind::Accelerometer,
                t[a..b].to_vec(),
                v[a..b].iter().map(|x| Vector3::from(*x)).collect(),
            );
            log.streams.insert(stream.kind, stream);
            log
        };
        let mut w = PoseWatcher::new(FollowOptions::default());
        let mut out = Vec::new();
        let piece = (piece_s * 100.0) as usize;
        let mut n = piece.min(t.len());
        let mut live: Option<LiveRecording> = None;
        let mut had = 0;
        loop {
            if n >= 300 {
                match &mut live {
                    None => {
                        live = Some(
                            LiveRecording::new(
                                "samples",
                                log_of(0, n),
                                &DeclaredUnits::si(),
                                &AnalysisOptions::default(),
                            )
                            .unwrap(),
                        );
                    }
                    Some(l) => l.append(log_of(had, n)),
                }
                had = n;
                let l = live.as_mut().unwrap();
                for e in w.update_live(l).unwrap() {
                    out.push((n as f64 / 100.0, e));
                }
            }
            if n == t.len() {
                break;
            }
            n = (n + piece).min(t.len());
        }
        out
    }

    const Z: [f64; 3] = [0.0, 0.0, 1.0];
    const Y: [f64; 3] = [0.0, 1.0, 0.0];
    const XZ: [f64; 3] = [1.0, 0.0, 1.0];

    #[test]
    fn poses_are_reported_once_in_order_whatever_the_pieces() {
        let steps = [
            Step::Still(Z, 6.0),
            Step::Turn(Y, 3.0),
            Step::Still(Y, 6.0),
            Step::Turn(XZ, 3.0),
            Step::Still(XZ, 6.0),
            Step::Turn(Z, 4.0),
        ];
        let whole = follow(&steps, 100.0);
        let kept: Vec<[f64; 3]> = whole
            .iter()
            .filter_map(|(_, e)| match e {
                PoseEvent::Kept { up, still_s, .. } => {
                    // 6 s still, less the window's reach and the trimming.
                    assert!((4.0..6.0).contains(still_s), "{still_s}");
                    Some(*up)
                }
                _ => None,
            })
            .collect();
        assert_eq!(kept.len(), 3, "{whole:?}");
        for (got, want) in kept.iter().zip([Z, Y, XZ]) {
            let want = Vector3::from(want).normalize();
            assert!(Vector3::from(*got).dot(&want) > 0.9999, "{got:?}");
        }
        for piece in [0.5, 1.3, 4.0] {
            let pieces = follow(&steps, piece);
            let a: Vec<&PoseEvent> = pieces.iter().map(|(_, e)| e).collect();
            assert_eq!(a.len(), 3, "piece {piece}: {a:?}");
            for (k, e) in a.iter().enumerate() {
                assert!(matches!(e, PoseEvent::Kept { pose, .. } if *pose == k + 1));
            }
        }
        // Each pose is reported once the device has left it for the settle time, not later
        // than a second after that (pieces of 0.5 s).
        let fine = follow(&steps, 0.5);
        for ((at, _), left) in fine.iter().zip([6.0, 15.0, 24.0]) {
            assert!(
                *at > left && *at <= left + 3.0 + 1.5,
                "reported at {at}, left at {left}"
            );
        }
    }

    #[test]
    fn a_tap_is_reported_when_the_device_settles_and_the_pose_still_counts() {
        let steps = [
            Step::Still(Z, 5.0),
            Step::Turn(Y, 3.0),
            Step::Still(Y, 4.0),
            Step::Tap(3.0),
            Step::Still(Y, 5.0),
            Step::Turn(Z, 4.0),
        ];
        let ev = follow(&steps, 0.5);
        let kinds: Vec<&str> = ev
            .iter()
            .map(|(_, e)| match e {
                PoseEvent::Kept { .. } => "kept",
                PoseEvent::TooShort { .. } => "short",
                PoseEvent::Disturbed { .. } => "disturbed",
            })
            .collect();
        assert_eq!(kinds, ["kept", "disturbed", "kept"], "{ev:?}");
        let (
            at,
            PoseEvent::Disturbed {
                pose, at_s, cause, ..
            },
        ) = &ev[1]
        else {
            unreachable!()
        };
        assert_eq!(*pose, 2);
        // The knock is at 12 s: named within the settle time, while the pose goes on.
        assert!((11.0..12.2).contains(at_s), "{at_s}");
        assert!(*at < 12.1 + 3.0, "reported at {at}");
        assert!(cause.contains("moved"), "{cause}");
        let PoseEvent::Kept { segments, .. } = &ev[2].1 else {
            unreachable!()
        };
        assert_eq!(*segments, 2);
    }

    #[test]
    fn a_noise_burst_is_named_and_a_short_pose_is_asked_again() {
        let steps = [
            Step::Still(Z, 5.0),
            Step::Turn(Y, 3.0),
            Step::Still(Y, 2.8),
            Step::Turn(XZ, 3.0),
            Step::Still(XZ, 4.0),
            Step::Burst(3.0, 0.5),
            Step::Still(XZ, 4.0),
            Step::Turn(Z, 4.0),
        ];
        let ev: Vec<PoseEvent> = follow(&steps, 1.0).into_iter().map(|(_, e)| e).collect();
        assert!(matches!(ev[0], PoseEvent::Kept { pose: 1, .. }), "{ev:?}");
        let PoseEvent::TooShort {
            pose: 2,
            still_s,
            needed_s,
        } = ev[1]
        else {
            panic!("{ev:?}")
        };
        assert!(still_s < needed_s && still_s > 1.0, "{still_s} {needed_s}");
        // One measure for kept and too short: every kept pose has at least what a short one
        // lacks (the detector's minimum duration, after trimming).
        assert!((needed_s - imu_io_oars::SegmentOptions::default().min_duration_s).abs() < 1e-12);
        for e in &ev {
            if let PoseEvent::Kept { still_s, .. } = e {
                assert!(*still_s >= needed_s, "{e:?}");
            }
        }
        let PoseEvent::Disturbed { pose: 2, cause, .. } = &ev[2] else {
            panic!("{ev:?}")
        };
        assert!(cause.contains("noise burst"), "{cause}");
        assert!(matches!(ev[3], PoseEvent::Kept { pose: 2, .. }), "{ev:?}");
        assert_eq!(ev.len(), 4);
    }

    /// Followed in place, in time that follows the pose in progress, a recording gives the
    /// events of the whole recording analysed again at every update, at the same updates:
    /// poses kept, too short, disturbed by a tap and by a burst, in pieces of every size,
    /// and over a long session whose levels settle as it grows.
    #[test]
    fn a_recording_followed_in_place_gives_the_events_of_the_whole() {
        let mut long = vec![Step::Still(Z, 8.0)];
        for k in 0..24 {
            let to = [Y, XZ, Z, [1.0, -1.0, 0.3]][k % 4];
            long.push(Step::Turn(to, 3.0));
            long.push(Step::Still(to, 6.0 + (k % 3) as f64));
            if k % 5 == 2 {
                long.push(Step::Tap(3.0));
                long.push(Step::Still(to, 4.0));
            }
            if k == 9 {
                long.push(Step::Burst(3.0, 0.5));
                long.push(Step::Still(to, 4.0));
            }
            if k == 13 {
                long.push(Step::Turn(Y, 3.0));
                long.push(Step::Still(Y, 2.8)); // too short
            }
        }
        long.push(Step::Turn(Z, 4.0));
        let scenarios: [&[Step]; 2] = [
            &[
                Step::Still(Z, 5.0),
                Step::Turn(Y, 3.0),
                Step::Still(Y, 4.0),
                Step::Tap(3.0),
                Step::Still(Y, 5.0),
                Step::Turn(XZ, 3.0),
                Step::Still(XZ, 4.0),
                Step::Burst(3.0, 0.5),
                Step::Still(XZ, 4.0),
                Step::Turn(Z, 4.0),
            ],
            &long,
        ];
        for (k, steps) in scenarios.iter().enumerate() {
            for piece in [0.25, 1.3, 4.0] {
                let whole = follow(steps, piece);
                let live = follow_live(steps, piece);
                let has = |f: fn(&PoseEvent) -> bool| whole.iter().any(|(_, e)| f(e));
                assert!(has(|e| matches!(e, PoseEvent::Kept { .. })));
                assert!(has(|e| matches!(e, PoseEvent::Disturbed { .. })));
                assert!(k == 0 || has(|e| matches!(e, PoseEvent::TooShort { .. })));
                assert_eq!(live, whole, "scenario {k}, pieces of {piece} s");
            }
        }
    }
}
