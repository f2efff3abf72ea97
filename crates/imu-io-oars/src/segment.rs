//! Static segmentation: the still poses of a recording.
//!
//! As in the imu_tk method (Tedaldi et al. 2014): the variance of each axis over a window
//! centred on every sample, and the norm of that variance vector; a sample is still when the
//! norm is below `k` times the still-noise level. Here the level comes from the data (a low
//! quantile of the norms, or their median over an initial still period when one is known),
//! excluded stretches are cut out, edges trimmed, and short spans dropped.
//!
//! Two sets come out. The accelerometer's poses need only the accelerometer still: a slow
//! turn about the vertical, which the gyroscope sees, moves neither |a| nor gravity's
//! direction in the sensor frame ([`Segmentation::accel_segments`]). The gyroscope's poses
//! (and the rotations between poses) need both still: the accelerometer's and the
//! gyroscope's still spans intersected in time, each on its own clock
//! ([`Segmentation::segments`]). [`Segmentation::for_sensor`] picks the right one.

use imu_model::nalgebra::Vector3;
use imu_model::{SensorKind, StaticPose};
use serde::Serialize;

use crate::clean::stream_stats;
use crate::log::{Log, Stream};

/// Options of [`find_static_segments`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentOptions {
    /// Moving-variance window, s (imu_tk: 101 samples at 100 Hz).
    pub window_s: f64,
    /// Still when the variance norm is below this many times the still-noise level.
    pub threshold_factor: f64,
    /// The still-noise level is this quantile of all variance norms ...
    pub level_quantile: f64,
    /// ... or, when given, their median over the first this-many seconds (an initial still
    /// period, as imu_tk uses).
    pub initial_still_s: Option<f64>,
    /// Shortest segment kept, s.
    pub min_duration_s: f64,
    /// Trimmed from both ends of each segment, s.
    pub trim_s: f64,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        Self {
            window_s: 1.0,
            threshold_factor: 6.0,
            level_quantile: 0.1,
            initial_still_s: None,
            min_duration_s: 2.0,
            trim_s: 0.25,
        }
    }
}

/// One still pose: a time span and the mean accelerometer reading in it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StaticSegment {
    /// Start, ns.
    pub start_ns: i64,
    /// End, ns.
    pub end_ns: i64,
    /// Accelerometer samples inside.
    pub samples: usize,
    /// Gyroscope samples inside (0 without a gyroscope).
    pub gyro_samples: usize,
    /// Mean accelerometer vector (the gyroscope's mean rate in a recording without an
    /// accelerometer: [`find_gyro_static_segments`]).
    pub mean: [f64; 3],
    /// The user's name for the pose, where the user gave the segments
    /// ([`segments_from_spans`]); poses are then labelled by it.
    pub label: Option<String>,
}

impl StaticSegment {
    /// The name the pose of this segment, the `index`th (from 0), is reported by: the
    /// user's label, else its number and time span.
    ///
    /// ```
    /// use imu_io_oars::StaticSegment;
    /// let seg = StaticSegment {
    ///     start_ns: 2_000_000_000, end_ns: 7_000_000_000, samples: 500, gyro_samples: 0,
    ///     mean: [0.0, 0.0, 9.81], label: None,
    /// };
    /// assert_eq!(seg.pose_label(2), "segment 3 (2.0-7.0 s)");
    /// ```
    pub fn pose_label(&self, index: usize) -> String {
        self.label.clone().unwrap_or_else(|| {
            format!(
                "segment {} ({:.1}-{:.1} s)",
                index + 1,
                self.start_ns as f64 * 1e-9,
                self.end_ns as f64 * 1e-9
            )
        })
    }
}

/// What the segmentation found and how.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Segmentation {
    /// The segments where the accelerometer and the gyroscope (when there is one) are both
    /// still, in time order: the gyroscope's poses.
    pub segments: Vec<StaticSegment>,
    /// The segments where the accelerometer is still, in time order: its poses.
    pub accel_segments: Vec<StaticSegment>,
    /// How many accelerometer still spans each test removed.
    pub removed: SegmentsRemoved,
    /// Accelerometer still-noise level (variance norm) and the threshold used.
    pub accel_level: f64,
    /// The accelerometer threshold.
    pub accel_threshold: f64,
    /// The accelerometer's still spans `(start, end)` in ns, excluded stretches cut out,
    /// before trimming and the minimum duration: what a guided recording watches (a span
    /// that ends and resumes at the same attitude was a tap).
    #[serde(skip)]
    pub accel_still_spans: Vec<(i64, i64)>,
}

/// How many of the accelerometer's still spans each test removed (`-v` prints them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct SegmentsRemoved {
    /// Still spans of the accelerometer before any test.
    pub still_spans: usize,
    /// Spans (or parts) lost to excluded stretches.
    pub by_exclusions: usize,
    /// Spans shorter than the minimum duration after trimming.
    pub too_short: usize,
    /// Accelerometer segments in which the gyroscope moved (not gyroscope poses).
    pub gyroscope_moving: usize,
}

impl Segmentation {
    /// The segments whose samples are a sensor's poses: the accelerometer still for the
    /// accelerometer, both still for the gyroscope.
    pub fn for_sensor(&self, sensor: SensorKind) -> &[StaticSegment] {
        match sensor {
            SensorKind::Accelerometer => &self.accel_segments,
            SensorKind::Gyroscope => &self.segments,
        }
    }
}

/// Moving-variance norms of a stream, one per sample (a centred window of `w` samples,
/// shortened at the ends).
pub fn moving_variance_norm(s: &Stream, w: usize) -> Vec<f64> {
    match s.samples.first() {
        Some(&origin) => moving_moments(&s.samples, w, None, origin),
        None => Vec::new(),
    }
}

/// As [`moving_variance_norm`]; with `reference`, each window's norm is the larger of its
/// variance's and the squared distance of its mean from `reference` (a rate sensor turning
/// at a steady rate has a small variance, but its mean is far from its still value). The
/// sums are of the differences from `origin` (the stream's first sample).
fn moving_moments(
    samples: &[Vector3<f64>],
    w: usize,
    reference: Option<Vector3<f64>>,
    origin: Vector3<f64>,
) -> Vec<f64> {
    let n = samples.len();
    if n == 0 {
        return Vec::new();
    }
    let half = (w.max(3) / 2).min(n.saturating_sub(1) / 2);
    // The sums of d = v - origin and of d * d over the window [lo, hi), moved one sample at
    // a time (memory: the output only; prefix sums of every sample would double a long
    // recording's), and summed afresh every RESUM windows so that rounding cannot drift.
    const RESUM: usize = 4096;
    let sq = |v: &Vector3<f64>| {
        let d = v - origin;
        (d, d.component_mul(&d))
    };
    let (mut s1, mut s2) = (Vector3::zeros(), Vector3::zeros());
    let (mut lo, mut hi) = (0usize, 0usize);
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let (to_lo, to_hi) = (i.saturating_sub(half), (i + half + 1).min(n));
        if i % RESUM == 0 {
            (lo, hi) = (to_lo, to_hi);
            (s1, s2) = samples[lo..hi]
                .iter()
                .map(sq)
                .fold((Vector3::zeros(), Vector3::zeros()), |(a, b), (d, dd)| {
                    (a + d, b + dd)
                });
        }
        while hi < to_hi {
            let (d, dd) = sq(&samples[hi]);
            (s1, s2) = (s1 + d, s2 + dd);
            hi += 1;
        }
        while lo < to_lo {
            let (d, dd) = sq(&samples[lo]);
            (s1, s2) = (s1 - d, s2 - dd);
            lo += 1;
        }
        let m = (hi - lo) as f64;
        let var = (s2 / m - (s1 / m).component_mul(&(s1 / m))).map(|v| v.max(0.0));
        out.push(match reference {
            None => var.norm(),
            Some(r) => var.norm().max((s1 / m + origin - r).norm_squared()),
        });
    }
    out
}

/// The per-axis median of a stream's samples.
fn median(s: &Stream) -> Vector3<f64> {
    let n = s.samples.len();
    Vector3::from_fn(|k, _| {
        let [m] = crate::order::f64_ranks(|| s.samples.iter().map(|v| v[k]), n, [n / 2]);
        m
    })
}

/// What a stream's still test compares its moving windows with: the levels taken from the
/// whole stream, so that a part of it can be tested as the whole is.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct StillLevels {
    /// The moving window, samples (from the stream's median rate).
    pub window: usize,
    /// The stream's first sample: the window sums are of the differences from it.
    pub origin: Vector3<f64>,
    /// For a rate sensor, the stream's per-axis median (its still value).
    pub reference: Option<Vector3<f64>>,
    /// The still-noise level (a variance norm).
    pub level: f64,
    /// A window is still at or below this.
    pub threshold: f64,
}

/// A stream's still spans and the levels they were found with. For a rate sensor (`rate`:
/// the gyroscope) a window is still only when also its mean is near the stream's median
/// (the still value, where the sensor is still most of the time): a steady turn has a small
/// variance too.
fn still_spans(
    s: &Stream,
    opts: &SegmentOptions,
    rate: bool,
) -> (Vec<(i64, i64)>, Option<StillLevels>) {
    let Some(st) = stream_stats(s) else {
        return (Vec::new(), None);
    };
    let window = ((opts.window_s * st.rate_hz).round() as usize).max(3);
    let origin = s.samples[0];
    let reference = rate.then(|| median(s));
    let v = moving_moments(&s.samples, window, reference, origin);
    let level = match opts.initial_still_s {
        Some(init) => {
            let end = st.start_ns + (init * 1e9) as i64;
            let mut first: Vec<f64> = v
                .iter()
                .zip(&s.timestamps_ns)
                .filter(|(_, t)| **t <= end)
                .map(|(v, _)| *v)
                .collect();
            // The order statistic in place (a full sort costs n log n and a buffer).
            let k = first.len() / 2;
            if first.is_empty() {
                f64::NAN
            } else {
                *first.select_nth_unstable_by(k, f64::total_cmp).1
            }
        }
        None => {
            let k = ((v.len() - 1) as f64 * opts.level_quantile.clamp(0.0, 1.0)) as usize;
            let [level] = crate::order::f64_ranks(|| v.iter().copied(), v.len(), [k]);
            level
        }
    };
    // A perfectly quiet (quantised, synthetic) stream has level 0: then any change moves.
    let threshold = opts.threshold_factor * level.max(f64::MIN_POSITIVE);
    let levels = StillLevels {
        window,
        origin,
        reference,
        level,
        threshold,
    };
    (runs_below(&s.timestamps_ns, &v, threshold), Some(levels))
}

/// A stream's still spans against given levels (a whole stream's, for a part of it).
fn still_spans_with(s: &Stream, levels: &StillLevels) -> Vec<(i64, i64)> {
    let v = moving_moments(&s.samples, levels.window, levels.reference, levels.origin);
    runs_below(&s.timestamps_ns, &v, levels.threshold)
}

/// The still levels of a recording's accelerometer and gyroscope.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct SegmentLevels {
    /// The accelerometer's (none without one).
    pub accel: Option<StillLevels>,
    /// The gyroscope's (none without one, or with too few samples to judge).
    pub gyro: Option<StillLevels>,
}

/// A stream's spans from its levels when given, else from the stream itself.
fn spans_by(
    s: &Stream,
    opts: &SegmentOptions,
    rate: bool,
    given: Option<Option<StillLevels>>,
) -> (Vec<(i64, i64)>, Option<StillLevels>) {
    match given {
        Some(Some(l)) => (still_spans_with(s, &l), Some(l)),
        Some(None) => (Vec::new(), None),
        None => still_spans(s, opts, rate),
    }
}

/// The runs `(first_ns, last_ns)` of samples whose variance norm `v` is at most `threshold`.
fn runs_below(timestamps_ns: &[i64], v: &[f64], threshold: f64) -> Vec<(i64, i64)> {
    let mut runs = Vec::new();
    let mut start: Option<usize> = None;
    for i in 0..=v.len() {
        let still = v.get(i).is_some_and(|&x| x <= threshold);
        match (still, start) {
            (true, None) => start = Some(i),
            (false, Some(a)) => {
                runs.push((timestamps_ns[a], timestamps_ns[i - 1]));
                start = None;
            }
            _ => {}
        }
    }
    runs
}

fn intersect(a: &[(i64, i64)], b: &[(i64, i64)]) -> Vec<(i64, i64)> {
    let (mut i, mut j, mut out) = (0, 0, Vec::new());
    while i < a.len() && j < b.len() {
        let lo = a[i].0.max(b[j].0);
        let hi = a[i].1.min(b[j].1);
        if lo <= hi {
            out.push((lo, hi));
        }
        if a[i].1 < b[j].1 { i += 1 } else { j += 1 }
    }
    out
}

fn subtract(spans: &[(i64, i64)], cut: &[(i64, i64)]) -> Vec<(i64, i64)> {
    let mut out = Vec::new();
    for &(mut a, b) in spans {
        for &(c, d) in cut {
            if d < a || c > b {
                continue;
            }
            if c > a {
                out.push((a, c - 1));
            }
            a = a.max(d + 1);
        }
        if a <= b {
            out.push((a, b));
        }
    }
    out
}

/// Still spans as segments: each trimmed by `trim` at both ends, kept when it lasts `min` or
/// more and holds samples of `of`, with `of`'s mean over it; `counts(start, end, n)` gives
/// the segment's accelerometer and gyroscope sample counts from `of`'s `n`.
fn to_segments(
    spans: &[(i64, i64)],
    of: &Stream,
    trim: i64,
    min: i64,
    counts: impl Fn(i64, i64, usize) -> (usize, usize),
) -> Vec<StaticSegment> {
    spans
        .iter()
        .map(|(a, b)| (a + trim, b - trim))
        .filter(|(a, b)| b - a >= min)
        .filter_map(|(a, b)| {
            let r = of.range(a, b);
            if r.is_empty() {
                return None;
            }
            let n = r.len();
            let mean = of.samples[r].iter().sum::<Vector3<f64>>() / n as f64;
            let (samples, gyro_samples) = counts(a, b, n);
            Some(StaticSegment {
                start_ns: a,
                end_ns: b,
                samples,
                gyro_samples,
                mean: [mean.x, mean.y, mean.z],
                label: None,
            })
        })
        .collect()
}

/// Finds the still segments of a recording that has a gyroscope and no accelerometer, from
/// the gyroscope alone: the spans where its rate stays within its still noise of its median
/// (the detector's test for the gyroscope), the `excluded` spans cut out, trimmed and at
/// least the minimum duration long. They are the gyroscope's poses (`segments`); there are
/// no accelerometer segments, each segment's `samples` is 0 and its `mean` the gyroscope's
/// mean rate. A gyroscope alone cannot tell a slow steady turn from stillness: the
/// accelerometer, where there is one, is the better judge.
///
/// ```
/// use imu_io_oars::{find_gyro_static_segments, SegmentOptions, Stream, StreamKind};
/// use imu_model::nalgebra::Vector3;
/// // 100 Hz: still (bias and noise) for 5 s, turning for 2 s, still for 5 s.
/// let t: Vec<i64> = (0..1200).map(|i| i * 10_000_000).collect();
/// let w: Vec<Vector3<f64>> = (0..1200)
///     .map(|i| {
///         let noise = 1e-3 * ((i * 7919 % 13) as f64 - 6.0);
///         let turn = if (500..700).contains(&i) { 1.5 } else { 0.0 };
///         Vector3::new(0.01 + noise, -0.02 - noise, turn + noise)
///     })
///     .collect();
/// let g = Stream::new(StreamKind::Gyroscope, t, w);
/// let seg = find_gyro_static_segments(&g, &[], &SegmentOptions::default());
/// assert_eq!(seg.segments.len(), 2);
/// assert!(seg.accel_segments.is_empty());
/// assert!(seg.segments[0].end_ns < 5_000_000_000 && seg.segments[1].start_ns > 7_000_000_000);
/// assert!((seg.segments[0].mean[0] - 0.01).abs() < 1e-3);
/// ```
pub fn find_gyro_static_segments(
    gyro: &Stream,
    excluded: &[(i64, i64)],
    opts: &SegmentOptions,
) -> Segmentation {
    gyro_segments(gyro, excluded, opts, None).0
}

/// [`find_gyro_static_segments`], with the gyroscope's levels found (`levels: None`) or
/// given.
pub(crate) fn gyro_segments(
    gyro: &Stream,
    excluded: &[(i64, i64)],
    opts: &SegmentOptions,
    levels: Option<&SegmentLevels>,
) -> (Segmentation, SegmentLevels) {
    let (spans, gyro_levels) = spans_by(gyro, opts, true, levels.map(|l| l.gyro));
    let trim = (opts.trim_s * 1e9) as i64;
    let min = (opts.min_duration_s * 1e9) as i64;
    let segments = to_segments(&subtract(&spans, excluded), gyro, trim, min, |_, _, n| {
        (0, n)
    });
    let seg = Segmentation {
        segments,
        accel_level: f64::NAN,
        accel_threshold: f64::NAN,
        ..Segmentation::default()
    };
    let levels = SegmentLevels {
        accel: None,
        gyro: gyro_levels,
    };
    (seg, levels)
}

/// Finds the still segments of a log's accelerometer (and gyroscope, when present), leaving
/// out the `excluded` time spans (sorted, disjoint: see [`crate::merged_spans`]).
pub fn find_static_segments(
    accel: &Stream,
    gyro: Option<&Stream>,
    excluded: &[(i64, i64)],
    opts: &SegmentOptions,
) -> Segmentation {
    static_segments(accel, gyro, excluded, opts, None).0
}

/// [`find_static_segments`], with the streams' levels found (`levels: None`) or given.
pub(crate) fn static_segments(
    accel: &Stream,
    gyro: Option<&Stream>,
    excluded: &[(i64, i64)],
    opts: &SegmentOptions,
    levels: Option<&SegmentLevels>,
) -> (Segmentation, SegmentLevels) {
    let (accel_spans, accel_levels) = spans_by(accel, opts, false, levels.map(|l| l.accel));
    let (level, threshold) = accel_levels.map_or((f64::NAN, f64::NAN), |l| (l.level, l.threshold));
    let trim = (opts.trim_s * 1e9) as i64;
    let min = (opts.min_duration_s * 1e9) as i64;
    let counts = |a: i64, b: i64, n: usize| (n, gyro.map_or(0, |g| g.range(a, b).len()));
    let to_segments = |spans: Vec<(i64, i64)>| to_segments(&spans, accel, trim, min, counts);
    let mut gyro_levels = None;
    let both_spans = match gyro.filter(|g| g.len() > 3) {
        Some(g) => {
            let (spans, l) = spans_by(g, opts, true, levels.map(|l| l.gyro));
            gyro_levels = l;
            match (levels, l) {
                // Given levels without the gyroscope's: it was too short to judge then.
                (Some(_), None) => accel_spans.clone(),
                _ => intersect(&accel_spans, &spans),
            }
        }
        None => accel_spans.clone(),
    };
    let kept = subtract(&accel_spans, excluded);
    let long_enough = kept
        .iter()
        .filter(|(a, b)| (b - trim) - (a + trim) >= min)
        .count();
    let accel_segments = to_segments(kept.clone());
    let accel_still_spans = kept.clone();
    let segments = to_segments(subtract(&both_spans, excluded));
    let overlapping_kept = accel_spans
        .iter()
        .filter(|(a, b)| kept.iter().any(|(c, d)| c <= b && d >= a))
        .count();
    let removed = SegmentsRemoved {
        still_spans: accel_spans.len(),
        by_exclusions: accel_spans.len() - overlapping_kept,
        too_short: kept.len() - long_enough,
        gyroscope_moving: accel_segments
            .iter()
            .filter(|a| {
                !segments
                    .iter()
                    .any(|s| s.start_ns <= a.end_ns && s.end_ns >= a.start_ns)
            })
            .count(),
    };
    let seg = Segmentation {
        segments,
        accel_segments,
        removed,
        accel_level: level,
        accel_threshold: threshold,
        accel_still_spans,
    };
    let levels = SegmentLevels {
        accel: accel_levels,
        gyro: gyro_levels,
    };
    (seg, levels)
}

/// The samples of one sensor inside each segment, as poses for the estimators (matched by
/// time on the sensor's own clock, never by row).
pub fn poses_for(log: &Log, segments: &[StaticSegment], sensor: SensorKind) -> Vec<StaticPose> {
    let Some(s) = log.stream_for(sensor) else {
        return Vec::new();
    };
    pose_ranges(s, segments)
        .map(|(i, r)| StaticPose::new(segments[i].pose_label(i), s.samples[r].to_vec()))
        .collect()
}

/// Where the poses of [`poses_for`] lie in a stream: for each segment with samples of the
/// stream, the segment's index and the range of its samples, in the segments' order.
///
/// ```
/// use imu_io_oars::{pose_ranges, Stream, StreamKind, StaticSegment};
/// use imu_model::nalgebra::Vector3;
/// let t: Vec<i64> = (0..10).map(|i| i * 10).collect();
/// let s = Stream::new(StreamKind::Accelerometer, t, vec![Vector3::zeros(); 10]);
/// let seg = |a, b| StaticSegment {
///     start_ns: a, end_ns: b, samples: 0, gyro_samples: 0, mean: [0.0; 3], label: None,
/// };
/// let r: Vec<_> = pose_ranges(&s, &[seg(20, 50), seg(51, 55), seg(60, 200)]).collect();
/// assert_eq!(r, [(0, 2..6), (2, 6..10)]);
/// ```
pub fn pose_ranges<'a>(
    stream: &'a Stream,
    segments: &'a [StaticSegment],
) -> impl Iterator<Item = (usize, std::ops::Range<usize>)> + 'a {
    segments
        .iter()
        .enumerate()
        .map(|(i, seg)| (i, stream.range(seg.start_ns, seg.end_ns)))
        .filter(|(_, r)| !r.is_empty())
}

/// Groups segments into distinct attitudes: mean directions within `tol_deg` of a group's
/// first member join it. Directions are taken from the origin when the means are about
/// gravity's size (SI units, 5-15 m/s^2), else from the per-axis mid-range of the means
/// (raw counts around an offset). Returns the group index of every segment.
pub fn distinct_attitudes(segments: &[StaticSegment], tol_deg: f64) -> Vec<usize> {
    let means: Vec<Vector3<f64>> = segments.iter().map(|s| Vector3::from(s.mean)).collect();
    let mut norms: Vec<f64> = means.iter().map(|m| m.norm()).collect();
    norms.sort_by(f64::total_cmp);
    let median = norms.get(norms.len() / 2).copied().unwrap_or(0.0);
    let center = if (5.0..=15.0).contains(&median) {
        Vector3::zeros()
    } else {
        let lo = means
            .iter()
            .fold(Vector3::repeat(f64::INFINITY), |a, m| a.inf(m));
        let hi = means
            .iter()
            .fold(Vector3::repeat(f64::NEG_INFINITY), |a, m| a.sup(m));
        (lo + hi) / 2.0
    };
    let cos_tol = tol_deg.to_radians().cos();
    let mut reps: Vec<Vector3<f64>> = Vec::new();
    means
        .iter()
        .map(|m| {
            let d = (m - center).normalize();
            match reps.iter().position(|r| r.dot(&d) >= cos_tol) {
                Some(k) => k,
                None => {
                    reps.push(d);
                    reps.len() - 1
                }
            }
        })
        .collect()
}

/// How a pose the user gave was used: the part of it the detector found still.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct GivenPose {
    /// The fraction of the span the detector found still (and not excluded).
    pub still_fraction: f64,
    /// The part used, `(start_ns, end_ns)`: the longest still stretch of the span, trimmed
    /// where it borders motion inside the span; `None` when no stretch lasts the minimum
    /// duration.
    pub used: Option<(i64, i64)>,
}

/// The segmentation a user gives: named time spans (`(label, start_ns, end_ns)` on the
/// accelerometer's clock, both ends included), used for both sensors instead of the
/// detector's. Each span is judged on its own samples: the detector's moving variance over
/// windows that stay inside the span (so that two poses given back to back, with no motion
/// between them, lose nothing at their common edge), against the detector's threshold
/// (`detected.accel_threshold`), with the `excluded` stretches (sorted, disjoint) cut out.
/// Each span's longest still stretch is its pose, trimmed by `opts.trim_s` where it borders
/// motion inside the span, and kept when it lasts `opts.min_duration_s`; [`GivenPose`] says
/// what was used of each span, so that a span in which the device moved can be named and
/// one with no still stretch refused.
///
/// ```
/// use imu_io_oars::{segments_from_spans, SegmentOptions, Segmentation, Stream, StreamKind};
/// use imu_model::nalgebra::Vector3;
/// // Still for 4 s, then turning (a reading that changes at every sample).
/// let t: Vec<i64> = (0..600).map(|i| i * 10_000_000).collect();
/// let v = (0..600)
///     .map(|i| if i <= 400 { Vector3::new(0.0, 0.0, 9.8) } else { Vector3::new((i % 2) as f64, 0.0, 9.8) })
///     .collect();
/// let a = Stream::new(StreamKind::Accelerometer, t, v);
/// let mut detected = Segmentation::default();
/// detected.accel_threshold = 1e-6;
/// let opts = SegmentOptions::default();
/// let s = |a: f64, b: f64| ("z_p".to_string(), (a * 1e9) as i64, (b * 1e9) as i64);
/// let (seg, given) = segments_from_spans(&a, None, &[s(1.0, 5.0)], &detected, &[], &opts);
/// assert_eq!(seg.accel_segments[0].label.as_deref(), Some("z_p"));
/// // Still from 1 s until the centred 1 s window reaches the motion at 4.01 s (3.50 s),
/// // less the trim where the motion begins.
/// assert_eq!(given[0].used, Some((1_000_000_000, 3_250_000_000)));
/// assert!((given[0].still_fraction - 2.5 / 4.0).abs() < 1e-9);
/// // A pose with no still stretch of the minimum duration (2 s) is not used.
/// let (_, given) = segments_from_spans(&a, None, &[s(3.0, 5.9)], &detected, &[], &opts);
/// assert_eq!(given[0].used, None);
/// // Nor one whose still part an excluded stretch (a gap, a burst) cuts short.
/// let cut = [(2_000_000_000, 2_100_000_000)];
/// let (_, given) = segments_from_spans(&a, None, &[s(0.5, 3.9)], &detected, &cut, &opts);
/// assert_eq!(given[0].used, None);
/// ```
pub fn segments_from_spans(
    accel: &Stream,
    gyro: Option<&Stream>,
    spans: &[(String, i64, i64)],
    detected: &Segmentation,
    excluded: &[(i64, i64)],
    opts: &SegmentOptions,
) -> (Segmentation, Vec<GivenPose>) {
    let trim = (opts.trim_s * 1e9) as i64;
    let min = (opts.min_duration_s * 1e9) as i64;
    let window = stream_stats(accel).map_or(3, |st| {
        ((opts.window_s * st.rate_hz).round() as usize).max(3)
    });
    let mut segments = Vec::new();
    let mut given = Vec::new();
    for (label, a, b) in spans {
        let parts = subtract(
            &span_still_runs(accel, *a, *b, window, detected.accel_threshold),
            excluded,
        );
        let covered: i64 = parts.iter().map(|(c, d)| d - c).sum();
        // Trimmed where the still stretch ends inside the span (motion there), not at the
        // span's first or last sample.
        let r = accel.range(*a, *b);
        let (first, last) = match (r.is_empty(), r.end.checked_sub(1)) {
            (false, Some(e)) => (accel.timestamps_ns[r.start], accel.timestamps_ns[e]),
            _ => (*a, *b),
        };
        let trimmed = parts.iter().map(|&(c, d)| {
            (
                if c > first { c + trim } else { c },
                if d < last { d - trim } else { d },
            )
        });
        let used = trimmed
            .filter(|(c, d)| d - c >= min && !accel.range(*c, *d).is_empty())
            .max_by_key(|(c, d)| d - c);
        given.push(GivenPose {
            still_fraction: covered as f64 / (b - a).max(1) as f64,
            used,
        });
        let Some((c, d)) = used else {
            continue;
        };
        let r = accel.range(c, d);
        let n = r.len();
        let mean = accel.samples[r].iter().sum::<Vector3<f64>>() / n as f64;
        segments.push(StaticSegment {
            start_ns: c,
            end_ns: d,
            samples: n,
            gyro_samples: gyro.map(|g| g.range(c, d).len()).unwrap_or(0),
            mean: [mean.x, mean.y, mean.z],
            label: Some(label.clone()),
        });
    }
    (
        Segmentation {
            accel_segments: segments.clone(),
            segments,
            removed: SegmentsRemoved::default(),
            accel_level: detected.accel_level,
            accel_threshold: detected.accel_threshold,
            accel_still_spans: detected.accel_still_spans.clone(),
        },
        given,
    )
}

/// The still runs `(start_ns, end_ns)` of a stream's samples in `[a, b]`, by the moving
/// variance over windows of `window` samples kept inside the span, below `threshold`.
fn span_still_runs(s: &Stream, a: i64, b: i64, window: usize, threshold: f64) -> Vec<(i64, i64)> {
    let r = s.range(a, b);
    if r.is_empty() || !threshold.is_finite() {
        return Vec::new();
    }
    let v = moving_moments(&s.samples[r.clone()], window, None, s.samples[r.start]);
    runs_below(&s.timestamps_ns[r], &v, threshold)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_algebra() {
        assert_eq!(
            intersect(&[(0, 10), (20, 30)], &[(5, 25)]),
            vec![(5, 10), (20, 25)]
        );
        assert_eq!(
            subtract(&[(0, 100)], &[(10, 20), (50, 60)]),
            vec![(0, 9), (21, 49), (61, 100)]
        );
        assert_eq!(subtract(&[(0, 100)], &[(0, 100)]), vec![]);
    }

    #[test]
    fn moving_variance_of_a_step() {
        let s = Stream::new(
            crate::StreamKind::Accelerometer,
            (0..20).collect(),
            (0..20)
                .map(|i| Vector3::new(if i < 10 { 0.0 } else { 2.0 }, 0.0, 0.0))
                .collect(),
        );
        let v = moving_variance_norm(&s, 3);
        assert!(v[0].abs() < 1e-12 && v[5].abs() < 1e-12 && v[15].abs() < 1e-12);
        // The window [8, 9, 10] holds 0, 0, 2: variance 8/9.
        assert!((v[9] - 8.0 / 9.0).abs() < 1e-12, "{}", v[9]);
    }

    /// Against each window's variance taken directly (two passes: its mean, then the mean
    /// square deviation), over a long noisy signal with turns and a spike, past several
    /// fresh sums, for the plain and the rate form.
    #[test]
    fn moving_moments_are_each_windows_own() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut noise = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let n = 20_000;
        let samples: Vec<Vector3<f64>> = (0..n)
            .map(|i| {
                let turn = if (i / 3000) % 2 == 1 { 3.0 } else { 0.0 };
                let spike = if i == 12_345 { 900.0 } else { 0.0 };
                Vector3::new(0.1 + turn, -0.2, 9.8 + spike)
                    + Vector3::new(noise(), noise(), noise()) * 0.02
            })
            .collect();
        let reference = Vector3::new(0.1, -0.2, 9.8);
        for w in [3, 50, 401] {
            for r in [None, Some(reference)] {
                let got = moving_moments(&samples, w, r, samples[0]);
                let half = (w / 2).min((n - 1) / 2);
                for i in (0..n).step_by(7).chain([n - 1]) {
                    let win = &samples[i.saturating_sub(half)..(i + half + 1).min(n)];
                    let m = win.len() as f64;
                    let mean = win.iter().sum::<Vector3<f64>>() / m;
                    let var = win
                        .iter()
                        .map(|v| (v - mean).component_mul(&(v - mean)))
                        .sum::<Vector3<f64>>()
                        / m;
                    let want = match r {
                        None => var.norm(),
                        Some(r) => var.norm().max((mean - r).norm_squared()),
                    };
                    // Rounding: 1e-9 of the value, or 1e-10 (m/s^2)^2 where a spike of 900
                    // has just left the window (the noise's own variance is 3e-5).
                    assert!(
                        (got[i] - want).abs() <= 1e-9 * want + 1e-10,
                        "w {w}, {r:?}, sample {i}: {} against {want}",
                        got[i]
                    );
                }
            }
        }
    }
}
