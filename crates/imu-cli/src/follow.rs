//! `imu-calib plan --follow`: a guided recording. The log is read again as it grows (a file
//! every `--poll` seconds, or the lines arriving on standard input), analysed as
//! `calibrate` analyses it, each finished pose reported (kept, too short, disturbed), the
//! next attitude asked for until the targets are met, and the calibration run at the end.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant, SystemTime};

use anyhow::{Context, Result, bail};
use imu_calibrate::follow::{FollowOptions, PoseEvent};
use imu_calibrate::nalgebra::Vector3;
use imu_calibrate::plan::{Plan, attitude};
use imu_calibrate::session::{GuidedSession, SessionEvent};
use imu_calibrate::{ErrorModel, Format, ReadSettings, Recording, SensorKind};

use crate::plan::{PlanArgs, groups, hold_word, plan_request, read_settings};
use crate::{errln, out, outln};

/// Seconds of accelerometer data before the first analysis (the detector's level needs
/// some still samples).
const FIRST_ANALYSIS_S: f64 = 3.0;

/// How long lines on standard input are gathered before the recording is read again.
const STDIN_BATCH: Duration = Duration::from_millis(250);

/// Where the growing log comes from.
enum Feed {
    /// Lines of text on standard input, read on a thread of their own.
    Stdin {
        lines: Receiver<std::io::Result<String>>,
        text: String,
        format: Format,
        ended: bool,
    },
    /// A file a logger is writing, read again whenever it (or its `-wal`) changes.
    File {
        path: PathBuf,
        poll: Duration,
        idle: Duration,
        seen: Option<Signature>,
        changed_at: Instant,
        last_error: Option<anyhow::Error>,
        /// Whether the current read error was said.
        said_error: bool,
        /// The file's identity and the accelerometer's seconds at the last good read: a
        /// file replaced, rotated or truncated meanwhile ends the session.
        last_good: Option<(Option<u64>, f64)>,
    },
}

/// The file's inode, where the platform has one.
fn inode(path: &Path) -> Option<u64> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(path).ok().map(|m| m.ino())
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

/// Length and modification time of the log and of its SQLite write-ahead log.
type Signature = [(u64, Option<SystemTime>); 2];

fn signature(path: &Path) -> Signature {
    let one = |p: &Path| {
        std::fs::metadata(p)
            .map(|m| (m.len(), m.modified().ok()))
            .unwrap_or((0, None))
    };
    let mut wal = path.as_os_str().to_owned();
    wal.push("-wal");
    [one(path), one(Path::new(&wal))]
}

impl Feed {
    /// The recording so far once it has grown, or `None` when it has ended (standard input
    /// closed, or the file idle for `--idle` seconds).
    fn next(&mut self, name: &str, settings: &ReadSettings) -> Result<Option<Recording>> {
        match self {
            Feed::Stdin {
                lines,
                text,
                format,
                ended,
            } => loop {
                if *ended {
                    return Ok(None);
                }
                // Wait for a line, then take every line already there.
                let mut got = false;
                let take = |r: std::io::Result<String>, text: &mut String| -> Result<()> {
                    text.push_str(&r.context("reading standard input")?);
                    text.push('\n');
                    Ok(())
                };
                match lines.recv() {
                    Ok(r) => {
                        take(r, text)?;
                        got = true;
                    }
                    Err(_) => *ended = true,
                }
                // Every line that comes within STDIN_BATCH of the first: the recording is
                // read again per batch, not per line (a 100 Hz feed read 100 times a
                // second grew the CPU time tenfold within 100 s).
                let batch_end = Instant::now() + STDIN_BATCH;
                while !*ended {
                    let wait = batch_end.saturating_duration_since(Instant::now());
                    match lines.recv_timeout(wait) {
                        Ok(r) => {
                            take(r, text)?;
                            got = true;
                        }
                        Err(RecvTimeoutError::Timeout) => break,
                        Err(RecvTimeoutError::Disconnected) => *ended = true,
                    }
                }
                if !got {
                    return Ok(None);
                }
                let log = loop {
                    match imu_calibrate::io::read_log_text(name, text, format.clone()) {
                        Ok(log) => break Some(log),
                        // A header line and no samples yet.
                        Err(imu_calibrate::io::IoError::EmptyTable { .. }) if !*ended => {
                            break None;
                        }
                        // A bad line is left out, said once, and the stream read on: it
                        // cannot be read again.
                        Err(imu_calibrate::io::IoError::Parse { line, detail, .. })
                            if drop_line(text, line) =>
                        {
                            errln!("warning: {name}, line {line}: {detail}; the line is left out");
                        }
                        Err(e) => {
                            return Err(anyhow::Error::from(e).context(format!("reading {name}")));
                        }
                    }
                };
                let Some(log) = log else { continue };
                return Ok(Some(Recording::from_log(
                    name,
                    log,
                    &settings.units,
                    &settings.analysis,
                )?));
            },
            Feed::File {
                path,
                poll,
                idle,
                seen,
                changed_at,
                last_error,
                said_error,
                last_good,
            } => loop {
                let now = signature(path);
                if seen.as_ref() != Some(&now) {
                    *seen = Some(now);
                    *changed_at = Instant::now();
                    let id = inode(path);
                    match Recording::read(&*path, settings) {
                        Ok(rec) => {
                            let secs = accel_seconds(&rec);
                            if let Some((was_id, was_secs)) = *last_good
                                && (was_id != id || secs + 1.0 < was_secs)
                            {
                                errln!(
                                    "warning: {} was replaced or truncated while followed ({was_secs:.1} s of accelerometer data before, {secs:.1} s now): the session ends here, with what was read before",
                                    path.display()
                                );
                                return Ok(None);
                            }
                            *last_good = Some((id, secs));
                            *last_error = None;
                            *said_error = false;
                            return Ok(Some(rec));
                        }
                        // A logger may not have written the first rows, or a whole last
                        // line, yet: read it again when it changes; said once when it
                        // stays unreadable.
                        Err(e) => {
                            let e = anyhow::Error::from(e);
                            if last_error.is_some() && !*said_error {
                                errln!(
                                    "warning: {} cannot be read ({}); waiting for it to change",
                                    path.display(),
                                    e.to_string().replace('\n', " ")
                                );
                                *said_error = true;
                            }
                            *last_error = Some(e);
                        }
                    }
                }
                if changed_at.elapsed() >= *idle {
                    if let Some(e) = last_error.take() {
                        return Err(e.context(format!(
                            "{}: the log did not become readable within --idle {} s",
                            path.display(),
                            idle.as_secs_f64()
                        )));
                    }
                    return Ok(None);
                }
                std::thread::sleep(*poll);
            },
        }
    }
}

/// Replaces line `line` (1-based) of `text` by a comment, so that later lines keep their
/// numbers; false where there is no such line, or it is a comment already.
fn drop_line(text: &mut String, line: usize) -> bool {
    if line == 0 {
        return false;
    }
    let start: usize = text
        .split_inclusive('\n')
        .take(line - 1)
        .map(str::len)
        .sum();
    let Some(len) = text.get(start..).and_then(|rest| rest.find('\n')) else {
        return false;
    };
    if text[start..start + len].trim_start().starts_with('#') {
        return false;
    }
    text.replace_range(start..start + len, "#");
    true
}

fn accel_seconds(rec: &Recording) -> f64 {
    rec.log
        .stream_for(SensorKind::Accelerometer)
        .and_then(|s| s.span_ns())
        .map_or(0.0, |(a, b)| (b - a) as f64 * 1e-9)
}

/// Prints a line, or with `--json` one JSON object.
fn say(json: bool, text: &str, value: serde_json::Value) -> Result<()> {
    if json {
        outln!("{value}")
    } else {
        outln!("{text}")
    }
}

/// Says a session event: a pose's fate, the next pose, or that the session is complete.
/// `asked_up` is the attitude the pose in progress was asked for.
fn tell(a: &PlanArgs, e: &SessionEvent, p: &Plan, asked_up: Option<[f64; 3]>) -> Result<()> {
    let value = serde_json::to_value(e)?;
    match e {
        SessionEvent::Pose(pe) => report_event(a, pe, asked_up),
        SessionEvent::Next {
            pose,
            attitude,
            std,
            ..
        } => {
            let u = attitude.up;
            say(
                a.json,
                &format!(
                    "next: pose {pose}: {} (up {:.3} {:.3} {:.3}; {}); worst std then: {}",
                    attitude.words,
                    u[0],
                    u[1],
                    u[2],
                    hold_word(attitude.hold),
                    groups(p, std).trim()
                ),
                value,
            )
        }
        SessionEvent::Complete {
            poses,
            std,
            targets_met,
            ..
        } => {
            let why = if *targets_met {
                format!("targets met with {poses} poses")
            } else {
                format!("{poses} poses recorded, as asked (--count {})", a.poses)
            };
            say(
                a.json,
                &format!(
                    "{why}; worst std (bias, scale, misalignment): {}",
                    groups(p, std).trim()
                ),
                value,
            )
        }
        _ => say(a.json, &value.to_string(), value),
    }
}

/// Runs `plan --follow`.
pub fn run(a: &PlanArgs, model: ErrorModel, src: &Path, quiet: bool) -> Result<()> {
    let settings = read_settings(a)?;
    let stdin = src == Path::new("-");
    let name = if stdin {
        "standard input".to_string()
    } else {
        src.display().to_string()
    };
    let mut feed = if stdin {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in std::io::stdin().lock().lines() {
                let stop = line.is_err();
                if tx.send(line).is_err() || stop {
                    break;
                }
            }
        });
        Feed::Stdin {
            lines: rx,
            text: String::new(),
            format: settings.format.clone(),
            ended: false,
        }
    } else {
        if !src.exists() {
            bail!(
                "{}: no such file; start the logger first, then follow its file",
                src.display()
            );
        }
        Feed::File {
            path: src.to_path_buf(),
            poll: Duration::from_secs_f64(a.poll),
            idle: Duration::from_secs_f64(a.idle),
            seen: None,
            changed_at: Instant::now(),
            last_error: None,
            said_error: false,
            last_good: None,
        }
    };
    if !quiet && !a.json {
        errln!(
            "following {name}: hold each pose still for {:.0} s or more, then move to the next",
            (a.samples as f64 / 100.0).max(settings.analysis.segment.min_duration_s + 1.5)
        );
    }
    let mut options = FollowOptions::default();
    options.settle_s = a.settle;
    let (mut session, first) = GuidedSession::new(plan_request(a, model)?, options)?;
    let mut asked_up = None;
    let mut tell_all = |session: &mut GuidedSession, events: &[SessionEvent]| -> Result<()> {
        if !quiet {
            for w in session.take_warnings() {
                errln!("plan: {}", crate::hint::warning_line(&w));
            }
        }
        for e in events {
            tell(a, e, session.plan(), asked_up)?;
            if let SessionEvent::Next { attitude, .. } = e {
                asked_up = Some(attitude.up);
            }
        }
        Ok(())
    };
    tell_all(&mut session, &first)?;
    let mut last: Option<Recording> = None;
    while !session.is_complete() {
        let Some(rec) = feed.next(&name, &settings)? else {
            break;
        };
        if accel_seconds(&rec) < FIRST_ANALYSIS_S {
            continue;
        }
        let events = session.update(&rec)?;
        tell_all(&mut session, &events)?;
        last = Some(rec);
        if crate::output::stdout_closed() {
            // Nobody reads the guidance any more (`| head`): stop, as `cat` would.
            return Ok(());
        }
    }
    let done = session.is_complete();
    if !done {
        say(
            a.json,
            &format!(
                "{name} ended after {} kept poses, before the {}",
                session.kept(),
                if a.target_std.is_some() {
                    "targets were met".to_string()
                } else {
                    format!("{} poses asked for (--count)", a.poses)
                }
            ),
            serde_json::json!({"event": "ended", "poses": session.kept()}),
        )?;
    }
    let Some(rec) = last else {
        bail!("{name}: no accelerometer data to calibrate from");
    };
    calibrate(a, &session, &rec, quiet)
}

fn report_event(a: &PlanArgs, e: &PoseEvent, planned_up: Option<[f64; 3]>) -> Result<()> {
    let value = serde_json::to_value(e)?;
    let text = match e {
        PoseEvent::Kept {
            pose, still_s, up, ..
        } => {
            let off = planned_up
                .map(|p| {
                    Vector3::from(p)
                        .dot(&Vector3::from(*up))
                        .clamp(-1.0, 1.0)
                        .acos()
                        .to_degrees()
                })
                .filter(|d| *d > 10.0)
                .map(|d| {
                    format!("; {d:.0} degrees from the attitude asked for, planning around it")
                })
                .unwrap_or_default();
            format!(
                "pose {pose}: {still_s:.1} s still, kept ({}{off})",
                attitude(&Vector3::from(*up)).words
            )
        }
        PoseEvent::TooShort {
            pose,
            still_s,
            needed_s,
        } => format!(
            "pose {pose}: {still_s:.1} s still, too short (a pose needs {needed_s:.1} s or more): record it again, longer"
        ),
        PoseEvent::Disturbed {
            pose,
            at_s,
            still_before_s,
            cause,
        } => format!(
            "pose {pose}: disturbed at {at_s:.1} s after {still_before_s:.1} s still ({cause}): hold it still again"
        ),
        _ => format!("{value}"),
    };
    say(a.json, &text, value)
}

/// The calibration the session was for (MP on the pose means of the whole recording).
fn calibrate(a: &PlanArgs, session: &GuidedSession, rec: &Recording, quiet: bool) -> Result<()> {
    let report = session
        .calibrate(rec)
        .context("the calibration could not run")?;
    if !quiet {
        for w in &report.warnings {
            errln!("warning: {}", crate::hint::warning_line(w));
        }
    }
    if a.json {
        outln!(
            "{}",
            serde_json::json!({"event": "calibration", "report": report})
        )
    } else {
        outln!()?;
        out!("{}", crate::report::table(&report, !quiet))
    }
}
