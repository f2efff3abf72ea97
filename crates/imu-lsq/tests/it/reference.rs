//! Against independent references: an independent numpy Gauss-Helmert (fixture with its
//! generator), and imu_tk's published calibration of a real Xsens session (raw counts).

use std::path::PathBuf;

use imu_lsq::{InputKind, MpOptions, Setup, mp};
use imu_model::{ErrorModel, SensorKind, StaticPose};
use nalgebra::{Matrix3, Vector3};
use serde_json::Value;

fn fixture(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(rel)
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `fixtures/gauss_helmert/generate.py` solves the same problem with vectorised numpy.
#[test]
fn mp_matches_the_numpy_gauss_helmert() {
    let text = std::fs::read_to_string(fixture("gauss_helmert/mp_reference.json")).unwrap();
    let fx: Value = serde_json::from_str(&text).unwrap();
    let g = fx["gravity"].as_f64().unwrap();
    let poses: Vec<StaticPose> = fx["poses"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let s = p
                .as_array()
                .unwrap()
                .iter()
                .map(|r| Vector3::from_vec(floats(r)))
                .collect();
            StaticPose::new(format!("pose {i}"), s)
        })
        .collect();
    for (key, input) in [("rd", InputKind::Raw), ("md", InputKind::Mean)] {
        let mut setup = Setup::new(SensorKind::Accelerometer, g);
        setup.input = input;
        let res = mp(&poses, &setup, &MpOptions::default()).unwrap();
        let x = floats(&fx[key]["x"]);
        let std = floats(&fx[key]["std"]);
        for i in 0..9 {
            // Agreement far inside the parameters' own precision, and to 1e-9 relative.
            assert!(
                (res.params[i] - x[i]).abs() <= 1e-9 * (1.0 + x[i].abs()),
                "{key} x[{i}]: {} vs {}",
                res.params[i],
                x[i]
            );
            assert!(
                (res.std[i] - std[i]).abs() <= 1e-6 * std[i],
                "{key} std[{i}]: {} vs {}",
                res.std[i],
                std[i]
            );
        }
        let s0 = fx[key]["sigma0"].as_f64().unwrap();
        assert!(
            (res.sigma0 - s0).abs() <= 1e-8 * s0,
            "{key} sigma0 {} vs {s0}",
            res.sigma0
        );
    }
    // scipy's least_squares (a different algorithm on the same MD problem) agrees to far
    // below the standard deviations.
    let mut setup = Setup::new(SensorKind::Accelerometer, g);
    setup.input = InputKind::Mean;
    let res = mp(&poses, &setup, &MpOptions::default()).unwrap();
    let ls = floats(&fx["md_scipy_least_squares"]["x"]);
    for (i, (x, l)) in res.params.iter().zip(&ls).enumerate() {
        assert!(
            (x - l).abs() < 0.01 * res.std[i],
            "scipy x[{i}]: {x} vs {l}"
        );
    }
}

fn read_intervals(rel: &str) -> Vec<StaticPose> {
    let text = std::fs::read_to_string(fixture(rel)).unwrap();
    let mut poses: Vec<StaticPose> = Vec::new();
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let f: Vec<f64> = line
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        let k = f[0] as usize;
        if poses.len() <= k {
            poses.push(StaticPose::new(format!("interval {k}"), Vec::new()));
        }
        poses[k].samples.push(Vector3::new(f[2], f[3], f[4]));
    }
    poses
}

/// The real imu_tk Xsens session, raw counts: the lower-triangular reference of
/// `fixtures/README.md` (inverse scale 414.478 / 412.102 / 414.538 counts per m/s^2,
/// misalignment [[1,0,0], [-0.00354989,1,0], [-0.00890444,-0.0213032,1]]) from the same
/// 38 intervals x 100 samples imu_tk used.
#[test]
fn xsens_raw_counts_reach_the_imu_tk_reference() {
    let poses = read_intervals("imu_tk_xsens/acc_static_100.txt");
    assert_eq!(poses.len(), 38);
    let mut setup = Setup::new(SensorKind::Accelerometer, 9.81744);
    setup.input = InputKind::Raw;
    setup.model = ErrorModel::NineParam;
    let res = mp(&poses, &setup, &MpOptions::default()).unwrap();
    let m = res.calibration.m;
    for (i, reference) in [414.478, 412.102, 414.538].into_iter().enumerate() {
        let rel = (m[(i, i)] - reference).abs() / reference;
        assert!(
            rel < 1e-3,
            "scale {i}: {} vs {reference} ({:.4} %)",
            m[(i, i)],
            rel * 100.0
        );
    }
    // imu_tk: a = T K (l - b); here a = M^-1 (l - B), so T = M^-1 diag(M).
    let t = m.try_inverse().unwrap() * Matrix3::from_diagonal(&m.diagonal());
    let t_ref = Matrix3::new(
        1.0,
        0.0,
        0.0,
        -0.00354989,
        1.0,
        0.0,
        -0.00890444,
        -0.0213032,
        1.0,
    );
    // Each entry to about twice the difference the code reaches (2.9e-4 at most, on
    // mzx): zeroing the 0.0036 term, or a sign, fails.
    let tol = Matrix3::new(0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 6e-4, 5e-5, 0.0);
    let d = (t - t_ref).abs();
    assert!(
        d.iter()
            .zip(tol.iter())
            .all(|(d, tol): (&f64, &f64)| *d <= f64::max(*tol, 1e-12)),
        "misalignment {t} vs {t_ref}"
    );
    // Biases within 1.2 counts of imu_tk's (the code reaches 0.56 / 0.09 / 0.23).
    for (i, b) in [33124.18, 33275.18, 32364.42].into_iter().enumerate() {
        assert!(
            (res.calibration.b[i] - b).abs() < 1.2,
            "bias {i}: {} vs {b}",
            res.calibration.b[i]
        );
    }
    // RMS of |a| - g over the still samples: about 0.0082 m/s^2 in imu_tk's run.
    assert!(res.rmse_fit < 0.0095, "rmse {}", res.rmse_fit);
}

/// imu_tk's gyroscope calibration of the same session, from the rotations between poses:
/// inverse scale 4777.96 / 4764.21 / 4773.66 counts per rad/s, misalignment
/// [[1, 0.00593634, 0.00111101], [0.00808812, 1, -0.0535569], [0.0253067, -0.0025513, 1]]
/// (`fixtures/README.md`), with the accelerometer calibrated first by MP.
#[test]
fn xsens_gyro_from_rotations_reaches_the_imu_tk_reference() {
    use imu_lsq::{RotationOptions, RotationPair, gyro_rotations};
    let acc = read_intervals("imu_tk_xsens/acc_static_100.txt");
    let mut setup = Setup::new(SensorKind::Accelerometer, 9.81744);
    setup.input = InputKind::Raw;
    let accel = mp(&acc, &setup, &MpOptions::default()).unwrap();
    let c = accel.calibration.corrector().unwrap();
    // imu_tk's gyroscope reference is relative to imu_tk's own accelerometer frame, from its
    // upper-triangular model. Our lower-triangular Q = M^-1 and an upper-triangular one
    // differ by a rotation of the frame (the unobservable gauge): Q = O U (QR), and
    // U (l - b) = O^T Q (l - b). So the directions are rotated by O^T into imu_tk's frame.
    let qr = c.m_inverse().qr();
    let mut o = qr.q();
    let u = qr.r();
    for i in 0..3 {
        if u[(i, i)] < 0.0 {
            o.set_column(i, &(-o.column(i)));
        }
    }
    let dirs: Vec<Vector3<f64>> = acc
        .iter()
        .map(|p| {
            let m = p.samples.iter().sum::<Vector3<f64>>() / p.len() as f64;
            o.transpose() * c.correct(&m).normalize()
        })
        .collect();
    let text = std::fs::read_to_string(fixture("imu_tk_xsens/gyro_motions.txt")).unwrap();
    let mut bias = Vector3::zeros();
    let mut bias_cov = Matrix3::zeros();
    let mut pairs: Vec<RotationPair> = Vec::new();
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let mut f = line.split_whitespace();
        let tag = f.next().unwrap();
        let v: Vec<f64> = f.map(|x| x.parse().unwrap()).collect();
        match tag {
            "bias" => bias = Vector3::new(v[0], v[1], v[2]),
            "bias_cov" => bias_cov = Matrix3::from_row_slice(&v),
            _ => {
                let k = v[0] as usize;
                if pairs.len() <= k {
                    pairs.push(RotationPair {
                        before: dirs[k],
                        after: dirs[k + 1],
                        timestamps_ns: vec![],
                        samples: vec![],
                    });
                }
                pairs[k].timestamps_ns.push((v[1] * 1e9).round() as i64);
                pairs[k].samples.push(Vector3::new(v[2], v[3], v[4]));
            }
        }
    }
    assert_eq!(pairs.len(), 37);
    let res = gyro_rotations(
        &pairs,
        ErrorModel::TwelveParam,
        bias,
        bias_cov,
        Matrix3::identity() * 4770.0,
        &RotationOptions::default(),
    )
    .unwrap();
    assert!(res.converged);
    // imu_tk: w = T K (l - b), T with a unit diagonal: Q = M^-1, K = diag(Q), T = Q K^-1.
    let q = res.calibration.m.try_inverse().unwrap();
    for (i, reference) in [4777.96, 4764.21, 4773.66].into_iter().enumerate() {
        let inv_scale = 1.0 / q[(i, i)];
        let rel = (inv_scale - reference).abs() / reference;
        assert!(
            rel < 1e-3,
            "axis {i}: {inv_scale} vs {reference} ({:.4} %)",
            rel * 100.0
        );
    }
    let t = q * Matrix3::from_diagonal(&q.diagonal().map(|v| 1.0 / v));
    let t_ref = Matrix3::new(
        1.0, 0.00593634, 0.00111101, 0.00808812, 1.0, -0.0535569, 0.0253067, -0.0025513, 1.0,
    );
    // Each entry to about twice the difference the code reaches (up to 2e-4).
    let tol = Matrix3::new(0.0, 2.5e-4, 3e-4, 1.2e-4, 0.0, 8e-5, 4e-4, 1.2e-4, 0.0);
    let d = (t - t_ref).abs();
    assert!(
        d.iter()
            .zip(tol.iter())
            .all(|(d, tol): (&f64, &f64)| *d <= f64::max(*tol, 1e-12)),
        "misalignment {t} vs {t_ref}: {d}"
    );
    // Cost per pose pair as imu_tk counts it (0.5 sum r^2 = 0.00150696 over 37 pairs).
    let cost = 0.5 * res.rmse_fit.powi(2) * (3 * pairs.len()) as f64;
    assert!(cost < 2.0 * 0.00150696, "cost {cost}");
    assert!(res.std.iter().all(|s| s.is_finite()));
}

/// The gyroscope's g-sensitivity on the same session: its 38 pose means scatter with
/// attitude (sigma0 2.35 with the bias alone, 1.18 with `G a`, as an independent fit
/// measured them), and `B + G a` at the first pose's attitude reproduces the mean of the
/// initial still period (imu_tk's bias, 32777.14 / 32459.80 / 32511.85 counts from 5141
/// samples; the fit has 100 of them, as pose 0), where the bias-only fit is 9 counts off.
#[test]
fn xsens_gyro_g_sensitivity_explains_the_pose_means() {
    use imu_lsq::{EarthRateKnowledge, GyroBiasOptions, gyro_bias};
    use imu_model::{EARTH_RATE_RADPS, GyroModel};
    let acc = read_intervals("imu_tk_xsens/acc_static_100.txt");
    let gyro = read_intervals("imu_tk_xsens/gyro_static_100.txt");
    let means: Vec<Option<Vector3<f64>>> = acc
        .iter()
        .map(|p| Some(p.samples.iter().sum::<Vector3<f64>>() / p.len() as f64))
        .collect();
    let mut earth = EarthRateKnowledge::from_accelerometer(None, &means);
    earth.units_per_radps = 4770.0;
    let mut setup = Setup::new(SensorKind::Gyroscope, EARTH_RATE_RADPS);
    setup.input = InputKind::Mean;
    let mut o = GyroBiasOptions::default();
    o.model = GyroModel::BiasG;
    let with_g = gyro_bias(&gyro, &setup, &earth, &o).unwrap();
    let bias_only = gyro_bias(&gyro, &setup, &earth, &GyroBiasOptions::default()).unwrap();
    let t = with_g.g_test.unwrap();
    println!(
        "sigma0 bias {:.3} (fit {:.3}), with G {:.3}; F {:.1} p {:.1e}",
        t.sigma0_bias, bias_only.sigma0, t.sigma0_bias_g, t.f, t.p_value
    );
    assert!(
        (bias_only.sigma0 - 2.35).abs() < 0.03,
        "{}",
        bias_only.sigma0
    );
    assert!((with_g.sigma0 - 1.18).abs() < 0.03, "{}", with_g.sigma0);
    assert!((t.sigma0_bias - bias_only.sigma0).abs() < 1e-12);
    assert!(t.significant() && t.f > 30.0, "F {}", t.f);
    let g = with_g.g_sensitivity.unwrap();
    let a0 = earth.up[0].unwrap() * earth.gravity_mps2;
    let initial = Vector3::new(32777.14, 32459.80, 32511.85);
    let at_first = with_g.calibration.b + g * a0;
    println!(
        "B + G a_0 {:?}; bias only {:?}",
        at_first.as_slice(),
        bias_only.calibration.b.as_slice()
    );
    for i in 0..3 {
        assert!(
            (at_first[i] - initial[i]).abs() < 2.5,
            "axis {i}: B + G a = {} against the initial still period's {}",
            at_first[i],
            initial[i]
        );
    }
    assert!((bias_only.calibration.b - initial).norm() > 4.0);
}
