//! `--method turns` on a simulated Ferraris session (fixtures/imucal/generate_turns.py):
//! six faces, one full turn about each axis with that axis vertical, quarter and half turns
//! between faces, raw counts. The gyroscope's M comes out within its stds of the
//! simulation's truth and of imucal 2.6.0's own Ferraris calibration of the same samples;
//! the face changes are named and left out.

use assert_cmd::Command;
use serde_json::Value;

fn fixture(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/imucal")
        .join(name)
}

fn json(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(fixture(name)).unwrap()).unwrap()
}

fn matrix(v: &Value) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| v[i][j].as_f64().unwrap()))
}

/// The name of M's entry (row, column) in the parameter layout.
fn name(r: usize, c: usize) -> &'static str {
    match (r, c) {
        (0, 0) => "sx",
        (1, 1) => "sy",
        (2, 2) => "sz",
        (1, 0) => "myx",
        (2, 0) => "mzx",
        (2, 1) => "mzy",
        (0, 1) => "mxy",
        (0, 2) => "mxz",
        _ => "myz",
    }
}

#[test]
fn whole_turns_give_the_gyroscope_m_as_imucal_does() {
    let o = Command::cargo_bin("imu-calib")
        .unwrap()
        .args(["calibrate", fixture("turns_session.csv").to_str().unwrap()])
        .args([
            "--accel-units",
            "counts",
            "--gyro-units",
            "counts",
            "--sensor",
            "gyro",
        ])
        .args([
            "--method",
            "turns",
            "--gyro-scale-guess",
            "940",
            "--json",
            "-q",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: Value = serde_json::from_slice(&o.stdout).unwrap();
    let fit = &report["fits"][0];
    assert_eq!(fit["method"], "turns");
    assert_eq!(fit["model"], "12");
    let truth = matrix(&json("turns_truth.json")["gyro_m_counts_per_radps"]);
    // imucal: gyr (deg/s) = (K_g R_g)^-1 (raw - ...), so K_g R_g is M in counts per deg/s.
    let cal = json("turns_imucal.json");
    let (k, r) = (matrix(&cal["K_g"]), matrix(&cal["R_g"]));
    let deg = 180.0 / std::f64::consts::PI;
    let mut z2 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let n = name(i, j);
            let est = fit["parameters"][n].as_f64().unwrap();
            let sd = fit["std"][n].as_f64().unwrap();
            let theirs = k[i][i] * r[i][j] * deg;
            let z = (est - truth[i][j]) / sd;
            z2 += z * z;
            assert!(z.abs() < 3.5, "{n}: {est} ± {sd} vs truth {}", truth[i][j]);
            assert!(
                (est - theirs).abs() < 4.0 * sd,
                "{n}: {est} ± {sd} vs imucal {theirs}"
            );
        }
    }
    // The stds are honest: RMS standardised error over the nine entries near 1.
    let rms = (z2 / 9.0).sqrt();
    assert!((0.4..1.8).contains(&rms), "RMS standardised error {rms:.2}");
    // The five face changes (quarter and half turns) are named, not used.
    let left: Vec<&str> = fit["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|w| w["code"] == "motion_left_out")
        .map(|w| w["message"].as_str().unwrap())
        .collect();
    assert_eq!(left.len(), 5, "{left:?}");
    assert!(
        left.iter().all(|m| m.contains("not a whole turn")),
        "{left:?}"
    );
    // One turn an axis: no redundancy, so no sigma0 is claimed.
    assert!(fit["sigma0"].is_null() && fit["redundancy"] == 0);
}

/// The same session with a g-sensitivity of about 1 count per m/s^2: with
/// `--gyro-model bias+g` G comes out of the still poses and each turn loses `G a(t)`, so M
/// and G land within their stds of the truth; with the bias alone the report says G is
/// there.
#[test]
fn whole_turns_with_a_g_sensitivity() {
    let run = |model: &str| -> Value {
        let o = Command::cargo_bin("imu-calib")
            .unwrap()
            .args([
                "calibrate",
                fixture("turns_session_g.csv").to_str().unwrap(),
            ])
            .args([
                "--accel-units",
                "counts",
                "--gyro-units",
                "counts",
                "--sensor",
                "gyro",
            ])
            .args([
                "--method",
                "turns",
                "--gyro-scale-guess",
                "940",
                "--json",
                "-q",
            ])
            .args(["--gyro-model", model])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let truth = json("turns_truth_g.json");
    let (m, g) = (
        matrix(&truth["gyro_m_counts_per_radps"]),
        matrix(&truth["gyro_g_counts_per_mps2"]),
    );
    let report = run("bias+g");
    let fit = &report["fits"][0];
    for i in 0..3 {
        for j in 0..3 {
            for (n, t, k) in [
                (name(i, j).to_string(), m[i][j], 3.5),
                (
                    format!("g{}{}", ["x", "y", "z"][i], ["x", "y", "z"][j]),
                    g[i][j],
                    4.0,
                ),
            ] {
                let est = fit["parameters"][&n].as_f64().unwrap();
                let sd = fit["std"][&n].as_f64().unwrap();
                assert!((est - t).abs() < k * sd, "{n}: {est} ± {sd} vs truth {t}");
            }
        }
    }
    let plain = run("bias");
    let said = |r: &Value, code: &str| {
        let run_level = r["warnings"].as_array().unwrap().iter();
        let fit_level = r["fits"][0]["warnings"].as_array().unwrap().iter();
        run_level.chain(fit_level).any(|w| w["code"] == code)
    };
    assert!(said(&plain, "g_sensitivity_significant"));
    assert!(!said(&report, "g_sensitivity_significant"));
}
