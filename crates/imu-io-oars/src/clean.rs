//! Cleaning: bad rows out (reported), stream statistics, gaps, and the stretches that must
//! be kept out of a calibration (screen off, paused, noise bursts, rate drops).

use imu_model::nalgebra::Vector3;
use serde::Serialize;

use crate::log::{Event, EventKind, Excluded, ExclusionReason, Finding, Stream, StreamKind};

/// Builds a stream from raw rows in log order, dropping (and reporting) rows with a
/// non-finite value, a value beyond any sensor's range ([`imu_model::MAX_ABS_READING`]), a
/// repeated timestamp or a timestamp that steps backwards.
///
/// ```
/// use imu_io_oars::{sanitize, Finding, StreamKind};
/// use imu_model::nalgebra::Vector3;
/// let ts = vec![0, 10, 10, 5, 20, 30, 40];
/// let v = vec![Vector3::zeros(), Vector3::zeros(), Vector3::zeros(), Vector3::zeros(),
///              Vector3::new(f64::NAN, 0.0, 0.0), Vector3::new(0.0, 1e308, 0.0), Vector3::zeros()];
/// let (s, findings) = sanitize(StreamKind::Gyroscope, ts, v, Vec::new());
/// assert_eq!(s.timestamps_ns, vec![0, 10, 40]);
/// assert!(matches!(findings[1], Finding::OutOfRangeRows { count: 1, first_ns: 30, .. }));
/// assert_eq!(findings.len(), 4); // one NaN row, one glitch, one duplicate, one backward
/// ```
///
/// The rows kept are moved to the front of the vectors given (no second copy of a long
/// recording).
pub fn sanitize(
    kind: StreamKind,
    mut timestamps_ns: Vec<i64>,
    mut samples: Vec<Vector3<f64>>,
    mut row_ids: Vec<i64>,
) -> (Stream, Vec<Finding>) {
    let keep_rows = !row_ids.is_empty();
    let n = timestamps_ns.len().min(samples.len());
    let mut kept = 0usize;
    let (mut nan, mut dup, mut back) = ((0usize, 0i64), (0usize, 0i64), (0usize, 0i64));
    let (mut range, mut largest) = ((0usize, 0i64), 0.0f64);
    let mut last: Option<i64> = None;
    for i in 0..n {
        let t = timestamps_ns[i];
        let s = samples[i];
        if !s.iter().all(|v| v.is_finite()) {
            if nan.0 == 0 {
                nan.1 = t;
            }
            nan.0 += 1;
            continue;
        }
        let m = s.amax();
        if m > imu_model::MAX_ABS_READING {
            if range.0 == 0 {
                range.1 = t;
            }
            range.0 += 1;
            largest = largest.max(m);
            continue;
        }
        if let Some(l) = last {
            if t == l {
                if dup.0 == 0 {
                    dup.1 = t;
                }
                dup.0 += 1;
                continue;
            }
            if t < l {
                if back.0 == 0 {
                    back.1 = t;
                }
                back.0 += 1;
                continue;
            }
        }
        last = Some(t);
        timestamps_ns[kept] = t;
        samples[kept] = s;
        if keep_rows {
            row_ids[kept] = row_ids[i];
        }
        kept += 1;
    }
    timestamps_ns.truncate(kept);
    samples.truncate(kept);
    row_ids.truncate(if keep_rows { kept } else { 0 });
    let out = Stream {
        kind,
        timestamps_ns,
        samples,
        row_ids,
    };
    let mut findings = Vec::new();
    if nan.0 > 0 {
        findings.push(Finding::NonFiniteRows {
            stream: kind,
            count: nan.0,
            first_ns: nan.1,
        });
    }
    if range.0 > 0 {
        findings.push(Finding::OutOfRangeRows {
            stream: kind,
            count: range.0,
            first_ns: range.1,
            largest,
        });
    }
    if dup.0 > 0 {
        findings.push(Finding::DuplicateTimestamps {
            stream: kind,
            count: dup.0,
            first_ns: dup.1,
        });
    }
    if back.0 > 0 {
        findings.push(Finding::BackwardTimestamps {
            stream: kind,
            count: back.0,
            first_ns: back.1,
        });
    }
    (out, findings)
}

/// A stream's actual timing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StreamStats {
    /// Samples.
    pub samples: usize,
    /// First timestamp, ns.
    pub start_ns: i64,
    /// Last timestamp, ns.
    pub end_ns: i64,
    /// Rate from the median sample period, Hz.
    pub rate_hz: f64,
    /// Median sample period, ns.
    pub median_period_ns: f64,
    /// Interquartile range of the sample periods, ns (the spread, jitter included).
    pub period_iqr_ns: f64,
}

/// Timing statistics of a stream (`None` for fewer than two samples).
pub fn stream_stats(s: &Stream) -> Option<StreamStats> {
    if s.len() < 2 {
        return None;
    }
    // The three quartiles as order statistics (what a full sort of the periods would put
    // at those places), without a copy of the periods.
    let n = s.len() - 1;
    let at = |p: f64| ((n - 1) as f64 * p).round() as usize;
    let [q25, median, q75] =
        crate::order::period_ranks(&s.timestamps_ns, [at(0.25), at(0.5), at(0.75)])
            .map(|v| v as f64);
    Some(StreamStats {
        samples: s.len(),
        start_ns: s.timestamps_ns[0],
        end_ns: s.timestamps_ns[s.len() - 1],
        rate_hz: if median > 0.0 { 1e9 / median } else { f64::NAN },
        median_period_ns: median,
        period_iqr_ns: q75 - q25,
    })
}

/// Options of the data-driven checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CleanOptions {
    /// A gap is a sample period longer than this many median periods.
    pub gap_factor: f64,
    /// Window for the burst and rate checks, s.
    pub window_s: f64,
    /// A noise burst: the RMS of second differences in a window above this many times the
    /// stream's median window RMS. (Second differences are small for the smooth motion
    /// between poses, and sqrt(6) sigma for white noise.)
    pub burst_factor: f64,
    /// A rate drop: a window holding fewer than this fraction of the expected samples.
    pub rate_drop_fraction: f64,
}

impl Default for CleanOptions {
    fn default() -> Self {
        Self {
            gap_factor: 5.0,
            window_s: 0.5,
            burst_factor: 20.0,
            rate_drop_fraction: 0.5,
        }
    }
}

/// Gaps of a stream, as findings and as exclusions.
pub fn find_gaps(s: &Stream, opts: &CleanOptions) -> (Vec<Finding>, Vec<Excluded>) {
    match stream_stats(s) {
        Some(st) => gaps_with(s, opts, st.median_period_ns),
        None => (Vec::new(), Vec::new()),
    }
}

/// [`find_gaps`] against a given median sample period (a whole recording's, for a part of
/// it).
pub(crate) fn gaps_with(
    s: &Stream,
    opts: &CleanOptions,
    median_period_ns: f64,
) -> (Vec<Finding>, Vec<Excluded>) {
    let limit = opts.gap_factor * median_period_ns;
    let mut f = Vec::new();
    let mut e = Vec::new();
    for w in s.timestamps_ns.windows(2) {
        if (w[1] - w[0]) as f64 > limit {
            f.push(Finding::Gap {
                stream: s.kind,
                start_ns: w[0],
                end_ns: w[1],
            });
            e.push(Excluded {
                start_ns: w[0],
                end_ns: w[1],
                reason: ExclusionReason::Gap,
                stream: Some(s.kind),
            });
        }
    }
    (f, e)
}

/// Stretches the events mark as untrustworthy: `screen_off` to the next `screen_on`, and
/// `pause` to the next `resume` (to the end of the log, `end_ns`, when the closing event
/// never comes).
pub fn event_exclusions(events: &[Event], end_ns: i64) -> Vec<Excluded> {
    let mut ev: Vec<&Event> = events.iter().collect();
    ev.sort_by_key(|e| e.timestamp_ns);
    let mut out = Vec::new();
    let mut screen: Option<i64> = None;
    let mut pause: Option<i64> = None;
    for e in ev {
        match e.kind {
            EventKind::ScreenOff => screen = screen.or(Some(e.timestamp_ns)),
            EventKind::ScreenOn => {
                if let Some(s) = screen.take() {
                    out.push(Excluded {
                        start_ns: s,
                        end_ns: e.timestamp_ns,
                        reason: ExclusionReason::ScreenOff,
                        stream: None,
                    });
                }
            }
            EventKind::Pause => pause = pause.or(Some(e.timestamp_ns)),
            EventKind::Resume => {
                if let Some(s) = pause.take() {
                    out.push(Excluded {
                        start_ns: s,
                        end_ns: e.timestamp_ns,
                        reason: ExclusionReason::Paused,
                        stream: None,
                    });
                }
            }
            _ => {}
        }
    }
    if let Some(s) = screen {
        out.push(Excluded {
            start_ns: s,
            end_ns: end_ns.max(s),
            reason: ExclusionReason::ScreenOff,
            stream: None,
        });
    }
    if let Some(s) = pause {
        out.push(Excluded {
            start_ns: s,
            end_ns: end_ns.max(s),
            reason: ExclusionReason::Paused,
            stream: None,
        });
    }
    out
}

/// Finds noise bursts and rate drops in a stream from the data alone (for logs whose
/// events do not mark the screen-off stretches).
///
/// A burst is a window whose sample-to-sample noise (the RMS of second differences) is far
/// above the stream's typical level *and* noise-like: the energy of its second differences is
/// at least twice that of its first differences (white noise: three times; any motion a hand
/// makes, a few hertz at a 100 Hz rate, well under once), *and* not the motion between
/// poses: a run of such windows of at most a second across which the sensor reads
/// differently is the bump of setting the device down (or a jerky turn), not a burst.
/// Static segmentation keeps motion out of the poses anyway.
pub fn detect_trouble(s: &Stream, opts: &CleanOptions) -> Vec<Excluded> {
    trouble(s, opts, None).0
}

/// The levels [`detect_trouble`] compares a stream's windows with: what it takes from the
/// whole stream, so that a part of the stream can be checked as the whole is.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct TroubleLevels {
    /// The stream's first time stamp, ns: the windows are counted from it.
    pub start_ns: i64,
    /// The stream's median sample period, ns (a rate drop is against it).
    pub median_period_ns: f64,
    /// The median over the windows of the RMS of second differences (a burst is far above
    /// it).
    pub typical_rms: f64,
}

/// [`detect_trouble`], with the levels of the stream (`levels: None`, and they are
/// returned) or given ones (a whole stream's, for a part of it).
pub(crate) fn trouble(
    s: &Stream,
    opts: &CleanOptions,
    levels: Option<&TroubleLevels>,
) -> (Vec<Excluded>, Option<TroubleLevels>) {
    let win_ns = (opts.window_s * 1e9) as i64;
    let compute_typical = levels.is_none();
    let levels = match levels {
        Some(l) => Some(*l),
        None => stream_stats(s).map(|st| TroubleLevels {
            start_ns: st.start_ns,
            median_period_ns: st.median_period_ns,
            typical_rms: f64::NAN,
        }),
    };
    let Some(mut lv) = levels else {
        return (Vec::new(), None);
    };
    if win_ns <= 0 || s.len() < 8 {
        return (Vec::new(), Some(lv));
    }
    let expected = opts.window_s * 1e9 / lv.median_period_ns;
    // One pass over the samples; only windows that hold samples are kept, so memory follows
    // the number of samples, not the time span (a corrupt timestamp far in the future must
    // not allocate a window for every half second up to it). Empty stretches are gaps,
    // which `find_gaps` reports.
    let t0 = lv.start_ns;
    struct Win {
        k: i64,
        count: usize,
        ss: f64,
        ss1: f64,
        nd: usize,
        sum: Vector3<f64>,
    }
    let mut wins: Vec<Win> = Vec::new();
    for i in 0..s.len() {
        let k = (s.timestamps_ns[i] - t0).div_euclid(win_ns);
        if wins.last().is_none_or(|w| w.k != k) {
            wins.push(Win {
                k,
                count: 0,
                ss: 0.0,
                ss1: 0.0,
                nd: 0,
                sum: Vector3::zeros(),
            });
        }
        let w = wins.last_mut().unwrap_or_else(|| unreachable!());
        w.count += 1;
        w.sum += s.samples[i];
        if i >= 2 {
            let d2 = s.samples[i] - 2.0 * s.samples[i - 1] + s.samples[i - 2];
            w.ss += d2.norm_squared();
            w.ss1 += (s.samples[i] - s.samples[i - 1]).norm_squared();
            w.nd += 1;
        }
    }
    let rms: Vec<f64> = wins
        .iter()
        .map(|w| {
            if w.nd > 0 {
                (w.ss / w.nd as f64).sqrt()
            } else {
                f64::NAN
            }
        })
        .collect();
    if compute_typical {
        let mut finite: Vec<f64> = rms.iter().copied().filter(|v| v.is_finite()).collect();
        lv.typical_rms = if finite.is_empty() {
            0.0
        } else {
            let mid = finite.len() / 2;
            *finite.select_nth_unstable_by(mid, f64::total_cmp).1
        };
    }
    let typical = lv.typical_rms;
    let mut out: Vec<Excluded> = Vec::new();
    let mut push = |k: i64, reason: ExclusionReason| {
        let (a, b) = (t0 + k * win_ns, t0 + (k + 1) * win_ns);
        if let Some(last) = out
            .last_mut()
            .filter(|l| l.reason == reason && l.end_ns >= a)
        {
            last.end_ns = b;
            return;
        }
        out.push(Excluded {
            start_ns: a,
            end_ns: b,
            reason,
            stream: Some(s.kind),
        });
    };
    let n_win = wins.len();
    let candidate: Vec<bool> = wins
        .iter()
        .zip(&rms)
        .map(|(w, r)| typical > 0.0 && *r > opts.burst_factor * typical && w.ss >= 2.0 * w.ss1)
        .collect();
    // The motion between two poses is no burst: the bump of setting the device down (or a
    // jerky turn) is as noise-like as a burst, but brief, and what the sensor reads differs
    // across it. A run of candidates no longer than `MOTION_BUMP_NS` whose neighbouring
    // windows read differently is such a motion. (The means of two still windows differ by
    // far less than one sample's noise, and `typical`, the RMS of second differences, is
    // about 2.4 of it.)
    let mean = |w: &Win| w.sum / w.count as f64;
    let mut is_burst = vec![false; n_win];
    let mut j = 0;
    while j < n_win {
        if !candidate[j] {
            j += 1;
            continue;
        }
        let start = j;
        while j < n_win && candidate[j] {
            j += 1;
        }
        let span_ns = (wins[j - 1].k - wins[start].k + 1) * win_ns;
        let before = start.checked_sub(1).map(|b| &wins[b]);
        let after = wins.get(j);
        let motion = span_ns <= MOTION_BUMP_NS.max(win_ns)
            && match (before, after) {
                (Some(b), Some(a)) => (mean(b) - mean(a)).norm() > typical,
                // At an end of the stream there is one side only: noise it is.
                _ => false,
            };
        for flag in &mut is_burst[start..j] {
            *flag = !motion;
        }
    }
    for (j, w) in wins.iter().enumerate() {
        if is_burst[j] {
            push(w.k, ExclusionReason::NoiseBurst);
        } else if j > 0 && j + 1 < n_win && (w.count as f64) < opts.rate_drop_fraction * expected {
            // The first and last windows are partial.
            push(w.k, ExclusionReason::RateDrop);
        }
    }
    (out, Some(lv))
}

/// The longest run of burst-like windows that can be the motion between two poses rather
/// than a burst, ns.
pub(crate) const MOTION_BUMP_NS: i64 = 1_000_000_000;

/// Merges overlapping exclusions of any reason into disjoint sorted time spans.
pub fn merged_spans(ex: &[Excluded]) -> Vec<(i64, i64)> {
    let mut v: Vec<(i64, i64)> = ex.iter().map(|e| (e.start_ns, e.end_ns)).collect();
    v.sort_unstable();
    let mut out: Vec<(i64, i64)> = Vec::new();
    for (a, b) in v {
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quartiles of the sample periods are those of the sorted periods, for every
    /// length (odd, even, two samples) and with many equal periods.
    #[test]
    fn stream_stats_quartiles_are_those_of_the_sorted_periods() {
        let mut lcg = crate::testing::Lcg(3);
        for n in 2..60 {
            let mut t = vec![0i64];
            for _ in 1..n {
                let state = lcg.next_u64();
                let step = [10_000_000, 10_000_000, 9_990_000, 10_020_000, 35_000_000]
                    [(state >> 33) as usize % 5]
                    + (state >> 60) as i64;
                t.push(t.last().unwrap() + step);
            }
            let s = Stream::new(
                StreamKind::Accelerometer,
                t.clone(),
                vec![Vector3::zeros(); n],
            );
            let st = stream_stats(&s).unwrap();
            let mut dt: Vec<i64> = t.windows(2).map(|w| w[1] - w[0]).collect();
            dt.sort_unstable();
            let q = |p: f64| dt[((dt.len() - 1) as f64 * p).round() as usize] as f64;
            assert_eq!(st.median_period_ns.to_bits(), q(0.5).to_bits(), "{n}");
            assert_eq!(
                st.period_iqr_ns.to_bits(),
                (q(0.75) - q(0.25)).to_bits(),
                "{n}"
            );
        }
    }

    fn stream(n: usize, period: i64) -> Stream {
        Stream::new(
            StreamKind::Accelerometer,
            (0..n as i64).map(|i| i * period).collect(),
            (0..n)
                .map(|i| Vector3::new(0.0, 0.0, 9.8 + if i % 2 == 0 { 0.01 } else { -0.01 }))
                .collect(),
        )
    }

    #[test]
    fn gaps_and_rate() {
        let mut s = stream(1000, 10_000_000);
        for t in s.timestamps_ns[500..].iter_mut() {
            *t += 200_000_000; // a 0.2 s hole
        }
        let st = stream_stats(&s).unwrap();
        assert!((st.rate_hz - 100.0).abs() < 1e-9);
        let (f, e) = find_gaps(&s, &CleanOptions::default());
        assert_eq!(
            f,
            vec![Finding::Gap {
                stream: StreamKind::Accelerometer,
                start_ns: 4_990_000_000,
                end_ns: 5_200_000_000
            }]
        );
        assert_eq!(e.len(), 1);
    }

    #[test]
    fn screen_off_until_on_or_end() {
        let ev = vec![
            Event {
                timestamp_ns: 100,
                kind: EventKind::ScreenOff,
            },
            Event {
                timestamp_ns: 200,
                kind: EventKind::ScreenOn,
            },
            Event {
                timestamp_ns: 300,
                kind: EventKind::Pause,
            },
        ];
        let ex = event_exclusions(&ev, 1000);
        assert_eq!(ex.len(), 2);
        assert_eq!(
            (ex[0].start_ns, ex[0].end_ns, &ex[0].reason),
            (100, 200, &ExclusionReason::ScreenOff)
        );
        assert_eq!(
            (ex[1].start_ns, ex[1].end_ns, &ex[1].reason),
            (300, 1000, &ExclusionReason::Paused)
        );
    }

    /// A corrupt timestamp far in the future costs nothing: windows follow the samples.
    #[test]
    fn outlier_timestamp_does_not_allocate_the_time_span() {
        let mut s = stream(1000, 10_000_000);
        s.timestamps_ns.push(9_000_000_000_000_000_000);
        s.samples.push(Vector3::new(0.0, 0.0, 9.8));
        let ex = detect_trouble(&s, &CleanOptions::default());
        assert!(ex.len() <= 1, "{ex:?}");
        let (gaps, _) = find_gaps(&s, &CleanOptions::default());
        assert_eq!(gaps.len(), 1);
    }

    #[test]
    fn burst_is_found_and_smooth_motion_is_not() {
        let mut s = stream(3000, 10_000_000);
        // Smooth motion: a slow rotation of gravity over 10 s, then still on the new face.
        for i in 1000..3000 {
            let a = ((i - 1000) as f64 / 1000.0).min(1.0) * std::f64::consts::FRAC_PI_2;
            let noise = s.samples[i].z - 9.8;
            s.samples[i] = Vector3::new(9.8 * a.sin() + noise, 0.0, 9.8 * a.cos());
        }
        assert!(detect_trouble(&s, &CleanOptions::default()).is_empty());
        // A burst of +-1 m/s^2 noise for 1 s.
        for i in 2400..2500 {
            s.samples[i].x += if i % 3 == 0 { 1.0 } else { -0.5 };
        }
        let ex = detect_trouble(&s, &CleanOptions::default());
        assert_eq!(ex.len(), 1, "{ex:?}");
        assert_eq!(ex[0].reason, ExclusionReason::NoiseBurst);
        assert!(ex[0].start_ns <= 24_000_000_000 && ex[0].end_ns >= 25_000_000_000);
    }

    /// A hand turn between two poses that ends in the bump of setting the device down (a
    /// decaying ring of a few m/s^2, as noise-like as a burst): motion, not a burst. The
    /// same ring inside a still stretch (a knock on the table) is one.
    #[test]
    fn the_bump_of_setting_down_after_a_turn_is_not_a_burst() {
        let ring = |k: usize| {
            let decay = (-(k as f64) / 15.0).exp();
            3.0 * decay * if k.is_multiple_of(2) { 1.0 } else { -1.0 }
        };
        let mut s = stream(3000, 10_000_000);
        // Still on z until 10 s; turned onto x over 1 s; set down with a 0.4 s ring.
        for i in 1000..3000 {
            let a = ((i - 1000) as f64 / 100.0).min(1.0) * std::f64::consts::FRAC_PI_2;
            let noise = s.samples[i].z - 9.8;
            s.samples[i] = Vector3::new(9.8 * a.sin() + noise, 0.0, 9.8 * a.cos());
            if (1100..1140).contains(&i) {
                s.samples[i].x += ring(i - 1100);
                s.samples[i].y += ring(i - 1100 + 7);
            }
        }
        let ex = detect_trouble(&s, &CleanOptions::default());
        assert!(ex.is_empty(), "{ex:?}");
        // The same ring at 20 s, where the device lies still on x.
        for i in 2000..2040 {
            s.samples[i].x += ring(i - 2000);
            s.samples[i].y += ring(i - 2000 + 7);
        }
        let ex = detect_trouble(&s, &CleanOptions::default());
        assert_eq!(ex.len(), 1, "{ex:?}");
        assert_eq!(ex[0].reason, ExclusionReason::NoiseBurst);
        assert!(ex[0].start_ns <= 20_000_000_000 && ex[0].end_ns >= 20_400_000_000);
    }
}
