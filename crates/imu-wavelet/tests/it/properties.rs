//! Perfect reconstruction and error handling.

use imu_wavelet::{DenoiseOptions, Mode, Wavelet, WaveletError, denoise, wavedec};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// waverec(wavedec(x)) == x for every wavelet (orthogonal and biorthogonal) and mode,
    /// odd and even lengths, to 1e-10 of the transform's scale (the
    /// largest of |x| and |coefficients|): PyWavelets' filters are orthonormal to about
    /// 1e-11 (see `every_filter_bank_is_orthonormal`), so the error grows with the largest
    /// value the transform handles, not with each sample.
    #[test]
    fn perfect_reconstruction(
        x in proptest::collection::vec(-1e3f64..1e3, 2..300),
        wi in 0usize..75,
        mi in 0usize..9,
        lvl in 1usize..8,
    ) {
        let name = Wavelet::names().nth(wi).unwrap();
        let w = Wavelet::from_name(name).unwrap();
        let mode = Mode::ALL[mi];
        let max = imu_wavelet::dwt_max_level(x.len(), w.filter_len());
        let level = lvl.min(max.max(1));
        let dec = match wavedec(&x, &w, mode, Some(level)) {
            Ok(d) => d,
            Err(WaveletError::LevelTooHigh { .. }) => wavedec(&x, &w, mode, Some(0)).unwrap(),
            Err(e) => panic!("{e}"),
        };
        let y = dec.reconstruct().unwrap();
        prop_assert_eq!(y.len(), x.len());
        // The error is PyWavelets' filter precision times the largest coefficient, which the
        // extension can make much larger than the signal (smooth mode extrapolates over up to
        // 39 samples for sym20/db20).
        let scale = dec
            .to_list()
            .iter()
            .flatten()
            .chain(x.iter())
            .fold(1.0_f64, |m, v| m.max(v.abs()));
        for (a, b) in x.iter().zip(&y) {
            prop_assert!((a - b).abs() <= 1e-10 * scale, "{} {}: {} vs {}", name, mode, a, b);
        }
    }
}

#[test]
fn bad_input_gives_typed_errors() {
    let w = Wavelet::from_name("db4").unwrap();
    assert_eq!(
        wavedec(&[], &w, Mode::Symmetric, None).unwrap_err(),
        WaveletError::Empty
    );
    let err = wavedec(&[1.0; 20], &w, Mode::Symmetric, Some(3)).unwrap_err();
    assert!(
        matches!(
            err,
            WaveletError::LevelTooHigh {
                level: 3,
                max: 1,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("at most 1"));
    let err = wavedec(&[1.0, f64::NAN], &w, Mode::Symmetric, None).unwrap_err();
    assert!(matches!(err, WaveletError::NonFinite { index: 1, .. }));
    assert!(Wavelet::from_name("bior9.9").is_err());
    assert!("wrap".parse::<Mode>().is_err());
    let err = wavedec(&[1.0], &w, Mode::Reflect, None).unwrap_err();
    assert!(matches!(err, WaveletError::TooShortForMode { .. }));
    // One level of a filter of length L takes 2 (L - 1) samples (PyWavelets'
    // `dwt_max_level`, floor(log2(n / (L - 1)))): one fewer is too short to denoise at all.
    for name in ["haar", "db4", "sym8", "coif5"] {
        let opts = DenoiseOptions {
            wavelet: Wavelet::from_name(name).unwrap(),
            ..DenoiseOptions::default()
        };
        let min = 2 * (opts.wavelet.filter_len() - 1);
        let x: Vec<f64> = (0..min).map(|i| (i % 3) as f64).collect();
        let err = denoise(&x[..min - 1], &opts).unwrap_err();
        assert_eq!(
            err,
            WaveletError::TooShortToDenoise {
                len: min - 1,
                wavelet: opts.wavelet.name(),
                filter_len: opts.wavelet.filter_len(),
                min_len: min,
            },
            "{name}"
        );
        assert!(
            err.to_string().contains(&format!("at least {min}")),
            "{err}"
        );
        assert_eq!(denoise(&x, &opts).unwrap().0.len(), min, "{name}");
    }
    let level_zero = DenoiseOptions {
        level: Some(0),
        ..DenoiseOptions::default()
    };
    assert_eq!(
        denoise(&[1.0; 64], &level_zero).unwrap_err(),
        WaveletError::ZeroLevel
    );
}
