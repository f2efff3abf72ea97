//! Baarda's reliability figures (MP and SPS) against their definitions: the redundancy
//! numbers add up, a bias of one minimal detectable bias is found with the power the MDB is
//! defined for (80 % at the w-test's alpha of 0.001), also where a face mean's noise
//! correlates its axes; and SPS's checks of its faces (tilted, missing, recorded twice).

use crate::common;

use common::*;
use imu_lsq::{
    InputKind, MpOptions, RlsOptions, Setup, SpsOptions, W_TEST_CRITICAL, Warning, mp, rls, sps,
};
use imu_model::nalgebra::{Matrix3, Vector3};
use imu_model::{ErrorModel, SensorKind, SpsFace, StaticPose};
use rand_distr::{Distribution, StandardNormal};

/// The six faces of the phone's accelerometer, each sample's noise correlated across the
/// axes (`sigma^2` on the diagonal, `rho sigma^2` off it), face `biased` moved by `shift`.
fn correlated_faces(
    seed: u64,
    rho: f64,
    samples: usize,
    biased: usize,
    shift: Vector3<f64>,
) -> Vec<StaticPose> {
    let truth = phone_truth(ErrorModel::NineParam);
    let sigma = 0.01;
    let cov = Matrix3::from_fn(|i, j| if i == j { 1.0 } else { rho }) * sigma * sigma;
    let l = cov.cholesky().expect("positive definite").l();
    let mut rng = rng(seed);
    SpsFace::ALL
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let mean = truth.forward(&(f.direction() * G))
                + if k == biased { shift } else { Vector3::zeros() };
            let s = (0..samples)
                .map(|_| {
                    let z = Vector3::from_fn(|_, _| StandardNormal.sample(&mut rng));
                    mean + l * z
                })
                .collect();
            StaticPose::new(f.to_string(), s)
        })
        .collect()
}

/// SPS on pose means whose axes correlate (rho 0.5): a face component moved by the MDB SPS
/// reports for it fails the w-test in 80 % of sessions, within four Monte Carlo errors.
#[test]
fn sps_w_test_has_its_power_where_face_axes_correlate() {
    let mut setup = Setup::new(SensorKind::Accelerometer, G);
    setup.model = ErrorModel::NineParam;
    setup.input = InputKind::Mean;
    let (rho, samples) = (0.5, 400);
    // The MDB of face 0's y component: move it far, so that component is the face's worst;
    // the MDB depends on the geometry and the covariance, not on the shift.
    let far = correlated_faces(1, rho, samples, 0, Vector3::new(0.0, 1.0, 0.0));
    let r = sps(&far, &setup, &SpsOptions::default()).unwrap();
    let mdb = r.reliability[0].mdb;
    assert!(mdb.is_finite() && mdb > 0.0, "{mdb}");
    let runs = 400;
    let found = (0..runs)
        .filter(|k| {
            let faces = correlated_faces(100 + k, rho, samples, 0, Vector3::new(0.0, mdb, 0.0));
            let r = sps(&faces, &setup, &SpsOptions::default()).unwrap();
            r.reliability[0].w.abs() > W_TEST_CRITICAL
        })
        .count();
    let power = found as f64 / runs as f64;
    let se = (0.8f64 * 0.2 / runs as f64).sqrt();
    assert!(
        (power - 0.8).abs() < 4.0 * se,
        "power {power} at the reported MDB {mdb:.3e} (expected 0.80 +- {:.3})",
        4.0 * se
    );
}

/// With the bias-only model the references are not estimated: the fitted face means hold
/// them, so a clean face's w-test is a standard normal draw, not g over its std.
#[test]
fn sps_bias_only_w_tests_are_of_the_residuals() {
    let mut setup = Setup::new(SensorKind::Accelerometer, G);
    setup.model = ErrorModel::BiasOnly;
    setup.input = InputKind::Mean;
    let truth = imu_model::Calibration {
        m: Matrix3::identity(),
        b: Vector3::new(0.05, -0.02, 0.01),
    };
    let mut rng = rng(9);
    let faces: Vec<StaticPose> = SpsFace::ALL
        .iter()
        .map(|f| {
            pose(
                &mut rng,
                f.to_string(),
                &truth,
                &f.direction(),
                G,
                400,
                0.01,
            )
        })
        .collect();
    let r = sps(&faces, &setup, &SpsOptions::default()).unwrap();
    assert_eq!(r.reliability.len(), 6);
    for p in &r.reliability {
        assert!(p.w.abs() < 5.0, "{}: w {}", p.label, p.w);
    }
}

/// The w-test and MDB of a single bias against a closed form that does not use them: faces
/// whose samples have an exact mean and an exact, axis-correlated covariance (rho 0.5), one
/// component of one face moved by `delta`. The fit's own `v^T P v` (sigma0^2 times the
/// redundancy, weights absolute) is then all the bias's: the optimal test of that component
/// has `w^2 = v^T P v`, and its MDB is `delta_0 delta / sqrt(v^T P v)`. (`v_i / sqrt(Q_v,ii)`,
/// exact only for uncorrelated axes, misses both by about 20 %.)
#[test]
fn sps_w_test_and_mdb_of_one_bias_match_the_closed_form() {
    let truth = phone_truth(ErrorModel::NineParam);
    let cov = Matrix3::from_fn(|i, j| if i == j { 1.0 } else { 0.5 }) * 1e-4;
    let l = cov.cholesky().expect("positive definite").l();
    // +- each axis of L: mean zero, covariance proportional to L L^T, exactly.
    let pattern: Vec<Vector3<f64>> = (0..3)
        .flat_map(|j| [1.0, -1.0].map(|s| l * Vector3::ith(j, s)))
        .collect();
    let mut setup = Setup::new(SensorKind::Accelerometer, G);
    setup.model = ErrorModel::NineParam;
    setup.input = InputKind::Mean;
    for (face, axis, delta) in [(0, 1, 0.004), (3, 2, 0.007), (4, 0, -0.005)] {
        let faces: Vec<StaticPose> = SpsFace::ALL
            .iter()
            .enumerate()
            .map(|(k, f)| {
                let mut mean = truth.forward(&(f.direction() * G));
                if k == face {
                    mean[axis] += delta;
                }
                let s = (0..50)
                    .flat_map(|_| pattern.iter().map(move |e| mean + e))
                    .collect();
                StaticPose::new(f.to_string(), s)
            })
            .collect();
        let r = sps(&faces, &setup, &SpsOptions::default()).unwrap();
        let vtpv = r.sigma0 * r.sigma0 * r.redundancy as f64;
        let rel = &r.reliability[face];
        assert!(
            (rel.w.abs() / vtpv.sqrt() - 1.0).abs() < 1e-6,
            "face {face}: |w| {} against sqrt(v^T P v) {}",
            rel.w.abs(),
            vtpv.sqrt()
        );
        let mdb = imu_lsq::MDB_DELTA_0 * delta.abs() / vtpv.sqrt();
        assert!(
            (rel.mdb / mdb - 1.0).abs() < 1e-6,
            "face {face}: MDB {} against {mdb}",
            rel.mdb
        );
    }
}

/// Baarda's reliability figures of MP on pose means: the redundancy numbers add up to the
/// redundancy (the trace identity), clean poses' w-tests scatter as a standard normal, and a
/// pose bumped by three times its minimal detectable bias fails the test and is named.
#[test]
fn mp_reliability_figures() {
    let truth = phone_truth(ErrorModel::NineParam);
    let s = setup(ErrorModel::NineParam, InputKind::Mean);
    let (mut w2, mut n) = (0.0, 0usize);
    for seed in 0..20 {
        let mut rng = rng(700 + seed);
        let dirs = random_directions(&mut rng, 23);
        let p = poses(&mut rng, &truth, &dirs, G, 200, 0.01);
        let r = mp(&p, &s, &MpOptions::default()).unwrap();
        assert_eq!(r.reliability.len(), 23);
        let sum: f64 = r.reliability.iter().map(|x| x.redundancy).sum();
        // Up to the weak prior that holds unobservable directions (its share here: 1e-5).
        assert!(
            (sum - r.redundancy as f64).abs() < 1e-4,
            "{sum} vs {}",
            r.redundancy
        );
        for x in &r.reliability {
            assert!((0.0..=1.0).contains(&x.redundancy));
            w2 += x.w * x.w;
            n += 1;
        }
    }
    let rms_w = (w2 / n as f64).sqrt();
    assert!((0.85..1.15).contains(&rms_w), "RMS w {rms_w}");
    // Bump pose 7 along its own direction by three MDBs.
    let mut rng = rng(701);
    let dirs = random_directions(&mut rng, 23);
    let mut p = poses(&mut rng, &truth, &dirs, G, 200, 0.01);
    let clean = mp(&p, &s, &MpOptions::default()).unwrap();
    let mdb = clean.reliability[7].mdb;
    let shift = dirs[7] * 3.0 * mdb;
    let label = p[7].label.clone();
    let bumped: Vec<_> = p[7].samples.iter().map(|v| v + shift).collect();
    p[7] = imu_model::StaticPose::new(label.clone(), bumped);
    let r = mp(&p, &s, &MpOptions::default()).unwrap();
    assert!(r.reliability[7].w.abs() > imu_lsq::W_TEST_CRITICAL);
    assert!(r.warnings.iter().any(|w| matches!(
        w,
        Warning::PoseFailsWTest { label: l, .. } if *l == label
    )));
}

/// SPS on MD reports each face's redundancy (adding up to the redundancy, 18 - 9) and names
/// a face whose mean was moved sideways, where the other faces check it.
#[test]
fn sps_face_reliability() {
    use imu_model::nalgebra::Vector3;
    let truth = phone_truth(ErrorModel::NineParam);
    let mut rng = rng(77);
    let mut faces = sps_poses(&mut rng, &truth, 0.0, 300, 0.01);
    let s = setup(ErrorModel::NineParam, InputKind::Mean);
    let clean = sps(&faces, &s, &SpsOptions::default()).unwrap();
    assert_eq!(clean.reliability.len(), 6);
    let sum: f64 = clean.reliability.iter().map(|r| r.redundancy).sum();
    assert!((sum - clean.redundancy as f64).abs() < 1e-6, "{sum}");
    assert!(
        !clean
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::PoseFailsWTest { .. }))
    );
    // X up moved by 0.2 m/s^2 along y: the y components of the six faces hold three
    // unknowns (by, myx, sy), so the other faces see it.
    let label = faces[0].label.clone();
    let moved: Vec<_> = faces[0]
        .samples
        .iter()
        .map(|v| v + Vector3::new(0.0, 0.2, 0.0))
        .collect();
    faces[0] = imu_model::StaticPose::new(label.clone(), moved);
    let r = sps(&faces, &s, &SpsOptions::default()).unwrap();
    assert!(
        r.warnings.iter().any(|w| matches!(
            w,
            Warning::PoseFailsWTest { label: l, .. } if *l == label
        )),
        "{:?}",
        r.reliability
    );
}

/// SPS names a face tilted off level (and no levelled one), and when a sensor has the upper
/// misalignment the 9-parameter model lacks, says that 12 parameters fit markedly better.
#[test]
fn sps_names_tilted_faces_and_a_missing_upper_misalignment() {
    use imu_model::nalgebra::{Rotation3, Vector3};
    let mut rng = rng(5);
    let truth = phone_truth(ErrorModel::NineParam);
    let mut faces = sps_poses(&mut rng, &truth, 0.0, 300, 0.01);
    // Z up tilted by 6 degrees about x.
    let d = Rotation3::from_euler_angles(6f64.to_radians(), 0.0, 0.0) * Vector3::z();
    faces[4] = common::pose(&mut rng, "tilted".into(), &truth, &d, G, 300, 0.01);
    let r = sps(
        &faces,
        &setup(ErrorModel::NineParam, InputKind::Mean),
        &SpsOptions::default(),
    )
    .unwrap();
    let tilted: Vec<(&String, f64)> = r
        .warnings
        .iter()
        .filter_map(|w| match w {
            Warning::FaceOffLevel {
                label, tilt_deg, ..
            } => Some((label, *tilt_deg)),
            _ => None,
        })
        .collect();
    assert_eq!(tilted.len(), 1, "{tilted:?}");
    assert_eq!(tilted[0].0, "tilted");
    // Misalignment (up to 2 degrees here) adds to or takes from the tilt.
    assert!((tilted[0].1 - 6.0).abs() < 2.5, "{tilted:?}");
    // An upper misalignment (mxy = -0.0148, as a real six-face session had).
    let t12 = imu_model::Calibration::from_params(
        ErrorModel::TwelveParam,
        &[
            0.0957, -0.0638, 0.1122, 0.9816, 0.9722, 1.0074, 0.0114, 0.0298, -0.0239, -0.0148, 0.0,
            0.0,
        ],
    )
    .unwrap();
    let faces = sps_poses(&mut rng, &t12, 0.0, 300, 0.01);
    let nine = sps(
        &faces,
        &setup(ErrorModel::NineParam, InputKind::Mean),
        &SpsOptions::default(),
    )
    .unwrap();
    assert!(
        nine.warnings
            .iter()
            .any(|w| matches!(w, Warning::TwelveParamFitsBetter { .. })),
        "{:?}",
        nine.warnings
    );
    // A sensor the 9-parameter model describes: no such advice.
    let faces = sps_poses(&mut rng, &truth, 0.0, 300, 0.01);
    let clean = sps(
        &faces,
        &setup(ErrorModel::NineParam, InputKind::Mean),
        &SpsOptions::default(),
    )
    .unwrap();
    assert!(!clean.warnings.iter().any(|w| matches!(
        w,
        Warning::TwelveParamFitsBetter { .. } | Warning::FaceOffLevel { .. }
    )));
}

/// A face recorded twice is two observations of that face: SPS and RLS on RD use both,
/// which for unit-weighted samples is exactly the fit with the two poses' samples pooled
/// into one (the normal equations are the same), and the result names both poses.
#[test]
fn a_face_recorded_twice_is_used_twice() {
    let mut rng = rng(41);
    let truth = phone_truth(ErrorModel::NineParam);
    let mut faces = sps_poses(&mut rng, &truth, 0.0, 200, 0.01);
    let again = common::pose(
        &mut rng,
        "X up again".into(),
        &truth,
        &imu_model::SpsFace::XUp.direction(),
        G,
        150,
        0.01,
    );
    let mut pooled = faces.clone();
    let mut samples = pooled[0].samples.clone();
    samples.extend_from_slice(&again.samples);
    pooled[0] = imu_model::StaticPose::new(pooled[0].label.clone(), samples);
    faces.push(again);
    let s = setup(ErrorModel::NineParam, InputKind::Raw);
    let both = sps(&faces, &s, &SpsOptions::default()).unwrap();
    let one = sps(&pooled, &s, &SpsOptions::default()).unwrap();
    for (a, b) in both.params.iter().zip(&one.params) {
        assert!((a - b).abs() < 1e-10, "{a} vs {b}");
    }
    assert_eq!(both.faces.len(), 7);
    assert!(both.warnings.iter().any(|w| matches!(
        w,
        Warning::DuplicateFace { again, .. } if again == "X up again"
    )));
    let both = rls(&faces, &s, &RlsOptions::default()).unwrap();
    let one = rls(&pooled, &s, &RlsOptions::default()).unwrap();
    for (a, b) in both.params.iter().zip(&one.params) {
        assert!((a - b).abs() < 1e-8, "{a} vs {b}");
    }
}
