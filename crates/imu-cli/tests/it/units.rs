//! Units are declared, converted and checked, never assumed silently: the example log
//! rewritten in g and deg/s (and raw-count-like values) must give the SI results when
//! declared, and a clear refusal naming the likely unit when not.

use crate::common;
use common::fits;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_imu-calib");
const G0: f64 = 9.80665;
/// Rows whose values are numbers (the example stores its NaN rows as text).
const REAL: &str = "WHERE typeof(x) = 'real' AND typeof(y) = 'real' AND typeof(z) = 'real'";

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn json(dir: &Path, args: &[&str]) -> serde_json::Value {
    let o = run(dir, args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    fits(serde_json::from_slice(&o.stdout).unwrap())
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The example with the accelerometer in g and the gyroscope in deg/s.
fn scaled_copy(dir: &Path) {
    std::fs::copy(fixture("example.sqlite"), dir.join("si.sqlite")).unwrap();
    std::fs::copy(fixture("example.sqlite"), dir.join("scaled.sqlite")).unwrap();
    let c = rusqlite::Connection::open(dir.join("scaled.sqlite")).unwrap();
    let d = 180.0 / std::f64::consts::PI;
    c.execute_batch(&format!(
        "UPDATE accelerometer SET x = x / {G0}, y = y / {G0}, z = z / {G0} {REAL};
         UPDATE gyroscope SET x = x * {d}, y = y * {d}, z = z * {d} {REAL};"
    ))
    .unwrap();
}

fn params(v: &serde_json::Value) -> Vec<(String, f64)> {
    v["parameters"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, x)| (k.clone(), x.as_f64().unwrap()))
        .collect()
}

#[test]
fn declared_units_give_the_si_results_and_wrong_ones_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    scaled_copy(dir);
    // Undeclared: refused, with the likely unit, and the flag on a hint line of its own
    // (the library's message names the setting, never a flag).
    let o = run(dir, &["calibrate", "scaled.sqlite", "--sensor", "accel"]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("look like g: declare the accelerometer's units as g"),
        "{e}"
    );
    assert_eq!(e.lines().last(), Some("hint: pass --accel-units g"), "{e}");
    assert_eq!(e.matches("--").count(), 1, "{e}");
    let o = run(
        dir,
        &[
            "calibrate",
            "scaled.sqlite",
            "--sensor",
            "gyro",
            "--accel-units",
            "g",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("look like deg/s: declare the gyroscope's units as deg/s"),
        "{}",
        stderr(&o)
    );
    assert!(
        stderr(&o).contains("hint: pass --gyro-units deg/s"),
        "{}",
        stderr(&o)
    );
    // SI declared as counts: refused too.
    let o = run(
        dir,
        &[
            "calibrate",
            "si.sqlite",
            "--sensor",
            "accel",
            "--units",
            "counts",
        ],
    );
    assert!(stderr(&o).contains("declared in counts"), "{}", stderr(&o));
    // A unit of the other sensor.
    let o = run(dir, &["inspect", "si.sqlite", "--gyro-units", "g"]);
    assert!(
        stderr(&o).contains("not a unit of the gyro"),
        "{}",
        stderr(&o)
    );
    // Declared: the same numbers as the SI log, in SI units, saying what was read.
    let flags = ["--accel-units", "g", "--gyro-units", "deg/s"];
    for sensor in ["accel", "gyro"] {
        let si = json(
            dir,
            &["calibrate", "si.sqlite", "--sensor", sensor, "--json", "-q"],
        );
        let mut a = vec![
            "calibrate",
            "scaled.sqlite",
            "--sensor",
            sensor,
            "--json",
            "-q",
        ];
        a.extend_from_slice(&flags);
        let sc = json(dir, &a);
        assert_eq!(si["units"], sc["units"]);
        assert_eq!(
            sc["input_units"],
            if sensor == "accel" { "g" } else { "deg/s" }
        );
        for ((n, x), (_, y)) in params(&si).iter().zip(params(&sc)) {
            assert!(
                (x - y).abs() <= 1e-9 * x.abs().max(1e-3),
                "{sensor} {n}: {x} vs {y}"
            );
        }
    }
    // The table says it too.
    let mut a = vec!["calibrate", "scaled.sqlite", "--sensor", "accel", "-q"];
    a.extend_from_slice(&flags);
    let o = run(dir, &a);
    assert!(String::from_utf8_lossy(&o.stdout).contains("readings in g converted to m/s^2"));
    // A calibration from the g log corrects the g log into m/s^2: the SI log's corrected
    // values.
    let mut a = vec![
        "calibrate",
        "scaled.sqlite",
        "--sensor",
        "accel",
        "-q",
        "--out",
        "cal.json",
    ];
    a.extend_from_slice(&flags);
    assert!(run(dir, &a).status.success());
    let mut a = vec![
        "apply",
        "cal.json",
        "scaled.sqlite",
        "--out",
        "from-g.sqlite",
    ];
    a.extend_from_slice(&flags);
    assert!(run(dir, &a).status.success(), "{}", stderr(&run(dir, &a)));
    assert!(
        run(
            dir,
            &["apply", "cal.json", "si.sqlite", "--out", "from-si.sqlite"]
        )
        .status
        .success()
    );
    let rows = |p: &str| -> Vec<[f64; 3]> {
        let c = rusqlite::Connection::open(dir.join(p)).unwrap();
        let mut st = c
            .prepare("SELECT x, y, z FROM accelerometer WHERE typeof(x) = 'real' AND typeof(y) = 'real' AND typeof(z) = 'real' ORDER BY rowid")
            .unwrap();
        st.query_map([], |r| Ok([r.get(0)?, r.get(1)?, r.get(2)?]))
            .unwrap()
            .map(Result::unwrap)
            .collect()
    };
    let (a, b) = (rows("from-g.sqlite"), rows("from-si.sqlite"));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        for k in 0..3 {
            assert!((x[k] - y[k]).abs() < 1e-9, "{x:?} vs {y:?}");
        }
    }
    // A calibration in SI units on a log declared in counts: refused.
    let as_counts = |log: &str| {
        let o = run(
            dir,
            &[
                "apply",
                "cal.json",
                log,
                "--out",
                "x.sqlite",
                "--accel-units",
                "counts",
            ],
        );
        assert_eq!(o.status.code(), Some(1));
        assert!(!dir.join("x.sqlite").exists());
        stderr(&o)
    };
    as_counts("si.sqlite");
    // Readings that are counts (the SI log times 1000), declared so: the calibration in
    // m/s^2 does not suit them, and the unit is the setting to look at.
    std::fs::copy(dir.join("si.sqlite"), dir.join("counts.sqlite")).unwrap();
    rusqlite::Connection::open(dir.join("counts.sqlite"))
        .unwrap()
        .execute_batch(&format!(
            "UPDATE accelerometer SET x = x * 1000, y = y * 1000, z = z * 1000 {REAL};"
        ))
        .unwrap();
    let e = as_counts("counts.sqlite");
    assert!(
        e.contains("the accelerometer calibration is in m/s^2 but the readings are in counts"),
        "{e}"
    );
    assert_eq!(
        e.lines().last(),
        Some("hint: pass --accel-units UNIT"),
        "{e}"
    );
}

/// Sensor Logger on iOS writes the accelerometer in g: read as g without a flag, while the
/// same values under an Android export are refused with the hint.
#[test]
fn sensor_logger_conventions() {
    let d = tempfile::tempdir().unwrap();
    for platform in ["ios", "android"] {
        let dir = d.path().join(platform);
        std::fs::create_dir(&dir).unwrap();
        for e in std::fs::read_dir(fixture("sensor_logger_android")).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), dir.join(e.file_name())).unwrap();
        }
        let meta = std::fs::read_to_string(dir.join("Metadata.csv")).unwrap();
        std::fs::write(
            dir.join("Metadata.csv"),
            meta.replace(",android,", &format!(",{platform},")),
        )
        .unwrap();
        // TotalAcceleration in g: time,seconds_elapsed,z,y,x.
        let acc = std::fs::read_to_string(dir.join("TotalAcceleration.csv")).unwrap();
        let mut out = String::new();
        for (i, line) in acc.lines().enumerate() {
            if i == 0 {
                out += line;
            } else {
                let f: Vec<&str> = line.split(',').collect();
                let g = |s: &str| s.parse::<f64>().unwrap() / G0;
                out += &format!("{},{},{},{},{}", f[0], f[1], g(f[2]), g(f[3]), g(f[4]));
            }
            out.push('\n');
        }
        std::fs::write(dir.join("TotalAcceleration.csv"), out).unwrap();
        std::fs::remove_file(dir.join("AccelerometerUncalibrated.csv")).unwrap();
        let o = run(d.path(), &["inspect", platform]);
        if platform == "ios" {
            assert!(o.status.success(), "{}", stderr(&o));
        } else {
            assert_eq!(o.status.code(), Some(1));
            assert!(stderr(&o).contains("--accel-units g"), "{}", stderr(&o));
        }
    }
}

/// `--accel-calib` corrects the log's accelerometer, so its calibration must suit the
/// log's readings, as `apply` requires: one made from raw counts is refused for a log in
/// m/s^2 (it was taken silently).
#[test]
fn an_accelerometer_calibration_in_other_units_is_refused_by_accel_calib() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let session =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/imucal/turns_session.csv");
    let session = session.to_str().unwrap();
    let o = run(
        dir,
        &[
            "calibrate",
            session,
            "--units",
            "counts",
            "--sensor",
            "accel",
            "--method",
            "sps",
            "--out",
            "counts.json",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let example = fixture("example.sqlite");
    let o = run(
        dir,
        &[
            "calibrate",
            example.to_str().unwrap(),
            "--sensor",
            "gyro",
            "--method",
            "rotations",
            "--accel-calib",
            "counts.json",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--accel-calib") && err.contains("counts"),
        "{err}"
    );
}

/// A real hand-turned rad/s session (fixtures/mpu9150) declared in deg/s: at rest the two
/// units look alike, so only the turns between the poses can tell; the command is refused
/// with the unit the turns fit, and the right declaration goes through.
#[test]
fn a_real_rad_per_s_log_declared_in_deg_per_s_is_refused_by_its_turns() {
    let d = tempfile::tempdir().unwrap();
    let log = fixture("mpu9150/imu0.log");
    let log = log.to_str().unwrap();
    let args = |unit: &'static str| {
        vec![
            "calibrate",
            log,
            "--columns",
            "ax,ay,az,gx,gy,gz",
            "--rate",
            "100",
            "--sensor",
            "gyro",
            "--gyro-units",
            unit,
            "-q",
        ]
    };
    let o = run(d.path(), &args("deg/s"));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("the data look like rad/s"), "{e}");
    assert_eq!(
        e.lines().last(),
        Some("hint: pass --gyro-units rad/s"),
        "{e}"
    );
    let o = run(d.path(), &args("rad/s"));
    assert!(o.status.success(), "{}", stderr(&o));
}
