//! Outputs and standard output.
//!
//! Every command's outputs go through one [`Guard`] (the library's
//! [`imu_calibrate::output::OutputSet`], whose rules `--help` and the README state): made in
//! `main`, given every input before anything is read, committed only when the command
//! succeeded, so that its outputs appear all together or not at all. Ctrl-C, SIGTERM and
//! SIGHUP remove what is staged (after a commit under way) and exit with 130.
//!
//! Standard output goes through [`print()`]: a closed pipe (`| head`) ends the printing
//! quietly, as `cat` does; any other write error (a full disk) is an error.

use std::fmt;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};

pub use imu_calibrate::output::{OutputSet as Guard, is_stdout};

/// Installs the handler that removes unfinished outputs on Ctrl-C, SIGTERM or SIGHUP and
/// exits with 130.
pub fn install_signal_cleanup() {
    // A second handler cannot be installed; then unfinished outputs are still never under
    // their final name.
    let _ = ctrlc::set_handler(|| {
        INTERRUPTED.store(true, Ordering::SeqCst);
        imu_calibrate::output::remove_staged();
        let said = if imu_calibrate::output::any_committed() {
            "imu-calib: interrupted after its outputs were written"
        } else {
            "imu-calib: interrupted; no output was written"
        };
        let _ = writeln!(std::io::stderr(), "{said}");
        std::process::exit(130);
    });
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Whether a signal is being handled: the handler removes the unfinished outputs (so the
/// command's own writes may fail meanwhile) and then exits with 130.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Stages `out` through `write`, which receives the path to write (inside a fresh hidden
/// folder); `main` commits it with the command's other outputs.
pub fn write(guard: &mut Guard, out: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let tmp = guard.stage(out)?;
    write(&tmp)
}

/// Stages a file's whole contents.
pub fn write_bytes(guard: &mut Guard, out: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = guard.stage(out)?;
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", out.display()))
}

/// Commits a command's outputs (standard output's last, through [`print_bytes`]).
pub fn commit(guard: Guard) -> Result<()> {
    let mut failed = None;
    guard.commit(|bytes| {
        if let Err(e) = print_bytes(bytes) {
            failed = Some(e);
        }
        Ok(())
    })?;
    failed.map_or(Ok(()), Err)
}

static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Whether standard output's reader went away (a closed pipe): nothing printed reaches
/// anyone, so a command that only reports may stop.
pub fn stdout_closed() -> bool {
    STDOUT_CLOSED.load(Ordering::Relaxed)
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

/// Where a page's result came from: this command line, and the input file (its size and
/// digest; none for standard input).
pub fn provenance(input: &Path) -> Result<imu_calibrate::html::Provenance> {
    let words: Vec<String> = std::env::args()
        .map(|a| {
            if a.is_empty() || a.contains(|c: char| c.is_whitespace() || "'\"$`\\".contains(c)) {
                format!("'{}'", a.replace('\'', "'\\''"))
            } else {
                a
            }
        })
        .collect();
    let input = (!is_stdout(input)).then_some(input);
    Ok(imu_calibrate::html::Provenance::of_call(
        words.join(" "),
        input,
    )?)
}
