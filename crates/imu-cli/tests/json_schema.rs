//! `docs/json.md` and the JSON `calibrate --json` prints are one: the test reads the
//! documented table and checks real output against it, both ways, and the values where the
//! table lists them.

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_imu-calib");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `key -> listed values` from the table rows of docs/json.md (`| `key` | ... |`).
fn documented() -> Vec<(String, Vec<String>)> {
    let text = std::fs::read_to_string(root().join("docs/json.md")).unwrap();
    let mut out = Vec::new();
    for line in text.lines().filter(|l| l.starts_with("| `")) {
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

#[test]
fn calibrate_json_matches_docs_json_md() {
    let doc = documented();
    let doc_keys: BTreeSet<&str> = doc.iter().map(|(k, _)| k.as_str()).collect();
    assert!(doc_keys.len() > 20, "{doc_keys:?}");
    let log = root().join("fixtures/example.sqlite");
    let log = log.to_str().unwrap();
    let mut objects = Vec::new();
    let all = output(&[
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
    ]);
    objects.extend(all.as_array().unwrap().iter().cloned());
    objects.push(output(&[
        "calibrate",
        log,
        "--sensor",
        "gyro",
        "--json",
        "-q",
    ]));
    for v in &objects {
        let keys: BTreeSet<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        let undocumented: Vec<_> = keys.difference(&doc_keys).collect();
        let missing: Vec<_> = doc_keys.difference(&keys).collect();
        assert!(
            undocumented.is_empty(),
            "in the output, not in docs/json.md: {undocumented:?}"
        );
        assert!(
            missing.is_empty(),
            "in docs/json.md, not in the output: {missing:?}"
        );
        for (k, values) in &doc {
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
                "`{k}` is {got}, docs/json.md lists {values:?}"
            );
        }
    }
}
