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

/// An iOS Sensor Logger export of the uncalibrated streams alone (no TotalAcceleration.csv,
/// no Metadata.csv; header `time,seconds_elapsed,z,y,x`, time in Unix ns, the accelerometer
/// in g): found as a Sensor Logger folder, its accelerometer read in g, and calibrated to
/// the simulated truth.
#[test]
fn an_ios_export_of_uncalibrated_streams_alone() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("export");
    std::fs::create_dir(&dir).unwrap();
    let (t, v) = imu_calibrate::doc_support::attitudes();
    let t0: i64 = 1_707_663_721_345_109_200;
    let csv = |scale: f64, values: &dyn Fn(usize) -> [f64; 3]| -> String {
        let mut s = String::from("time,seconds_elapsed,z,y,x\n");
        for (i, ti) in t.iter().enumerate() {
            let r = values(i);
            s += &format!(
                "{},{},{},{},{}\n",
                t0 + ti,
                *ti as f64 * 1e-9,
                r[2] * scale,
                r[1] * scale,
                r[0] * scale
            );
        }
        s
    };
    let g = 9.80665;
    std::fs::write(
        dir.join("AccelerometerUncalibrated.csv"),
        csv(1.0 / g, &|i| v[i]),
    )
    .unwrap();
    std::fs::write(
        dir.join("GyroscopeUncalibrated.csv"),
        csv(1.0, &|i| [1e-3 * (i % 3) as f64, 0.002, -0.001]),
    )
    .unwrap();
    std::fs::write(
        dir.join("MagnetometerUncalibrated.csv"),
        csv(1.0, &|_| [20.0, -5.0, 40.0]),
    )
    .unwrap();
    let o = Command::new(BIN)
        .args(["calibrate", "export", "--sensor", "accel", "--json", "-q"])
        .args(["--gravity", "9.80665"])
        .current_dir(d.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = crate::common::fits(serde_json::from_slice(&o.stdout).unwrap());
    assert_eq!(v["input_units"], "g", "{v}");
    assert_doc_support_truth(&v);
    // inspect says which reader and platform, and names the file it does not read.
    let o = Command::new(BIN)
        .args(["inspect", "export"])
        .current_dir(d.path())
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("Sensor Logger"), "{out}");
    assert!(out.contains("MagnetometerUncalibrated.csv"), "{out}");
}

/// A real hand-turned session (fixtures/mpu9150, plain text without a header or time): the
/// first command is told the columns and the rate; with them, no motion between poses is
/// taken for a noise burst (each turn ends in a set-down bump), so the rotation method
/// leaves no motion out for one.
#[test]
fn a_hand_turned_mpu9150_session_reads_and_keeps_its_motions() {
    let log = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/mpu9150/imu0.log");
    let o = Command::new(BIN).arg("inspect").arg(&log).output().unwrap();
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("hint: pass --columns ax,ay,az,gx,gy,gz and --rate HZ"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let read = ["--columns", "ax,ay,az,gx,gy,gz", "--rate", "100"];
    let o = Command::new(BIN)
        .arg("inspect")
        .arg(&log)
        .args(read)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let bursts: Vec<&serde_json::Value> = v["excluded"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["reason"] == "noise_burst")
        .collect();
    assert!(bursts.is_empty(), "{bursts:?}");
    let o = Command::new(BIN)
        .arg("calibrate")
        .arg(&log)
        .args(read)
        .args(["--sensor", "gyro", "--method", "rotations", "--json", "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = crate::common::fits(serde_json::from_slice(&o.stdout).unwrap());
    let left: Vec<&serde_json::Value> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|w| w["code"] == "motion_left_out")
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// A GnssLogger v3 file (the header of fixtures/gnsslogger/pixel6.txt, a Pixel 7's) whose
/// UncalAccel and UncalGyro records hold a simulated session: the first command calibrates
/// it to the simulation's truth, and `inspect` names the reader.
#[test]
fn a_gnsslogger_file_calibrates_on_the_first_command() {
    let d = tempfile::tempdir().unwrap();
    let fixture = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/gnsslogger/pixel6.txt");
    let header: String = std::fs::read_to_string(fixture)
        .unwrap()
        .lines()
        .take_while(|l| l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    let (t, v) = imu_calibrate::doc_support::attitudes();
    let (utc0, boot0) = (1_699_400_633_245_i64, 16_175_331_060_713_i64);
    let mut text = header;
    for (ti, a) in t.iter().zip(&v) {
        let (utc, boot) = (utc0 + ti / 1_000_000, boot0 + ti);
        text += &format!(
            "UncalAccel,{utc},{boot},{},{},{},0.065,0.002,-0.031\n",
            a[0], a[1], a[2]
        );
        text += &format!(
            "UncalGyro,{utc},{},0.001,-0.002,0.0005,0,0,0\n",
            boot + 4_000_000
        );
    }
    std::fs::write(d.path().join("gnss_log.txt"), text).unwrap();
    let o = Command::new(BIN)
        .args([
            "calibrate",
            "gnss_log.txt",
            "--sensor",
            "accel",
            "--json",
            "-q",
        ])
        .current_dir(d.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = crate::common::fits(serde_json::from_slice(&o.stdout).unwrap());
    // At standard gravity: the file has no fixes.
    assert_doc_support_truth(&v);
    let o = Command::new(BIN)
        .args(["inspect", "gnss_log.txt"])
        .current_dir(d.path())
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("GnssLogger"), "{out}");
}

/// The fit (a `fits` report) is doc_support's simulated truth, within 4 stds.
fn assert_doc_support_truth(v: &serde_json::Value) {
    let truth = [
        ("bx", 0.0695),
        ("by", 0.0338),
        ("bz", 0.0078),
        ("sx", 0.9816),
        ("sy", 0.9793),
        ("sz", 0.9917),
        ("myx", 0.0014),
        ("mzx", 0.0150),
        ("mzy", -0.0239),
    ];
    for (name, want) in truth {
        let got = v["parameters"][name].as_f64().unwrap();
        let sd = v["std"][name].as_f64().unwrap();
        assert!(
            (got - want).abs() < 4.0 * sd,
            "{name}: {got} vs {want} ({sd})"
        );
    }
}
