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

/// The poses' moments, then the poses denoised as the calibration pipeline denoises them.
fn denoised(
    raw: &[StaticPose],
    opts: &imu_wavelet::DenoiseOptions,
) -> (Vec<Moments>, Vec<StaticPose>) {
    let before = raw.iter().map(|p| moments(&p.samples)).collect();
    let dd = raw
        .iter()
        .map(|p| {
            let (d, _) = imu_wavelet::denoise_xyz(&p.samples, opts).unwrap();
            StaticPose::new(p.label.clone(), d)
        })
        .collect();
    (before, dd)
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
        let (before, dd) = denoised(&raw, &opts);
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

/// Given the samples' noise, DD's weights are absolute as RD's are: its sigma0 is near 1
/// and the chi-square test applies (its variance factor is RD's, to first order).
#[test]
fn with_the_sample_noise_dd_has_rds_sigma0_and_its_test() {
    let opts = Settings::new(SensorKind::Accelerometer)
        .denoise
        .options()
        .unwrap();
    for seed in 0..10u64 {
        let mut noise = Noise(0x51_7cc1_b727_220a ^ (seed + 1).wrapping_mul(0x2545_f491));
        let dirs: Vec<Vector3<f64>> = (0..23)
            .map(|_| Vector3::new(noise.normal(), noise.normal(), noise.normal()).normalize())
            .collect();
        let raw = poses(&mut noise, &dirs, 300, 0.01);
        let (before, dd) = denoised(&raw, &opts);
        let mut setup = Setup::new(SensorKind::Accelerometer, G);
        setup.sample_noise = Some(Vector3::repeat(0.01));
        setup.input = InputKind::Raw;
        let rd = imu_lsq::mp(&raw, &setup, &MpOptions::default()).unwrap();
        setup.input = InputKind::Denoised;
        setup.undenoised = Some(&before);
        let dd = imu_lsq::mp(&dd, &setup, &MpOptions::default()).unwrap();
        assert!(
            (0.95..1.05).contains(&dd.sigma0),
            "seed {seed}: {}",
            dd.sigma0
        );
        assert!(
            (dd.sigma0 / rd.sigma0 - 1.0).abs() < 0.01,
            "{} vs {}",
            dd.sigma0,
            rd.sigma0
        );
        assert!(dd.variance_test.is_some(), "seed {seed}");
    }
}

/// Without the moments before denoising the stds stay as small as the denoised samples'
/// scatter makes them (and the result warns of it): the ratio the tests above bound.
#[test]
fn without_the_moments_before_denoising_the_stds_are_too_small() {
    let ratios = dd_scatter_over_std(Method::Mp, 40, false);
    assert!(ratios.iter().all(|r| *r > 2.0), "{ratios:.2?}");
}
