//! `imu-calib inspect`: what is in a log, what is wrong with it, and the poses found.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use imu_io_oars::{distinct_attitudes, local_gravity};
use serde_json::json;

use crate::input::LogArgs;
use crate::outln;
use crate::report::{finding_json, finding_text};

/// Arguments of `inspect`.
#[derive(Args, Debug)]
pub struct InspectArgs {
    /// The log.
    pub log: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub read: LogArgs,
}

/// Runs `inspect`.
pub fn run(args: &InspectArgs, quiet: bool) -> Result<()> {
    let rec = args.read.recording(&args.log, quiet)?;
    let (log, a, pose_warnings) = (&rec.log, &rec.analysis, &rec.warnings);
    if !quiet {
        for w in pose_warnings {
            crate::errln!("warning: {w}");
        }
    }
    let gravity = local_gravity(&log.location)?;
    // The accelerometer's segments (its poses); each says whether the gyroscope was still too
    // (the gyroscope's poses).
    let accel_segs = &a.segmentation.accel_segments;
    let both_still = |s: &imu_io_oars::StaticSegment| {
        a.segmentation
            .segments
            .iter()
            .any(|b| b.start_ns <= s.end_ns && b.end_ns >= s.start_ns)
    };
    let groups = distinct_attitudes(accel_segs, 5.0);
    let distinct = groups.iter().max().map(|m| m + 1).unwrap_or(0);
    if args.json {
        let streams: Vec<_> = a
            .stats
            .iter()
            .map(|(k, s)| {
                json!({"name": k.table(), "samples": s.samples, "rate_hz": s.rate_hz,
                "start_ns": s.start_ns, "end_ns": s.end_ns, "period_iqr_ns": s.period_iqr_ns})
            })
            .collect();
        let segs: Vec<_> = accel_segs
            .iter()
            .zip(&groups)
            .map(|(s, g)| {
                json!({"start_ns": s.start_ns, "end_ns": s.end_ns, "samples": s.samples,
                "gyro_samples": s.gyro_samples, "mean": s.mean, "attitude": g,
                "gyro_still": both_still(s)})
            })
            .collect();
        let excluded: Vec<_> = a
            .excluded
            .iter()
            .map(|e| {
                json!({"start_ns": e.start_ns, "end_ns": e.end_ns, "reason": e.reason,
                "stream": e.stream.map(|s| s.table())})
            })
            .collect();
        let findings: Vec<_> = a.findings.iter().map(finding_json).collect();
        let g = match &gravity {
            Some(g) => {
                json!({"value": g.value_mps2, "source": g.source.to_string(), "fixes": log.location.len(),
                "horizontal_spread_m": g.horizontal_spread_m, "height_spread_m": g.height_spread_m})
            }
            None => json!({"value": null, "source": "no location fixes"}),
        };
        let out = json!({"streams": streams, "static_segments": segs, "distinct_attitudes": distinct,
            "excluded": excluded, "findings": findings, "gravity": g,
            "segmentation": {"accel_level": a.segmentation.accel_level, "accel_threshold": a.segmentation.accel_threshold,
                "removed": a.segmentation.removed, "gyro_static_segments": a.segmentation.segments.len()},
            "meta": log.meta, "format": log.format});
        outln!("{}", serde_json::to_string_pretty(&out)?)?;
        return Ok(());
    }
    outln!("{}", args.log.display())?;
    // Unix-epoch clocks (Sensor Logger) print from the recording's start.
    let t0 = a.stats.values().map(|s| s.start_ns).min().unwrap_or(0);
    let epoch = log
        .meta
        .get("time_base")
        .is_some_and(|t| t == "unix_epoch_ns");
    let origin = if epoch { t0 } else { 0 };
    let t = |ns: i64| (ns - origin) as f64 * 1e-9;
    if epoch {
        outln!(
            "(times in s from the recording's first sample, {} ns after the Unix epoch)",
            t0
        )?;
    }
    outln!("format: {}", log.format)?;
    if let Some(files) = log.meta.get("unread_files") {
        outln!("other files in the export, not read: {files}")?;
    }
    outln!("\nstreams:")?;
    for (k, s) in &a.stats {
        outln!(
            "  {:<28} {:>9} samples  {:>8.3} Hz (period spread {:.3} ms)  {:.3}-{:.3} s",
            k.table(),
            s.samples,
            s.rate_hz,
            s.period_iqr_ns * 1e-6,
            t(s.start_ns),
            t(s.end_ns)
        )?;
    }
    outln!(
        "\nfindings: {}",
        if a.findings.is_empty() { "none" } else { "" }
    )?;
    for f in &a.findings {
        outln!("  {}", finding_text(f))?;
    }
    outln!(
        "\nexcluded stretches: {}",
        if a.excluded.is_empty() { "none" } else { "" }
    )?;
    for e in &a.excluded {
        outln!(
            "  {:.3}-{:.3} s  {:?}{}",
            t(e.start_ns),
            t(e.end_ns),
            e.reason,
            e.stream.map(|s| format!(" ({s})")).unwrap_or_default()
        )?;
    }
    let rm = &a.segmentation.removed;
    outln!(
        "\nstatic segments: {} ({} distinct attitudes; threshold {:.3e}, still level {:.3e}); of {} still spans of the accelerometer, {} fell in excluded stretches and {} were too short; the gyroscope moved in {} (marked *, not gyroscope poses)",
        accel_segs.len(),
        distinct,
        a.segmentation.accel_threshold,
        a.segmentation.accel_level,
        rm.still_spans,
        rm.by_exclusions,
        rm.too_short,
        rm.gyroscope_moving
    )?;
    for (i, (s, g)) in accel_segs.iter().zip(&groups).enumerate() {
        outln!(
            "  {:>3}{} {:>9.3}-{:>9.3} s  {:>6} samples  mean ({:>10.4}, {:>10.4}, {:>10.4})  attitude {}",
            i + 1,
            if both_still(s) { ' ' } else { '*' },
            t(s.start_ns),
            t(s.end_ns),
            s.samples,
            s.mean[0],
            s.mean[1],
            s.mean[2],
            g + 1
        )?;
    }
    match gravity {
        Some(g) => outln!(
            "\ngravity: {:.6} m/s^2 from {} (spread {:.1} m horizontal, {:.1} m height)",
            g.value_mps2,
            g.source,
            g.horizontal_spread_m,
            g.height_spread_m
        )?,
        None => outln!(
            "\ngravity: no location fixes (calibrate will use 9.80665 m/s^2 unless --gravity is given)"
        )?,
    }
    Ok(())
}
