//! A gyroscope with a g-sensitivity from the command line: `calibrate --gyro-model bias+g`
//! into one device file with the accelerometer, `apply` to an SQLite copy and to CSV (each
//! gyroscope reading corrected with the accelerometer's specific force of its moment:
//! still poses at zero rate), `export --to openvins` with that `G` as `Tg`.

use assert_cmd::Command;
use imu_calibrate::doc_support;
use imu_io_oars::{Log, Stream, StreamKind, write_oars};
use imu_model::nalgebra::{Matrix3, Vector3};

fn cli() -> Command {
    Command::cargo_bin("imu-calib").unwrap()
}

/// Runs the binary with `args`, which must succeed.
fn run(args: &[&str]) {
    cli().args(args).assert().success();
}

fn g_sensitivity() -> Matrix3<f64> {
    Matrix3::new(1.2e-4, -3e-5, 5e-5, 2e-5, -9e-5, 4e-5, -6e-5, 8e-5, 1.5e-4)
}

/// The mean of each second of still gyroscope readings (the simulation's poses are 5 s
/// long every 7 s, from 0 s), rad/s: the largest component over the poses.
fn worst_still_mean(t: &[i64], w: &[Vector3<f64>]) -> f64 {
    (0..14)
        .map(|k| {
            let (a, b) = (
                k * 7_000_000_000 + 2_000_000_000,
                k * 7_000_000_000 + 3_000_000_000,
            );
            let (sum, n) = t
                .iter()
                .zip(w)
                .filter(|(t, _)| (a..b).contains(*t))
                .fold((Vector3::zeros(), 0), |(s, n), (_, v)| (s + v, n + 1));
            (sum / f64::from(n)).amax()
        })
        .fold(0.0, f64::max)
}

#[test]
fn calibrate_apply_and_export_carry_the_g_sensitivity() {
    let dir = tempfile::tempdir().unwrap();
    let log_path = dir.path().join("imu.sqlite");
    let (t, a, w) = doc_support::imu(&g_sensitivity(), &Vector3::new(3e-3, -2e-3, 1e-3));
    let v = |x: &[[f64; 3]]| x.iter().map(|r| Vector3::from(*r)).collect::<Vec<_>>();
    let mut log = Log::default();
    for (kind, s) in [
        (StreamKind::Accelerometer, v(&a)),
        (StreamKind::Gyroscope, v(&w)),
    ] {
        log.streams.insert(kind, Stream::new(kind, t.clone(), s));
    }
    write_oars(&log_path, &log).unwrap();
    let path = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let log_arg = log_path.to_str().unwrap();
    run(&[
        "calibrate",
        log_arg,
        "--sensor",
        "accel",
        "-q",
        "--out",
        &path("accel.json"),
    ]);
    run(&[
        "calibrate",
        log_arg,
        "--sensor",
        "gyro",
        "--gyro-model",
        "bias+g",
        "-q",
        "--add-to",
        &path("accel.json"),
        "--out",
        &path("dev.json"),
    ]);
    let dev: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path("dev.json")).unwrap()).unwrap();
    assert_eq!(dev["format_version"], 3);
    let gxx = dev["gyroscope"]["parameters"]["gxx"].as_f64().unwrap();
    assert!((gxx - 1.2e-4).abs() < 2e-5, "gxx {gxx}");
    // Into an SQLite copy: the gyroscope's still readings at zero rate.
    run(&[
        "apply",
        &path("dev.json"),
        log_arg,
        "-q",
        "--out",
        &path("out.sqlite"),
    ]);
    let out = imu_io_oars::read_log(
        path("out.sqlite"),
        imu_io_oars::Format::Auto,
        &Default::default(),
    )
    .unwrap();
    let g = &out.streams[&StreamKind::Gyroscope];
    let worst = worst_still_mean(&g.timestamps_ns, &g.samples);
    assert!(worst < 1.5e-4, "SQLite: worst still mean {worst:.2e} rad/s");
    // As CSV (the stream in memory), the same.
    run(&[
        "apply",
        &path("dev.json"),
        log_arg,
        "-q",
        "--sensor",
        "gyro",
        "--out",
        &path("gyro.csv"),
    ]);
    let text = std::fs::read_to_string(path("gyro.csv")).unwrap();
    let (mut tc, mut wc) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        tc.push(f[0] as i64);
        wc.push(Vector3::new(f[1], f[2], f[3]));
    }
    let worst_csv = worst_still_mean(&tc, &wc);
    assert!((worst_csv - worst).abs() < 1e-12, "{worst_csv} vs {worst}");
    // OpenVINS's Tg is G (the noise figures from a Kalibr imu.yaml).
    std::fs::write(
        path("imu.yaml"),
        "accelerometer_noise_density: 1.0e-3\naccelerometer_random_walk: 1.0e-4\ngyroscope_noise_density: 1.0e-4\ngyroscope_random_walk: 1.0e-5\nrostopic: /imu0\nupdate_rate: 100.0\n",
    )
    .unwrap();
    run(&[
        "export",
        &path("dev.json"),
        "--to",
        "openvins",
        "-q",
        "--noise-from",
        &path("imu.yaml"),
        "--out",
        &path("chain.yaml"),
    ]);
    let chain = std::fs::read_to_string(path("chain.yaml")).unwrap();
    let tg_line = chain
        .lines()
        .find(|l| l.trim_start().starts_with("Tg:"))
        .unwrap();
    assert!(tg_line.contains(&format!("{gxx}")), "{tg_line}");
}

/// The shipped example's gyroscope has no g-sensitivity, and its poses share the world's
/// heading, so the unresolved Earth rate varies with attitude: the F-test alone rejects
/// (F 4.4, p 2e-4), and the heading-free check keeps it from naming a G.
#[test]
fn the_example_without_g_is_not_said_to_have_one() {
    let fixture =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/example.sqlite");
    let o = cli()
        .args([
            "calibrate",
            fixture.to_str().unwrap(),
            "--sensor",
            "gyro",
            "--json",
            "-q",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let fit = &v["fits"][0];
    let t = &fit["g_test"];
    assert_eq!(t["significant"], false, "{t}");
    assert!(t["heading_free_z"].as_f64().unwrap() < 3.0, "{t}");
    assert!(
        !fit["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w["code"] == "g_sensitivity_significant")
    );
}
