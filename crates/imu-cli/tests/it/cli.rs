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

/// The figures show what the JSON report says: each parameter panel puts every fit's point
/// at its estimate and its error bar at +-1 std (read back through the panel's own axis
/// ticks), each heat-map cell holds the correlation of the row and column its labels name,
/// and the histogram's axes are labelled.
#[test]
fn plots_show_the_reported_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let out = cli()
        .args([
            "calibrate",
            fixture("example.sqlite").to_str().unwrap(),
            "--sensor",
            "accel",
            "--method",
            "all",
            "-q",
            "--json",
            "--plots",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    let fits = report["fits"].as_array().unwrap();
    let fit = |label: &str| {
        fits.iter()
            .find(|f| {
                format!(
                    "{}/{}",
                    f["method"].as_str().unwrap(),
                    f["input"].as_str().unwrap()
                ) == label
            })
            .unwrap_or_else(|| panic!("no fit {label} in the report"))
    };
    let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();

    let params = read("parameters.svg");
    let panels = svg::parameter_panels(&params);
    let names = ["bx", "by", "bz", "sx", "sy", "sz", "myx", "mzx", "mzy"];
    assert_eq!(
        panels.iter().map(|p| p.name.as_str()).collect::<Vec<_>>(),
        names,
        "one panel a parameter, in order"
    );
    for p in &panels {
        assert_eq!(p.points.len(), 3, "{}: one point per fit", p.name);
        for (label, value_at_point, half_bar) in &p.points {
            let f = fit(label);
            let (v, s) = (
                f["parameters"][&p.name].as_f64().unwrap(),
                f["std"][&p.name].as_f64().unwrap(),
            );
            // Pixel positions are whole numbers: half a pixel each way, in value units.
            let tol = 1.5 * p.value_per_pixel;
            assert!(
                (value_at_point - v).abs() <= tol,
                "{} {label}: the point shows {value_at_point}, the report says {v}",
                p.name
            );
            assert!(
                (half_bar - s).abs() <= tol,
                "{} {label}: the bar shows +-{half_bar}, the report's std is {s}",
                p.name
            );
        }
    }

    let heat = read("correlation_sps_md.svg");
    let cells = svg::heatmap_cells(&heat);
    assert_eq!(cells.len(), 81, "a 9 x 9 heat map");
    let corr = &fit("sps/md")["correlation"];
    let order: Vec<&str> = corr["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    for (row, col, shown) in &cells {
        let (i, j) = (
            order.iter().position(|n| n == row).unwrap(),
            order.iter().position(|n| n == col).unwrap(),
        );
        let want = corr["matrix"][i][j].as_f64().unwrap();
        assert_eq!(shown, &format!("{want:.2}"), "cell ({row}, {col})");
    }

    let hist = svg::texts(&read("residuals_mp_md.svg"));
    for label in ["samples", "residual (m/s^2)"] {
        assert!(
            hist.iter().any(|(_, _, t)| t == label),
            "histogram axis `{label}`: {hist:?}"
        );
    }
}

/// Reading back what an SVG figure of `imu-plot` draws.
mod svg {
    /// Every `<text>` element: its x, y and text.
    pub fn texts(svg: &str) -> Vec<(f64, f64, String)> {
        let doc = roxmltree::Document::parse(svg).expect("an SVG figure is well-formed XML");
        doc.descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| {
                (
                    num(&n, "x"),
                    num(&n, "y"),
                    n.text().unwrap_or("").trim().to_string(),
                )
            })
            .collect()
    }

    fn num(n: &roxmltree::Node, attr: &str) -> f64 {
        n.attribute(attr)
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    }

    /// One panel of the parameter figure: the parameter, the value one pixel stands for,
    /// and per fit label its point's value and its error bar's half-length, in the units
    /// of the panel's axis.
    pub struct Panel {
        pub name: String,
        pub value_per_pixel: f64,
        pub points: Vec<(String, f64, f64)>,
    }

    pub fn parameter_panels(svg: &str) -> Vec<Panel> {
        let doc = roxmltree::Document::parse(svg).expect("well-formed XML");
        struct Raw {
            name: String,
            ticks: Vec<(f64, f64)>,
            labels: Vec<(String, f64)>,
            circles: Vec<(f64, f64)>,
            bars: Vec<(f64, f64, f64)>,
        }
        let mut raw: Vec<Raw> = Vec::new();
        for n in doc.descendants() {
            let text = n.text().unwrap_or("").trim();
            if n.has_tag_name("text") {
                if let Some((name, _unit)) = text.split_once(" (") {
                    raw.push(Raw {
                        name: name.into(),
                        ticks: vec![],
                        labels: vec![],
                        circles: vec![],
                        bars: vec![],
                    });
                } else if let Some(p) = raw.last_mut() {
                    match (n.attribute("text-anchor"), text.parse::<f64>()) {
                        (Some("end"), Ok(v)) => p.ticks.push((v, num(&n, "y"))),
                        (Some("middle"), Err(_)) => p.labels.push((text.into(), num(&n, "x"))),
                        _ => {}
                    }
                }
            } else if let Some(p) = raw.last_mut() {
                if n.has_tag_name("circle") {
                    p.circles.push((num(&n, "cx"), num(&n, "cy")));
                } else if n.has_tag_name("line")
                    && n.attribute("stroke") == Some("#FF0000")
                    && n.attribute("x1") == n.attribute("x2")
                {
                    p.bars.push((num(&n, "x1"), num(&n, "y1"), num(&n, "y2")));
                }
            }
        }
        raw.into_iter()
            .map(|p| {
                assert!(p.ticks.len() >= 2, "{}: the value axis has ticks", p.name);
                let ((v0, y0), (v1, y1)) = (p.ticks[0], p.ticks[p.ticks.len() - 1]);
                let per_px = (v1 - v0) / (y1 - y0);
                let value = |y: f64| v0 + (y - y0) * per_px;
                let points = p
                    .labels
                    .iter()
                    .map(|(label, x)| {
                        let &(_, cy) = p
                            .circles
                            .iter()
                            .find(|c| (c.0 - x).abs() < 0.5)
                            .unwrap_or_else(|| {
                                panic!("{}: no point above the label {label}", p.name)
                            });
                        let &(_, ya, yb) = p
                            .bars
                            .iter()
                            .find(|b| (b.0 - x).abs() < 0.5)
                            .unwrap_or_else(|| {
                                panic!("{}: no error bar above the label {label}", p.name)
                            });
                        (label.clone(), value(cy), ((ya - yb) * per_px).abs() / 2.0)
                    })
                    .collect();
                Panel {
                    name: p.name,
                    value_per_pixel: per_px.abs(),
                    points,
                }
            })
            .collect()
    }

    /// The heat map's cells: (row label, column label, the text in the cell), each cell
    /// placed by the axis labels nearest to it.
    pub fn heatmap_cells(svg: &str) -> Vec<(String, String, String)> {
        let all = texts(svg);
        let is_value = |t: &str| t.parse::<f64>().is_ok();
        let names: Vec<&(f64, f64, String)> = all
            .iter()
            .filter(|(_, _, t)| !is_value(t) && !t.contains(' ') && t.len() <= 3)
            .collect();
        // Column labels share one y (below the map), row labels one x (left of it).
        let bottom = names.iter().map(|n| n.1).fold(f64::NEG_INFINITY, f64::max);
        let cols: Vec<_> = names
            .iter()
            .filter(|n| (n.1 - bottom).abs() < 0.5)
            .collect();
        let rows: Vec<_> = names
            .iter()
            .filter(|n| (n.1 - bottom).abs() >= 0.5)
            .collect();
        assert_eq!(
            (rows.len(), cols.len()),
            (9, 9),
            "nine row and nine column labels"
        );
        let nearest =
            |set: &[&&(f64, f64, String)], key: &dyn Fn(&(f64, f64, String)) -> f64, at: f64| {
                set.iter()
                    .min_by(|a, b| (key(a) - at).abs().total_cmp(&(key(b) - at).abs()))
                    .map(|n| n.2.clone())
                    .unwrap()
            };
        all.iter()
            .filter(|(_, _, t)| is_value(t))
            .map(|(x, y, t)| {
                (
                    nearest(&rows, &|n| n.1, *y),
                    nearest(&cols, &|n| n.0, *x),
                    t.clone(),
                )
            })
            .collect()
    }
}

/// `denoise --text` through the binary against PyWavelets (fixtures/wavelet/generate.py).
#[test]
fn denoise_text_matches_pywavelets() {
    let fx: Value = serde_json::from_str(
        &std::fs::read_to_string(fixture("wavelet/pywt_reference.json")).unwrap(),
    )
    .unwrap();
    let case = fx["denoise"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["wavelet"] == "db4" && c["rule"] == "soft")
        .unwrap();
    let x: Vec<f64> = case["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let y: Vec<f64> = case["y"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.csv");
    let output = dir.path().join("out.csv");
    let mut text = String::from("ax,copy\n");
    for v in &x {
        text += &format!("{v},{v}\n");
    }
    std::fs::write(&input, text).unwrap();
    let level = case["level"].as_u64().unwrap().to_string();
    cli()
        .args([
            "denoise",
            "--wavelet",
            "db4",
            "--threshold",
            "soft",
            "--level",
            &level,
            "--text",
        ])
        .arg(&input)
        .arg("--out")
        .arg(&output)
        .assert()
        .success();
    let out = std::fs::read_to_string(&output).unwrap();
    assert_eq!(out.lines().count(), y.len() + 1, "a header and every row");
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("ax,copy"), "header kept");
    for (i, line) in lines.enumerate() {
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        assert!(
            (f[0] - y[i]).abs() < 1e-10 && (f[1] - y[i]).abs() < 1e-10,
            "row {i}"
        );
    }
}

/// The example's gyroscope has M = I: the rotation method finds the identity within its stds
/// and the MP bias near the truth.
#[test]
fn gyro_rotations_on_the_example() {
    let v = run_json(&[
        "calibrate",
        fixture("example.sqlite").to_str().unwrap(),
        "--sensor",
        "gyro",
        "--method",
        "rotations",
    ]);
    assert_eq!(v["method"], "rotations");
    assert_eq!(
        v["reference_source"],
        "gravity directions of the calibrated accelerometer"
    );
    assert_eq!(v["model"], "12");
    for (name, id) in [
        ("sx", 1.0),
        ("sy", 1.0),
        ("sz", 1.0),
        ("myx", 0.0),
        ("mzx", 0.0),
        ("mzy", 0.0),
        ("mxy", 0.0),
        ("mxz", 0.0),
        ("myz", 0.0),
    ] {
        let est = v["parameters"][name].as_f64().unwrap();
        let std = v["std"][name].as_f64().unwrap();
        assert!((est - id).abs() < 4.5 * std, "{name}: {est} ± {std}");
    }
    let t = truth();
    for name in ["bx", "by", "bz"] {
        let est = v["parameters"][name].as_f64().unwrap();
        let std = v["std"][name].as_f64().unwrap();
        let tv = t["gyro"]["parameters"][name].as_f64().unwrap();
        assert!((est - tv).abs() < 4.5 * std, "{name}: {est} vs {tv}");
    }
    // The accelerometer is refused for this method.
    cli()
        .args([
            "calibrate",
            fixture("example.sqlite").to_str().unwrap(),
            "--sensor",
            "accel",
            "--method",
            "rotations",
        ])
        .assert()
        .failure()
        .code(1);
}

/// A still log of white noise (std 0.02 at 100 Hz) has white-noise density 0.02 / sqrt(100).
#[test]
fn allan_on_a_still_log() {
    use imu_io_oars::{Log, Stream, StreamKind, write_oars};
    use imu_model::nalgebra::Vector3;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("still.sqlite");
    let mut normal = crate::common::normal_source(5);
    let n = 60_000i64;
    let t: Vec<i64> = (0..n).map(|i| i * 10_000_000).collect();
    let v: Vec<Vector3<f64>> = (0..n)
        .map(|_| Vector3::new(0.02 * normal(), 0.02 * normal(), 9.8 + 0.02 * normal()))
        .collect();
    // A gyroscope of white noise 0.001 rad/s at 100 Hz: density 1e-4 rad/s/sqrt(Hz).
    let g: Vec<Vector3<f64>> = (0..n)
        .map(|_| Vector3::new(0.001 * normal(), 0.001 * normal(), 0.001 * normal()))
        .collect();
    let mut log = Log::default();
    log.streams.insert(
        StreamKind::Accelerometer,
        Stream::new(StreamKind::Accelerometer, t.clone(), v),
    );
    // Kalibr's file needs both sensors: an accelerometer alone is refused, with the reason.
    let alone = dir.path().join("accel-only.sqlite");
    write_oars(&alone, &log).unwrap();
    let out = cli()
        .arg("allan")
        .arg(&alone)
        .args(["--sensor", "accel", "-q", "--kalibr"])
        .arg(dir.path().join("never.yaml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("both sensors") && err.contains("no gyro"),
        "{err}"
    );
    assert!(!dir.path().join("never.yaml").exists());
    log.streams.insert(
        StreamKind::Gyroscope,
        Stream::new(StreamKind::Gyroscope, t, g),
    );
    write_oars(&path, &log).unwrap();
    let kalibr = dir.path().join("imu.yaml");
    let plot = dir.path().join("adev.svg");
    let v = {
        let out = cli()
            .arg("allan")
            .arg(&path)
            .args(["--sensor", "accel", "--json", "-q", "--kalibr"])
            .arg(&kalibr)
            .arg("--plot")
            .arg(&plot)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<Value>(&out.stdout).unwrap()
    };
    for axis in ["x", "y", "z"] {
        let nd = v[axis]["white_noise_density"].as_f64().unwrap();
        assert!((nd - 0.002).abs() < 0.0001, "{axis}: {nd}");
        assert_eq!(
            v[axis]["tau"].as_array().unwrap().len(),
            v[axis]["adev"].as_array().unwrap().len()
        );
        // White noise only: no rate random walk to see.
        assert!(v[axis]["rate_random_walk"].is_null(), "{axis}");
    }
    // The YAML's figures are the JSON's, and finite (no NaN in a file Kalibr reads); it
    // holds every key Kalibr's IMU reader requires, for both sensors.
    let yaml: serde_norway::Value =
        serde_norway::from_str(&std::fs::read_to_string(&kalibr).unwrap()).unwrap();
    let figure = |key: &str| -> f64 {
        yaml[key]
            .as_f64()
            .unwrap_or_else(|| panic!("no number {key} in {yaml:?}"))
    };
    assert_eq!(yaml["rostopic"].as_str(), Some("/imu0"));
    assert!((figure("update_rate") - 100.0).abs() < 1e-6);
    let nd = figure("accelerometer_noise_density");
    let json_nd = v["kalibr"]["accelerometer_noise_density"].as_f64().unwrap();
    assert!((nd - json_nd).abs() <= 1e-12 * json_nd, "{nd} vs {json_nd}");
    assert!((nd - 0.002).abs() < 0.0001);
    let gd = figure("gyroscope_noise_density");
    assert!((gd - 1e-4).abs() < 5e-6, "{gd}");
    for key in ["accelerometer_random_walk", "gyroscope_random_walk"] {
        let rw = figure(key);
        assert!(rw.is_finite() && rw > 0.0, "{key}: {yaml:?}");
    }
    // White noise only: each random walk is the bound, and the file says so.
    let text = std::fs::read_to_string(&kalibr).unwrap();
    assert_eq!(text.matches("upper bound").count(), 2, "{text}");
    assert!(std::fs::read_to_string(&plot).unwrap().contains("<svg"));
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

/// The Xsens set writes the accelerometer and the gyroscope to two files; `--with` joins them,
/// and `--method rotations` then reaches imu_tk's gyroscope calibration. The two frames differ
/// by a rotation (imu_tk's accelerometer is upper-triangular, ours lower-triangular), so the
/// comparison is on the rotation-invariant `M M^T` (`M` maps rad/s to counts): imu_tk's is
/// `K T^-1` from its published inverse scales `K` and misalignment `T`
/// (fixtures/README.md).
#[test]
fn rotations_from_two_files_reach_imu_tk() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/imu_tk_xsens");
    assert!(
        dir.join("xsens_acc.txt").exists(),
        "this test reads the real Xsens set from {}",
        dir.display()
    );
    let (acc, gyro) = (dir.join("xsens_acc.txt"), dir.join("xsens_gyro.txt"));
    let v = run_json(&[
        "calibrate",
        acc.to_str().unwrap(),
        "--format",
        "text",
        "--columns",
        "t,ax,ay,az",
        "--with",
        gyro.to_str().unwrap(),
        "--with-columns",
        "t,gx,gy,gz",
        "--units",
        "counts",
        "--gravity",
        "9.81744",
        "--window",
        "1.01",
        "--init-still",
        "50",
        "--sensor",
        "gyro",
        "--method",
        "rotations",
        "--gyro-scale-guess",
        "4770",
        "--gyro-bias",
        "first",
    ]);
    let p = |n: &str| v["parameters"][n].as_f64().unwrap();
    let m = imu_model::nalgebra::Matrix3::new(
        p("sx"),
        p("mxy"),
        p("mxz"),
        p("myx"),
        p("sy"),
        p("myz"),
        p("mzx"),
        p("mzy"),
        p("sz"),
    );
    let k = imu_model::nalgebra::Matrix3::from_diagonal(&imu_model::nalgebra::Vector3::new(
        4777.96, 4764.21, 4773.66,
    ));
    let t = imu_model::nalgebra::Matrix3::<f64>::new(
        1.0, 0.00593634, 0.00111101, 0.00808812, 1.0, -0.0535569, 0.0253067, -0.0025513, 1.0,
    );
    let reference = k * t.try_inverse().unwrap();
    let (ours, theirs) = (m * m.transpose(), reference * reference.transpose());
    for i in 0..3 {
        let (a, b) = (ours[(i, i)].sqrt(), theirs[(i, i)].sqrt());
        assert!(
            ((a - b) / b).abs() < 5e-4,
            "row {i}: |M row| {a} vs imu_tk {b}"
        );
    }
    let rel = (ours - theirs).abs().max() / theirs.abs().max();
    assert!(
        rel < 1e-3,
        "M M^T differs by {rel:.2e} of its largest entry"
    );
    // A second file with a stream the log has already is a clear error.
    let out = cli()
        .args([
            "inspect",
            acc.to_str().unwrap(),
            "--columns",
            "t,ax,ay,az",
            "--with",
        ])
        .arg(&acc)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("both files have the accelerometer stream"),
        "{err}"
    );
    // Bias from the first still pose, as imu_tk's (32777.14 / 32459.80 / 32511.85).
    for (n, b) in [("bx", 32777.14), ("by", 32459.80), ("bz", 32511.85)] {
        assert!((p(n) - b).abs() < 0.5, "{n}: {} vs {b}", p(n));
    }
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
