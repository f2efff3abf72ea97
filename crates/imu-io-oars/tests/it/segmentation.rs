//! Segmentation against known poses.

use imu_io_oars::*;
use imu_model::nalgebra::Vector3;

use crate::{faces, synthetic};

#[test]
fn segmentation_finds_known_poses_and_drops_screen_off() {
    let (mut log, truth) = synthetic(&faces(), 8.0);
    // Screen off during the fourth pose (marked by events), with garbage values.
    let (a4, b4) = truth[3];
    let (off, on) = (a4 + 2_000_000_000, a4 + 4_000_000_000);
    log.events.push(Event {
        timestamp_ns: off,
        kind: EventKind::ScreenOff,
    });
    log.events.push(Event {
        timestamp_ns: on,
        kind: EventKind::ScreenOn,
    });
    let acc = log.streams.get_mut(&StreamKind::Accelerometer).unwrap();
    for (t, v) in acc.timestamps_ns.iter().zip(acc.samples.iter_mut()) {
        if (off..on).contains(t) {
            *v += Vector3::new(((t / 10_000_000) % 7) as f64 - 3.0, 0.0, 0.0);
        }
    }
    // An unmarked noise burst in the sixth pose.
    let (a6, _) = truth[5];
    for (t, v) in acc.timestamps_ns.iter().zip(acc.samples.iter_mut()) {
        if (a6 + 3_000_000_000..a6 + 4_000_000_000).contains(t) {
            *v += Vector3::new(0.0, if (t / 10_000_000) % 2 == 0 { 0.8 } else { -0.8 }, 0.0);
        }
    }
    let a = analyse(&log, &AnalysisOptions::default());
    assert!(
        a.excluded
            .iter()
            .any(|e| e.reason == ExclusionReason::ScreenOff && e.start_ns == off)
    );
    // The screen-off garbage is found from the data too; the unmarked burst must be.
    let bursts: Vec<&Excluded> = a
        .excluded
        .iter()
        .filter(|e| e.reason == ExclusionReason::NoiseBurst && e.start_ns > b4)
        .collect();
    assert_eq!(bursts.len(), 1, "smooth turns are not bursts: {bursts:?}");
    let burst = bursts[0];
    assert!(
        burst.start_ns <= a6 + 3_000_000_000 && burst.end_ns >= a6 + 4_000_000_000 - 10_000_000
    );
    let segs = &a.segmentation.segments;
    // Seven poses; the fourth and sixth are cut in two by the exclusions (pieces >= 2 s).
    for (k, (ta, tb)) in truth.iter().enumerate() {
        let inside: Vec<&StaticSegment> = segs
            .iter()
            .filter(|s| s.start_ns >= *ta - 50_000_000 && s.end_ns <= *tb + 50_000_000)
            .collect();
        assert!(!inside.is_empty(), "pose {k} not found: {segs:?}");
        for s in &inside {
            assert!(
                !(s.start_ns < on && s.end_ns > off),
                "segment overlaps the screen-off stretch"
            );
        }
        if k == 3 || k == 5 {
            continue; // cut by the exclusions: pieces shorter than 2 s are dropped
        }
        // Boundaries within the window, the trim and a few samples of the true still span.
        let first = inside.first().unwrap();
        let last = inside.last().unwrap();
        assert!(
            (first.start_ns - ta).abs() < 1_000_000_000,
            "pose {k} start {} vs {ta}",
            first.start_ns
        );
        assert!(
            (last.end_ns - tb).abs() < 1_000_000_000,
            "pose {k} end {} vs {tb}",
            last.end_ns
        );
    }
    assert!(segs.len() <= truth.len() + 2, "{} segments", segs.len());
    let groups = distinct_attitudes(segs, 5.0);
    assert_eq!(groups.iter().max().unwrap() + 1, 7);
    // Samples of each sensor are matched by time.
    let poses = poses_for(&log, segs, imu_model::SensorKind::Gyroscope);
    assert_eq!(poses.len(), segs.len());
    let g = local_gravity(&log.location).unwrap().unwrap();
    assert!(
        (g.value_mps2 - imu_model::normal_gravity_mps2(35.70251, 1192.0).unwrap()).abs() < 1e-5
    );
}

/// A slow turn about the vertical during a pose moves the gyroscope but neither |a| nor
/// gravity's direction: the pose is the accelerometer's, not the gyroscope's (once the
/// accelerometer lost such poses to the gyroscope's still spans, and nothing said why).
#[test]
fn accelerometer_poses_need_only_the_accelerometer_still() {
    let (mut log, truth) = synthetic(&faces(), 6.0);
    let g = log.streams.get_mut(&StreamKind::Gyroscope).unwrap();
    // A turn about the vertical in the middle of pose 3: 0.3 rad/s, rising and falling.
    let (a, b) = truth[2];
    for (t, v) in g.timestamps_ns.iter().zip(g.samples.iter_mut()) {
        if *t > a + 1_000_000_000 && *t < b - 1_000_000_000 {
            let u = (*t - a - 1_000_000_000) as f64 / (b - a - 2_000_000_000) as f64;
            v.z += 0.3 * (std::f64::consts::PI * u).sin();
        }
    }
    let an = analyse(&log, &AnalysisOptions::default());
    let seg = &an.segmentation;
    assert_eq!(seg.accel_segments.len(), truth.len(), "{seg:?}");
    assert!(seg.segments.len() < truth.len());
    assert!(seg.removed.gyroscope_moving >= 1, "{:?}", seg.removed);
    // The accelerometer's poses come from its own segments, the gyroscope's from both.
    let acc = poses_for(
        &log,
        seg.for_sensor(imu_model::SensorKind::Accelerometer),
        imu_model::SensorKind::Accelerometer,
    );
    let gyr = poses_for(
        &log,
        seg.for_sensor(imu_model::SensorKind::Gyroscope),
        imu_model::SensorKind::Gyroscope,
    );
    assert_eq!(acc.len(), truth.len());
    assert_eq!(gyr.len(), seg.segments.len());
}

/// A part of a recording analysed with the whole recording's levels finds what the whole's
/// analysis finds there, past the part's margin: still spans, both sets of segments (their
/// means and sample counts too) and the excluded stretches, on a log with a screen-off
/// stretch, an unmarked burst, a tap and a gap in the samples, for parts starting anywhere.
#[test]
fn a_part_analysed_with_the_whole_levels_agrees_past_its_margin() {
    let (mut log, truth) = synthetic(&faces(), 8.0);
    let (a2, _) = truth[1];
    log.events.push(Event {
        timestamp_ns: a2 + 2_000_000_000,
        kind: EventKind::ScreenOff,
    });
    log.events.push(Event {
        timestamp_ns: a2 + 3_000_000_000,
        kind: EventKind::ScreenOn,
    });
    let acc = log.streams.get_mut(&StreamKind::Accelerometer).unwrap();
    let (a4, _) = truth[3];
    let (a5, _) = truth[4];
    for (t, v) in acc.timestamps_ns.iter().zip(acc.samples.iter_mut()) {
        if (a4 + 3_000_000_000..a4 + 4_000_000_000).contains(t) {
            *v += Vector3::new(0.0, if (t / 10_000_000) % 2 == 0 { 0.8 } else { -0.8 }, 0.0);
        }
        if (a5 + 4_000_000_000..a5 + 4_100_000_000).contains(t) {
            *v += Vector3::new(3.0, -3.0, 3.0);
        }
    }
    // A 1.5 s gap in both streams during the sixth pose.
    let (a6, _) = truth[5];
    for s in log.streams.values_mut() {
        let keep: Vec<bool> = s
            .timestamps_ns
            .iter()
            .map(|t| !(a6 + 3_000_000_000..a6 + 4_500_000_000).contains(t))
            .collect();
        let mut k = keep.iter();
        s.samples.retain(|_| *k.next().unwrap());
        let mut k = keep.iter();
        s.timestamps_ns.retain(|_| *k.next().unwrap());
    }
    let opts = AnalysisOptions::default();
    let whole = analyse(&log, &opts);
    assert!(
        whole
            .excluded
            .iter()
            .any(|e| e.reason == ExclusionReason::Gap)
            && whole
                .excluded
                .iter()
                .any(|e| e.reason == ExclusionReason::NoiseBurst),
        "the log has the troubles the test is about: {:?}",
        whole.excluded
    );
    let margin = (opts.part_margin_s() * 1e9) as i64;
    let clip = |spans: &mut dyn Iterator<Item = (i64, i64)>, cut: i64| -> Vec<(i64, i64)> {
        spans
            .filter(|s| s.1 >= cut)
            .map(|(a, b)| (a.max(cut), b))
            .collect()
    };
    let end = log
        .streams
        .values()
        .map(|s| *s.timestamps_ns.last().unwrap())
        .max()
        .unwrap();
    let mut parts = 0;
    let mut start = 0;
    while start < end - 5_000_000_000 {
        let tail = log.tail_from(start);
        let part = analyse_with_levels(&tail, &opts, &whole.levels);
        let first = tail
            .streams
            .values()
            .map(|s| s.timestamps_ns[0])
            .max()
            .unwrap();
        let cut = first + margin;
        let (w, p) = (&whole.segmentation, &part.segmentation);
        assert_eq!(
            clip(&mut w.accel_still_spans.iter().copied(), cut),
            clip(&mut p.accel_still_spans.iter().copied(), cut),
            "still spans, part from {start}"
        );
        for (ws, ps) in [
            (&w.accel_segments, &p.accel_segments),
            (&w.segments, &p.segments),
        ] {
            let spans = |s: &[StaticSegment]| -> Vec<(i64, i64)> {
                clip(&mut s.iter().map(|s| (s.start_ns, s.end_ns)), cut)
            };
            assert_eq!(spans(ws), spans(ps), "segments, part from {start}");
            let after = |s: &[StaticSegment]| -> Vec<StaticSegment> {
                s.iter().filter(|s| s.start_ns >= cut).cloned().collect()
            };
            assert_eq!(
                after(ws),
                after(ps),
                "segments past the margin, part from {start}"
            );
        }
        let excluded = |a: &Analysis| -> Vec<(i64, i64)> {
            clip(&mut merged_spans(&a.excluded).into_iter(), cut)
        };
        assert_eq!(
            excluded(&whole),
            excluded(&part),
            "excluded, part from {start}"
        );
        assert_eq!(part.levels, whole.levels);
        parts += 1;
        start += 1_700_000_000;
    }
    assert!(parts > 30);
}
