//! The gyroscope's unit checked against the turns between poses: a synthetic recording in
//! closed form (gravity carried by known turns about the body axes, the gyroscope reading
//! their exact rates) is accepted in its own unit and refused, naming that unit, when
//! declared in the other.

use imu_calibrate::nalgebra::{Rotation3, Unit, Vector3};
use imu_calibrate::units::DeclaredUnits;
use imu_calibrate::{CalibrateError, InputUnit, Recording, SensorKind};

const G: f64 = 9.80665;
const RATE_HZ: f64 = 100.0;

/// A small deterministic noise in [-1, 1].
fn noise(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

type Samples = (Vec<i64>, Vec<[f64; 3]>);

/// Both streams, sampled together at [`RATE_HZ`].
struct Builder {
    t_s: f64,
    state: u64,
    gyro_factor: f64,
    accel: Samples,
    gyro: Samples,
}

impl Builder {
    /// One sample of gravity `up` (body frame) and turn rate `w` (rad/s).
    fn push(&mut self, up: &Vector3<f64>, w: &Vector3<f64>) {
        let ns = (self.t_s * 1e9).round() as i64;
        let f = up * G;
        let k = self.gyro_factor;
        let s = &mut self.state;
        self.accel.0.push(ns);
        self.accel.1.push([
            f.x + 0.01 * noise(s),
            f.y + 0.01 * noise(s),
            f.z + 0.01 * noise(s),
        ]);
        self.gyro.0.push(ns);
        self.gyro.1.push([
            (w.x + 1e-3 * noise(s)) * k,
            (w.y + 1e-3 * noise(s)) * k,
            (w.z + 1e-3 * noise(s)) * k,
        ]);
        self.t_s += 1.0 / RATE_HZ;
    }

    fn still(&mut self, up: &Vector3<f64>) {
        for _ in 0..(4.0 * RATE_HZ) as usize {
            self.push(up, &Vector3::zeros());
        }
    }
}

/// Still 4 s, then a turn of `angle_deg` about each body axis of `turns` in 1.5 s, still
/// again, and so on; the accelerometer reads gravity in the body frame (m/s^2), the
/// gyroscope the turn rate, multiplied by `gyro_factor` (1 for rad/s, 57.3 for deg/s).
fn turning_recording(turns: &[(Vector3<f64>, f64)], gyro_factor: f64) -> (Samples, Samples) {
    let mut b = Builder {
        t_s: 0.0,
        state: 7,
        gyro_factor,
        accel: Samples::default(),
        gyro: Samples::default(),
    };
    let mut up = Vector3::new(0.0, 0.0, 1.0);
    b.still(&up);
    for (axis, angle_deg) in turns {
        let axis = Unit::new_normalize(*axis);
        let steps = (1.5 * RATE_HZ) as usize;
        let duration_s = steps as f64 / RATE_HZ;
        let w = axis.into_inner() * angle_deg.to_radians() / duration_s;
        for k in 0..steps {
            // Gravity in the body frame after turning by w t: u = exp(-[w t]x) u0.
            let angle = angle_deg.to_radians() * k as f64 / steps as f64;
            b.push(&(Rotation3::from_axis_angle(&axis, -angle) * up), &w);
        }
        up = Rotation3::from_axis_angle(&axis, -angle_deg.to_radians()) * up;
        b.still(&up);
    }
    (b.accel, b.gyro)
}

fn turns() -> Vec<(Vector3<f64>, f64)> {
    vec![
        (Vector3::x(), 90.0),
        (Vector3::y(), 90.0),
        (Vector3::x(), -60.0),
        (Vector3::z(), 45.0),
        (Vector3::y(), -120.0),
        (Vector3::x(), 75.0),
    ]
}

fn read(factor: f64, declared: InputUnit) -> Result<Recording, CalibrateError> {
    let ((ta, a), (tg, g)) = turning_recording(&turns(), factor);
    Recording::from_imu(
        (&ta, &a),
        (&tg, &g),
        DeclaredUnits::si().with(SensorKind::Gyroscope, declared),
    )
}

fn refused_for(r: Result<Recording, CalibrateError>) -> Option<InputUnit> {
    match r {
        Err(CalibrateError::Unit {
            sensor: SensorKind::Gyroscope,
            likely,
            ..
        }) => likely,
        Err(e) => panic!("refused for another reason: {e}"),
        Ok(_) => None,
    }
}

#[test]
fn turns_in_rad_per_s_are_accepted_as_rad_per_s_and_refused_as_deg_per_s() {
    let rec = read(1.0, InputUnit::RadiansPerSecond).expect("rad/s read as rad/s");
    assert!(rec.segments(SensorKind::Gyroscope).len() >= 6);
    let e = read(1.0, InputUnit::DegreesPerSecond).unwrap_err();
    assert!(
        e.to_string()
            .contains("declare the gyroscope's units as rad/s"),
        "{e}"
    );
    assert_eq!(refused_for(Err(e)), Some(InputUnit::RadiansPerSecond));
}

#[test]
fn turns_in_deg_per_s_are_accepted_as_deg_per_s_and_refused_as_rad_per_s() {
    let rec = read(1f64.to_degrees(), InputUnit::DegreesPerSecond).expect("deg/s read as deg/s");
    assert!(rec.segments(SensorKind::Gyroscope).len() >= 6);
    assert_eq!(
        refused_for(read(1f64.to_degrees(), InputUnit::RadiansPerSecond)),
        Some(InputUnit::DegreesPerSecond)
    );
}

/// Slow turns in deg/s (30 degrees in 1.5 s: 20 deg/s) stay below every magnitude bound of
/// rad/s (40 rad/s at the fastest), so declared as rad/s only the turns tell the units
/// apart.
#[test]
fn slow_turns_in_deg_per_s_declared_as_rad_per_s_are_refused() {
    let slow: Vec<(Vector3<f64>, f64)> = vec![
        (Vector3::x(), 30.0),
        (Vector3::y(), 30.0),
        (Vector3::x(), -30.0),
    ];
    let ((ta, a), (tg, g)) = turning_recording(&slow, 1f64.to_degrees());
    let read = |unit| {
        Recording::from_imu(
            (&ta, &a),
            (&tg, &g),
            DeclaredUnits::si().with(SensorKind::Gyroscope, unit),
        )
    };
    assert!(read(InputUnit::DegreesPerSecond).is_ok());
    assert_eq!(
        refused_for(read(InputUnit::RadiansPerSecond)),
        Some(InputUnit::DegreesPerSecond)
    );
}
