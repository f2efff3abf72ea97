//! The error type of `imu-io-oars`.

use std::path::PathBuf;

/// What can go wrong reading or writing a log.
///
/// ```
/// use imu_io_oars::{read_log, Format, IoError, ReadOptions};
/// let err = read_log("/no/such/file.sqlite", Format::Auto, &ReadOptions::default()).unwrap_err();
/// assert!(matches!(err, IoError::NotFound(_)));
/// ```
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IoError {
    /// The path does not exist.
    #[error("{0}: no such file or folder")]
    NotFound(PathBuf),
    /// The file exists but cannot be opened or read (permissions, a lock, a link loop).
    #[error("{path}: cannot read it ({source}){}", unreadable_hint(source))]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A text log that is not UTF-8 text.
    #[error(
        "{path}: not UTF-8 text (invalid byte 0x{value:02x} at byte offset {offset}); a text log must be UTF-8 (or ASCII): convert it, e.g. `iconv -f latin1 -t utf-8`"
    )]
    NotText {
        /// The file.
        path: PathBuf,
        /// Offset of the first invalid byte.
        offset: usize,
        /// That byte.
        value: u8,
    },
    /// The file is not an SQLite database.
    #[error(
        "{0}: not an SQLite database; name the log's format (oars, sensor-logger, gnsslogger, or text with its column layout)"
    )]
    NotSqlite(PathBuf),
    /// A folder that holds no log this crate recognises.
    #[error(
        "{0} is a folder without a Sensor Logger stream (TotalAcceleration.csv, Gyroscope.csv or their Uncalibrated files): give a log file, or name the log's format"
    )]
    FolderWithoutLog(PathBuf),
    /// An SQLite database given as text.
    #[error(
        "{0} is an SQLite database, not text: read it as an OARS log (or let the format be found)"
    )]
    SqliteAsText(PathBuf),
    /// An SQLite database on standard input (or another pipe): SQLite reads files only.
    #[error(
        "{0}: an SQLite database on a pipe, which SQLite cannot read (it needs a file it can seek in): save it to a file and give that file's name"
    )]
    SqliteOnPipe(PathBuf),
    /// Text columns without a time base.
    #[error("{}", if *index_column {
        "a sample-index column needs the sample rate to be a time base"
    } else {
        "no time column: give the sample rate, or a time column (t, t_ms, t_ns)"
    })]
    NoTimeBase {
        /// Whether a sample-index column was given (which a sample rate turns into times).
        index_column: bool,
    },
    /// Text whose columns no header line names, read without a column layout.
    #[error("{}: no header line names the columns (such as `t,ax,ay,az`){}: give the column layout{}{}",
        path.display(),
        fields.map_or(String::new(), |n| format!("; its lines hold {n} numbers{}", if *index_column { ", the first counting the samples" } else if *time_column { ", the first increasing as a time does" } else { ", none increasing as a time does" })),
        proposal.as_ref().map_or(" (e.g. t,ax,ay,az)".to_string(), |p| format!(", likely `{p}`")),
        if *needs_rate { ", and the sample rate, since no column is a time" } else { "" })]
    NoColumnNames {
        /// The text.
        path: PathBuf,
        /// The numbers on each of its first lines, where they agree.
        fields: Option<usize>,
        /// Whether the first column increases as a time does.
        time_column: bool,
        /// Whether the first column counts the samples (0, 1, 2, ...): a sample index.
        index_column: bool,
        /// The likely column layout (`t,ax,ay,az,gx,gy,gz`; `_` for a column it cannot
        /// tell).
        proposal: Option<String>,
        /// The layout proposed has no time column, and no sample rate was given.
        needs_rate: bool,
    },
    /// Text given for a format that is read from files only.
    #[error(
        "{0}: this format is read from a file, not from text; give the text's column layout, or a header line"
    )]
    NotFromText(PathBuf),
    /// The database file is damaged.
    #[error(
        "{path}: the SQLite database is corrupt or truncated ({detail}); copy the log from the phone again"
    )]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// SQLite's message.
        detail: String,
    },
    /// A required table is missing.
    #[error(
        "{path}: no `{table}` table; found tables: {found}. Is this an OARS log? A logger with other names can be read through a mapping file"
    )]
    MissingTable {
        /// The file.
        path: PathBuf,
        /// The table.
        table: String,
        /// The tables that are there.
        found: String,
    },
    /// A table lacks required columns.
    #[error("{path}: table `{table}` lacks column(s) {missing}; it has {found}")]
    MissingColumns {
        /// The file.
        path: PathBuf,
        /// The table.
        table: String,
        /// The missing columns.
        missing: String,
        /// The columns it has.
        found: String,
    },
    /// A table with no usable rows.
    #[error("{path}: table `{table}` has no rows with finite values")]
    EmptyTable {
        /// The file.
        path: PathBuf,
        /// The table.
        table: String,
    },
    /// A value of the wrong type.
    #[error("{path}: table `{table}` row {row} column `{column}`: {detail}")]
    BadValue {
        /// The file.
        path: PathBuf,
        /// The table.
        table: String,
        /// 1-based row number.
        row: usize,
        /// The column.
        column: String,
        /// What was wrong.
        detail: String,
    },
    /// A malformed number or line in a text file.
    #[error("{path}:{line}: column {column}: {detail}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// 1-based column number (or a name).
        column: String,
        /// What was wrong.
        detail: String,
    },
    /// A format name no reader has, or one that needs more than its name.
    #[error("{0}")]
    UnknownFormat(String),
    /// A column specification or mapping that cannot be used.
    #[error("invalid column specification or mapping: {0}")]
    Spec(String),
    /// A file or folder that is not what the reader needs (an SQLite file given as text, a
    /// file given as an export folder, a log without the records calibration needs).
    #[error("{0}")]
    Unusable(String),
    /// The output file exists already.
    #[error("{0}: exists already; choose another output or remove it first")]
    OutputExists(PathBuf),
    /// An SQLite log, but this build of the crate was made without its `sqlite` feature.
    #[error(
        "{0}: an SQLite log, and this build reads none (it was built without the `sqlite` feature of imu-io-oars): enable the feature, or export the log as text"
    )]
    SqliteDisabled(PathBuf),
    /// An SQLite log with a hot journal: a writer stopped mid-transaction, and the journal
    /// must be rolled back before the log reads consistently, which a read-only reader
    /// cannot do.
    #[error(
        "{0}: a program stopped while writing this log and left its journal (the `-journal` file beside it), which must be rolled back before the log can be read; this reader opens logs read-only and never does that itself: open the log once with the logger, or with `sqlite3 LOG 'PRAGMA quick_check'` (which rolls the journal back), then try again"
    )]
    HotJournal(PathBuf),
    /// A text log longer than [`crate::MAX_TEXT_BYTES`].
    #[error(
        "{path}: longer than {} GiB of text, the most this reader takes; split it (e.g. `split -l 50000000`), or convert it to SQLite",
        limit_bytes >> 30
    )]
    TextTooLong {
        /// The file (`-` for standard input).
        path: PathBuf,
        /// The limit, bytes.
        limit_bytes: u64,
    },
    /// The disk is full.
    #[error("{0}: no space left on the device")]
    DiskFull(PathBuf),
    /// A ROS bag this build cannot read (built without the `ros` feature).
    #[error(
        "{0}: a ROS bag or MCAP file, and this build reads none (it was built without the `ros` feature of imu-io-oars): enable the feature"
    )]
    RosDisabled(PathBuf),
    /// A ROS bag or MCAP file that cannot be read (damaged, truncated, compressed by file).
    #[error("{path}: {detail}")]
    Ros {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        detail: String,
    },
    /// The topic to read is not there, or must be named.
    #[error("{path}: {detail}{}", imu_topics_text(imu_topics))]
    RosTopic {
        /// The bag.
        path: PathBuf,
        /// What is wrong.
        detail: String,
        /// The bag's `sensor_msgs/Imu` topics.
        imu_topics: Vec<String>,
    },
    /// Any other SQLite error.
    #[cfg(feature = "sqlite")]
    #[error("{path}: SQLite: {source}")]
    Sqlite {
        /// The file.
        path: PathBuf,
        /// rusqlite's error.
        source: rusqlite::Error,
    },
    /// Two files of one recording both hold a stream of this kind.
    #[error(
        "both files have the {kind} stream; the second file of a recording may only add streams the first lacks"
    )]
    DuplicateStream {
        /// The stream kind.
        kind: crate::StreamKind,
    },
    /// Any other I/O error while writing.
    #[error("{path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// What to do about an unreadable file, by the operating system's reason.
fn unreadable_hint(e: &std::io::Error) -> &'static str {
    use std::io::ErrorKind;
    match e.kind() {
        ErrorKind::PermissionDenied => "; check the file's permissions",
        ErrorKind::IsADirectory => "; give a file, or name the folder's format",
        ErrorKind::ResourceBusy | ErrorKind::WouldBlock => {
            "; another program holds it locked: try again when it is done"
        }
        _ if e.raw_os_error() == Some(40) => "; a symbolic link points (through others) to itself",
        _ => "",
    }
}

/// The error for a file the operating system would not open or read.
pub(crate) fn unreadable(path: &std::path::Path, e: std::io::Error) -> IoError {
    if e.kind() == std::io::ErrorKind::NotFound {
        IoError::NotFound(path.to_path_buf())
    } else {
        IoError::Unreadable {
            path: path.to_path_buf(),
            source: e,
        }
    }
}

impl IoError {
    #[cfg(feature = "sqlite")]
    pub(crate) fn sqlite(path: &std::path::Path, e: rusqlite::Error) -> Self {
        use rusqlite::ErrorCode;
        let p = path.to_path_buf();
        match &e {
            // SQLITE_READONLY_ROLLBACK: a hot journal, and a read-only connection.
            rusqlite::Error::SqliteFailure(f, _) if f.extended_code.get() == 776 => {
                IoError::HotJournal(p)
            }
            rusqlite::Error::SqliteFailure(f, msg) => match f.code {
                ErrorCode::NotADatabase => IoError::NotSqlite(p),
                ErrorCode::DiskFull => IoError::DiskFull(p),
                ErrorCode::DatabaseCorrupt => IoError::Corrupt {
                    path: p,
                    detail: msg
                        .clone()
                        .unwrap_or_else(|| "database disk image is malformed".into()),
                },
                ErrorCode::DatabaseBusy | ErrorCode::DatabaseLocked => IoError::Unreadable {
                    path: p,
                    source: std::io::Error::new(
                        std::io::ErrorKind::ResourceBusy,
                        "the database is locked",
                    ),
                },
                ErrorCode::PermissionDenied => IoError::Unreadable {
                    path: p,
                    source: std::io::Error::from(std::io::ErrorKind::PermissionDenied),
                },
                ErrorCode::CannotOpen => IoError::Unreadable {
                    path: p,
                    source: std::io::Error::other(
                        msg.clone()
                            .unwrap_or_else(|| "SQLite cannot open it".to_string()),
                    ),
                },
                _ => IoError::Sqlite { path: p, source: e },
            },
            _ => IoError::Sqlite { path: p, source: e },
        }
    }
}

/// "; its Imu topics: /a, /b" (or that it has none).
fn imu_topics_text(topics: &[String]) -> String {
    match topics {
        [] => String::new(),
        t => format!("; its sensor_msgs/Imu topics: {}", t.join(", ")),
    }
}
