//! Agreement with Python allantools: the deviation (`fixtures/allan/generate.py`), the
//! equivalent degrees of freedom and confidence limits (`fixtures/allan/generate_edf.py`).

use imu_allan::{PowerLawNoise, Taus, edf_simple, overlapping_adev, upper_confidence_limit};

fn fixture(name: &str) -> serde_json::Value {
    let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/allan")
        .join(name);
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn oadev_matches_allantools() {
    let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/allan/oadev_reference.json");
    let fx: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    let f = |k: &str| -> Vec<f64> {
        fx[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let a = overlapping_adev(&f("data"), fx["rate"].as_f64().unwrap(), Taus::Octave).unwrap();
    let (taus, adev) = (f("taus"), f("adev"));
    assert_eq!(a.tau_s.len(), taus.len(), "{:?} vs {:?}", a.tau_s, taus);
    for i in 0..taus.len() {
        assert!((a.tau_s[i] - taus[i]).abs() < 1e-12, "tau {i}");
        assert!(
            (a.adev[i] - adev[i]).abs() <= 1e-9 * adev[i],
            "adev {i}: {} vs {}",
            a.adev[i],
            adev[i]
        );
        assert_eq!(a.terms[i] as u64, fx["n"][i].as_u64().unwrap());
        // The averaging factor read back from the terms: allantools' tau / tau0.
        let m = a.averaging_factor(i).unwrap();
        let want = (taus[i] * fx["rate"].as_f64().unwrap()).round();
        assert!((m - want).abs() < 1e-9, "m at {i}: {m} vs {want}");
    }
}

/// Stein's degrees of freedom for each power-law noise and allantools' chi-square interval
/// (scipy's quantiles) at three recording lengths and every octave.
#[test]
fn edf_and_upper_limit_match_allantools() {
    let fx = fixture("edf_reference.json");
    let cases = fx["cases"].as_array().unwrap();
    assert!(cases.len() > 100);
    for c in cases {
        let (n, m) = (
            c["phase_points"].as_f64().unwrap(),
            c["m"].as_f64().unwrap(),
        );
        let noise = match c["alpha"].as_i64().unwrap() {
            2 => PowerLawNoise::WhitePhase,
            1 => PowerLawNoise::FlickerPhase,
            0 => PowerLawNoise::WhiteFrequency,
            -1 => PowerLawNoise::FlickerFrequency,
            _ => PowerLawNoise::RandomWalkFrequency,
        };
        let want = c["edf"].as_f64().unwrap();
        let edf = edf_simple(n, m, noise);
        assert!((edf - want).abs() <= 1e-12 * want, "{c}: edf {edf}");
        let upper = upper_confidence_limit(1.0, edf, 0.95);
        let want = c["upper_95"].as_f64().unwrap();
        assert!((upper / want - 1.0).abs() < 1e-8, "{c}: upper {upper}");
    }
}
