//! `calibrate` and `inspect` on the shipped example: the truth recovered, every method and
//! input, usage errors, the JSON, robust options, jobs, MD weights from a still log.

use super::*;

#[test]
fn mp_md_recovers_the_synthetic_truth() {
    let example = fixture("example.sqlite");
    let check = fixture("example-check.sqlite");
    let v = run_json(&[
        "calibrate",
        example.to_str().unwrap(),
        "--sensor",
        "accel",
        "--check",
        check.to_str().unwrap(),
    ]);
    for key in [
        "sensor",
        "method",
        "input",
        "model",
        "reference_magnitude",
        "reference_source",
        "parameters",
        "std",
        "correlation",
        "sigma0",
        "redundancy",
        "iterations",
        "converged",
        "poses_used",
        "samples_used",
        "rmse_fit",
        "rmse_check",
        "warnings",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(
        (
            v["method"].as_str(),
            v["input"].as_str(),
            v["model"].as_str()
        ),
        (Some("mp"), Some("md"), Some("9"))
    );
    assert!(
        v["reference_source"]
            .as_str()
            .unwrap()
            .starts_with("location: ")
    );
    let t = truth();
    for (name, tv) in t["accel"]["parameters"].as_object().unwrap() {
        let est = v["parameters"][name].as_f64().unwrap();
        let std = v["std"][name].as_f64().unwrap();
        let tv = tv.as_f64().unwrap();
        assert!(
            (est - tv).abs() < 4.5 * std,
            "{name}: {est} vs truth {tv} ({:.1} std)",
            (est - tv) / std
        );
    }
    // Noise 0.012 m/s^2 per axis: |a| - g on check samples has about that RMS.
    let rc = v["rmse_check"].as_f64().unwrap();
    assert!((rc - 0.012).abs() < 0.002, "rmse_check {rc}");
    let names = v["correlation"]["names"].as_array().unwrap();
    assert_eq!(names.len(), 9);
    // The report names the stretches it kept out (the example's screen-off stretch).
    let out = cli()
        .args(["calibrate", fixture("example.sqlite").to_str().unwrap()])
        .args(["--sensor", "accel", "--json", "-q"])
        .output()
        .unwrap();
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        report["exclusions"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["reason"] == "screen_off"),
        "{}",
        report["exclusions"]
    );
}

#[test]
fn all_methods_make_an_array_and_failures_keep_their_reason() {
    let example = fixture("example.sqlite");
    let v = run_json(&[
        "calibrate",
        example.to_str().unwrap(),
        "--sensor",
        "gyro",
        "--method",
        "all",
        "--input",
        "md",
    ]);
    let a = v.as_array().unwrap();
    assert_eq!(a.len(), 3);
    // The reason keeps its kind and the setting that would do: the method.
    assert!(
        a[0]["error"]["message"]
            .as_str()
            .unwrap()
            .contains("rate table")
    );
    assert_eq!(a[0]["error"]["code"], "invalid_input");
    assert_eq!(a[0]["error"]["hint"]["setting"], "method");
    assert_eq!(a[0]["error"]["hint"]["value"], "mp");
    assert_eq!(a[2]["method"], "mp");
    assert!(a[2]["parameters"]["bx"].is_number());
    let table = cli()
        .args([
            "calibrate",
            example.to_str().unwrap(),
            "--sensor",
            "accel",
            "--method",
            "all",
            "--input",
            "all",
            "-q",
        ])
        .output()
        .unwrap();
    assert!(table.status.success());
    let text = String::from_utf8(table.stdout).unwrap();
    for col in ["sps/rd", "rls/dd", "mp/md", "RMSE fit", "sigma0"] {
        assert!(text.contains(col), "table lacks {col}:\n{text}");
    }
}

#[test]
fn bad_usage_and_bad_input_exit_with_clear_messages() {
    cli().args(["calibrate"]).assert().failure().code(2);
    cli()
        .args(["calibrate", "x.sqlite", "--sensor", "magnet"])
        .assert()
        .failure()
        .code(2);
    let out = cli()
        .args(["calibrate", "/no/such/log.sqlite", "--sensor", "accel"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.starts_with("error: ") && err.contains("no such file"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.sqlite");
    std::fs::write(&junk, b"not a database at all").unwrap();
    let out = cli().arg("inspect").arg(&junk).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("not an SQLite database")
    );
    let out = cli()
        .args([
            "calibrate",
            fixture("example.sqlite").to_str().unwrap(),
            "--sensor",
            "accel",
            "--gravity",
            "abc",
        ])
        .output()
        .unwrap();
    // A flag out of its range is a usage error, found at parse time.
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr).unwrap().contains("--gravity"));
    cli().arg("--version").assert().success();
    cli().args(["calibrate", "--help"]).assert().success();
}

#[test]
fn inspect_json_has_the_documented_fields() {
    let v = run_json(&["inspect", fixture("example.sqlite").to_str().unwrap()]);
    let streams = v["streams"].as_array().unwrap();
    assert_eq!(streams.len(), 2);
    for s in streams {
        for k in ["name", "samples", "rate_hz", "start_ns", "end_ns"] {
            assert!(s.get(k).is_some(), "stream lacks {k}");
        }
    }
    let segs = v["static_segments"].as_array().unwrap();
    assert_eq!(
        segs.len(),
        23,
        "24 poses, one lost to the screen-off stretch"
    );
    assert_eq!(segs[0]["mean"].as_array().unwrap().len(), 3);
    assert!(
        v["excluded"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["reason"] == "screen_off")
    );
    let kinds: Vec<&str> = v["findings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["kind"].as_str().unwrap())
        .collect();
    assert!(
        kinds.contains(&"non_finite_rows")
            && kinds.contains(&"duplicate_timestamps")
            && kinds.contains(&"gap"),
        "{kinds:?}"
    );
    assert!((v["gravity"]["value"].as_f64().unwrap() - 9.7943).abs() < 1e-3);
}

#[test]
fn robust_option_runs_every_method_and_parses_strictly() {
    let example = fixture("example.sqlite");
    // `--robust` alone (Tukey) may stand before the log; every method runs and MP still
    // recovers the truth.
    let v = run_json(&[
        "calibrate",
        "--robust",
        example.to_str().unwrap(),
        "--sensor",
        "accel",
        "--method",
        "all",
        "--input",
        "md",
    ]);
    let a = v.as_array().unwrap();
    assert_eq!(a.len(), 3);
    for r in a {
        assert!(r.get("error").is_none(), "{r}");
    }
    let t = truth();
    for (name, tv) in t["accel"]["parameters"].as_object().unwrap() {
        let (est, std) = (
            a[2]["parameters"][name].as_f64().unwrap(),
            a[2]["std"][name].as_f64().unwrap(),
        );
        let tv = tv.as_f64().unwrap();
        assert!((est - tv).abs() < 4.5 * std, "{name}: {est} vs {tv}");
    }
    let huber = run_json(&[
        "calibrate",
        example.to_str().unwrap(),
        "--sensor",
        "accel",
        "--robust=huber",
    ]);
    assert_eq!(huber["method"], "mp");
    assert_eq!(huber["robust"], "huber (k = 2.5)");
    assert_eq!(a[0]["robust"], "tukey (c = 4.685)");
    cli()
        .args(["calibrate", example.to_str().unwrap(), "--robust=bogus"])
        .assert()
        .failure()
        .code(2);
}

/// Fits run in parallel; the numbers do not depend on how many at once.
#[test]
fn results_do_not_depend_on_jobs() {
    let example = fixture("example.sqlite");
    let run = |jobs: &str| {
        run_json(&[
            "calibrate",
            example.to_str().unwrap(),
            "--sensor",
            "accel",
            "--method",
            "all",
            "--input",
            "all",
            "-j",
            jobs,
        ])
    };
    let one = run("1");
    assert_eq!(one.as_array().unwrap().len(), 9);
    assert_eq!(one, run("2"));
    assert_eq!(one, run("5"));
}

/// `--noise-from` a still log weighs MD by the Allan variance at each pose's length. The
/// example's noise is white (no bias walk), so with a still log of that noise the weights
/// are the truth and the global test accepts sigma0; a factor or unit slip (adev for its
/// square, tau in samples) moves sigma0 by orders of magnitude. A still log of twice the
/// noise halves sigma0.
#[test]
fn md_weights_from_a_still_logs_allan_variance() {
    use imu_io_oars::{Log, Stream, StreamKind, write_oars};
    use imu_model::nalgebra::Vector3;
    let dir = tempfile::tempdir().unwrap();
    // The example's accelerometer has white noise of this std per axis (its truth file).
    let noise = truth()["accel"]["sim"]["noise"].as_f64().unwrap();
    // Two still logs of the same draws, one at the true noise, one at twice it.
    let still_log = |name: &str, sigma: f64| {
        let mut normal = crate::common::normal_source(9);
        let n = 100_000i64;
        let t: Vec<i64> = (0..n).map(|i| i * 10_000_000).collect();
        let v: Vec<Vector3<f64>> = (0..n)
            .map(|_| Vector3::new(sigma * normal(), sigma * normal(), 9.8 + sigma * normal()))
            .collect();
        let mut log = Log::default();
        log.streams.insert(
            StreamKind::Accelerometer,
            Stream::new(StreamKind::Accelerometer, t, v),
        );
        let path = dir.path().join(name);
        write_oars(&path, &log).unwrap();
        path
    };
    let example = fixture("example.sqlite");
    let fit_with = |still: &std::path::Path| -> Value {
        let out = cli()
            .args([
                "calibrate",
                example.to_str().unwrap(),
                "--sensor",
                "accel",
                "--json",
                "--noise-from",
            ])
            .arg(still)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        fits(serde_json::from_slice(&out.stdout).unwrap())
    };
    let right = fit_with(&still_log("still.sqlite", noise));
    let doubled = fit_with(&still_log("still-2x.sqlite", 2.0 * noise));
    // With the true noise the weights are right: the two-sided global test accepts sigma0.
    let test = &right["variance_test"];
    let (p_upper, p_lower) = (
        test["p_value"].as_f64().unwrap(),
        test["p_value_lower"].as_f64().unwrap(),
    );
    assert!(
        p_upper > 1e-3 && p_lower > 1e-3,
        "sigma0 {} with the true noise: the test rejects it ({test})",
        right["sigma0"]
    );
    // Twice the noise is a quarter of the weights: sigma0 halves exactly (the two still
    // logs' Allan variances differ by the factor 4 to rounding).
    let (a, b) = (
        right["sigma0"].as_f64().unwrap(),
        doubled["sigma0"].as_f64().unwrap(),
    );
    assert!(
        (b / a - 0.5).abs() < 1e-6,
        "sigma0 {a} with the true noise, {b} with twice it"
    );
    assert!(
        right["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w["code"] == "mean_weights_from_allan"
                && w["message"].as_str().unwrap().contains("Allan variance")),
        "{}",
        right["warnings"]
    );
}
