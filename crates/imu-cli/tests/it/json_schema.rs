//! `docs/json.md` and the JSON `imu-calib` writes are one: the test reads each documented
//! table (the report, each fit, the device file, each sensor of it) and checks real output
//! against it, both ways, and the values where the table lists them.

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_imu-calib");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `key -> listed values` from the table rows of docs/json.md (`| `key` | ... |`) of the
/// `n`th table (0: the report, 1: each fit, 2: the device file, 3: each sensor, 4: warnings
/// and errors, 5: `inspect`, 6: `allan`).
fn documented(n: usize) -> Vec<(String, Vec<String>)> {
    let text = std::fs::read_to_string(root().join("docs/json.md")).unwrap();
    let tables: Vec<&str> = text.split("| key | meaning |").skip(1).collect();
    assert_eq!(tables.len(), 7, "docs/json.md has seven tables");
    let table = tables[n].split("\n\n").next().unwrap();
    let mut out = Vec::new();
    for line in table.lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<&str> = line.split(" | ").collect();
        let keys = cells[0].trim_start_matches("| ");
        let meaning = cells.get(1).copied().unwrap_or("");
        // The values a row lists: its backticked words (after a colon where there is one;
        // `x ...` stands for any value that starts with `x`).
        let list = meaning.split_once(": `").map_or(meaning, |(_, rest)| rest);
        // A row is a list when its meaning starts with one (or follows a colon); other rows
        // describe, with examples.
        let list = if meaning.starts_with('`') || meaning.contains(": `") {
            format!("`{}", list.trim_start_matches('`'))
        } else {
            String::new()
        };
        let values: Vec<String> = list
            .split('`')
            .skip(1)
            .step_by(2)
            .map(|v| v.trim_matches('"').to_string())
            .collect();
        for k in keys.split(", ") {
            out.push((k.trim_matches('`').to_string(), values.clone()));
        }
    }
    out
}

fn output(args: &[&str]) -> serde_json::Value {
    let o = Command::new(BIN).args(args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// Checks an object's keys against a table (`optional` keys may be missing), and its
/// string values against the values the table lists.
fn check(what: &str, v: &serde_json::Value, doc: &[(String, Vec<String>)], optional: &[&str]) {
    let doc_keys: BTreeSet<&str> = doc.iter().map(|(k, _)| k.as_str()).collect();
    let keys: BTreeSet<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    let undocumented: Vec<_> = keys.difference(&doc_keys).collect();
    let missing: Vec<_> = doc_keys
        .difference(&keys)
        .filter(|k| !optional.contains(k))
        .collect();
    assert!(
        undocumented.is_empty(),
        "{what}: in the output, not in docs/json.md: {undocumented:?}"
    );
    assert!(
        missing.is_empty(),
        "{what}: in docs/json.md, not in the output: {missing:?}"
    );
    for (k, values) in doc {
        if values.is_empty() {
            continue;
        }
        // Only string values are listed; objects and numbers are described.
        let serde_json::Value::String(got) = &v[k.as_str()] else {
            continue;
        };
        assert!(
            values
                .iter()
                .any(|x| x == got || x.strip_suffix("...").is_some_and(|p| got.starts_with(p))),
            "{what}: `{k}` is {got}, docs/json.md lists {values:?}"
        );
    }
}

/// The keys of a fit that only a fit that ran has.
const ESTIMATE_KEYS: [&str; 21] = [
    "parameters",
    "std",
    "covariance",
    "correlation",
    "sigma0",
    "redundancy",
    "iterations",
    "converged",
    "condition_number",
    "poses_used",
    "samples_used",
    "rmse_fit",
    "rmse_check",
    "variance_test",
    "g_test",
    "heading_free_std",
    "robust",
    "faces",
    "reliability",
    "poses_left_out",
    "warnings",
];

#[test]
fn calibrate_json_matches_docs_json_md() {
    let (report_doc, fit_doc) = (documented(0), documented(1));
    assert!(fit_doc.len() > 20, "{fit_doc:?}");
    let log = root().join("fixtures/example.sqlite");
    let log = log.to_str().unwrap();
    let mut reports = vec![output(&[
        "calibrate",
        log,
        "--sensor",
        "accel",
        "--method",
        "all",
        "--input",
        "all",
        "--json",
        "-q",
    ])];
    reports.push(output(&[
        "calibrate",
        log,
        "--sensor",
        "gyro",
        "--method",
        "all",
        "--json",
        "-q",
    ]));
    let notice_doc = documented(4);
    let (codes, settings) = (&notice_doc[0].1, &notice_doc[2].1);
    assert!(codes.len() > 30 && settings.len() > 10, "{notice_doc:?}");
    // A warning or an error: its keys, its code among those listed, its hint's setting too.
    let notice = |what: &str, n: &serde_json::Value| {
        check(what, n, &notice_doc, &["hint"]);
        let code = n["code"].as_str().unwrap();
        assert!(codes.iter().any(|c| c == code), "{what}: code {code}");
        if let Some(h) = n.get("hint") {
            let s = h["setting"].as_str().unwrap();
            assert!(settings.iter().any(|x| x == s), "{what}: setting {s}");
        }
    };
    let mut notices = 0;
    let mut failed = 0;
    // A finding record's keys: the `{...}` the `findings` row lists.
    let finding_keys: BTreeSet<String> =
        report_doc.iter().find(|(k, _)| k == "findings").unwrap().1[0]
            .trim_matches(['{', '}'])
            .split(", ")
            .map(str::to_string)
            .collect();
    for r in &reports {
        check("report", r, &report_doc, &[]);
        let findings = r["findings"].as_array().unwrap();
        assert!(!findings.is_empty(), "the example's findings are checked");
        for f in findings {
            let keys: BTreeSet<String> = f.as_object().unwrap().keys().cloned().collect();
            assert!(keys.is_subset(&finding_keys), "finding {keys:?}");
            assert!(
                keys.contains("kind") && keys.contains("message"),
                "{keys:?}"
            );
        }
        for w in r["warnings"].as_array().unwrap() {
            notice("warning", w);
            notices += 1;
        }
        for f in r["fits"].as_array().unwrap() {
            for w in f["warnings"].as_array().into_iter().flatten() {
                notice("fit warning", w);
                notices += 1;
            }
            if let Some(e) = f.get("error") {
                notice("error", e);
                notices += 1;
            }
        }
        for f in r["fits"].as_array().unwrap() {
            if f.get("error").is_some() {
                failed += 1;
                // A failed fit: the common keys and the reason, none of the estimate's.
                check("failed fit", f, &fit_doc, &ESTIMATE_KEYS);
                for k in &ESTIMATE_KEYS {
                    assert!(f.get(*k).is_none(), "a failed fit has `{k}`");
                }
            } else {
                check("fit", f, &fit_doc, &["error"]);
            }
        }
    }
    assert!(
        failed > 0,
        "the gyroscope's SPS/RLS fail: a failed fit is checked too"
    );
    assert!(notices > 3, "only {notices} warnings and errors checked");
}

#[test]
fn device_file_matches_docs_json_md() {
    let (file_doc, sensor_doc) = (documented(2), documented(3));
    let dir = tempfile::tempdir().unwrap();
    let log = root().join("fixtures/example.sqlite");
    let accel = dir.path().join("accel.json");
    let both = dir.path().join("both.json");
    let run = |args: &[&std::ffi::OsStr]| {
        let o = Command::new(BIN).args(args).arg("-q").output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&[
        "calibrate".as_ref(),
        log.as_os_str(),
        "--sensor".as_ref(),
        "accel".as_ref(),
        "--out".as_ref(),
        accel.as_os_str(),
        "--device".as_ref(),
        "simulated phone".as_ref(),
    ]);
    run(&[
        "calibrate".as_ref(),
        log.as_os_str(),
        "--sensor".as_ref(),
        "gyro".as_ref(),
        "--out".as_ref(),
        both.as_os_str(),
        "--add-to".as_ref(),
        accel.as_os_str(),
    ]);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&both).unwrap()).unwrap();
    check("device file", &v, &file_doc, &[]);
    assert_eq!(
        v["device"], "simulated phone",
        "--add-to keeps the earlier file's name"
    );
    for s in ["accelerometer", "gyroscope"] {
        assert!(v[s].is_object(), "{s} is in the file: {v}");
        check(s, &v[s], &sensor_doc, &[]);
    }
}

#[test]
fn allan_json_matches_docs_json_md() {
    let doc = documented(6);
    // The axis object's keys: the `{...}` the `x, y, z` row lists first.
    let axis_keys: BTreeSet<String> = doc.iter().find(|(k, _)| k == "x").unwrap().1[0]
        .trim_matches(['{', '}'])
        .split(", ")
        .map(str::to_string)
        .collect();
    assert_eq!(axis_keys.len(), 8, "{axis_keys:?}");
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("still.csv");
    crate::common::write_still_log(&log);
    for sensor in ["accel", "gyro"] {
        let v = output(&[
            "allan",
            log.to_str().unwrap(),
            "--sensor",
            sensor,
            "--json",
            "-q",
        ]);
        // The axes are objects, not listed values: checked by their keys below.
        check("allan", &v, &doc, &[]);
        assert_eq!(v["sensor"], sensor);
        for axis in ["x", "y", "z"] {
            let keys: BTreeSet<String> = v[axis].as_object().unwrap().keys().cloned().collect();
            assert_eq!(keys, axis_keys, "allan `{axis}`");
        }
        let k = v["kalibr"].as_object().unwrap();
        let prefix = if sensor == "accel" {
            "accelerometer"
        } else {
            "gyroscope"
        };
        assert!(k.contains_key(&format!("{prefix}_noise_density")), "{k:?}");
        assert!(k.contains_key(&format!("{prefix}_random_walk")), "{k:?}");
    }
}

#[test]
fn inspect_json_matches_docs_json_md() {
    let doc = documented(5);
    let example = root().join("fixtures/example.sqlite");
    let v = output(&["inspect", example.to_str().unwrap(), "--json"]);
    check("inspect", &v, &doc, &["topics"]);
    let bag = root().join("fixtures/ros/session.bag");
    let v = output(&["inspect", bag.to_str().unwrap(), "--json"]);
    check("inspect of a bag", &v, &doc, &[]);
}
