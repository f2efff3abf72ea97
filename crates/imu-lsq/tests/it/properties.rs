//! Property tests of the robust location estimate: it moves with the data (translation and
//! scale equivariance), does not care about the order of the samples, and stays inside the
//! samples' range, for Huber's and Tukey's weights, with and without outliers.

use imu_lsq::{Robust, SampleWeights};
use nalgebra::Vector3;
use proptest::prelude::*;

fn samples() -> impl Strategy<Value = Vec<Vector3<f64>>> {
    (
        proptest::collection::vec(proptest::array::uniform3(-1.0f64..1.0), 20..200),
        proptest::collection::vec(proptest::array::uniform3(-50.0f64..50.0), 0..8),
    )
        .prop_map(|(noise, outliers)| {
            noise
                .into_iter()
                .chain(outliers)
                .map(|a| Vector3::from(a) * 0.01 + Vector3::new(0.1, -0.2, 9.8))
                .collect()
        })
}

fn kind() -> impl Strategy<Value = Robust> {
    prop_oneof![Just(Robust::HUBER), Just(Robust::TUKEY)]
}

proptest! {
    #[test]
    fn centre_is_translation_and_scale_equivariant(
        s in samples(),
        k in kind(),
        t in proptest::array::uniform3(-1e3f64..1e3),
        c in 0.01f64..100.0,
    ) {
        let base = SampleWeights::fit(&s, k).unwrap().center();
        let t = Vector3::from(t);
        let moved: Vec<_> = s.iter().map(|x| x * c + t).collect();
        let got = SampleWeights::fit(&moved, k).unwrap().center();
        let want = base * c + t;
        let tol = 1e-9 * (1.0 + want.norm()) + 1e-9 * c;
        prop_assert!((got - want).norm() <= tol, "{got} vs {want}");
    }

    #[test]
    fn centre_ignores_sample_order_and_stays_in_range(s in samples(), k in kind()) {
        let w = SampleWeights::fit(&s, k).unwrap();
        let mut rev = s.clone();
        rev.reverse();
        let r = SampleWeights::fit(&rev, k).unwrap();
        prop_assert!((w.center() - r.center()).norm() <= 1e-12 * (1.0 + w.center().norm()));
        for a in 0..3 {
            let lo = s.iter().map(|x| x[a]).fold(f64::INFINITY, f64::min);
            let hi = s.iter().map(|x| x[a]).fold(f64::NEG_INFINITY, f64::max);
            prop_assert!(w.center()[a] >= lo && w.center()[a] <= hi);
        }
        // Every weight lies in [0, 1].
        prop_assert!(s.iter().all(|x| (0.0..=1.0).contains(&w.weight(x))));
    }
}
