//! Safe outputs and standard output.
//!
//! The rules every command follows (stated in `--help` and the README):
//!
//! - An output never replaces an input: every file a command reads (the log, `--check`,
//!   `--with`, `--noise-from`, `--accel-calib`, a calibration, a mapping, and an SQLite
//!   log's `-wal`, `-shm` and `-journal` files) is registered with the [`Guard`] before
//!   anything is read, and an output path that is (after resolving links) one of them is
//!   refused before anything is written.
//! - An output appears complete or not at all: it is written into a fresh hidden folder
//!   beside the target, synced, and renamed into place only after the writer succeeded. On
//!   an error, Ctrl-C or SIGTERM the folder is removed and nothing appears under the final
//!   name (a SIGKILL can leave the hidden `.imu-calib-*` folder, never the target).
//! - An existing output file is kept: the command stops with an error unless `--force`
//!   (which replaces it, atomically, and still never an input).
//!
//! Standard output goes through [`print()`]: a closed pipe (`| head`) ends the printing
//! quietly, as `cat` does; any other write error (a full disk) is an error.

use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result, bail};

/// The staging folders of outputs being written, removed on Ctrl-C or SIGTERM.
static STAGING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Installs the handler that removes unfinished outputs on Ctrl-C, SIGTERM or SIGHUP and
/// exits with 130.
pub fn install_signal_cleanup() {
    // A second handler cannot be installed; then unfinished outputs are still never under
    // their final name.
    let _ = ctrlc::set_handler(|| {
        INTERRUPTED.store(true, Ordering::SeqCst);
        if let Ok(dirs) = STAGING.lock() {
            for d in dirs.iter() {
                let _ = std::fs::remove_dir_all(d);
            }
        }
        let _ = writeln!(
            std::io::stderr(),
            "imu-calib: interrupted; no output was written"
        );
        std::process::exit(130);
    });
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Whether a signal is being handled: the handler removes the unfinished outputs (so the
/// command's own writes may fail meanwhile) and then exits with 130.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// The files a command reads, and the overwrite rule for its outputs.
#[derive(Debug, Default)]
pub struct Guard {
    inputs: Vec<(PathBuf, same_file::Handle)>,
    outputs: Vec<PathBuf>,
    force: bool,
}

impl Guard {
    /// A guard with no inputs yet; `force` allows replacing existing outputs.
    pub fn new(force: bool) -> Self {
        Self {
            force,
            ..Self::default()
        }
    }

    /// Registers a file (or folder) the command reads. A path that does not exist is
    /// skipped here (the reader reports it); an SQLite log's side files are added, and a
    /// folder's files.
    pub fn input(&mut self, path: &Path) -> &mut Self {
        if is_stdout(path) {
            // Standard input: nothing on disk to protect.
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
        self
    }

    /// Registers an optional input.
    pub fn maybe_input(&mut self, path: Option<&Path>) -> &mut Self {
        if let Some(p) = path {
            self.input(p);
        }
        self
    }

    /// Checks an output path before any work: refuses an input, a folder, an existing file
    /// without `--force`, the same output named twice, and a missing parent folder.
    pub fn output(&mut self, out: &Path) -> Result<()> {
        if out.as_os_str().is_empty() {
            bail!("an output path is empty");
        }
        if is_stdout(out) {
            if self.outputs.iter().any(|o| is_stdout(o)) {
                bail!("`-` (standard output) named as two outputs of one command");
            }
            self.outputs.push(out.to_path_buf());
            return Ok(());
        }
        self.refuse_input(out)?;
        if out.is_dir() {
            bail!(
                "{}: is a folder; give a file name for this output",
                out.display()
            );
        }
        if self.outputs.iter().any(|o| o == out) {
            bail!("{}: named as two outputs of one command", out.display());
        }
        if !self.force && out.symlink_metadata().is_ok() {
            bail!(
                "{}: exists already; choose another output, remove it, or pass --force to replace it",
                out.display()
            );
        }
        let parent = parent_of(out);
        if !parent.is_dir() {
            bail!(
                "{}: the folder {} does not exist",
                out.display(),
                parent.display()
            );
        }
        self.outputs.push(out.to_path_buf());
        Ok(())
    }

    /// Checks an output folder (`--plots`): it may exist (its files are checked one by one
    /// as they are written) and must not be an input.
    pub fn output_dir(&self, dir: &Path) -> Result<()> {
        self.refuse_input(dir)?;
        if dir.exists() && !dir.is_dir() {
            bail!(
                "{}: exists and is not a folder; --plots takes a folder",
                dir.display()
            );
        }
        Ok(())
    }

    /// Refuses a path that is (after resolving links) one of the inputs.
    fn refuse_input(&self, out: &Path) -> Result<()> {
        if let Ok(h) = same_file::Handle::from_path(out)
            && let Some((p, _)) = self.inputs.iter().find(|(_, i)| *i == h)
        {
            bail!(
                "{}: this output is the input {}; refusing to overwrite what the command reads (choose another output)",
                out.display(),
                p.display()
            );
        }
        Ok(())
    }

    /// Writes `out` through `write`, which receives a path inside a fresh hidden folder
    /// beside `out`; renamed into place only when `write` succeeds. `out` must have been
    /// checked by [`Guard::output`] (checked again here).
    pub fn write(&mut self, out: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
        if !self.outputs.iter().any(|o| o == out) {
            self.output(out)?;
        }
        if is_stdout(out) {
            // Made complete in a private folder first, then copied out: an error leaves
            // nothing half-written on the pipe either.
            let stage = tempfile::Builder::new()
                .prefix(".imu-calib-")
                .tempdir()
                .context("cannot make a temporary folder")?;
            let tmp = stage.path().join("stdout");
            write(&tmp)?;
            let bytes = std::fs::read(&tmp).context("reading the staged output")?;
            return print_bytes(&bytes);
        }
        let name = out
            .file_name()
            .with_context(|| format!("{}: not a file name", out.display()))?;
        let parent = parent_of(out);
        let stage = tempfile::Builder::new()
            .prefix(".imu-calib-")
            .tempdir_in(&parent)
            .with_context(|| format!("cannot write into {}", parent.display()))?;
        register(stage.path(), true);
        let tmp = stage.path().join(name);
        let result = write(&tmp).and_then(|()| self.commit(&tmp, out));
        register(stage.path(), false);
        drop(stage);
        result
    }

    /// Writes a file's whole contents atomically.
    pub fn write_bytes(&mut self, out: &Path, bytes: &[u8]) -> Result<()> {
        self.write(out, |tmp| {
            std::fs::write(tmp, bytes).with_context(|| format!("writing {}", out.display()))
        })
    }

    /// Whether one of the outputs is standard output (so that the command prints nothing
    /// else there).
    pub fn stdout_taken(&self) -> bool {
        self.outputs.iter().any(|o| is_stdout(o))
    }

    fn commit(&self, tmp: &Path, out: &Path) -> Result<()> {
        let f = std::fs::File::open(tmp).with_context(|| {
            format!(
                "{}: the writer produced no file (internal error)",
                out.display()
            )
        })?;
        f.sync_all()
            .with_context(|| format!("writing {}", out.display()))?;
        drop(f);
        self.refuse_input(out)?;
        if self.force {
            std::fs::rename(tmp, out).with_context(|| format!("writing {}", out.display()))?;
        } else {
            // A hard link fails if the target exists: no window in which another file
            // created meanwhile could be replaced.
            match std::fs::hard_link(tmp, out) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => bail!(
                    "{}: appeared while the command ran; nothing written (pass --force to replace it)",
                    out.display()
                ),
                Err(_) if out.symlink_metadata().is_err() => {
                    // File systems without hard links (FAT on a memory card).
                    std::fs::rename(tmp, out)
                        .with_context(|| format!("writing {}", out.display()))?;
                }
                Err(e) => {
                    return Err(e).with_context(|| format!("writing {}", out.display()));
                }
            }
        }
        if let Ok(d) = std::fs::File::open(parent_of(out)) {
            let _ = d.sync_all();
        }
        Ok(())
    }
}

fn parent_of(p: &Path) -> PathBuf {
    match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn register(dir: &Path, add: bool) {
    if let Ok(mut v) = STAGING.lock() {
        if add {
            v.push(dir.to_path_buf());
        } else {
            v.retain(|d| d != dir);
        }
    }
}

static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Whether a path names standard input or output (`-`).
pub fn is_stdout(p: &Path) -> bool {
    p.as_os_str() == "-"
}

/// Reads a whole input file, or standard input for `-`.
pub fn read_input(path: &Path) -> Result<Vec<u8>> {
    use std::io::Read;
    if is_stdout(path) {
        let mut b = Vec::new();
        std::io::stdin()
            .lock()
            .read_to_end(&mut b)
            .context("reading standard input")?;
        return Ok(b);
    }
    std::fs::read(path).with_context(|| format!("reading {}", path.display()))
}

/// [`read_input`] as UTF-8 text.
pub fn read_input_text(path: &Path) -> Result<String> {
    String::from_utf8(read_input(path)?)
        .map_err(|e| anyhow::anyhow!("{}: not UTF-8 text ({e})", path.display()))
}

/// Writes bytes to standard output (a closed pipe ends quietly, as in [`print()`]).
pub fn print_bytes(bytes: &[u8]) -> Result<()> {
    to_stdout(|o| o.write_all(bytes))
}

/// Writes to standard output. A closed pipe stops all further output quietly; any other
/// error is returned.
pub fn print(args: fmt::Arguments<'_>) -> Result<()> {
    to_stdout(|o| o.write_fmt(args))
}

/// Runs a write on the locked standard output and flushes it: a closed pipe (the reader
/// went away, as `| head` does) ends the output quietly, any other failure is an error.
fn to_stdout(
    write: impl FnOnce(&mut std::io::StdoutLock<'_>) -> std::io::Result<()>,
) -> Result<()> {
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return Ok(());
    }
    let mut o = std::io::stdout().lock();
    match write(&mut o).and_then(|()| o.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            STDOUT_CLOSED.store(true, Ordering::Relaxed);
            Ok(())
        }
        Err(e) => Err(anyhow::anyhow!("writing to standard output: {e}")),
    }
}

/// Writes to standard error, ignoring errors (there is nowhere left to report them).
pub fn warn(args: fmt::Arguments<'_>) {
    let _ = std::io::stderr().lock().write_fmt(args);
}

/// `print!` through [`print()`]; returns `anyhow::Result<()>`.
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => { $crate::output::print(format_args!($($t)*)) };
}

/// `println!` through [`print()`]; returns `anyhow::Result<()>`.
#[macro_export]
macro_rules! outln {
    () => { $crate::output::print(format_args!("\n")) };
    ($($t:tt)*) => { $crate::output::print(format_args!("{}\n", format_args!($($t)*))) };
}

/// `eprintln!` that never panics.
#[macro_export]
macro_rules! errln {
    ($($t:tt)*) => { $crate::output::warn(format_args!("{}\n", format_args!($($t)*))) };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_input_is_refused_as_output_even_through_a_link() {
        let d = tempfile::tempdir().unwrap();
        let log = d.path().join("log.sqlite");
        std::fs::write(&log, b"data").unwrap();
        let link = d.path().join("link.sqlite");
        std::os::unix::fs::symlink(&log, &link).unwrap();
        let mut g = Guard::new(true);
        g.input(&log);
        let e = g.output(&link).unwrap_err().to_string();
        assert!(e.contains("is the input"), "{e}");
        let wal = d.path().join("log.sqlite-wal");
        std::fs::write(&wal, b"wal").unwrap();
        let mut g = Guard::new(true);
        g.input(&log);
        assert!(g.output(&wal).is_err());
        assert_eq!(std::fs::read(&log).unwrap(), b"data");
    }

    #[test]
    fn existing_outputs_need_force_and_failures_leave_nothing() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("out.json");
        let mut g = Guard::new(false);
        let e = g.write(&out, |tmp| {
            std::fs::write(tmp, b"half")?;
            bail!("the writer failed")
        });
        assert!(e.is_err());
        assert!(!out.exists());
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 0);
        g.write_bytes(&out, b"one").unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"one");
        let mut g = Guard::new(false);
        assert!(g.output(&out).unwrap_err().to_string().contains("--force"));
        let mut g = Guard::new(true);
        g.write_bytes(&out, b"two").unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    }
}
