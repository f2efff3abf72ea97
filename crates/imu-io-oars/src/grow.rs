//! Reading a log while it is written: text taken a line at a time as it arrives
//! ([`TextFollower`]), an OARS log's rows past those read already
//! ([`read_oars_after`](crate::read_oars_after)). Each piece read is what a read of the
//! whole would give for those rows, to be added to what was read before with
//! [`Log::append`].

use std::path::{Path, PathBuf};

use crate::table::TextTable;
use crate::text::{self, ColumnSpec, Separator};
use crate::{Format, IoError, Log};

/// A text log read as its lines arrive (from a pipe, or a file a logger appends to).
///
/// The reader is decided once, from the first lines, as a read of the whole text decides it
/// (the separator from the first five; with [`Format::Auto`] the columns from the header and
/// the time unit from the first 64 rows), and every later line is read by it: the rows of
/// each piece are the rows a read of the whole text gives. A line that does not read is
/// left out and kept as its error ([`TextFollower::take_left_out`]); the lines after it are
/// read on. A GnssLogger text (rows of many kinds) is read whole again as it grows.
///
/// ```
/// use imu_io_oars::{Format, Growth, StreamKind, TextFollower};
/// let mut f = TextFollower::new("stdin", Format::Auto, None)?;
/// f.push_line("t,ax,ay,az")?;
/// for i in 0..100 {
///     f.push_line(&format!("{},0,0,9.81", i as f64 / 100.0))?;
/// }
/// f.push_line("0.99,0,zero,9.81")?; // left out, said
/// let Some(Growth::More(log)) = f.take()? else { panic!() };
/// assert_eq!(log.streams[&StreamKind::Accelerometer].len(), 100);
/// assert_eq!(f.take_left_out().len(), 1);
/// f.push_line("1.00,0,0,9.81")?;
/// let Some(Growth::More(more)) = f.take()? else { panic!() };
/// assert_eq!(more.streams[&StreamKind::Accelerometer].timestamps_ns, vec![1_000_000_000]);
/// # Ok::<(), imu_io_oars::IoError>(())
/// ```
pub struct TextFollower {
    name: PathBuf,
    format: Format,
    rate_hz: Option<f64>,
    state: State,
    line_no: usize,
    /// Whether the last text pushed ended in `\r` (a `\n` first in the next ends that line).
    after_cr: bool,
    left_out: Vec<IoError>,
}

enum State {
    /// Lines held until there are enough to decide the reader from, with how many of them
    /// hold data or a header.
    Undecided {
        lines: Vec<(usize, String)>,
        content: usize,
    },
    /// A table, and how it is read (for [`Log::format`]).
    Table {
        table: Box<TextTable>,
        described: String,
    },
    /// A GnssLogger text: held whole, read whole again, and whether it grew since.
    Whole { text: String, grown: bool },
}

/// What a [`TextFollower`] read since it was last asked.
#[derive(Debug)]
#[non_exhaustive]
pub enum Growth {
    /// The rows that came since, to append ([`Log::append`]).
    More(Log),
    /// The whole log again (a text read whole as it grows), to take instead.
    Whole(Log),
}

/// The rows of a header table the time unit is judged from, and its header line.
const HEADER_AND_ROWS: usize = 65;

impl TextFollower {
    /// A follower of text named `name` in messages, read by `format` ([`Format::Text`],
    /// [`Format::Auto`] or [`Format::GnssLogger`]); `rate_hz` is the time base of an
    /// [`Format::Auto`] table without a time column.
    pub fn new(
        name: impl AsRef<Path>,
        format: Format,
        rate_hz: Option<f64>,
    ) -> Result<Self, IoError> {
        let name = name.as_ref().to_path_buf();
        let state = match &format {
            Format::Text { .. } | Format::Auto => State::Undecided {
                lines: Vec::new(),
                content: 0,
            },
            Format::GnssLogger => State::Whole {
                text: String::new(),
                grown: false,
            },
            _ => return Err(IoError::NotFromText(name)),
        };
        Ok(Self {
            name,
            format,
            rate_hz,
            state,
            line_no: 0,
            after_cr: false,
            left_out: Vec::new(),
        })
    }

    /// Takes the next line (without its line end). Fails only when the text cannot be read
    /// at all (its first lines name no columns, say); a line that does not read is left
    /// out ([`TextFollower::take_left_out`]).
    pub fn push_line(&mut self, line: &str) -> Result<(), IoError> {
        self.line_no += 1;
        let no = self.line_no;
        let line = if no == 1 {
            line.strip_prefix('\u{feff}').unwrap_or(line)
        } else {
            line
        };
        match &mut self.state {
            State::Table { table, .. } => {
                if let Err(e) = table.push(no, line) {
                    self.left_out.push(e);
                }
                Ok(())
            }
            State::Whole { text, grown } => {
                text.push_str(line);
                text.push('\n');
                *grown = true;
                Ok(())
            }
            State::Undecided { lines, content } => {
                lines.push((no, line.to_string()));
                *content += usize::from(text::is_content(line));
                let enough = match self.format {
                    Format::Auto => HEADER_AND_ROWS,
                    _ => text::SEPARATOR_LINES,
                };
                if *content >= enough {
                    self.decide()?;
                }
                Ok(())
            }
        }
    }

    /// Takes whole lines of text: `text` ends where a line ends (a `\n`, `\r\n` or lone
    /// `\r`; a `\r` last and a `\n` first in the next text are one line end).
    pub fn push_text(&mut self, text: &str) -> Result<(), IoError> {
        let rest = match self.after_cr {
            true => text.strip_prefix('\n').unwrap_or(text),
            false => text,
        };
        self.after_cr = text.ends_with('\r');
        crate::files::for_each_line_range(rest, |range| self.push_line(&rest[range]))
    }

    /// The lines taken so far.
    pub fn lines(&self) -> usize {
        self.line_no
    }

    /// The lines left out since the last call, each as the error that left it out.
    pub fn take_left_out(&mut self) -> Vec<IoError> {
        std::mem::take(&mut self.left_out)
    }

    /// What was read since the last call; `None` while nothing new was read, or the reader
    /// is not decided yet (too few lines).
    pub fn take(&mut self) -> Result<Option<Growth>, IoError> {
        match &mut self.state {
            State::Undecided { .. } => Ok(None),
            State::Table { table, described } => {
                let mut log = table.take();
                if log.streams.is_empty() && log.findings.is_empty() {
                    return Ok(None);
                }
                log.format = described.clone();
                Ok(Some(Growth::More(log)))
            }
            State::Whole { text, grown } => {
                if !*grown {
                    return Ok(None);
                }
                *grown = false;
                let mut log = crate::read_log_text(&self.name, text, Format::GnssLogger)?;
                if log.format.is_empty() {
                    log.format = "GnssLogger text".into();
                }
                Ok(Some(Growth::Whole(log)))
            }
        }
    }

    /// At the end of the text: decides the reader with the lines there are, and returns
    /// what was read since the last call (as [`TextFollower::take`]).
    pub fn finish(&mut self) -> Result<Option<Growth>, IoError> {
        if matches!(self.state, State::Undecided { .. }) {
            self.decide()?;
        }
        self.take()
    }

    /// Decides the reader from the lines held, and reads them by it.
    fn decide(&mut self) -> Result<(), IoError> {
        let State::Undecided { lines, .. } = &mut self.state else {
            return Ok(());
        };
        let lines = std::mem::take(lines);
        let head: String = lines.iter().flat_map(|(_, l)| [l.as_str(), "\n"]).collect();
        let (spec, rate_hz, described) = match &self.format {
            Format::Text { spec, rate_hz } => {
                (spec.clone(), *rate_hz, format!("text, columns {spec}"))
            }
            _ if crate::csvlike::looks_like_gnsslogger(&head) => {
                self.state = State::Whole {
                    text: head,
                    grown: true,
                };
                return Ok(());
            }
            _ => match crate::header_spec(&self.name, &head) {
                Some(spec) => {
                    let (spec, note) = text::header_time_unit(&head, spec);
                    let described = format!("text, columns {spec} from its header{note}");
                    (spec, self.rate_hz, described)
                }
                None => return Err(text::no_column_names(&self.name, &head, self.rate_hz)),
            },
        };
        text::check_time_base(&spec, rate_hz)?;
        let sep = Separator::of_lines(lines.iter().map(|(_, l)| l.as_str()));
        let mut table = TextTable::new(&self.name, &spec, rate_hz, sep);
        for (no, line) in &lines {
            if let Err(e) = table.push(*no, line) {
                self.left_out.push(e);
            }
        }
        self.state = State::Table {
            table: Box::new(table),
            described,
        };
        Ok(())
    }

    /// The column spec the text is read by, once decided (none for a GnssLogger text).
    pub fn spec(&self) -> Option<&ColumnSpec> {
        match &self.state {
            State::Table { table, .. } => Some(table.spec()),
            _ => None,
        }
    }
}

impl std::fmt::Debug for TextFollower {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TextFollower")
            .field("name", &self.name)
            .field("lines", &self.line_no)
            .finish_non_exhaustive()
    }
}

/// How a log a logger is writing can be read as it grows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum GrowingKind {
    /// An OARS SQLite log: its new rows ([`crate::read_oars_after`]).
    Oars,
    /// A text table: its new lines ([`TextFollower`]).
    Text,
    /// Any other (a ROS bag, an export folder, a mapped layout): read whole again.
    Whole,
}

/// How the log at `path`, read by `format`, can be read as it grows (the reader
/// [`crate::read_log`] would choose for it).
pub fn growing_kind(path: &Path, format: &Format) -> Result<GrowingKind, IoError> {
    Ok(match format {
        Format::Oars => GrowingKind::Oars,
        Format::Text { .. } => GrowingKind::Text,
        Format::Auto => {
            if crate::ros_kind(path).is_some() || path.is_dir() {
                GrowingKind::Whole
            } else if crate::files::probe(path)? {
                GrowingKind::Oars
            } else if path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("zip"))
            {
                GrowingKind::Whole
            } else {
                GrowingKind::Text
            }
        }
        _ => GrowingKind::Whole,
    })
}
