//! ROS bags from the first command, with no ROS installed: a simulated session written by
//! the `rosbags` Python package (fixtures/ros/generate.py) calibrates to the calibration it
//! carries (fixtures/ros/session.truth.json); `inspect` lists the topics; Kalibr's file
//! takes the bag's topic; a bag with two Imu topics asks for one, naming them; the bag
//! calibrates as an OARS log of the same samples does.

use std::path::PathBuf;

use crate::common::{run_in as run, stderr_of as stderr};

fn fixture(rel: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/ros")
        .join(rel)
        .to_str()
        .unwrap()
        .to_string()
}

#[test]
fn a_ros1_bag_calibrates_to_the_calibration_its_samples_carry() {
    let d = tempfile::tempdir().unwrap();
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("session.truth.json")).unwrap())
            .unwrap();
    let o = run(
        d.path(),
        &[
            "calibrate",
            &fixture("session.bag"),
            "--sensor",
            "accel",
            "--gravity",
            "9.80665",
            "--json",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let fit = crate::common::fits(serde_json::from_slice(&o.stdout).unwrap());
    for name in ["bx", "by", "bz", "sx", "sy", "sz", "myx", "mzx", "mzy"] {
        let (est, std) = (
            fit["parameters"][name].as_f64().unwrap(),
            fit["std"][name].as_f64().unwrap(),
        );
        let t = truth[name].as_f64().unwrap();
        assert!(
            (est - t).abs() < 4.0 * std,
            "{name}: {est} +- {std}, truth {t}"
        );
    }
}

/// The bag and an OARS log of the same samples (session.csv, the rows the generator wrote
/// into the bag) give the same calibration, number for number, for both sensors.
#[test]
fn a_bag_calibrates_as_an_oars_log_of_the_same_samples() {
    use imu_io_oars::{Log, Stream, StreamKind, write_oars};
    use imu_model::nalgebra::Vector3;
    let d = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(fixture("session.csv")).unwrap();
    let (mut t, mut acc, mut gyr) = (Vec::new(), Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let v: Vec<&str> = line.split(',').collect();
        let f = |i: usize| v[i].parse::<f64>().unwrap();
        t.push(v[0].parse::<i64>().unwrap());
        acc.push(Vector3::new(f(1), f(2), f(3)));
        gyr.push(Vector3::new(f(4), f(5), f(6)));
    }
    let mut log = Log::default();
    log.streams.insert(
        StreamKind::Accelerometer,
        Stream::new(StreamKind::Accelerometer, t.clone(), acc),
    );
    log.streams.insert(
        StreamKind::Gyroscope,
        Stream::new(StreamKind::Gyroscope, t, gyr),
    );
    let oars = d.path().join("session.sqlite");
    write_oars(&oars, &log).unwrap();
    for sensor in ["accel", "gyro"] {
        let fit = |input: &str| {
            let o = run(
                d.path(),
                &[
                    "calibrate",
                    input,
                    "--sensor",
                    sensor,
                    "--method",
                    "all",
                    "--gravity",
                    "9.80665",
                    "--latitude",
                    "48.1",
                    "--json",
                    "-q",
                ],
            );
            assert!(o.status.success(), "{input}: {}", stderr(&o));
            let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            r["fits"].as_array().unwrap().clone()
        };
        let (bag, ours) = (fit(&fixture("session.bag")), fit(oars.to_str().unwrap()));
        assert_eq!(bag.len(), ours.len());
        assert!(bag.len() >= 2, "{sensor}: {} fits", bag.len());
        for (b, o) in bag.iter().zip(&ours) {
            same(b, o, &format!("{sensor} {}", b["method"]));
        }
    }
}

/// Two reports' values the same: numbers to 1e-12 (relative, or absolute below 1e-3),
/// everything else exactly.
fn same(a: &serde_json::Value, b: &serde_json::Value, at: &str) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(1e-3),
                "{at}: bag {x}, OARS {y}"
            );
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                same(x, y, &format!("{at}[{i}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{at}"
            );
            for (k, v) in x {
                same(v, &y[k], &format!("{at}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

#[test]
fn inspect_lists_the_topics_and_kalibr_takes_the_bags_topic() {
    let d = tempfile::tempdir().unwrap();
    let o = run(d.path(), &["inspect", &fixture("session.bag"), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> = v["topics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["/imu0", "/rosout"]);
    assert_eq!(v["topics"][0]["msgtype"], "sensor_msgs/Imu");
    for bag in ["short_db3", "short_mcap", "short_lz4.bag"] {
        let o = run(
            d.path(),
            &[
                "allan",
                &fixture(bag),
                "--sensor",
                "gyro",
                "--kalibr",
                "imu.yaml",
                "--force",
                "-q",
            ],
        );
        assert!(o.status.success(), "{bag}: {}", stderr(&o));
        let yaml = std::fs::read_to_string(d.path().join("imu.yaml")).unwrap();
        assert!(yaml.contains("rostopic: /imu0"), "{bag}: {yaml}");
        assert!(yaml.contains("update_rate: 25."), "{bag}: {yaml}");
    }
}

#[test]
fn a_bag_with_two_imu_topics_asks_for_one_by_name() {
    let d = tempfile::tempdir().unwrap();
    let o = run(d.path(), &["inspect", &fixture("two_imus.bag")]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("its sensor_msgs/Imu topics: /imu0, /imu1"),
        "{e}"
    );
    assert_eq!(e.lines().last(), Some("hint: pass --topic TOPIC"), "{e}");
    let o = run(
        d.path(),
        &["inspect", &fixture("two_imus.bag"), "--topic", "/imu"],
    );
    assert!(stderr(&o).contains("no topic /imu"), "{}", stderr(&o));
    let o = run(
        d.path(),
        &["inspect", &fixture("two_imus.bag"), "--topic", "/imu1"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("zero header stamp"), "{out}");
}
