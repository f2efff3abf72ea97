//! `apply` and `plan`: a calibration applied and undone, against the true inverse model;
//! planned sessions and turns.

use super::*;

#[test]
fn calibrate_apply_calibrate_gives_identity() {
    let dir = tempfile::tempdir().unwrap();
    let cal = dir.path().join("accel.json");
    let corrected = dir.path().join("corrected.sqlite");
    let example = fixture("example.sqlite");
    cli()
        .args([
            "calibrate",
            example.to_str().unwrap(),
            "--sensor",
            "accel",
            "-q",
            "--out",
        ])
        .arg(&cal)
        .assert()
        .success();
    cli()
        .arg("apply")
        .arg(&cal)
        .arg(&example)
        .arg("--out")
        .arg(&corrected)
        .arg("-q")
        .assert()
        .success();
    // Writing over an existing output is refused.
    cli()
        .arg("apply")
        .arg(&cal)
        .arg(&example)
        .arg("--out")
        .arg(&corrected)
        .assert()
        .failure()
        .code(1);
    let v = run_json(&[
        "calibrate",
        corrected.to_str().unwrap(),
        "--sensor",
        "accel",
    ]);
    let identity = [
        ("bx", 0.0),
        ("by", 0.0),
        ("bz", 0.0),
        ("sx", 1.0),
        ("sy", 1.0),
        ("sz", 1.0),
        ("myx", 0.0),
        ("mzx", 0.0),
        ("mzy", 0.0),
    ];
    for (name, id) in identity {
        let est = v["parameters"][name].as_f64().unwrap();
        let std = v["std"][name].as_f64().unwrap();
        assert!(
            (est - id).abs() < 3.0 * std,
            "{name}: {est} vs {id} (std {std})"
        );
    }
    // The gyroscope and every other table are as they were, row for row (read with plain
    // SQL, not through the crate that wrote them).
    let dump = |path: &std::path::Path, table: &str| -> Vec<String> {
        let c = rusqlite::Connection::open(path).unwrap();
        let mut st = c
            .prepare(&format!("SELECT * FROM {table} ORDER BY rowid"))
            .unwrap();
        let n = st.column_count();
        st.query_map([], |r| {
            Ok((0..n)
                .map(|i| format!("{:?}", r.get_ref(i).unwrap()))
                .collect::<Vec<_>>()
                .join("|"))
        })
        .unwrap()
        .map(Result::unwrap)
        .collect()
    };
    for table in ["gyroscope", "location", "events", "meta"] {
        let (a, b) = (dump(&example, table), dump(&corrected, table));
        assert!(!a.is_empty(), "{table}");
        assert_eq!(a, b, "{table} changed");
    }
    assert_ne!(
        dump(&example, "accelerometer"),
        dump(&corrected, "accelerometer")
    );
}

/// `apply` with the example's true calibration corrects every accelerometer row to
/// `M^-1 (l - B)`, computed here from the truth file with M built by hand (lower
/// triangular: `sx 0 0 / myx sy 0 / mzx mzy sz`), in the SQLite copy and the CSV output.
#[test]
fn apply_corrects_to_the_true_inverse_model() {
    use imu_model::nalgebra::{Matrix3, Vector3};
    let truth: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("example.truth.json")).unwrap())
            .unwrap();
    let p = &truth["accel"]["parameters"];
    let g = |k: &str| p[k].as_f64().unwrap();
    let m = Matrix3::new(
        g("sx"),
        0.0,
        0.0, //
        g("myx"),
        g("sy"),
        0.0, //
        g("mzx"),
        g("mzy"),
        g("sz"),
    );
    let b = Vector3::new(g("bx"), g("by"), g("bz"));
    let q = m.try_inverse().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cal = dir.path().join("true.json");
    std::fs::write(
        &cal,
        serde_json::json!({"sensor": "accel", "model": "9", "units": "m/s^2", "parameters": p})
            .to_string(),
    )
    .unwrap();
    let example = fixture("example.sqlite");
    let raw: Vec<(i64, [f64; 3])> = {
        let c = rusqlite::Connection::open(&example).unwrap();
        let mut st = c
            .prepare("SELECT timestamp_ns, x, y, z FROM accelerometer WHERE typeof(x) = 'real' AND typeof(y) = 'real' AND typeof(z) = 'real' ORDER BY rowid")
            .unwrap();
        st.query_map([], |r| Ok((r.get(0)?, [r.get(1)?, r.get(2)?, r.get(3)?])))
            .unwrap()
            .map(Result::unwrap)
            .collect()
    };
    let expect = |l: [f64; 3]| q * (Vector3::from(l) - b);
    // The SQLite copy: every numeric row, in rowid order.
    let out = dir.path().join("corrected.sqlite");
    cli()
        .arg("apply")
        .arg(&cal)
        .arg(&example)
        .arg("--out")
        .arg(&out)
        .arg("-q")
        .assert()
        .success();
    let c = rusqlite::Connection::open(&out).unwrap();
    let mut st = c
        .prepare("SELECT x, y, z FROM accelerometer WHERE typeof(x) = 'real' AND typeof(y) = 'real' AND typeof(z) = 'real' ORDER BY rowid")
        .unwrap();
    let got: Vec<[f64; 3]> = st
        .query_map([], |r| Ok([r.get(0)?, r.get(1)?, r.get(2)?]))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(got.len(), raw.len());
    for ((_, l), a) in raw.iter().zip(&got) {
        let e = expect(*l);
        for k in 0..3 {
            assert!((a[k] - e[k]).abs() < 1e-12, "{a:?} vs {e}");
        }
    }
    // The CSV: the samples the reader keeps (NaN, duplicate and backward rows dropped).
    let csv = dir.path().join("corrected.csv");
    cli()
        .arg("apply")
        .arg(&cal)
        .arg(&example)
        .arg("--out")
        .arg(&csv)
        .arg("-q")
        .assert()
        .success();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("timestamp_ns,x,y,z"));
    let by_time: std::collections::HashMap<i64, [f64; 3]> = raw.iter().rev().cloned().collect();
    let mut n = 0;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let t: i64 = f[0].parse().unwrap();
        let e = expect(by_time[&t]);
        for k in 0..3 {
            let v: f64 = f[k + 1].parse().unwrap();
            assert!((v - e[k]).abs() < 1e-12, "t {t}: {v} vs {}", e[k]);
        }
        n += 1;
    }
    assert!(n > 15_000 && n <= raw.len(), "{n}");
}

/// `plan` from scratch: the asked-for number of attitudes, in words, the predicted stds
/// falling as poses are added and every parameter determined by the end; without the
/// attitudes that need a jig on request; after the example log's 23 poses its targets are
/// met at once and nothing more is asked for.
#[test]
fn plan_designs_a_session_and_knows_when_a_log_is_enough() {
    let v = plan_json(&["--count", "14", "--avoid-hard"]);
    let next = v["next"].as_array().unwrap();
    assert_eq!(next.len(), 14);
    let worst = |p: &Value| {
        p["std"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    assert!(worst(&next[13]) < 1e-3, "{}", worst(&next[13]));
    assert!(worst(&next[13]) <= worst(&next[9]));
    assert!(next.iter().all(|p| p["attitude"]["hold"] != "on_corner"));
    assert!(
        next.iter()
            .all(|p| !p["attitude"]["words"].as_str().unwrap().is_empty())
    );
    let example = fixture("example.sqlite");
    let v: Value = serde_json::from_slice(
        &cli()
            .args([
                "plan",
                example.to_str().unwrap(),
                "--target-std",
                "bias=0.002,scale=0.0005,misalignment=0.0005",
                "--json",
            ])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    assert_eq!(v["targets_met"], true);
    assert!(v["next"].as_array().unwrap().is_empty());
}

/// `plan --sensor gyro`: turns for the rotation method. Each turn ends in the attitude the
/// rigid-body rotation gives (checked here by Rodrigues' formula, independently of the
/// planner), every axis is turned about, the stop rule holds, and a log is refused.
#[test]
fn plan_gyro_turns_are_rigid_rotations_that_reach_the_targets() {
    let v = plan_json(&[
        "--sensor",
        "gyro",
        "--count",
        "12",
        "--target-std",
        "scale=0.0005,misalignment=0.0005",
    ]);
    assert_eq!(v["targets_met"], true);
    let turns = v["turns"].as_array().unwrap();
    // Six M entries, two constraints a turn: at least four turns (the method's minimum).
    assert!((4..=12).contains(&turns.len()), "{}", turns.len());
    let vec3 = |x: &Value| -> [f64; 3] {
        let a = x.as_array().unwrap();
        [0, 1, 2].map(|i| a[i].as_f64().unwrap())
    };
    let mut up = vec3(&v["start"]["up"]);
    assert!(
        up[2] > 0.999_999 && up[0].abs() + up[1].abs() < 1e-9,
        "{up:?}"
    );
    let mut axes = [false; 3];
    for t in turns {
        let k = vec3(&t["axis"]);
        let theta = -t["angle_deg"].as_f64().unwrap().to_radians();
        // Rodrigues: v cos + (k x v) sin + k (k.v)(1 - cos); gravity turns the other way.
        let kv = k[0] * up[0] + k[1] * up[1] + k[2] * up[2];
        let cross = [
            k[1] * up[2] - k[2] * up[1],
            k[2] * up[0] - k[0] * up[2],
            k[0] * up[1] - k[1] * up[0],
        ];
        let next: [f64; 3] = [0, 1, 2].map(|i| {
            up[i] * theta.cos() + cross[i] * theta.sin() + k[i] * kv * (1.0 - theta.cos())
        });
        let then = vec3(&t["then"]["up"]);
        for i in 0..3 {
            assert!((then[i] - next[i]).abs() < 1e-9, "{t}");
        }
        for (i, a) in k.iter().enumerate() {
            axes[i] |= a.abs() > 0.5;
        }
        up = then;
    }
    assert_eq!(axes, [true; 3], "every axis turned about");
    let last: Vec<f64> = turns.last().unwrap()["std"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_f64().unwrap())
        .collect();
    assert!(last.iter().all(|s| *s <= 5e-4), "{last:?}");
    let refused = cli()
        .arg("plan")
        .arg(fixture("example.sqlite"))
        .args(["--sensor", "gyro"])
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("from scratch"));
}

/// `plan` takes the same sensor and model values as `calibrate` (the same enums): the long
/// sensor names too, a model it cannot plan for refused by name, an unknown one by clap.
#[test]
fn plan_takes_calibrates_sensor_and_model_values() {
    let ok = cli()
        .args([
            "plan",
            "--sensor",
            "accelerometer",
            "--model",
            "12",
            "--count",
            "2",
            "-q",
        ])
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let bias = cli().args(["plan", "--model", "bias"]).output().unwrap();
    assert_eq!(bias.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bias.stderr).contains("--model bias"));
    let unknown = cli().args(["plan", "--model", "7"]).output().unwrap();
    assert_eq!(unknown.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&unknown.stderr).contains("[possible values: bias, 9, 12]"));
}
