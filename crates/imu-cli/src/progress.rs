//! Progress bars on stderr, only when stderr is a terminal.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar, or `None` when quiet or not on a terminal.
pub fn bar(quiet: bool) -> Option<ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let b = ProgressBar::new(0);
    if let Ok(style) = ProgressStyle::with_template("{msg:>24} [{bar:40}] {pos}/{len} rows ({eta})")
    {
        b.set_style(style.progress_chars("=> "));
    }
    Some(b)
}

/// Moves a bar (if any) to `done` of `total` rows of `table`.
pub fn advance(bar: &Option<ProgressBar>, table: &str, done: u64, total: u64) {
    if let Some(b) = bar {
        b.set_length(total);
        b.set_position(done);
        b.set_message(table.to_string());
    }
}

/// A spinner for work of unknown length, or `None`.
pub fn spinner(quiet: bool, msg: &str) -> Option<ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let b = ProgressBar::new_spinner();
    b.set_message(msg.to_string());
    // Ticked from a thread of our own rather than by `enable_steady_tick`, whose thread
    // panics where the system refuses it; here a refused thread leaves the spinner still. The
    // thread ends with the spinner (finished or dropped).
    let weak = b.downgrade();
    let _ = std::thread::Builder::new()
        .name("spinner".into())
        .spawn(move || {
            while let Some(b) = weak.upgrade() {
                if b.is_finished() {
                    break;
                }
                b.tick();
                drop(b);
                std::thread::sleep(std::time::Duration::from_millis(120));
            }
        });
    Some(b)
}
