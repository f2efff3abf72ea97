//! Out-of-range flag values, refused at parse time.

use super::*;

#[test]
fn out_of_range_flags_are_refused_at_parse_time() {
    let s = Scratch::new();
    let cal = |flag: &str, v: &str| -> Vec<String> {
        vec![
            "calibrate".into(),
            "log.sqlite".into(),
            "--sensor".into(),
            "accel".into(),
            "-q".into(),
            format!("{flag}={v}"),
        ]
    };
    let mut cases: Vec<Vec<String>> = Vec::new();
    for v in ["nan", "inf", "-inf", "0", "-1", "1e300", "x"] {
        for flag in [
            "--window",
            "--threshold-factor",
            "--min-duration",
            "--init-still",
            "--gravity",
            "--gyro-scale-guess",
            "--sample-noise",
            "--level",
            "--jobs",
        ] {
            if flag == "--gyro-scale-guess" && v == "-1" {
                continue; // a negative scale is a valid start
            }
            cases.push(cal(flag, v));
        }
        cases.push(
            [
                "inspect",
                "x.txt",
                "--format",
                "text",
                "--columns",
                "ax,ay,az",
            ]
            .map(String::from)
            .into_iter()
            .chain([format!("--rate={v}")])
            .collect(),
        );
        cases.push(
            ["allan", "log.sqlite", "--sensor", "accel"]
                .map(String::from)
                .into_iter()
                .chain([format!("--per-octave={v}")])
                .collect(),
        );
        for flag in ["--count", "--samples", "--sample-std", "--gravity"] {
            cases.push(vec!["plan".into(), format!("{flag}={v}")]);
        }
    }
    // Targets: not numbers, not positive, unknown or repeated groups.
    for t in [
        "bias=nan",
        "bias=0",
        "bias=-1",
        "tilt=0.1",
        "bias=0.1,bias=0.2",
        "bias",
    ] {
        cases.push(vec!["plan".into(), format!("--target-std={t}")]);
    }
    // Counts beyond what a plan can use (they grew without bound before).
    for c in ["--count=1001", "--count=1000000000", "--samples=1000000000"] {
        cases.push(vec!["plan".into(), c.into()]);
        cases.push(vec!["plan".into(), "--sensor=gyro".into(), c.into()]);
    }
    for c in &cases {
        let a: Vec<&str> = c.iter().map(String::as_str).collect();
        let o = s.run(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains("out of range")
                || err.contains("not a")
                || err.contains("finite")
                || err.contains("group"),
            "{a:?}: {err}"
        );
    }
    // In range, but longer than the recording.
    check_fails(
        &s,
        &[
            "calibrate",
            "log.sqlite",
            "--sensor",
            "accel",
            "--init-still",
            "1e5",
        ],
        "longer than the accelerometer's recording",
    );
    // The range is in the message.
    let o = s.run(&["denoise", "log.sqlite", "--out", "d.sqlite", "--level", "0"]);
    assert!(stderr(&o).contains("from 1 to 32"), "{}", stderr(&o));
    // A gravity outside Earth's is accepted with a warning.
    let o = s.run(&[
        "calibrate",
        "log.sqlite",
        "--sensor",
        "accel",
        "--gravity",
        "98.0665",
    ]);
    assert!(o.status.success());
    assert!(stderr(&o).contains("outside what Earth's surface allows"));
    // The sample noise in the documented SX,SY,SZ form.
    let o = s.run(&[
        "calibrate",
        "log.sqlite",
        "--sensor",
        "accel",
        "--input",
        "rd",
        "-q",
        "--sample-noise",
        "0.01,0.01,0.012",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}
