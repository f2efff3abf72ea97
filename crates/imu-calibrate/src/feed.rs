//! A recording that is still being made: read again as it grows, from a file a logger is
//! writing or from lines of text arriving on a stream (a pipe, a socket).
//!
//! [`RecordingFeed::grown`] waits until the recording has grown, then returns it whole, read
//! and analysed as [`Recording::read`] reads a finished one (so the poses a guided session
//! announces are those the calibration will use). A feed ends when the stream closes or
//! the file has not changed for the idle time.
//!
//! What can go wrong while a recording is made is said as a [`Warning`] and the feed goes
//! on: a malformed line of a stream is left out ([`WarningCode::LineLeftOut`]; it cannot be
//! read again), a file that stays unreadable is waited for
//! ([`WarningCode::LogUnreadable`]), and a file replaced, rotated or truncated while
//! followed ends the feed with what was read before ([`WarningCode::LogReplaced`]).
//!
//! ```
//! use imu_calibrate::feed::RecordingFeed;
//! use imu_calibrate::{Format, ReadSettings};
//! // Ten seconds of a still accelerometer at 100 Hz, as a logger would print them.
//! let mut text = String::from("t,ax,ay,az\n");
//! for i in 0..1000 {
//!     let noise = 1e-3 * ((i * 7919 % 13) as f64 - 6.0);
//!     text.push_str(&format!("{},0,{noise},9.81\n", i as f64 / 100.0));
//! }
//! let mut feed = RecordingFeed::lines("stdin", std::io::Cursor::new(text), ReadSettings::with_format(Format::Auto));
//! let rec = feed.grown()?.expect("the lines so far");
//! assert_eq!(rec.log.stream_for(imu_calibrate::SensorKind::Accelerometer).unwrap().len(), 1000);
//! assert!(feed.grown()?.is_none()); // the stream closed
//! assert!(feed.take_warnings().is_empty());
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant, SystemTime};

use imu_io_oars::{Format, IoError};
use imu_model::SensorKind;

use crate::diagnostics::{Warning, WarningCode};
use crate::{CalibrateError, ReadSettings, Recording};

/// Seconds of accelerometer data before a recording is returned (the detector's level
/// needs some still samples).
pub const FIRST_ANALYSIS_S: f64 = 3.0;

/// How long lines of a stream are gathered before the recording is read again: per batch,
/// not per line (a 100 Hz feed read 100 times a second grew the CPU time tenfold within
/// 100 s).
pub const LINE_BATCH: Duration = Duration::from_millis(250);

/// How a file is followed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct FileFollow {
    /// How often the file is looked at.
    pub poll: Duration,
    /// The feed ends when the file has not changed for this long.
    pub idle: Duration,
}

impl FileFollow {
    /// Looks every `poll`, ends after `idle` without a change.
    pub fn new(poll: Duration, idle: Duration) -> Self {
        Self { poll, idle }
    }
}

/// Length and modification time of the log and of its SQLite write-ahead log.
type Signature = [(u64, Option<SystemTime>); 2];

enum Source {
    Lines {
        lines: Receiver<std::io::Result<String>>,
        text: String,
        ended: bool,
    },
    File {
        path: PathBuf,
        follow: FileFollow,
        seen: Option<Signature>,
        changed_at: Instant,
        last_error: Option<Box<CalibrateError>>,
        said_error: bool,
        /// The file's identity and the accelerometer's seconds at the last good read.
        last_good: Option<(Option<u64>, f64)>,
    },
}

/// A recording read again as it grows (see the module's account).
pub struct RecordingFeed {
    name: String,
    settings: ReadSettings,
    source: Source,
    warnings: Vec<Warning>,
}

impl std::fmt::Debug for RecordingFeed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordingFeed")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

/// The accelerometer's span in seconds (0 without one).
pub fn accel_seconds(rec: &Recording) -> f64 {
    rec.log
        .stream_for(SensorKind::Accelerometer)
        .and_then(|s| s.span_ns())
        .map_or(0.0, |(a, b)| (b - a) as f64 * 1e-9)
}

impl RecordingFeed {
    /// Lines of text from `reader` (a header line first where the format needs one), read on
    /// a thread of their own; `name` names the stream in messages.
    pub fn lines(
        name: impl Into<String>,
        reader: impl BufRead + Send + 'static,
        settings: ReadSettings,
    ) -> Self {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in reader.lines() {
                let stop = line.is_err();
                if tx.send(line).is_err() || stop {
                    break;
                }
            }
        });
        Self {
            name: name.into(),
            settings,
            source: Source::Lines {
                lines: rx,
                text: String::new(),
                ended: false,
            },
            warnings: Vec::new(),
        }
    }

    /// A file a logger is writing (it must exist: the logger starts first).
    pub fn file(
        path: impl AsRef<Path>,
        settings: ReadSettings,
        follow: FileFollow,
    ) -> Result<Self, CalibrateError> {
        let path = path.as_ref();
        if !path.exists() {
            return Err(CalibrateError::file(
                path,
                "no such file; start the logger first, then follow its file",
            ));
        }
        Ok(Self {
            name: path.display().to_string(),
            settings,
            source: Source::File {
                path: path.to_path_buf(),
                follow,
                seen: None,
                changed_at: Instant::now(),
                last_error: None,
                said_error: false,
                last_good: None,
            },
            warnings: Vec::new(),
        })
    }

    /// The name of what is followed, for messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// What was found while reading since the last call.
    pub fn take_warnings(&mut self) -> Vec<Warning> {
        std::mem::take(&mut self.warnings)
    }

    /// Waits until the recording has grown and holds at least [`FIRST_ANALYSIS_S`] of
    /// accelerometer data, and returns it whole; `None` once it has ended.
    pub fn grown(&mut self) -> Result<Option<Recording>, CalibrateError> {
        loop {
            let rec = match &mut self.source {
                Source::Lines { .. } => self.next_lines()?,
                Source::File { .. } => self.next_file()?,
            };
            match rec {
                Some(r) if accel_seconds(&r) < FIRST_ANALYSIS_S => continue,
                other => return Ok(other),
            }
        }
    }

    fn next_lines(&mut self) -> Result<Option<Recording>, CalibrateError> {
        let Source::Lines { lines, text, ended } = &mut self.source else {
            unreachable!("called for a stream")
        };
        loop {
            if *ended {
                return Ok(None);
            }
            let mut got = false;
            let take = |r: std::io::Result<String>, text: &mut String| match r {
                Ok(line) => {
                    text.push_str(&line);
                    text.push('\n');
                    Ok(())
                }
                Err(e) => Err(CalibrateError::Io(IoError::Unreadable {
                    path: PathBuf::from(&self.name),
                    source: e,
                })),
            };
            // Wait for a line, then take every line that comes within LINE_BATCH of it.
            match lines.recv() {
                Ok(r) => {
                    take(r, text)?;
                    got = true;
                }
                Err(_) => *ended = true,
            }
            let batch_end = Instant::now() + LINE_BATCH;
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
            let format: Format = self.settings.format.clone();
            let log = loop {
                match imu_io_oars::read_log_text(&self.name, text, format.clone()) {
                    Ok(log) => break Some(log),
                    // A header line and no samples yet.
                    Err(IoError::EmptyTable { .. }) if !*ended => break None,
                    // A bad line is left out and said once: a stream cannot be read again.
                    Err(IoError::Parse { line, detail, .. }) if drop_line(text, line) => {
                        self.warnings.push(Warning::new(
                            WarningCode::LineLeftOut,
                            format!("{}, line {line}: {detail}; the line is left out", self.name),
                        ));
                    }
                    Err(e) => return Err(e.into()),
                }
            };
            let Some(log) = log else { continue };
            return Recording::from_log(
                self.name.clone(),
                log,
                &self.settings.units,
                &self.settings.analysis,
            )
            .map(Some);
        }
    }

    fn next_file(&mut self) -> Result<Option<Recording>, CalibrateError> {
        let Source::File {
            path,
            follow,
            seen,
            changed_at,
            last_error,
            said_error,
            last_good,
        } = &mut self.source
        else {
            unreachable!("called for a file")
        };
        loop {
            let now = signature(path);
            if seen.as_ref() != Some(&now) {
                *seen = Some(now);
                *changed_at = Instant::now();
                let id = inode(path);
                match Recording::read(&*path, &self.settings) {
                    Ok(rec) => {
                        let secs = accel_seconds(&rec);
                        if let Some((was_id, was_secs)) = *last_good
                            && (was_id != id || secs + 1.0 < was_secs)
                        {
                            self.warnings.push(Warning::new(
                                WarningCode::LogReplaced,
                                format!(
                                    "{} was replaced or truncated while followed ({was_secs:.1} s of accelerometer data before, {secs:.1} s now): the session ends here, with what was read before",
                                    path.display()
                                ),
                            ));
                            return Ok(None);
                        }
                        *last_good = Some((id, secs));
                        *last_error = None;
                        *said_error = false;
                        return Ok(Some(rec));
                    }
                    // A logger may not have written the first rows, or a whole last line,
                    // yet: read again when the file changes; said once while it stays
                    // unreadable.
                    Err(e) => {
                        if last_error.is_some() && !*said_error {
                            self.warnings.push(Warning::new(
                                WarningCode::LogUnreadable,
                                format!(
                                    "{} cannot be read ({}); waiting for it to change",
                                    path.display(),
                                    e.to_string().replace('\n', " ")
                                ),
                            ));
                            *said_error = true;
                        }
                        *last_error = Some(Box::new(e));
                    }
                }
            }
            if changed_at.elapsed() >= follow.idle {
                if let Some(e) = last_error.take() {
                    return Err(CalibrateError::NeverReadable {
                        path: path.clone(),
                        idle_s: follow.idle.as_secs_f64(),
                        source: e,
                    });
                }
                return Ok(None);
            }
            std::thread::sleep(follow.poll);
        }
    }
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

#[cfg(test)]
mod tests {
    use super::drop_line;

    #[test]
    fn a_dropped_line_becomes_a_comment_and_the_others_keep_their_numbers() {
        let mut t = "a\nb\nc\n".to_string();
        assert!(drop_line(&mut t, 2));
        assert_eq!(t, "a\n#\nc\n");
        assert!(!drop_line(&mut t, 2), "a comment already");
        assert!(!drop_line(&mut t, 9));
        assert!(!drop_line(&mut t, 0));
    }
}
