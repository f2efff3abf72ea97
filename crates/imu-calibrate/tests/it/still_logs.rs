//! Still logs for the Allan deviation: refused where the device turns (a calibration
//! session's curves are its turns, not its noise), said where the sensor moves for a tenth
//! of the log or more, and silent where it lies still.

use imu_calibrate::still::{StillNoise, Taus};
use imu_calibrate::{CalibrateError, Recording, SensorKind, WarningCode};

/// The accelerometer flat for `secs` at 100 Hz, white-ish noise of 0.01 m/s^2, and shaken
/// (noise of 1 m/s^2, the attitude kept) from `shaken.0` s to `shaken.1` s.
fn flat(secs: usize, shaken: (f64, f64)) -> Recording {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let n = secs * 100;
    let t: Vec<i64> = (0..n as i64).map(|i| i * 10_000_000).collect();
    let v: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let s = i as f64 * 0.01;
            let a = if (shaken.0..shaken.1).contains(&s) {
                1.0
            } else {
                0.01
            };
            [
                0.05 + a * uniform(),
                -0.02 + a * uniform(),
                9.81 + a * uniform(),
            ]
        })
        .collect();
    Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default()).unwrap()
}

fn noise(rec: &Recording) -> Result<StillNoise, CalibrateError> {
    StillNoise::of(
        &rec.log,
        &rec.name,
        SensorKind::Accelerometer,
        rec.input_unit(SensorKind::Accelerometer),
        Taus::Octave,
    )
}

#[test]
fn a_log_in_several_attitudes_is_no_still_log() {
    let (t, v) = imu_calibrate::doc_support::attitudes();
    let rec =
        Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default()).unwrap();
    let err = noise(&rec).unwrap_err();
    assert!(matches!(err, CalibrateError::InvalidInput(_)), "{err:?}");
    assert!(err.to_string().contains("rests in 14 attitudes"), "{err}");
}

#[test]
fn a_still_log_that_moves_for_a_third_of_its_length_is_said_to() {
    let w = noise(&flat(120, (40.0, 80.0))).unwrap().warnings;
    let moving: Vec<_> = w
        .iter()
        .filter(|w| w.code == WarningCode::StillLogMoving)
        .collect();
    assert_eq!(moving.len(), 1, "{w:?}");
    // Still for 80 of 120 s, less the detector's window at each edge of the shaking.
    let share: f64 = moving[0].message.split(" for ").nth(1).unwrap()[..3]
        .trim()
        .parse()
        .unwrap();
    assert!((60.0..=67.0).contains(&share), "{}", moving[0].message);
}

/// Long or short: the detector's trim at the ends of a still stretch is not motion.
#[test]
fn a_still_log_is_taken_without_a_word() {
    for secs in [120, 5] {
        let n = noise(&flat(secs, (0.0, 0.0))).unwrap();
        assert!(n.warnings.is_empty(), "{secs} s: {:?}", n.warnings);
    }
}

#[test]
fn a_log_too_short_for_the_still_detector_is_said_to_be() {
    let w = noise(&flat(2, (0.0, 0.0))).unwrap().warnings;
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].code, WarningCode::StillLogMoving);
    assert!(
        w[0].message.contains("too short for the still detector"),
        "{}",
        w[0].message
    );
}

/// MD's weights from a still log's Allan curves (`--noise-from STILL_LOG`) refuse a log in
/// several attitudes as `allan` does.
#[test]
fn mean_weights_from_a_log_in_several_attitudes_are_refused() {
    let (t, v) = imu_calibrate::doc_support::attitudes();
    let rec =
        Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default()).unwrap();
    let err = imu_calibrate::NoiseSource::from_still(&rec, SensorKind::Accelerometer).unwrap_err();
    assert!(err.to_string().contains("rests in 14 attitudes"), "{err}");
    assert!(
        imu_calibrate::NoiseSource::from_still(&flat(120, (0.0, 0.0)), SensorKind::Accelerometer)
            .is_ok()
    );
}
