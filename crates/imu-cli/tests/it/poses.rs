//! `--poses FILE`: the still poses given by the user (CSV or JSON, seconds or sample
//! indices) replace the detector's, name the six-position faces by their labels, and are
//! checked by the detector.

use crate::common;
use common::fits;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_imu-calib");

fn example() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/example.sqlite")
}

fn run(dir: &Path, extra: &[&str]) -> Output {
    Command::new(BIN)
        .arg("calibrate")
        .arg(example())
        .args(["--sensor", "accel", "--method", "sps", "--json", "-q"])
        .args(extra)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    fits(serde_json::from_slice(&o.stdout).unwrap())
}

#[test]
fn user_poses_by_label_seconds_samples_and_json() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    // The example's six faces (0.5 s inside each detected span), given out of order and
    // under imucal's names, with a span that holds a turn.
    let spans = [
        ("z_a", 33.5, 36.5),
        ("x_p", 0.5, 4.0),
        ("y_a", 20.5, 23.5),
        ("x_a", 7.5, 10.5),
        ("z_p", 27.0, 30.0),
        ("y_p", 14.0, 17.0),
        ("moved", 38.0, 44.0),
    ];
    let mut csv = String::from("label,start_s,end_s\n");
    let mut js = Vec::new();
    let mut samples = String::from("label,start_sample,end_sample_inclusive\n");
    let mut half_open = String::from("label,start_sample,end_sample_exclusive\n");
    // imucal's section list: label -> [start, end), and pandas' column layout of it.
    let mut section_list = serde_json::Map::new();
    let (mut starts, mut ends) = (serde_json::Map::new(), serde_json::Map::new());
    // The example's accelerometer: 100 Hz from t = 0, so sample i is at i / 100 s (before
    // the first dropped row at 38 s).
    for (l, a, b) in spans {
        csv += &format!("{l},{a},{b}\n");
        js.push(serde_json::json!({"label": l, "start_s": a, "end_s": b}));
        samples += &format!("{l},{},{}\n", (a * 100.0) as i64, (b * 100.0) as i64);
        half_open += &format!("{l},{},{}\n", (a * 100.0) as i64, (b * 100.0) as i64 + 1);
        let (s0, e0) = ((a * 100.0) as i64, (b * 100.0) as i64 + 1);
        section_list.insert(l.into(), serde_json::json!([s0, e0]));
        starts.insert(l.into(), s0.into());
        ends.insert(l.into(), e0.into());
    }
    std::fs::write(dir.join("p.csv"), csv).unwrap();
    std::fs::write(dir.join("p.json"), serde_json::Value::Array(js).to_string()).unwrap();
    let v = json(&run(dir, &["--poses", "p.csv"]));
    let faces: Vec<(String, String)> = v["faces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            (
                f["face"].as_str().unwrap().to_string(),
                f["pose"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    assert_eq!(faces[0], ("pose 1 (X up)".to_string(), "x_p".to_string()));
    assert_eq!(faces[5], ("pose 6 (Z down)".to_string(), "z_a".to_string()));
    let warnings = v["warnings"].to_string();
    assert!(
        warnings.contains("pose `moved`") && warnings.contains("still in only"),
        "{warnings}"
    );
    // The same spans as JSON give the same fit.
    let j = json(&run(dir, &["--poses", "p.json"]));
    assert_eq!(j["parameters"], v["parameters"]);
    // And as sample indices (the timestamps jitter around i / 100 s: the same fit to 1e-3 of
    // a std).
    std::fs::write(dir.join("s.csv"), samples).unwrap();
    let s = json(&run(dir, &["--poses", "s.csv"]));
    for (k, x) in v["parameters"].as_object().unwrap() {
        let (a, b) = (x.as_f64().unwrap(), s["parameters"][k].as_f64().unwrap());
        let sd = v["std"][k].as_f64().unwrap();
        assert!((a - b).abs() < 0.05 * sd, "{k}: {a} vs {b}");
    }
    // The same poses with the end given as the first sample after each: the same fit.
    std::fs::write(dir.join("h.csv"), half_open).unwrap();
    let h = json(&run(dir, &["--poses", "h.csv"]));
    assert_eq!(h["parameters"], s["parameters"]);
    // imucal's section list, in both of its JSON layouts: the same fit.
    std::fs::write(
        dir.join("x_session_list.json"),
        serde_json::Value::Object(section_list).to_string(),
    )
    .unwrap();
    let l = json(&run(dir, &["--poses", "x_session_list.json"]));
    assert_eq!(l["parameters"], s["parameters"]);
    std::fs::write(
        dir.join("pandas.json"),
        serde_json::json!({"start": starts, "end": ends}).to_string(),
    )
    .unwrap();
    let l = json(&run(dir, &["--poses", "pandas.json"]));
    assert_eq!(l["parameters"], s["parameters"]);
    // Wrong files: one clear error each.
    for (name, text, needle) in [
        (
            "a.csv",
            "label,start_s,end_s\nx_p,4,1\n",
            "ends before it starts",
        ),
        ("b.csv", "name,from,to\nx_p,1,4\n", "start_s,end_s"),
        ("c.csv", "label,start_s,end_s\nx_p,1,zz\n", "not a number"),
        (
            "d.csv",
            "label,start_sample,end_sample_inclusive\nx_p,0,99999999\n",
            "not one of the accelerometer's",
        ),
        // Whether the end sample is in the pose must be said.
        (
            "e.csv",
            "label,start_sample,end_sample\nx_p,0,300\n",
            "end_sample_exclusive",
        ),
        (
            "e.json",
            r#"[{"label": "x_p", "start_sample": 0, "end_sample": 300}]"#,
            "end_sample_inclusive",
        ),
        // Times whose nanoseconds overflow (the stillness check was skipped).
        (
            "g.csv",
            "label,start_s,end_s\nx_p,-9.9e9,9.9e9\n",
            "within 1e9 s",
        ),
        // A pose given where the device was turned from one face to the next.
        (
            "f.csv",
            "label,start_s,end_s\nx_p,0.5,4\nturning,4.7,6.8\nx_a,7.5,10.5\n",
            "pose `turning` (f.csv, 4.70-6.80 s): the detector found no still stretch",
        ),
    ] {
        std::fs::write(dir.join(name), text).unwrap();
        let o = run(dir, &["--poses", name]);
        assert_eq!(o.status.code(), Some(1), "{name}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(needle),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// A pose given too wide (over the turn and into the next face, as an off-by-one or a
/// careless end does) is its still stretch: the fit is the one of the pose given right,
/// and the part left out is named.
#[test]
fn a_pose_given_too_wide_is_its_still_stretch() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let faces = "y_p,14,17\ny_a,20.5,23.5\nx_a,7.5,10.5\nz_p,27,30\nz_a,33.5,36.5\n";
    std::fs::write(
        dir.join("right.csv"),
        format!("label,start_s,end_s\nx_p,0.5,4\n{faces}"),
    )
    .unwrap();
    // x_p runs over the turn and 0.8 s into the next face (x_a, from 7.18 s).
    std::fs::write(
        dir.join("wide.csv"),
        format!("label,start_s,end_s\nx_p,0.5,8\n{faces}"),
    )
    .unwrap();
    let right = json(&run(dir, &["--poses", "right.csv"]));
    let wide = json(&run(dir, &["--poses", "wide.csv"]));
    for (k, x) in right["parameters"].as_object().unwrap() {
        let (a, b) = (x.as_f64().unwrap(), wide["parameters"][k].as_f64().unwrap());
        let sd = right["std"][k].as_f64().unwrap();
        assert!((a - b).abs() < 0.5 * sd, "{k}: {a} vs {b} (std {sd})");
    }
    let warnings = wide["warnings"].to_string();
    assert!(
        warnings.contains("pose `x_p` (wide.csv, 0.50-8.00 s)")
            && warnings.contains("is the pose and"),
        "{warnings}"
    );
}

/// The pose file describes the log, not the --check log (which ends at 37 s, before every
/// span of this file): the check log's poses are detected.
#[test]
fn user_poses_do_not_apply_to_the_check_log() {
    let d = tempfile::tempdir().unwrap();
    let starts = [
        46.1, 52.6, 65.6, 72.1, 78.6, 85.1, 91.7, 98.1, 104.7, 111.1, 117.7, 124.1,
    ];
    let mut csv = String::from("label,start_s,end_s\n");
    for (i, a) in starts.iter().enumerate() {
        csv += &format!("p{i},{},{}\n", a + 0.3, a + 3.3);
    }
    std::fs::write(d.path().join("p.csv"), csv).unwrap();
    let check = example().with_file_name("example-check.sqlite");
    let o = Command::new(BIN)
        .arg("calibrate")
        .arg(example())
        .args([
            "--sensor", "accel", "--json", "-q", "--poses", "p.csv", "--check",
        ])
        .arg(&check)
        .current_dir(d.path())
        .output()
        .unwrap();
    let v = json(&o);
    assert_eq!(v["poses_used"], 12);
    let rc = v["rmse_check"].as_f64().unwrap();
    assert!(rc > 0.0 && rc < 0.05, "rmse_check {rc}");
}

/// imucal's annotated session (fixtures/imucal/generate_turns.py): only its sections, back
/// to back with no motion between them, each row labelled in a `part` column, no time
/// column. Read with `--poses-from-column part`: each face is its whole section (nothing
/// lost where one section's samples meet the next's), the rotation sections are named and
/// not used, and the accelerometer's M is imucal's own Ferraris M of the same sections, its
/// bias the simulation's.
#[test]
fn an_annotated_session_gives_its_poses_from_its_label_column() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/imucal");
    let o = Command::new(BIN)
        .arg("calibrate")
        .arg(dir.join("turns_annotated.csv"))
        .args(["--rate", "100", "--units", "counts", "--gravity", "9.81"])
        .args(["--poses-from-column", "part"])
        .args(["--sensor", "accel", "--method", "sps", "--model", "12"])
        .args(["--json", "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // Six faces of 300 samples (imucal's 3 s at 100 Hz), each whole.
    let poses = report["poses"].as_array().unwrap();
    let labels: Vec<&str> = poses.iter().map(|p| p["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ["x_p", "x_a", "y_p", "y_a", "z_p", "z_a"]);
    assert!(poses.iter().all(|p| p["samples"] == 300), "{poses:?}");
    let warnings = report["warnings"].to_string();
    assert!(!warnings.contains("still in only"), "{warnings}");
    assert!(
        warnings.contains("rotation_section_left_out") && warnings.contains("x_rot, y_rot, z_rot"),
        "{warnings}"
    );
    let fit = &report["fits"][0];
    let read = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap()
    };
    // imucal: acc (m/s^2) = (K_a R_a)^-1 (raw - b_a), so K_a R_a is M in counts per m/s^2.
    let cal = read("turns_imucal.json");
    let names = [
        ["sx", "mxy", "mxz"],
        ["myx", "sy", "myz"],
        ["mzx", "mzy", "sz"],
    ];
    for (i, row) in names.iter().enumerate() {
        for (j, n) in row.iter().enumerate() {
            let k = cal["K_a"][i][i].as_f64().unwrap();
            let theirs = k * cal["R_a"][i][j].as_f64().unwrap();
            let (est, sd) = (
                fit["parameters"][n].as_f64().unwrap(),
                fit["std"][n].as_f64().unwrap(),
            );
            assert!(
                (est - theirs).abs() < 0.5 * sd,
                "{n}: {est} vs imucal {theirs} (std {sd})"
            );
        }
    }
    // The bias against the simulation's truth (imucal's takes each axis from two faces
    // only, so it is not the same estimator).
    for (n, truth) in ["bx", "by", "bz"].iter().zip([120.0, -80.0, 45.0]) {
        let (est, sd) = (
            fit["parameters"][n].as_f64().unwrap(),
            fit["std"][n].as_f64().unwrap(),
        );
        assert!(
            (est - truth).abs() < 3.0 * sd,
            "{n}: {est} vs {truth} (std {sd})"
        );
    }
}

/// The label column is refused with the reason when it cannot be matched to the readings
/// or is not there.
#[test]
fn a_label_column_that_cannot_be_used_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let src =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/imucal/turns_annotated.csv");
    let text = std::fs::read_to_string(src).unwrap();
    // A row with a non-number (dropped on reading) shifts every later reading against the
    // labels.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[5] = "x_p,nan,0,0,0,0,0".into();
    let shifted = d.path().join("shifted.csv");
    std::fs::write(&shifted, lines.join("\n")).unwrap();
    let good = d.path().join("good.csv");
    std::fs::write(&good, &text).unwrap();
    for (file, column, needle) in [
        (&good, "phase", "no column `phase` in the header"),
        (&shifted, "part", "cannot be matched to the readings"),
    ] {
        let o = Command::new(BIN)
            .arg("calibrate")
            .arg(file)
            .args([
                "--rate",
                "100",
                "--units",
                "counts",
                "--poses-from-column",
                column,
            ])
            .args(["--sensor", "accel", "-q"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains(needle), "{column}: {err}");
    }
}

/// Faces given under the wrong labels (x_p and x_a swapped) make SPS fit a negative scale:
/// no sensor has one, so no calibration file is written.
#[test]
fn a_negative_scale_from_swapped_labels_is_never_written() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let faces = "y_p,14,17\ny_a,20.5,23.5\nz_p,27,30\nz_a,33.5,36.5\n";
    std::fs::write(
        dir.join("swapped.csv"),
        format!("label,start_s,end_s\nx_a,0.5,4\nx_p,7.5,10.5\n{faces}"),
    )
    .unwrap();
    let o = run(dir, &["--poses", "swapped.csv", "--out", "dev.json"]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no sensor has such a calibration"), "{err}");
    assert!(!dir.join("dev.json").exists());
}
