//! Agreement with Python allantools (`fixtures/allan/generate.py`).

use imu_allan::{Taus, overlapping_adev};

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
    }
}
