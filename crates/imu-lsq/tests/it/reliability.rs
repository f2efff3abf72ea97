//! Baarda's reliability figures against their definitions: a bias of one minimal
//! detectable bias is found with the power the MDB is defined for (80 % at the w-test's
//! alpha of 0.001), also where a face mean's noise correlates its axes.

use crate::common;

use common::*;
use imu_lsq::{InputKind, Setup, SpsOptions, W_TEST_CRITICAL, sps};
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
