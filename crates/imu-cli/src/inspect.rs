//! `imu-calib inspect`: what is in a log, what is wrong with it, and the poses found.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use imu_calibrate::inspect::Inspection;

use crate::input::LogArgs;
use crate::outln;
use crate::output::Guard;

/// Arguments of `inspect`.
#[derive(Args, Debug)]
pub struct InspectArgs {
    /// The log.
    pub log: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write one self-contained HTML page: the streams, the timeline with every still
    /// segment and excluded stretch, each segment's attitude, the findings.
    #[arg(long, value_name = "FILE.html")]
    pub report: Option<PathBuf>,
    #[command(flatten)]
    pub read: LogArgs,
}

/// Runs `inspect`.
pub fn run(args: &InspectArgs, quiet: bool, guard: &mut Guard) -> Result<()> {
    args.read.inputs(&args.log, guard);
    if let Some(p) = &args.report {
        guard.check(p)?;
    }
    let rec = args.read.recording(&args.log, quiet)?;
    let i = Inspection::of(&rec)?;
    if let Some(p) = &args.report {
        let page = i.html(&rec, &crate::output::provenance(&args.log)?)?;
        crate::output::write_bytes(guard, p, page.as_bytes())?;
        if guard.stdout_taken() {
            // `--report -`: the page is what standard output carries.
            return Ok(());
        }
    }
    if !quiet {
        for w in &i.warnings {
            crate::errln!("warning: {}", crate::hint::warning_line(w));
        }
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&i)?)?;
        return Ok(());
    }
    outln!("{}", args.log.display())?;
    // Unix-epoch clocks (Sensor Logger) print from the recording's start.
    let t0 = i.streams.iter().map(|s| s.start_ns).min().unwrap_or(0);
    let epoch = i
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
    outln!("format: {}", i.format)?;
    if !i.topics.is_empty() {
        outln!("\ntopics:")?;
        for t in &i.topics {
            let rate = t.rate_hz.map_or("-".into(), |r| format!("{r:.3} Hz"));
            outln!(
                "  {:<32} {:<28} {:>9} messages  {rate}",
                t.name,
                t.msgtype,
                t.messages
            )?;
        }
    }
    if let Some(files) = i.meta.get("unread_files") {
        outln!("other files in the export, not read: {files}")?;
    }
    outln!("\nstreams:")?;
    for s in &i.streams {
        let timing = match (s.rate_hz, s.period_iqr_ns) {
            (Some(r), Some(iqr)) => format!("{r:>8.3} Hz (period spread {:.3} ms)", iqr * 1e-6),
            _ => "no rate (one sample: no period)".to_string(),
        };
        outln!(
            "  {:<28} {:>9} samples  {timing}  {:.3}-{:.3} s",
            s.name,
            s.samples,
            t(s.start_ns),
            t(s.end_ns)
        )?;
    }
    outln!(
        "\nfindings: {}",
        if i.findings.is_empty() { "none" } else { "" }
    )?;
    for f in &i.findings {
        outln!("  {}", f.message)?;
    }
    outln!(
        "\nexcluded stretches: {}",
        if i.excluded.is_empty() { "none" } else { "" }
    )?;
    for e in &i.excluded {
        outln!(
            "  {:.3}-{:.3} s  {}{}",
            t(e.start_ns),
            t(e.end_ns),
            e.reason,
            e.stream
                .as_ref()
                .map(|s| format!(" ({s})"))
                .unwrap_or_default()
        )?;
    }
    let (seg, rm) = (&i.segmentation, &i.segmentation.removed);
    let gyro_only = i.segments_from == imu_calibrate::SensorKind::Gyroscope;
    if gyro_only {
        outln!(
            "\nstatic segments: {} of the gyroscope alone (the log has no accelerometer: its stillness found them, and no attitudes tell them apart)",
            i.static_segments.len()
        )?;
    } else {
        outln!(
            "\nstatic segments: {} ({} distinct attitudes; {}); of {} still spans of the accelerometer, {} fell in excluded stretches and {} were too short; the gyroscope moved in {} (marked *, not gyroscope poses)",
            i.static_segments.len(),
            i.distinct_attitudes,
            if seg.accel_threshold.is_finite() && seg.accel_level.is_finite() {
                format!(
                    "threshold {:.3e}, still level {:.3e}",
                    seg.accel_threshold, seg.accel_level
                )
            } else {
                "no still level: too few accelerometer samples to find one".to_string()
            },
            rm.still_spans,
            rm.by_exclusions,
            rm.too_short,
            rm.gyroscope_moving
        )?;
    }
    for (k, s) in i.static_segments.iter().enumerate() {
        outln!(
            "  {:>3}{} {:>9.3}-{:>9.3} s  {:>6} samples  mean ({:>10.4}, {:>10.4}, {:>10.4}){}",
            k + 1,
            if s.gyro_still { ' ' } else { '*' },
            t(s.start_ns),
            t(s.end_ns),
            i.samples_of(s),
            s.mean[0],
            s.mean[1],
            s.mean[2],
            s.attitude
                .map(|a| format!("  attitude {}", a + 1))
                .unwrap_or_default()
        )?;
    }
    match (i.gravity.value, &i.gravity) {
        (Some(v), g) => outln!(
            "\ngravity: {v:.6} m/s^2 from {} (spread {:.1} m horizontal, {:.1} m height)",
            g.source,
            g.horizontal_spread_m.unwrap_or(f64::NAN),
            g.height_spread_m.unwrap_or(f64::NAN)
        )?,
        (None, _) => outln!(
            "\ngravity: no location fixes (calibrate will use 9.80665 m/s^2 unless --gravity is given)"
        )?,
    }
    Ok(())
}
