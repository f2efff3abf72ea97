//! End-to-end tests of the built `imu-calib` binary on the shipped example logs.

use crate::common;
use common::fits;
use std::path::PathBuf;

use assert_cmd::Command;
use serde_json::Value;

fn fixture(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(rel)
}

fn cli() -> Command {
    Command::cargo_bin("imu-calib").unwrap()
}

fn run_json(args: &[&str]) -> Value {
    let out = cli().args(args).arg("--json").arg("-q").output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    fits(serde_json::from_slice(&out.stdout).unwrap())
}

/// `imu-calib plan ARGS --json`, which must succeed.
fn plan_json(args: &[&str]) -> Value {
    let out = cli().arg("plan").args(args).arg("--json").output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn truth() -> Value {
    serde_json::from_str(&std::fs::read_to_string(fixture("example.truth.json")).unwrap()).unwrap()
}

mod apply_plan;
mod calibrate;
mod gyro_allan_denoise;
mod plots;
