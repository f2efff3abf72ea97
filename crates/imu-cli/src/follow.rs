//! `imu-calib plan --follow`: a guided recording. The log is read again as it grows (a file
//! every `--poll` seconds, or the lines arriving on standard input), analysed as
//! `calibrate` analyses it, each finished pose reported (kept, too short, disturbed), the
//! next attitude asked for until the targets are met, and the calibration run at the end.

use std::path::Path;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use imu_calibrate::feed::{FileFollow, RecordingFeed};
use imu_calibrate::follow::{FollowOptions, PoseEvent};
use imu_calibrate::nalgebra::Vector3;
use imu_calibrate::plan::{Plan, attitude};
use imu_calibrate::session::{GuidedSession, SessionEvent};
use imu_calibrate::{ErrorModel, Recording};

use crate::plan::{PlanArgs, plan_request, read_settings};
use crate::{errln, out, outln};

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
                    attitude.hold.word(),
                    p.group_worst(std).trim()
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
                    p.group_worst(std).trim()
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
    let mut feed = if src == Path::new("-") {
        RecordingFeed::lines(
            "standard input",
            std::io::BufReader::new(std::io::stdin()),
            settings.clone(),
        )?
    } else {
        RecordingFeed::file(
            src,
            settings.clone(),
            FileFollow::new(
                Duration::from_secs_f64(a.poll),
                Duration::from_secs_f64(a.idle),
            ),
        )?
    };
    let name = feed.name().to_string();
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
    let say_feed = |feed: &mut RecordingFeed| {
        for w in feed.take_warnings() {
            errln!("warning: {}", crate::hint::warning_line(&w));
        }
    };
    while !session.is_complete() {
        let grown = feed.grown().map(|live| live.is_some());
        say_feed(&mut feed);
        let Some(live) = grown?.then(|| feed.live()).flatten() else {
            break;
        };
        let events = session.update_live(live)?;
        tell_all(&mut session, &events)?;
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
    let Some(rec) = feed.recording()? else {
        bail!("{name}: no accelerometer data to calibrate from");
    };
    calibrate(a, &session, rec, quiet)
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
        out!("{}", crate::hint::table(&report, !quiet))
    }
}
