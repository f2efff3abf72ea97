//! A recording that is still being made: read as it grows, from a file a logger is writing
//! or from lines of text arriving on a stream (a pipe, a socket).
//!
//! [`RecordingFeed::grown`] waits until the recording has grown and returns it as a
//! [`LiveRecording`]. Only what was added is read: the new lines of a text log or of a
//! stream ([`imu_io_oars::TextFollower`]), the new rows of an OARS log
//! ([`imu_io_oars::read_oars_after`]); each piece is what a read of the whole would give for
//! those rows, so an update costs time that follows the new samples, not the recording. A
//! log of another kind (a ROS bag or MCAP file, an export folder, a mapped SQLite layout, a
//! log read with a second file or with given poses, a GnssLogger text) is read whole again
//! each time it changes. A feed ends when the stream closes or the file has not changed for
//! the idle time.
//!
//! What can go wrong while a recording is made is said as a [`Warning`] and the feed goes
//! on: a malformed line is left out ([`WarningCode::LineLeftOut`]), a file that stays
//! unreadable is waited for ([`WarningCode::LogUnreadable`]), and a file replaced, rotated
//! or truncated while followed ends the feed with what was read before
//! ([`WarningCode::LogReplaced`]).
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
//! let mut feed = RecordingFeed::lines("stdin", std::io::Cursor::new(text), ReadSettings::with_format(Format::Auto))?;
//! let live = feed.grown()?.expect("the lines so far");
//! assert_eq!(live.log().stream_for(imu_calibrate::SensorKind::Accelerometer).unwrap().len(), 1000);
//! assert!(feed.grown()?.is_none()); // the stream closed
//! assert!(feed.take_warnings().is_empty());
//! let rec = feed.recording()?.expect("what was read"); // analysed whole
//! assert_eq!(rec.segments(imu_calibrate::SensorKind::Accelerometer).len(), 1);
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use std::collections::BTreeMap;
use std::io::{BufRead, Read, Seek};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant, SystemTime};

use imu_io_oars::{Format, GrowingKind, Growth, IoError, Log, ReadOptions, TextFollower};
use imu_model::SensorKind;

use crate::diagnostics::{Warning, WarningCode};
use crate::live::LiveRecording;
use crate::{CalibrateError, ReadSettings, Recording};

/// Seconds of accelerometer data before a recording is returned (the detector's level
/// needs some still samples).
pub const FIRST_ANALYSIS_S: f64 = 3.0;

/// How long lines of a stream are gathered before they are read: per batch, not per line.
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
        follower: TextFollower,
        ended: bool,
    },
    File {
        path: PathBuf,
        watch: Watch,
        reader: FileReader,
    },
}

/// How a followed file is read.
enum FileReader {
    /// Not known yet: the file is too short to tell.
    Undecided,
    /// Its new lines, from `offset` on (`partial`: the bytes of a line not ended yet).
    Text {
        follower: Box<TextFollower>,
        offset: u64,
        partial: Vec<u8>,
    },
    /// Its rows past the rowids read.
    Oars { after: BTreeMap<String, i64> },
    /// Whole again, with the accelerometer's seconds at the last read.
    Whole { last_secs: Option<f64> },
}

/// What a look at a followed file found.
struct Watch {
    follow: FileFollow,
    seen: Option<Signature>,
    changed_at: Instant,
    last_error: Option<Box<CalibrateError>>,
    said_error: bool,
    /// The file's identity (inode) and length at the last good read.
    last_good: Option<(Option<u64>, u64)>,
}

/// What one read gave.
enum Step {
    /// Rows to add, or the whole log again.
    Piece(Growth),
    /// A recording read whole.
    Recording(Box<Recording>),
    /// Nothing new.
    Nothing,
    /// The file cannot be read by its reader, however it grows (its first lines name no
    /// columns, say).
    Failed(CalibrateError),
    /// The end: the stream closed, or the file was replaced or idle.
    Ended,
}

/// A recording read as it grows (see the module's account).
pub struct RecordingFeed {
    name: String,
    settings: ReadSettings,
    source: Source,
    /// What was read before there was enough to analyse.
    pending: Option<Log>,
    live: Option<LiveRecording>,
    warnings: Vec<Warning>,
    /// The first line left out, as the error that left it out.
    first_left_out: Option<IoError>,
}

impl std::fmt::Debug for RecordingFeed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordingFeed")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

/// The accelerometer's span in seconds (0 without one).
pub fn accel_seconds(log: &Log) -> f64 {
    log.stream_for(SensorKind::Accelerometer)
        .and_then(|s| s.span_ns())
        .map_or(0.0, |(a, b)| (b - a) as f64 * 1e-9)
}

impl RecordingFeed {
    /// Lines of text from `reader` (a header line first where the format needs one), read on
    /// a thread of their own; `name` names the stream in messages. The format is
    /// `settings.format`: a column spec, or the automatic reader.
    ///
    /// # Errors
    ///
    /// [`CalibrateError::Thread`] when the system refuses the reading thread.
    pub fn lines(
        name: impl Into<String>,
        reader: impl BufRead + Send + 'static,
        settings: ReadSettings,
    ) -> Result<Self, CalibrateError> {
        let name = name.into();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::Builder::new()
            .name("stream reader".into())
            .spawn(move || {
                for line in reader.lines() {
                    let stop = line.is_err();
                    if tx.send(line).is_err() || stop {
                        break;
                    }
                }
            })
            .map_err(|source| CalibrateError::Thread {
                what: format!("{name}: reading the lines as they come"),
                source,
            })?;
        let format = match &settings.format {
            f @ (Format::Text { .. } | Format::GnssLogger) => f.clone(),
            _ => Format::Auto,
        };
        let follower = TextFollower::new(&name, format, settings.text_rate_hz)
            .unwrap_or_else(|_| unreachable!("a text format"));
        Ok(Self {
            name,
            settings,
            source: Source::Lines {
                lines: rx,
                follower,
                ended: false,
            },
            pending: None,
            live: None,
            warnings: Vec::new(),
            first_left_out: None,
        })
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
                watch: Watch {
                    follow,
                    seen: None,
                    changed_at: Instant::now(),
                    last_error: None,
                    said_error: false,
                    last_good: None,
                },
                reader: FileReader::Undecided,
            },
            pending: None,
            live: None,
            warnings: Vec::new(),
            first_left_out: None,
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
    /// accelerometer data, and returns it; `None` once it has ended.
    pub fn grown(&mut self) -> Result<Option<&mut LiveRecording>, CalibrateError> {
        loop {
            let step = match &self.source {
                Source::Lines { .. } => self.next_lines()?,
                Source::File { .. } => self.next_file()?,
            };
            match step {
                Step::Ended => return Ok(None),
                Step::Nothing => continue,
                Step::Failed(e) => return Err(e),
                Step::Recording(rec) => {
                    if accel_seconds(&rec.log) < FIRST_ANALYSIS_S {
                        continue;
                    }
                    self.live = Some(LiveRecording::from_recording(*rec));
                }
                Step::Piece(Growth::Whole(log)) => {
                    self.live = None;
                    self.pending = Some(log);
                    self.start_when_long_enough()?;
                }
                Step::Piece(Growth::More(log)) => match &mut self.live {
                    Some(live) => live.append(log),
                    None => {
                        match &mut self.pending {
                            Some(p) => p.append(log),
                            None => self.pending = Some(log),
                        }
                        self.start_when_long_enough()?;
                    }
                },
                Step::Piece(_) => unreachable!("no other growth"),
            }
            if self.live.is_some() {
                return Ok(self.live.as_mut());
            }
        }
    }

    /// The recording so far, as the last [`RecordingFeed::grown`] returned it.
    pub fn live(&mut self) -> Option<&mut LiveRecording> {
        self.live.as_mut()
    }

    /// The recording so far, analysed whole (after the feed ended: all it read); `None`
    /// before there was enough to analyse.
    pub fn recording(&mut self) -> Result<Option<&Recording>, CalibrateError> {
        match &mut self.live {
            Some(live) => live.whole().map(Some),
            None => Ok(None),
        }
    }

    /// Analyses what is pending once it holds enough accelerometer data.
    fn start_when_long_enough(&mut self) -> Result<(), CalibrateError> {
        if self
            .pending
            .as_ref()
            .is_some_and(|p| accel_seconds(p) >= FIRST_ANALYSIS_S)
        {
            let log = self.pending.take().unwrap_or_default();
            self.live = Some(LiveRecording::new(
                self.name.clone(),
                log,
                &self.settings.units,
                &self.settings.analysis,
            )?);
        }
        Ok(())
    }

    /// Says the lines left out since the last call (and keeps the first).
    fn say_left_out(
        name: &str,
        follower: &mut TextFollower,
        warnings: &mut Vec<Warning>,
        first: &mut Option<IoError>,
    ) {
        for e in follower.take_left_out() {
            let message = match &e {
                IoError::Parse { line, detail, .. } => {
                    format!("{name}, line {line}: {detail}; the line is left out")
                }
                other => format!("{name}: {other}; the line is left out"),
            };
            warnings.push(Warning::new(WarningCode::LineLeftOut, message));
            first.get_or_insert(e);
        }
    }

    fn next_lines(&mut self) -> Result<Step, CalibrateError> {
        let Source::Lines {
            lines,
            follower,
            ended,
        } = &mut self.source
        else {
            unreachable!("called for a stream")
        };
        if *ended {
            return Ok(Step::Ended);
        }
        let name = &self.name;
        let unreadable = |e: std::io::Error| {
            CalibrateError::Io(IoError::Unreadable {
                path: PathBuf::from(name),
                source: e,
            })
        };
        // Wait for a line, then take every line that comes within LINE_BATCH of it.
        match lines.recv() {
            Ok(line) => follower.push_line(&line.map_err(unreadable)?)?,
            Err(_) => *ended = true,
        }
        let batch_end = Instant::now() + LINE_BATCH;
        while !*ended {
            let wait = batch_end.saturating_duration_since(Instant::now());
            match lines.recv_timeout(wait) {
                Ok(line) => follower.push_line(&line.map_err(unreadable)?)?,
                Err(RecvTimeoutError::Timeout) => break,
                Err(RecvTimeoutError::Disconnected) => *ended = true,
            }
        }
        let growth = if *ended {
            follower.finish()?
        } else {
            follower.take()?
        };
        Self::say_left_out(name, follower, &mut self.warnings, &mut self.first_left_out);
        Ok(match growth {
            Some(g) => Step::Piece(g),
            None if *ended => Step::Ended,
            None => Step::Nothing,
        })
    }

    fn next_file(&mut self) -> Result<Step, CalibrateError> {
        loop {
            let Source::File {
                path,
                watch,
                reader,
            } = &mut self.source
            else {
                unreachable!("called for a file")
            };
            let now = signature(path);
            if watch.seen.as_ref() != Some(&now) {
                watch.seen = Some(now);
                watch.changed_at = Instant::now();
                let said = (&mut self.warnings, &mut self.first_left_out);
                match read_file(path, &self.settings, &self.name, watch, reader, said) {
                    Ok(step) => {
                        watch.last_error = None;
                        watch.said_error = false;
                        if !matches!(step, Step::Nothing) {
                            return Ok(step);
                        }
                    }
                    // A logger may not have written the first rows yet, or be in the middle
                    // of a write: read again when the file changes; said once while it stays
                    // unreadable.
                    Err(e) => {
                        if watch.last_error.is_some() && !watch.said_error {
                            self.warnings.push(Warning::new(
                                WarningCode::LogUnreadable,
                                format!(
                                    "{} cannot be read ({}); waiting for it to change",
                                    path.display(),
                                    e.to_string().replace('\n', " ")
                                ),
                            ));
                            watch.said_error = true;
                        }
                        watch.last_error = Some(Box::new(e));
                    }
                }
            }
            if watch.changed_at.elapsed() >= watch.follow.idle {
                // The lines held to decide the reader by are read now.
                if let FileReader::Text { follower, .. } = reader {
                    let growth = follower.finish();
                    Self::say_left_out(
                        &self.name,
                        follower,
                        &mut self.warnings,
                        &mut self.first_left_out,
                    );
                    if let Some(g) = growth? {
                        return Ok(Step::Piece(g));
                    }
                }
                if let Some(e) = watch.last_error.take() {
                    return Err(CalibrateError::NeverReadable {
                        path: path.clone(),
                        idle_s: watch.follow.idle.as_secs_f64(),
                        source: e,
                    });
                }
                // Not a line read: the file was never readable.
                if self.live.is_none()
                    && self.pending.is_none()
                    && let Some(e) = self.first_left_out.take()
                {
                    return Err(CalibrateError::NeverReadable {
                        path: path.clone(),
                        idle_s: watch.follow.idle.as_secs_f64(),
                        source: Box::new(CalibrateError::Io(e)),
                    });
                }
                return Ok(Step::Ended);
            }
            std::thread::sleep(watch.follow.poll);
        }
    }
}

/// Reads what a followed file has new; an error is the file's state (read again when it
/// changes).
fn read_file(
    path: &Path,
    settings: &ReadSettings,
    name: &str,
    watch: &mut Watch,
    reader: &mut FileReader,
    (warnings, first_left_out): (&mut Vec<Warning>, &mut Option<IoError>),
) -> Result<Step, CalibrateError> {
    let id = inode(path);
    let len = std::fs::metadata(path).map_or(0, |m| m.len());
    if let Some((was_id, was_len)) = watch.last_good
        && (was_id != id || len < was_len)
    {
        warnings.push(replaced(
            path,
            &format!("{was_len} bytes before, {len} now"),
        ));
        return Ok(Step::Ended);
    }
    if matches!(reader, FileReader::Undecided) {
        // An SQLite file is told by its first 16 bytes.
        if !path.is_dir() && len < 16 {
            return Ok(Step::Nothing);
        }
        let whole = settings.with.is_some()
            || settings.poses.is_some()
            || settings.poses_from_column.is_some();
        *reader = match imu_io_oars::growing_kind(path, &settings.format)? {
            _ if whole => FileReader::Whole { last_secs: None },
            GrowingKind::Oars => FileReader::Oars {
                after: BTreeMap::new(),
            },
            GrowingKind::Text => {
                let format = match &settings.format {
                    f @ Format::Text { .. } => f.clone(),
                    _ => Format::Auto,
                };
                FileReader::Text {
                    follower: Box::new(TextFollower::new(path, format, settings.text_rate_hz)?),
                    offset: 0,
                    partial: Vec::new(),
                }
            }
            _ => FileReader::Whole { last_secs: None },
        };
    }
    let step = match reader {
        FileReader::Undecided => Step::Nothing,
        FileReader::Text {
            follower,
            offset,
            partial,
        } => {
            let mut f = std::fs::File::open(path).map_err(|e| unreadable(path, e))?;
            f.seek(std::io::SeekFrom::Start(*offset + partial.len() as u64))
                .map_err(|e| unreadable(path, e))?;
            f.read_to_end(partial).map_err(|e| unreadable(path, e))?;
            // Whole lines only; a `\r` last may be the first half of a `\r\n`.
            let cut = partial
                .iter()
                .rposition(|b| *b == b'\n')
                .map_or(0, |i| i + 1)
                .max(
                    partial
                        .iter()
                        .rposition(|b| *b == b'\r')
                        .filter(|&i| i + 1 < partial.len())
                        .map_or(0, |i| i + 1),
                );
            let text = std::str::from_utf8(&partial[..cut]).map_err(|e| {
                let at = e.valid_up_to();
                IoError::NotText {
                    path: path.to_path_buf(),
                    offset: (*offset as usize) + at,
                    value: partial[at],
                }
            })?;
            // What the follower cannot read will not read later either.
            let pushed = follower.push_text(text);
            *offset += cut as u64;
            partial.drain(..cut);
            let growth = pushed.and_then(|()| follower.take());
            RecordingFeed::say_left_out(name, follower, warnings, first_left_out);
            match growth {
                Ok(g) => g.map_or(Step::Nothing, Step::Piece),
                Err(e) => Step::Failed(e.into()),
            }
        }
        FileReader::Oars { after } => {
            let opts = ReadOptions {
                text_rate_hz: settings.text_rate_hz,
                ..ReadOptions::default()
            };
            let log = oars_rows_after(path, &opts, after)?;
            if log.streams.is_empty() && log.events.is_empty() && log.location.is_empty() {
                Step::Nothing
            } else {
                Step::Piece(Growth::More(log))
            }
        }
        FileReader::Whole { last_secs } => {
            let rec = Recording::read(path, settings)?;
            let secs = accel_seconds(&rec.log);
            if let Some(was) = *last_secs
                && secs + 1.0 < was
            {
                warnings.push(replaced(
                    path,
                    &format!("{was:.1} s of accelerometer data before, {secs:.1} s now"),
                ));
                return Ok(Step::Ended);
            }
            *last_secs = Some(secs);
            Step::Recording(Box::new(rec))
        }
    };
    watch.last_good = Some((id, len));
    Ok(step)
}

#[cfg(feature = "sqlite")]
fn oars_rows_after(
    path: &Path,
    opts: &ReadOptions<'_>,
    after: &mut BTreeMap<String, i64>,
) -> Result<Log, CalibrateError> {
    Ok(imu_io_oars::read_oars_after(path, opts, after)?)
}

#[cfg(not(feature = "sqlite"))]
fn oars_rows_after(
    path: &Path,
    _: &ReadOptions<'_>,
    _: &mut BTreeMap<String, i64>,
) -> Result<Log, CalibrateError> {
    Err(IoError::SqliteDisabled(path.to_path_buf()).into())
}

/// That the file was replaced, rotated or truncated (`how`: what changed).
fn replaced(path: &Path, how: &str) -> Warning {
    Warning::new(
        WarningCode::LogReplaced,
        format!(
            "{} was replaced or truncated while followed ({how}): the session ends here, with what was read before",
            path.display()
        ),
    )
}

fn unreadable(path: &Path, e: std::io::Error) -> CalibrateError {
    CalibrateError::Io(IoError::Unreadable {
        path: path.to_path_buf(),
        source: e,
    })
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
