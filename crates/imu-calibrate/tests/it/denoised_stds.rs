//! The stds of fits on denoised samples (DD) against the scatter of their estimates over
//! simulated sessions: denoising takes most of the noise out of the samples but hardly any
//! out of the estimate, so a variance factor from the denoised samples' own scatter made the
//! stds several times too small (MP/DD 8x in docs/report.md's Monte Carlo). With the poses'
//! moments before denoising (`Setup::undenoised`, which the calibration pipeline gives), the
//! observed scatter over the sessions is within sampling error of the reported std.

use imu_calibrate::nalgebra::Vector3;
use imu_calibrate::{Calibration, ErrorModel, InputKind, SensorKind, Settings};
use imu_lsq::{Method, MpOptions, RlsOptions, Setup, SpsOptions};
use imu_model::{Moments, SpsFace, StaticPose, moments};

const G: f64 = 9.80665;

/// A small generator (xorshift), its normals the sum of twelve uniforms: a session's noise
/// from its seed alone.
struct Noise(u64);

impl Noise {
    fn normal(&mut self) -> f64 {
        (0..12)
            .map(|_| {
                self.0 ^= self.0 << 13;
                self.0 ^= self.0 >> 7;
                self.0 ^= self.0 << 17;
                (self.0 >> 11) as f64 / (1u64 << 53) as f64
            })
            .sum::<f64>()
            - 6.0
    }
}

fn truth() -> Calibration {
    Calibration::from_params(
        ErrorModel::NineParam,
        &[
            0.0957, -0.0638, 0.1122, 0.9816, 0.9722, 1.0074, 0.0114, 0.0298, -0.0239,
        ],
    )
    .unwrap()
}

/// Poses of `samples` outputs of the truth along each direction, white noise `sigma`.
fn poses(noise: &mut Noise, dirs: &[Vector3<f64>], samples: usize, sigma: f64) -> Vec<StaticPose> {
    let t = truth();
    dirs.iter()
        .enumerate()
        .map(|(i, d)| {
            let l = t.forward(&(d * G));
            let s = (0..samples)
                .map(|_| l + Vector3::new(noise.normal(), noise.normal(), noise.normal()) * sigma)
                .collect();
            StaticPose::new(format!("pose {i}"), s)
        })
        .collect()
}

/// Over `sessions` sessions: for every parameter, the observed scatter of the DD estimate
/// over its RMS reported std, within four sampling standard errors of 1
/// (`1 / sqrt(2 (n - 1))`). `undenoised`: whether the fits are given the poses' moments
/// before denoising.
fn dd_scatter_over_std(method: Method, sessions: u64, undenoised: bool) -> Vec<f64> {
    let opts = Settings::new(SensorKind::Accelerometer)
        .denoise
        .options()
        .unwrap();
    let u = 9;
    let (mut est, mut rep) = (vec![Vec::new(); u], vec![Vec::new(); u]);
    for seed in 0..sessions {
        let mut noise = Noise(0x9e37_79b9_7f4a_7c15 ^ (seed + 1).wrapping_mul(0x2545_f491));
        let dirs: Vec<Vector3<f64>> = match method {
            Method::Mp => (0..23)
                .map(|_| Vector3::new(noise.normal(), noise.normal(), noise.normal()).normalize())
                .collect(),
            _ => SpsFace::ALL.iter().map(|f| f.direction()).collect(),
        };
        let raw = poses(&mut noise, &dirs, 300, 0.01);
        let before: Vec<Moments> = raw.iter().map(|p| moments(&p.samples)).collect();
        let dd: Vec<StaticPose> = raw
            .iter()
            .map(|p| {
                let (d, _) = imu_wavelet::denoise_xyz(&p.samples, &opts).unwrap();
                StaticPose::new(p.label.clone(), d)
            })
            .collect();
        let mut setup = Setup::new(SensorKind::Accelerometer, G);
        setup.input = InputKind::Denoised;
        if undenoised {
            setup.undenoised = Some(&before);
        }
        let r = match method {
            Method::Mp => imu_lsq::mp(&dd, &setup, &MpOptions::default()),
            Method::Sps => imu_lsq::sps(&dd, &setup, &SpsOptions::default()),
            _ => imu_lsq::rls(&dd, &setup, &RlsOptions::default()),
        }
        .unwrap();
        for i in 0..u {
            est[i].push(r.params[i]);
            rep[i].push(r.std[i]);
        }
    }
    (0..u)
        .map(|i| {
            let n = est[i].len() as f64;
            let mean = est[i].iter().sum::<f64>() / n;
            let sd = (est[i].iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            let reported = (rep[i].iter().map(|s| s * s).sum::<f64>() / n).sqrt();
            sd / reported
        })
        .collect()
}

fn assert_honest(method: Method, sessions: u64) {
    let half = 4.0 / (2.0 * (sessions as f64 - 1.0)).sqrt();
    let ratios = dd_scatter_over_std(method, sessions, true);
    let names = ErrorModel::NineParam.param_names();
    for (name, ratio) in names.iter().zip(&ratios) {
        assert!(
            (1.0 - half..=1.0 + half).contains(ratio),
            "{method}/dd {name}: observed scatter / reported std {ratio:.2} (all: {ratios:.2?})"
        );
    }
}

#[test]
fn mp_on_denoised_samples_states_stds_its_estimates_scatter_by() {
    assert_honest(Method::Mp, 120);
}

#[test]
fn sps_and_rls_on_denoised_samples_state_stds_their_estimates_scatter_by() {
    assert_honest(Method::Sps, 120);
    assert_honest(Method::Rls, 120);
}

/// Without the moments before denoising the stds stay as small as the denoised samples'
/// scatter makes them (and the result warns of it): the ratio the tests above bound.
#[test]
fn without_the_moments_before_denoising_the_stds_are_too_small() {
    let ratios = dd_scatter_over_std(Method::Mp, 40, false);
    assert!(ratios.iter().all(|r| *r > 2.0), "{ratios:.2?}");
}
