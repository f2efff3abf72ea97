//! Fits on the samples (RD) against the same method on the pose means (MD): where the
//! poses do not fit together (faces off level, which SPS takes as exact), the samples'
//! stds are far too small, and the report says so; where they fit, it says nothing.

use imu_calibrate::nalgebra::{Rotation3, Vector3};
use imu_calibrate::{
    Calibration, ErrorModel, Gravity, InputKind, Method, Recording, SensorKind, Settings,
    WarningCode, calibrate,
};

const G: f64 = 9.80665;

/// Six faces, 5 s each at 100 Hz with 2 s turns, each face tilted by `tilt_deg` about an
/// axis of its own; white noise of 0.01 m/s^2. The truth and the recording.
fn six_faces(tilt_deg: f64) -> (Vec<f64>, Recording) {
    let params = [
        0.0695, 0.0338, 0.0078, 0.9816, 0.9793, 0.9917, 0.0014, 0.0150, -0.0239,
    ];
    let truth = Calibration::from_params(ErrorModel::NineParam, &params).unwrap();
    let faces = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let axes = [
        [0.0, 0.6, 0.8],
        [0.0, -0.8, 0.6],
        [0.8, 0.0, -0.6],
        [-0.6, 0.0, 0.8],
        [0.6, 0.8, 0.0],
        [0.8, -0.6, 0.0],
    ];
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut normal = move || {
        (0..12)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64
            })
            .sum::<f64>()
            - 6.0
    };
    let dirs: Vec<Vector3<f64>> = faces
        .iter()
        .zip(axes)
        .map(|(f, a)| {
            let r = Rotation3::from_axis_angle(
                &imu_calibrate::nalgebra::Unit::new_normalize(Vector3::from(a)),
                tilt_deg.to_radians(),
            );
            r * Vector3::from(*f)
        })
        .collect();
    let (mut t, mut v) = (Vec::new(), Vec::new());
    let mut i = 0i64;
    for (k, d) in dirs.iter().enumerate() {
        let next = dirs[(k + 1) % dirs.len()];
        let n_move = if k + 1 < dirs.len() { 200 } else { 0 };
        for j in 0..500 + n_move {
            let dir = if j < 500 {
                *d
            } else {
                let u = f64::from(j - 500) / 200.0;
                (d * (1.0 - u) + next * u + Vector3::new(0.3, 0.2, 0.1) * (u * (1.0 - u)))
                    .normalize()
            };
            let l = truth.forward(&(dir * G));
            t.push(i * 10_000_000);
            v.push([
                l.x + 0.01 * normal(),
                l.y + 0.01 * normal(),
                l.z + 0.01 * normal(),
            ]);
            i += 1;
        }
    }
    let rec =
        Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default()).unwrap();
    (params.to_vec(), rec)
}

/// SPS on RD and MD of the session; per fit its largest error against the truth in its own
/// stds, and whether it says that it disagrees with MD.
fn sps_rd_md(tilt_deg: f64) -> Vec<(InputKind, f64, bool)> {
    let (truth, rec) = six_faces(tilt_deg);
    let mut s = Settings::new(SensorKind::Accelerometer);
    s.methods = vec![Method::Sps];
    s.inputs = vec![InputKind::Raw, InputKind::Mean];
    s.gravity = Gravity::Given(G);
    let report = calibrate(&rec, &s).unwrap();
    report
        .fits
        .iter()
        .map(|f| {
            let e = f.estimate.as_ref().unwrap();
            let z = e
                .parameters
                .values()
                .iter()
                .zip(e.std.values())
                .zip(&truth)
                .map(|((p, sd), t)| (p - t).abs() / sd)
                .fold(0.0, f64::max);
            let said = e
                .warnings
                .iter()
                .any(|w| w.code == WarningCode::InputsDisagree);
            (f.input, z, said)
        })
        .collect()
}

#[test]
fn rd_far_from_md_is_said_and_only_then() {
    // Faces 2 degrees off level: RD's stds miss its error against the truth by far.
    let off = sps_rd_md(2.0);
    let (_, rd_z, rd_said) = off.iter().find(|f| f.0 == InputKind::Raw).copied().unwrap();
    let (_, md_z, md_said) = off
        .iter()
        .find(|f| f.0 == InputKind::Mean)
        .copied()
        .unwrap();
    assert!(rd_z > 10.0, "RD's error in its stds: {rd_z}");
    assert!(
        rd_said,
        "RD lies {rd_z} of its stds from the truth and says nothing"
    );
    assert!(!md_said);
    // MD's stds, inflated by its sigma0, cover the error.
    assert!(md_z < 4.0, "MD's error in its stds: {md_z}");
    // Level faces: RD is right within its stds, and nothing is said.
    let level = sps_rd_md(0.0);
    for (input, z, said) in level {
        assert!(z < 4.5, "{input}: {z}");
        assert!(!said, "{input}: said on level faces");
    }
}
