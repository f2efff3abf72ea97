//! The first command a new user types on a file: it works, or one message names every flag
//! still missing, and the command that message suggests works.

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_imu-calib");

#[test]
fn headerless_text_names_every_missing_flag_at_once() {
    let d = tempfile::tempdir().unwrap();
    // Six numbers a line, no header, no time: an accelerometer and a gyroscope at 100 Hz.
    let mut text = String::new();
    for i in 0..1000 {
        let e = 1e-3 * (i % 3) as f64;
        text += &format!("{e} 0.01 9.8 0.001 {e} 0.0\n");
    }
    std::fs::write(d.path().join("log.txt"), text).unwrap();
    let o = Command::new(BIN)
        .args(["inspect", "log.txt"])
        .current_dir(d.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("hint: pass --columns ax,ay,az,gx,gy,gz and --rate HZ"),
        "{err}"
    );
    assert_eq!(err.lines().filter(|l| l.starts_with("error:")).count(), 1);
    // The command the hint gives reads both streams.
    let o = Command::new(BIN)
        .args([
            "inspect",
            "log.txt",
            "--columns",
            "ax,ay,az,gx,gy,gz",
            "--rate",
            "100",
        ])
        .current_dir(d.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("accelerometer") && out.contains("gyroscope") && out.contains("100.000 Hz"),
        "{out}"
    );
    // A header without a time column takes the rate given.
    std::fs::write(
        d.path().join("acc.csv"),
        (0..1000).fold(String::from("acc_x,acc_y,acc_z\n"), |s, i| {
            s + &format!("0,{},9.8\n", 1e-3 * (i % 2) as f64)
        }),
    )
    .unwrap();
    let o = Command::new(BIN)
        .args(["inspect", "acc.csv", "--rate", "102.4"])
        .current_dir(d.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("102.400 Hz"));
}
