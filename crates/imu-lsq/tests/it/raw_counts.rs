//! Raw ADC counts (an MPU-9250-like accelerometer: about 209 counts per m/s^2, 5.4 counts of
//! noise per sample), where the observations' units and the true values' units differ by
//! the scale: every method must compare and weigh in consistent units.

use crate::common;

use common::{cube_attitudes, pose, rng};
use imu_lsq::{InputKind, LsqError, MpOptions, RlsOptions, Setup, SpsOptions, mp, rls, sps};
use imu_model::{Calibration, ErrorModel, SensorKind, SpsFace, StaticPose};
use nalgebra::Matrix3;

const G: f64 = 9.80665;
const NOISE_COUNTS: f64 = 5.4;

fn counts_truth() -> Calibration {
    let m = Matrix3::new(208.9, 0.0, 0.0, 0.9, 209.6, 0.0, -1.7, 2.3, 207.8);
    Calibration {
        m,
        b: nalgebra::Vector3::new(212.0, -148.0, 305.0),
    }
}

/// The six faces and the other cube attitudes, 400 samples each.
fn session(seed: u64) -> (Vec<StaticPose>, Vec<StaticPose>) {
    let mut r = rng(seed);
    let truth = counts_truth();
    let faces = SpsFace::ALL
        .iter()
        .map(|f| {
            let d = f.reference(1.0);
            pose(&mut r, f.to_string(), &truth, &d, G, 400, NOISE_COUNTS)
        })
        .collect();
    let all = cube_attitudes()
        .iter()
        .enumerate()
        .map(|(i, d)| pose(&mut r, format!("pose {i}"), &truth, d, G, 400, NOISE_COUNTS))
        .collect();
    (faces, all)
}

/// MP on raw-count samples: the noise (5.4 counts) is far below the reference in counts
/// (about 2050), and must not be compared with the reference in m/s^2 (9.8).
#[test]
fn mp_takes_raw_count_samples() {
    let (_, all) = session(11);
    let truth = counts_truth().params(ErrorModel::NineParam).unwrap();
    for input in [InputKind::Raw, InputKind::Denoised, InputKind::Mean] {
        let s = Setup {
            input,
            ..Setup::new(SensorKind::Accelerometer, G)
        };
        let r = mp(&all, &s, &MpOptions::default()).unwrap_or_else(|e| panic!("{input}: {e}"));
        for (i, t) in truth.iter().enumerate() {
            assert!(
                (r.params[i] - t).abs() < 5.0 * r.std[i],
                "{input} {}: {} vs {t} (std {})",
                ErrorModel::NineParam.param_names()[i],
                r.params[i],
                r.std[i]
            );
        }
    }
    // Noise truly above the reference still is refused: samples of 20 m/s^2 noise in SI.
    let mut rr = rng(3);
    let noisy: Vec<StaticPose> = cube_attitudes()
        .iter()
        .enumerate()
        .map(|(i, d)| {
            pose(
                &mut rr,
                format!("p{i}"),
                &Calibration::from_params(
                    ErrorModel::NineParam,
                    &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
                )
                .unwrap(),
                d,
                G,
                50,
                20.0,
            )
        })
        .collect();
    let s = Setup {
        input: InputKind::Raw,
        ..Setup::new(SensorKind::Accelerometer, G)
    };
    assert!(matches!(
        mp(&noisy, &s, &MpOptions::default()),
        Err(LsqError::NoiseAboveReference { .. })
    ));
}

/// With the sample noise given in counts, the weights are absolute: sigma0 is near 1 for
/// SPS, RLS and MP alike (RLS weighs each residual of its inverse model by the noise
/// carried through it, Q C Q^T; weighing by C in counts made sigma0 about 1/209).
#[test]
fn sigma0_is_near_one_in_counts_for_every_method() {
    let (faces, all) = session(12);
    let mut s = Setup {
        input: InputKind::Raw,
        ..Setup::new(SensorKind::Accelerometer, G)
    };
    s.sample_noise = Some(nalgebra::Vector3::repeat(NOISE_COUNTS));
    let a = sps(&faces, &s, &SpsOptions::default()).unwrap();
    let b = rls(&faces, &s, &RlsOptions::default()).unwrap();
    let c = mp(&all, &s, &MpOptions::default()).unwrap();
    for (name, r) in [("sps", &a), ("rls", &b), ("mp", &c)] {
        assert!(
            (r.sigma0 - 1.0).abs() < 0.05,
            "{name}: sigma0 {} with absolute weights",
            r.sigma0
        );
    }
    assert!(
        (a.sigma0 - b.sigma0).abs() < 0.02,
        "{} vs {}",
        a.sigma0,
        b.sigma0
    );
    // The parameters' stds of RLS and SPS agree (the same data, the same model).
    for i in 0..9 {
        assert!((a.std[i] / b.std[i] - 1.0).abs() < 0.05, "{i}");
    }
}
