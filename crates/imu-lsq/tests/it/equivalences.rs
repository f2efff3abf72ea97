//! Each method's shortcuts against the plain computation they stand for: threads, fit RMS,
//! per-sample SPS, batch RLS, RLS on long poses as SPS.

use crate::common;

use common::*;
use imu_lsq::{
    InputKind, MpOptions, PARALLEL_MIN_OBSERVATIONS, RlsOptions, SpsOptions, mp, rls, sps,
};
use imu_model::ErrorModel;

/// The Gauss-Helmert passes over the poses of an RD fit give the same result to the last
/// bit on one thread and on several (the sums are added up per pose, in pose order).
#[test]
fn mp_rd_is_bitwise_the_same_on_any_number_of_threads() {
    let mut rng = rng(606);
    let truth = phone_truth(ErrorModel::NineParam);
    let dirs = random_directions(&mut rng, 23);
    // A quarter more samples than the passes need before they use threads at all, so the
    // test keeps testing threads whatever the threshold is.
    let per_pose = (PARALLEL_MIN_OBSERVATIONS * 5 / 4).div_ceil(dirs.len());
    assert!(per_pose * dirs.len() > PARALLEL_MIN_OBSERVATIONS);
    let p = poses(&mut rng, &truth, &dirs, G, per_pose, 0.01);
    let s = setup(ErrorModel::NineParam, InputKind::Raw);
    let fit = |threads: usize| {
        let mut o = MpOptions::default();
        o.iteration.threads = threads;
        mp(&p, &s, &o).unwrap()
    };
    let one = fit(1);
    for threads in [2, 3, 7] {
        let many = fit(threads);
        assert!(
            one.params == many.params
                && one.std == many.std
                && one.sigma0.to_bits() == many.sigma0.to_bits(),
            "{threads} threads differ"
        );
    }
    assert_within(&one, &truth.params(ErrorModel::NineParam).unwrap());
}

/// The fit RMS of an MD fit (a vectorised pass, eight samples in lanes) against a plain
/// per-sample evaluation of `|M^-1 (l - B)| - r`, on poses whose lengths leave every
/// remainder of the lanes.
#[test]
fn mp_md_fit_rms_is_the_plain_per_sample_rms() {
    let mut rng = rng(607);
    let truth = phone_truth(ErrorModel::NineParam);
    let dirs = random_directions(&mut rng, 23);
    let mut p = poses(&mut rng, &truth, &dirs, G, 1000, 0.01);
    for (k, q) in p.iter_mut().enumerate() {
        q.samples.truncate(1000 - k % 8);
    }
    let one = mp(
        &p,
        &setup(ErrorModel::NineParam, InputKind::Mean),
        &MpOptions::default(),
    )
    .unwrap();
    // The fit RMS against a plain per-sample evaluation of |M^-1 (l - B)| - r.
    let c = one.calibration.corrector().unwrap();
    let (mut ss, mut n) = (0.0, 0usize);
    for q in &p {
        for l in &q.samples {
            ss += (c.correct(l).norm() - G).powi(2);
            n += 1;
        }
    }
    let plain = (ss / n as f64).sqrt();
    assert!(
        ((one.rmse_fit - plain) / plain).abs() < 1e-12,
        "{} vs {plain}",
        one.rmse_fit
    );
    assert_within(&one, &truth.params(ErrorModel::NineParam).unwrap());
}

/// SPS on samples runs on exact per-face sums; it must equal the adjustment with every
/// sample its own observation (built here from the public Gauss-Markov API), with and
/// without robust weights.
#[test]
fn sps_rd_equals_the_per_sample_adjustment() {
    use imu_lsq::{
        LinearObservations, ObservationBlock, RankPolicy, Robust, SampleWeights, Weight,
        gauss_markov,
    };
    use imu_model::{SpsFace, StaticPose};
    use nalgebra::Vector3;
    struct PerSample<'a> {
        model: ErrorModel,
        faces: Vec<(Vector3<f64>, &'a StaticPose, Option<SampleWeights>)>,
        sigma: f64,
    }
    impl LinearObservations for PerSample<'_> {
        fn unknowns(&self) -> usize {
            self.model.param_count()
        }
        fn for_each_block(&self, f: &mut dyn FnMut(ObservationBlock<'_>)) {
            let u = self.unknowns();
            for (a, pose, sw) in &self.faces {
                let mut design = vec![0.0; 3 * u];
                for r in 0..3 {
                    design[r * u + r] = 1.0;
                }
                for i in 3..u {
                    if let Some((r, c)) = ErrorModel::m_position(i) {
                        design[r * u + i] = a[c];
                    }
                }
                for s in &pose.samples {
                    let w = sw.as_ref().map_or(1.0, |sw| sw.weight(s)) / (self.sigma * self.sigma);
                    if w > 0.0 {
                        f(ObservationBlock {
                            design: &design,
                            values: s.as_slice(),
                            weight: Weight::Diagonal(&[w; 3]),
                        });
                    }
                }
            }
        }
    }
    let mut rng = rng(707);
    let truth = phone_truth(ErrorModel::TwelveParam);
    let mut six = sps_poses(&mut rng, &truth, 0.3, 500, 0.01);
    for s in six[3].samples.iter_mut().skip(100).take(25) {
        s.y += 0.8;
    }
    for robust in [Robust::None, Robust::TUKEY] {
        let mut s = setup(ErrorModel::TwelveParam, InputKind::Raw);
        s.robust = robust;
        s.sample_noise = Some(Vector3::repeat(0.01));
        let ours = sps(&six, &s, &SpsOptions::default()).unwrap();
        let faces = SpsFace::ALL
            .iter()
            .zip(&six)
            .map(|(f, p)| {
                let sw = (robust != Robust::None)
                    .then(|| SampleWeights::fit(&p.samples, robust).unwrap());
                (f.reference(G), p, sw)
            })
            .collect();
        let obs = PerSample {
            model: ErrorModel::TwelveParam,
            faces,
            sigma: 0.01,
        };
        let brute = gauss_markov(&obs, RankPolicy::Error, &[]).unwrap();
        let std = brute.std();
        for i in 0..12 {
            assert!(
                (ours.params[i] - brute.x[i]).abs() <= 1e-9 * std[i],
                "{robust:?} param {i}: {} vs {}",
                ours.params[i],
                brute.x[i]
            );
            assert!(
                (ours.std[i] / std[i] - 1.0).abs() < 1e-9,
                "{robust:?} std {i}"
            );
        }
        assert_eq!(ours.redundancy, brute.redundancy);
        assert!((ours.sigma0 / brute.sigma0_squared.sqrt() - 1.0).abs() < 1e-9);
    }
}

/// RLS on samples, one update per sample from a vague start, ends on the batch solution of
/// its inverse model `a = Q l - B'` (every sample its own observation, the public
/// Gauss-Markov API), carried to `(M, B) = (Q^-1, Q^-1 B')`: to 1e-9 relative.
#[test]
fn rls_rd_equals_the_batch_solution_of_its_model() {
    use imu_lsq::{LinearObservations, ObservationBlock, RankPolicy, Weight, gauss_markov};
    use imu_model::{Calibration, SpsFace, StaticPose};
    use nalgebra::{Matrix3, Vector3};
    struct Inverse<'a> {
        model: ErrorModel,
        faces: Vec<(Vector3<f64>, &'a StaticPose)>,
    }
    impl LinearObservations for Inverse<'_> {
        fn unknowns(&self) -> usize {
            self.model.param_count()
        }
        fn for_each_block(&self, f: &mut dyn FnMut(ObservationBlock<'_>)) {
            let u = self.unknowns();
            for (a, pose) in &self.faces {
                for l in &pose.samples {
                    let mut design = vec![0.0; 3 * u];
                    for r in 0..3 {
                        design[r * u + r] = -1.0;
                    }
                    for i in 3..u {
                        if let Some((r, c)) = ErrorModel::m_position(i) {
                            design[r * u + i] = l[c];
                        }
                    }
                    f(ObservationBlock {
                        design: &design,
                        values: a.as_slice(),
                        weight: Weight::Diagonal(&[1.0; 3]),
                    });
                }
            }
        }
    }
    let mut rng = rng(708);
    for model in [ErrorModel::NineParam, ErrorModel::TwelveParam] {
        let truth = phone_truth(model);
        let six = sps_poses(&mut rng, &truth, 0.3, 400, 0.01);
        let s = setup(model, InputKind::Raw);
        let ours = rls(&six, &s, &RlsOptions::default()).unwrap();
        let obs = Inverse {
            model,
            faces: SpsFace::ALL
                .iter()
                .zip(&six)
                .map(|(f, p)| (f.reference(G), p))
                .collect(),
        };
        let batch = gauss_markov(&obs, RankPolicy::Error, &[]).unwrap();
        let mut q = Matrix3::zeros();
        let mut bp = Vector3::zeros();
        for i in 0..model.param_count() {
            match ErrorModel::m_position(i) {
                None => bp[i] = batch.x[i],
                Some((r, c)) => q[(r, c)] = batch.x[i],
            }
        }
        let m = q.try_inverse().unwrap();
        let want = Calibration { m, b: m * bp }.params(model).unwrap();
        // The filter's vague prior (P0 = 1e8 in its scaled units) is the one difference:
        // against the data's information it moves the estimate by about 1e-8 of a std.
        for (i, w) in want.iter().enumerate() {
            assert!(
                (ours.params[i] - w).abs() <= 1e-9 * (1.0 + w.abs())
                    && (ours.params[i] - w).abs() <= 1e-7 * ours.std[i],
                "{model} param {i}: {} vs {w} (std {})",
                ours.params[i],
                ours.std[i]
            );
        }
    }
}

/// Long poses make MD cofactors tiny (1e-9); RLS must stay well conditioned: the same
/// estimate and stds as the batch SPS fit of the same means (a regression: a wrong
/// preconditioning once gave a std of 0 at 5000 samples and failed at 44000).
#[test]
fn rls_md_with_long_poses_matches_sps() {
    for n in [5000, 44_000] {
        let mut rng = rng(5);
        let truth = phone_truth(ErrorModel::NineParam);
        let p = sps_poses(&mut rng, &truth, 0.3, n, 0.012);
        let s = setup(ErrorModel::NineParam, InputKind::Mean);
        let r = rls(&p, &s, &RlsOptions::default()).unwrap();
        let q = sps(&p, &s, &SpsOptions::default()).unwrap();
        for i in 0..9 {
            assert!(r.std[i] > 0.0, "n {n} param {i}: std {}", r.std[i]);
            assert!(
                (r.std[i] / q.std[i] - 1.0).abs() < 0.15,
                "n {n} param {i}: {} vs {}",
                r.std[i],
                q.std[i]
            );
            assert!(
                (r.params[i] - q.params[i]).abs() < 0.2 * q.std[i],
                "n {n} param {i}"
            );
        }
    }
}
