//! Property tests: the correction inverts the forward model, and parameters round-trip.

use imu_model::{Calibration, ErrorModel, SensorCalibration, SensorKind, Units};
use nalgebra::Vector3;
use proptest::prelude::*;

fn well_conditioned(model: ErrorModel) -> impl Strategy<Value = Vec<f64>> {
    let n = model.param_count();
    proptest::collection::vec(-1.0f64..1.0, n).prop_map(move |u| {
        u.iter()
            .enumerate()
            .map(|(i, x)| match i {
                0..=2 => 50.0 * x,      // bias
                3..=5 => 1.0 + 0.2 * x, // scale 0.8 .. 1.2
                _ => 0.05 * x,          // misalignment +-0.05
            })
            .collect()
    })
}

fn any_model() -> impl Strategy<Value = ErrorModel> {
    prop_oneof![
        Just(ErrorModel::BiasOnly),
        Just(ErrorModel::NineParam),
        Just(ErrorModel::TwelveParam)
    ]
}

proptest! {
    #[test]
    fn correction_inverts_forward_model(
        (model, p) in any_model().prop_flat_map(|m| (Just(m), well_conditioned(m))),
        a in proptest::array::uniform3(-20.0f64..20.0),
    ) {
        let cal = Calibration::from_params(model, &p).unwrap();
        let a = Vector3::from(a);
        let back = cal.correct(&cal.forward(&a)).unwrap();
        prop_assert!((back - a).norm() <= 1e-12 * (1.0 + a.norm()), "{back} vs {a}");
    }

    #[test]
    fn params_round_trip(
        (model, p) in any_model().prop_flat_map(|m| (Just(m), well_conditioned(m))),
    ) {
        let cal = Calibration::from_params(model, &p).unwrap();
        prop_assert_eq!(cal.params(model).unwrap(), p.clone());
        // Every larger model holds it too, with the identity's values in the extra slots.
        let big = cal.params(ErrorModel::TwelveParam).unwrap();
        prop_assert_eq!(&big[..p.len()], &p[..]);
        let rec = SensorCalibration::new(SensorKind::Accelerometer, model, Units::Counts, cal).unwrap();
        let json = serde_json::to_string(&rec).unwrap();
        let back: SensorCalibration = serde_json::from_str(&json).unwrap();
        prop_assert_eq!(back, rec);
    }
}
