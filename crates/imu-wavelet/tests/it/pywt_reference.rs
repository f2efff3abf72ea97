//! Agreement with PyWavelets: golden fixtures from `fixtures/wavelet/generate.py`.

use std::path::PathBuf;

use imu_wavelet::{DenoiseOptions, Mode, ThresholdRule, Wavelet, denoise, dwt, wavedec, waverec};
use serde_json::Value;

fn load() -> Value {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/wavelet/pywt_reference.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn assert_close(ours: &[f64], theirs: &[f64], what: &str) {
    assert_eq!(ours.len(), theirs.len(), "{what}: length");
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!((a - b).abs() <= 1e-10, "{what}[{i}]: {a} vs {b}");
    }
}

#[test]
fn wavedec_and_waverec_match_pywavelets() {
    let fx = load();
    let cases = fx["cases"].as_array().unwrap();
    assert!(cases.len() > 500, "fixture holds {} cases", cases.len());
    let mut seen_modes = std::collections::HashSet::new();
    let mut short = 0;
    for c in cases {
        let w = Wavelet::from_name(c["wavelet"].as_str().unwrap()).unwrap();
        let mode: Mode = c["mode"].as_str().unwrap().parse().unwrap();
        seen_modes.insert(mode);
        let x = floats(&c["x"]);
        if x.len() < w.filter_len() {
            short += 1;
        }
        let level = c["level"].as_u64().unwrap() as usize;
        let expected: Vec<Vec<f64>> = c["coeffs"].as_array().unwrap().iter().map(floats).collect();
        let what = format!("{} {} N={} level {}", w, mode, x.len(), level);
        let ours: Vec<Vec<f64>> = if c["kind"] == "dwt" {
            let (a, d) = dwt(&x, &w, mode).unwrap();
            vec![a, d]
        } else {
            wavedec(&x, &w, mode, Some(level)).unwrap().to_list()
        };
        assert_eq!(ours.len(), expected.len(), "{what}");
        for (k, (o, e)) in ours.iter().zip(&expected).enumerate() {
            assert_close(o, e, &format!("{what} coeff {k}"));
        }
        if let Some(rec) = c["waverec"].as_array() {
            let rec: Vec<f64> = rec.iter().map(|v| v.as_f64().unwrap()).collect();
            let y = waverec(&expected, &w, mode).unwrap();
            assert_close(&y, &rec, &format!("{what} waverec"));
        }
    }
    assert_eq!(seen_modes.len(), 9);
    assert!(short > 50, "only {short} cases shorter than the filter");
}

#[test]
fn denoise_matches_pywavelets() {
    let fx = load();
    for c in fx["denoise"].as_array().unwrap() {
        let opts = DenoiseOptions {
            wavelet: Wavelet::from_name(c["wavelet"].as_str().unwrap()).unwrap(),
            mode: c["mode"].as_str().unwrap().parse().unwrap(),
            level: Some(c["level"].as_u64().unwrap() as usize),
            rule: c["rule"]
                .as_str()
                .unwrap()
                .parse::<ThresholdRule>()
                .unwrap(),
            per_level_sigma: false,
            threads: 1,
        };
        let x = floats(&c["x"]);
        let (y, report) = denoise(&x, &opts).unwrap();
        let what = format!("denoise {} {} {}", opts.wavelet, opts.mode, opts.rule);
        assert!(
            (report.sigma[0] - c["sigma"].as_f64().unwrap()).abs() < 1e-12,
            "{what} sigma"
        );
        assert!(
            (report.thresholds[0] - c["threshold"].as_f64().unwrap()).abs() < 1e-12,
            "{what} t"
        );
        assert_close(&y, &floats(&c["y"]), &what);
    }
}

/// `per_level_sigma: true`: each level's threshold comes from that level's own details,
/// `median(|d_j|) / 0.6745 * sqrt(2 ln n)`, and the output is the reconstruction of the
/// details so thresholded (wavedec/waverec are checked against PyWavelets above).
#[test]
fn per_level_sigma_thresholds_each_level_by_its_own_noise() {
    use imu_wavelet::{MAD_NORMAL, ThresholdRule, denoise, wavedec};
    // Noise whose level grows with frequency, so that the per-level sigmas differ.
    let mut st = 11u64;
    let mut u = move || {
        st = st
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (st >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut prev = 0.0;
    let x: Vec<f64> = (0..4096)
        .map(|i| {
            let e = u();
            let v = (i as f64 * 0.01).sin() + e - 0.6 * prev;
            prev = e;
            v
        })
        .collect();
    let opts = DenoiseOptions {
        wavelet: Wavelet::from_name("sym4").unwrap(),
        mode: Mode::Symmetric,
        level: Some(4),
        rule: ThresholdRule::Soft,
        per_level_sigma: true,
        threads: 1,
    };
    let (y, report) = denoise(&x, &opts).unwrap();
    let mut dec = wavedec(&x, &opts.wavelet, opts.mode, Some(4)).unwrap();
    let factor = (2.0 * (x.len() as f64).ln()).sqrt();
    let median_abs = |d: &[f64]| {
        let mut a: Vec<f64> = d.iter().map(|v| v.abs()).collect();
        a.sort_by(f64::total_cmp);
        let n = a.len();
        if n % 2 == 1 {
            a[n / 2]
        } else {
            0.5 * (a[n / 2 - 1] + a[n / 2])
        }
    };
    // The report lists the finest level first; the details are deepest first.
    for (j, d) in dec.details.iter_mut().rev().enumerate() {
        let sigma = median_abs(d) / MAD_NORMAL;
        assert!(
            (report.sigma[j] - sigma).abs() <= 1e-12 * sigma,
            "level {j}"
        );
        let t = sigma * factor;
        assert!((report.thresholds[j] - t).abs() <= 1e-12 * t);
        for c in d.iter_mut() {
            *c = c.signum() * (c.abs() - t).max(0.0);
        }
    }
    assert!(
        report.sigma[0] > 1.2 * report.sigma[3],
        "{:?}",
        report.sigma
    );
    let want = dec.reconstruct().unwrap();
    for (a, b) in y.iter().zip(&want) {
        assert!((a - b).abs() < 1e-12);
    }
}

/// A long signal (its first steps split across threads) denoises to the same bits on one
/// thread and on several, and to the same bits as the public decomposition, the universal
/// threshold by hand and the public reconstruction (the path the PyWavelets fixtures check).
#[test]
fn long_denoising_is_the_same_on_any_number_of_threads() {
    use imu_wavelet::{MAD_NORMAL, Mode, PARALLEL_MIN_LEN, wavedec};
    let n = 2 * PARALLEL_MIN_LEN + 12_345;
    let mut state = 3u64;
    let x: Vec<f64> = (0..n)
        .map(|i| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            9.8 + (i as f64 * 1e-4).sin()
                + 0.02 * ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
        })
        .collect();
    for mode in [Mode::Symmetric, Mode::Periodization] {
        let opts = |threads| DenoiseOptions {
            mode,
            threads,
            ..DenoiseOptions::default()
        };
        let (one, report) = denoise(&x, &opts(1)).unwrap();
        for threads in [0, 2, 3] {
            let (many, _) = denoise(&x, &opts(threads)).unwrap();
            assert!(
                one.iter()
                    .zip(&many)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{mode:?}: {threads} threads differ"
            );
        }
        let mut dec = wavedec(&x, &opts(1).wavelet, mode, Some(report.level)).unwrap();
        let mut d1: Vec<f64> = dec
            .details
            .last()
            .unwrap()
            .iter()
            .map(|v| v.abs())
            .collect();
        d1.sort_by(f64::total_cmp);
        let m = d1.len();
        let median = if m % 2 == 1 {
            d1[m / 2]
        } else {
            0.5 * (d1[m / 2 - 1] + d1[m / 2])
        };
        let t = median / MAD_NORMAL * (2.0 * (n as f64).ln()).sqrt();
        assert_eq!(t.to_bits(), report.thresholds[0].to_bits());
        for d in &mut dec.details {
            for c in d.iter_mut() {
                *c = ThresholdRule::Soft.apply(*c, t);
            }
        }
        let want = dec.reconstruct().unwrap();
        assert_eq!(want.len(), one.len());
        assert!(
            want.iter()
                .zip(&one)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{mode:?}: differs from wavedec / waverec"
        );
    }
    // Three axes, each on its own thread: the same as one after the other, and each axis
    // as denoised alone.
    use imu_model::nalgebra::Vector3;
    use imu_wavelet::denoise_xyz;
    let xyz: Vec<Vector3<f64>> = x
        .iter()
        .map(|v| Vector3::new(*v, -0.5 * v, 2.0 - v))
        .collect();
    let opts = |threads| DenoiseOptions {
        threads,
        ..DenoiseOptions::default()
    };
    let (one, _) = denoise_xyz(&xyz, &opts(1)).unwrap();
    let (many, _) = denoise_xyz(&xyz, &opts(0)).unwrap();
    assert!(one.iter().zip(&many).all(|(a, b)| a == b));
    let z: Vec<f64> = xyz.iter().map(|s| s.z).collect();
    let (alone, _) = denoise(&z, &opts(1)).unwrap();
    assert!(
        alone
            .iter()
            .zip(&many)
            .all(|(a, b)| a.to_bits() == b.z.to_bits())
    );
}
