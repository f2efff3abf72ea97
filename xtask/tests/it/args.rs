//! `cargo xtask` parses its arguments with clap: help for every task, without side effects;
//! unknown flags refused before anything runs.

use std::process::Command;

fn xtask(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

#[test]
fn help_for_every_task_and_no_file_written() {
    let dir = tempfile::tempdir().unwrap();
    for task in [
        "synth",
        "report",
        "peers",
        "example",
        "gen-wavelets",
        "fixtures",
    ] {
        let o = xtask(dir.path(), &[task, "--help"]);
        assert!(
            o.status.success(),
            "{task}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains("Usage: cargo xtask"), "{task}: {out}");
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "help wrote a file"
    );
}

#[test]
fn unknown_flags_and_values_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["synth", "--sead", "3"][..],
        &["synth", "--scenario", "cube"],
        &["synth", "--seed", "minus one"],
        &["report", "--check", "--seed", "3"],
        &["no-such-task"],
    ] {
        let o = xtask(dir.path(), args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
