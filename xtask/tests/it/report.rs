//! The committed `docs/report.md` and the README's picture of the HTML report are what the
//! code produces now.

/// Runs `cargo xtask ARGS`, failing the test with its output when it fails.
fn xtask_succeeds(args: &[&str]) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("run xtask");
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn committed_report_is_current() {
    xtask_succeeds(&["report", "--check"]);
}

/// `docs/report.png` shows the page the code makes now (its page's SHA-256 is recorded).
#[test]
fn committed_screenshot_is_current() {
    xtask_succeeds(&["screenshot", "--check"]);
}
