//! A command's outputs, written safely and all together.
//!
//! The rules (each front end states them in its own words):
//!
//! - An output never replaces an input: every file a command reads is registered with
//!   [`OutputSet::input`] before anything is read (an SQLite log's `-wal`, `-shm` and
//!   `-journal` files with it, and a folder's files), and an output that is one of them
//!   (after resolving links), or is named as an SQLite side file of one (existing or not:
//!   SQLite would take it for the log's journal), is refused before anything is written.
//! - An output is a regular file or does not exist yet: a device, a FIFO or a socket is
//!   refused even where replacing is allowed (it would be replaced by a regular file).
//! - Outputs appear complete, and all of a command's together, or not at all: each is
//!   staged in a fresh hidden folder beside its target ([`OutputSet::stage`]), and
//!   [`OutputSet::commit`] syncs and moves every one into place only after the whole command
//!   succeeded. Dropping the set without committing removes the staging; so does
//!   [`remove_staged`] (for a signal handler), which waits for a commit under way to finish,
//!   so that an interrupted command leaves either none of its outputs or all of them.
//! - An existing output is kept unless replacing was allowed ([`OutputSet::new`]); even then
//!   never an input.
//!
//! ```
//! use imu_calibrate::output::OutputSet;
//! let dir = tempfile::tempdir().unwrap();
//! let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
//! let mut outputs = OutputSet::new(false);
//! std::fs::write(outputs.stage(&a)?, "{}")?;
//! std::fs::write(outputs.stage(&b)?, "[]")?;
//! assert!(!a.exists() && !b.exists()); // nothing until the command succeeded
//! outputs.commit(|_| Ok(()))?;
//! assert_eq!(std::fs::read_to_string(&b)?, "[]");
//! // Now both exist: a second command may not replace them.
//! assert!(OutputSet::new(false).check(&a).is_err());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Why an output cannot be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// An empty output path.
    #[error("an output path is empty")]
    Empty,
    /// Standard output named as two outputs.
    #[error("`-` (standard output) named as two outputs of one command")]
    StdoutTwice,
    /// Standard output named for a folder of outputs.
    #[error("`-` (standard output) cannot take a folder of files: give a folder")]
    StdoutFolder,
    /// The same file named as two outputs.
    #[error("{0}: named as two outputs of one command")]
    NamedTwice(PathBuf),
    /// The output is one of the command's inputs.
    #[error(
        "{out}: this output is the input {input}; refusing to overwrite what the command reads (choose another output)"
    )]
    IsInput {
        /// The output.
        out: PathBuf,
        /// The input it is.
        input: PathBuf,
    },
    /// The output is named as an SQLite side file of an input.
    #[error(
        "{out}: this is the name of the SQLite {side} file of the input {input}; SQLite would take it for the log's own and break or delete it (choose another output)"
    )]
    SideFileOfInput {
        /// The output.
        out: PathBuf,
        /// `journal`, `wal` or `shm`.
        side: &'static str,
        /// The input.
        input: PathBuf,
    },
    /// The output is a folder.
    #[error("{0}: is a folder; give a file name for this output")]
    IsFolder(PathBuf),
    /// A folder output is a file.
    #[error("{0}: exists and is not a folder; give a folder for these outputs")]
    NotAFolder(PathBuf),
    /// The output exists and is not a regular file.
    #[error(
        "{out}: is a {kind}, not a regular file; an output is written as a new regular file, which would replace it (give a file name, or `-` for standard output)"
    )]
    NotRegular {
        /// The output.
        out: PathBuf,
        /// What it is: `character device`, `FIFO`, ...
        kind: &'static str,
    },
    /// The output exists and replacing was not allowed.
    #[error("{0}: exists already; choose another output, remove it, or allow replacing it")]
    Exists(PathBuf),
    /// The output appeared while the command ran.
    #[error("{0}: appeared while the command ran; nothing written")]
    Appeared(PathBuf),
    /// The output's folder does not exist.
    #[error("{out}: the folder {folder} does not exist")]
    NoFolder {
        /// The output.
        out: PathBuf,
        /// Its folder.
        folder: PathBuf,
    },
    /// Staging or moving an output failed.
    #[error("writing {path}: {source}")]
    Io {
        /// The output.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The writer left no staged file.
    #[error("{0}: the writer produced no file")]
    NothingStaged(PathBuf),
}

impl OutputError {
    fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// The staging folders of every set not yet committed or dropped.
static STAGING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Whether a set was committed in this process (set under the [`STAGING`] lock).
static COMMITTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether an output set of this process was committed: after [`remove_staged`], whether an
/// interrupted command had written its outputs (all of them) or none.
pub fn any_committed() -> bool {
    COMMITTED.load(std::sync::atomic::Ordering::SeqCst)
}

/// Removes every staged output of the process (for a signal handler, before it exits); a
/// commit under way finishes first. Returns whether anything staged was removed.
pub fn remove_staged() -> bool {
    let Ok(dirs) = STAGING.lock() else {
        return false;
    };
    let any = !dirs.is_empty();
    for d in dirs.iter() {
        let _ = std::fs::remove_dir_all(d);
    }
    any
}

fn register(dir: &Path) {
    if let Ok(mut v) = STAGING.lock() {
        v.push(dir.to_path_buf());
    }
}

fn unregister(dirs: &[&Path]) {
    if let Ok(mut v) = STAGING.lock() {
        v.retain(|d| !dirs.contains(&d.as_path()));
    }
}

/// Whether a path names standard output (`-`).
pub fn is_stdout(p: &Path) -> bool {
    p.as_os_str() == "-"
}

/// One staged output.
#[derive(Debug)]
struct Staged {
    out: PathBuf,
    folder: tempfile::TempDir,
    file: PathBuf,
}

/// A command's inputs and outputs: the checks before anything is written, the staging, and
/// the commit of all outputs together.
#[derive(Debug)]
pub struct OutputSet {
    inputs: Vec<(PathBuf, same_file::Handle)>,
    /// The resolved path of every input's SQLite side files: (side file, `journal`.., input).
    side_names: Vec<(PathBuf, &'static str, PathBuf)>,
    outputs: Vec<PathBuf>,
    /// Folders of outputs that do not exist yet: made at the commit.
    new_folders: Vec<PathBuf>,
    staged: Vec<Staged>,
    replace: bool,
}

impl OutputSet {
    /// A set with no inputs yet; `replace` allows replacing existing outputs (never an
    /// input, never a special file).
    pub fn new(replace: bool) -> Self {
        Self {
            inputs: Vec::new(),
            side_names: Vec::new(),
            outputs: Vec::new(),
            new_folders: Vec::new(),
            staged: Vec::new(),
            replace,
        }
    }

    /// Registers a file (or folder) the command reads. A path that does not exist is
    /// skipped (the reader reports it), but the names of its SQLite side files are
    /// reserved all the same; a folder's files are added.
    pub fn input(&mut self, path: &Path) -> &mut Self {
        if is_stdout(path) {
            return self;
        }
        let mut add = |p: &Path| {
            if let Ok(h) = same_file::Handle::from_path(p) {
                self.inputs.push((p.to_path_buf(), h));
            }
        };
        add(path);
        for side in ["-wal", "-shm", "-journal"] {
            let mut s = path.as_os_str().to_owned();
            s.push(side);
            add(Path::new(&s));
        }
        if path.is_dir()
            && let Ok(entries) = std::fs::read_dir(path)
        {
            for e in entries.flatten() {
                add(&e.path());
            }
        }
        // As given and with links resolved: SQLite names the side files after either.
        let mut bases = vec![resolved(path)];
        if let Ok(c) = std::fs::canonicalize(path) {
            bases.push(Some(c));
        }
        for base in bases.into_iter().flatten() {
            for (suffix, side) in [("-journal", "journal"), ("-wal", "wal"), ("-shm", "shm")] {
                let mut s = base.as_os_str().to_owned();
                s.push(suffix);
                self.side_names
                    .push((PathBuf::from(s), side, path.to_path_buf()));
            }
        }
        self
    }

    /// Registers an optional input.
    pub fn maybe_input(&mut self, path: Option<&Path>) -> &mut Self {
        if let Some(p) = path {
            self.input(p);
        }
        self
    }

    /// Checks an output path before any work: refuses an input or an input's SQLite side
    /// file, a folder, a special file, an existing file unless replacing is allowed, the
    /// same output named twice, and a missing folder.
    pub fn check(&mut self, out: &Path) -> Result<(), OutputError> {
        if out.as_os_str().is_empty() {
            return Err(OutputError::Empty);
        }
        if is_stdout(out) {
            if self.outputs.iter().any(|o| is_stdout(o)) {
                return Err(OutputError::StdoutTwice);
            }
            self.outputs.push(out.to_path_buf());
            return Ok(());
        }
        // Before anything opens it: opening a FIFO waits for a writer.
        if let Some(kind) = special_kind(out) {
            return Err(OutputError::NotRegular {
                out: out.to_path_buf(),
                kind,
            });
        }
        self.refuse_input(out)?;
        if out.is_dir() {
            return Err(OutputError::IsFolder(out.to_path_buf()));
        }
        if self.outputs.iter().any(|o| o == out) {
            return Err(OutputError::NamedTwice(out.to_path_buf()));
        }
        if !self.replace && out.symlink_metadata().is_ok() {
            return Err(OutputError::Exists(out.to_path_buf()));
        }
        let folder = parent_of(out);
        if !folder.is_dir() && !self.new_folders.contains(&folder) {
            return Err(OutputError::NoFolder {
                out: out.to_path_buf(),
                folder,
            });
        }
        self.outputs.push(out.to_path_buf());
        Ok(())
    }

    /// Checks a folder of outputs (each file in it is checked as it is staged): it may
    /// exist, must be a folder, and must not be an input. One that does not exist is made
    /// at the commit (its parent must exist), so a command that fails leaves none.
    pub fn check_folder(&mut self, dir: &Path) -> Result<(), OutputError> {
        if is_stdout(dir) {
            return Err(OutputError::StdoutFolder);
        }
        // Before anything opens it: opening a FIFO waits for a writer.
        if special_kind(dir).is_some() {
            return Err(OutputError::NotAFolder(dir.to_path_buf()));
        }
        self.refuse_input(dir)?;
        if dir.exists() && !dir.is_dir() {
            return Err(OutputError::NotAFolder(dir.to_path_buf()));
        }
        if !dir.exists() {
            let parent = parent_of(dir);
            if !parent.is_dir() {
                return Err(OutputError::NoFolder {
                    out: dir.to_path_buf(),
                    folder: parent,
                });
            }
            self.new_folders.push(dir.to_path_buf());
        }
        Ok(())
    }

    /// Whether one of the outputs is standard output (so that the command prints nothing
    /// else there).
    pub fn stdout_taken(&self) -> bool {
        self.outputs.iter().any(|o| is_stdout(o))
    }

    /// The path to write `out`'s contents to: a file in a fresh hidden folder beside `out`
    /// (for standard output, in the temporary folder), moved into place by
    /// [`OutputSet::commit`]. `out` is checked first if it was not.
    pub fn stage(&mut self, out: &Path) -> Result<PathBuf, OutputError> {
        if !self.outputs.iter().any(|o| o == out) {
            self.check(out)?;
        }
        let (folder, name) = if is_stdout(out) {
            let f = tempfile::Builder::new()
                .prefix(".imu-calib-")
                .tempdir()
                .map_err(|e| OutputError::io(out, e))?;
            (f, std::ffi::OsString::from("stdout"))
        } else {
            let name = out
                .file_name()
                .ok_or_else(|| OutputError::IsFolder(out.to_path_buf()))?
                .to_owned();
            // In a folder made at the commit: staged beside that folder.
            let folder = parent_of(out);
            let beside = if self.new_folders.contains(&folder) {
                parent_of(&folder)
            } else {
                folder
            };
            let f = tempfile::Builder::new()
                .prefix(".imu-calib-")
                .tempdir_in(beside)
                .map_err(|e| OutputError::io(out, e))?;
            (f, name)
        };
        register(folder.path());
        let file = folder.path().join(name);
        self.staged.push(Staged {
            out: out.to_path_buf(),
            folder,
            file: file.clone(),
        });
        Ok(file)
    }

    /// Moves every staged output into place, all together: each synced, checked again
    /// (an input, or a file that appeared meanwhile where replacing is not allowed, stops
    /// the commit before anything is moved), then renamed (or linked, so that a file made
    /// meanwhile is never replaced). A move that fails undoes the moves before it (each
    /// replaced file is kept as a hard link until the last move is done). Standard output's
    /// contents go to `stdout`, last.
    pub fn commit(
        mut self,
        mut stdout: impl FnMut(&[u8]) -> std::io::Result<()>,
    ) -> Result<(), OutputError> {
        let staged = std::mem::take(&mut self.staged);
        let placed = {
            // Held for the whole commit: a signal handler's `remove_staged` waits for it.
            let _lock = STAGING.lock();
            self.place_all(&staged)
        };
        let folders: Vec<&Path> = staged.iter().map(|s| s.folder.path()).collect();
        unregister(&folders);
        let printed = placed?;
        drop(staged);
        for bytes in printed {
            stdout(&bytes).map_err(|e| OutputError::io(Path::new("-"), e))?;
        }
        Ok(())
    }

    /// [`OutputSet::commit`]'s checks and moves; returns standard output's contents.
    fn place_all(&self, staged: &[Staged]) -> Result<Vec<Vec<u8>>, OutputError> {
        for s in staged {
            let f = std::fs::File::open(&s.file)
                .map_err(|_| OutputError::NothingStaged(s.out.clone()))?;
            f.sync_all().map_err(|e| OutputError::io(&s.out, e))?;
            if is_stdout(&s.out) {
                continue;
            }
            if let Some(kind) = special_kind(&s.out) {
                return Err(OutputError::NotRegular {
                    out: s.out.clone(),
                    kind,
                });
            }
            self.refuse_input(&s.out)?;
            if !self.replace && s.out.symlink_metadata().is_ok() {
                return Err(OutputError::Appeared(s.out.clone()));
            }
        }
        for f in &self.new_folders {
            if staged.iter().any(|s| parent_of(&s.out) == *f) {
                std::fs::create_dir_all(f).map_err(|e| OutputError::io(f, e))?;
            }
        }
        let mut printed = Vec::new();
        for s in staged {
            if is_stdout(&s.out) {
                printed.push(std::fs::read(&s.file).map_err(|e| OutputError::io(&s.out, e))?);
            }
        }
        // Each output placed so far, with the file it replaced (a hard link in its staging
        // folder): a move that fails undoes the earlier ones, so that the outputs appear all
        // together or none does.
        let mut placed: Vec<(&Path, Option<PathBuf>)> = Vec::new();
        for s in staged.iter().filter(|s| !is_stdout(&s.out)) {
            let previous = s.folder.path().join("previous");
            let kept = (self.replace
                && s.out.symlink_metadata().is_ok_and(|m| m.is_file())
                && std::fs::hard_link(&s.out, &previous).is_ok())
            .then_some(previous);
            if let Err(e) = place(&s.file, &s.out, self.replace) {
                for (out, kept) in placed.into_iter().rev() {
                    let _ = match kept {
                        Some(k) => std::fs::rename(k, out),
                        None => std::fs::remove_file(out),
                    };
                }
                for f in self.new_folders.iter().rev() {
                    let _ = std::fs::remove_dir(f);
                }
                return Err(e);
            }
            placed.push((&s.out, kept));
        }
        for s in staged.iter().filter(|s| !is_stdout(&s.out)) {
            if let Ok(d) = std::fs::File::open(parent_of(&s.out)) {
                let _ = d.sync_all();
            }
        }
        COMMITTED.store(true, std::sync::atomic::Ordering::SeqCst);
        Ok(printed)
    }

    /// Refuses a path that is (after resolving links) one of the inputs, or the name of an
    /// input's SQLite side file.
    fn refuse_input(&self, out: &Path) -> Result<(), OutputError> {
        if let Ok(h) = same_file::Handle::from_path(out)
            && let Some((p, _)) = self.inputs.iter().find(|(_, i)| *i == h)
        {
            return Err(OutputError::IsInput {
                out: out.to_path_buf(),
                input: p.clone(),
            });
        }
        let mut names = vec![resolved(out)];
        if let Ok(c) = std::fs::canonicalize(out) {
            names.push(Some(c));
        }
        for name in names.into_iter().flatten() {
            if let Some((_, side, input)) = self.side_names.iter().find(|(s, ..)| *s == name) {
                return Err(OutputError::SideFileOfInput {
                    out: out.to_path_buf(),
                    side,
                    input: input.clone(),
                });
            }
        }
        Ok(())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        let folders: Vec<&Path> = self.staged.iter().map(|s| s.folder.path()).collect();
        unregister(&folders);
    }
}

/// Moves a staged file to `out`: by rename where replacing is allowed, else by a hard link
/// (which fails where `out` exists, so a file made meanwhile is never replaced; a rename
/// on file systems without hard links).
fn place(tmp: &Path, out: &Path, replace: bool) -> Result<(), OutputError> {
    if replace {
        return std::fs::rename(tmp, out).map_err(|e| OutputError::io(out, e));
    }
    match std::fs::hard_link(tmp, out) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            Err(OutputError::Appeared(out.to_path_buf()))
        }
        Err(_) if out.symlink_metadata().is_err() => {
            std::fs::rename(tmp, out).map_err(|e| OutputError::io(out, e))
        }
        Err(e) => Err(OutputError::io(out, e)),
    }
}

/// What an existing path is when it is (or a link leads to) neither a regular file nor a
/// folder.
#[cfg(unix)]
fn special_kind(p: &Path) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    let t = std::fs::metadata(p).ok()?.file_type();
    if t.is_file() || t.is_dir() {
        None
    } else if t.is_char_device() {
        Some("character device")
    } else if t.is_block_device() {
        Some("block device")
    } else if t.is_fifo() {
        Some("FIFO")
    } else if t.is_socket() {
        Some("socket")
    } else {
        Some("special file")
    }
}

#[cfg(not(unix))]
fn special_kind(p: &Path) -> Option<&'static str> {
    let t = std::fs::metadata(p).ok()?.file_type();
    (!t.is_file() && !t.is_dir()).then_some("special file")
}

/// A path with its folder's links resolved (the path itself need not exist).
fn resolved(p: &Path) -> Option<PathBuf> {
    let name = p.file_name()?;
    let folder = std::fs::canonicalize(parent_of(p)).ok()?;
    Some(folder.join(name))
}

fn parent_of(p: &Path) -> PathBuf {
    match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}
