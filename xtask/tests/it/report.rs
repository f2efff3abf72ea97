//! The committed `docs/report.md` is what the code produces now.

#[test]
fn committed_report_is_current() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["report", "--check"])
        .output()
        .expect("run xtask");
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
