//! The gyroscope's unit checked against the turns between still poses.
//!
//! A still gyroscope reads Earth rate plus its bias in rad/s and in deg/s alike: tiny
//! either way, so the magnitudes [`crate::units::check_unit`] looks at cannot tell a rad/s
//! log declared as deg/s (every rate 57.3 times too small) from a slow one. The turns can.
//! Between two still poses the device turned, and the accelerometer saw how far: the
//! gravity direction moved by `theta`. The gyroscope's rates, integrated over the same
//! motion (bias from the pose before removed), must carry the first direction onto the
//! second. With the wrong unit the integrated turn is 57.3 times too small or too large and
//! misses by about `theta`; in the right one it misses by a few degrees (the accelerometer's
//! levelling, the gyroscope's scale error, timing).
//!
//! So the motions whose gravity direction moved by at least [`MIN_TURN_DEG`] are integrated
//! under the declared unit and under the other one (rad/s for deg/s, deg/s for rad/s), and
//! the declared unit is refused only when the data clearly favour the other: its median
//! miss at least [`MISS_DECLARED_DEG`], the other's at most [`MISS_OTHER_DEG`], over at
//! least [`MIN_MOTIONS`] motions. Anything less (saturated turns, a timing offset, logs
//! without turns) leaves the declared unit alone.

use imu_io_oars::{Analysis, Log};
use imu_model::nalgebra::{Matrix3, Vector3};
use imu_model::{InputUnit, SensorKind};

use crate::CalibrateError;

/// Motions whose gravity direction moved less than this (degrees) are not used: the miss
/// of a wrong unit is about the turn itself, and small turns cannot tell the units apart.
pub const MIN_TURN_DEG: f64 = 20.0;
/// The declared unit is refused only when its median miss is at least this (degrees).
pub const MISS_DECLARED_DEG: f64 = 25.0;
/// ... and the other unit's median miss is at most this (degrees).
pub const MISS_OTHER_DEG: f64 = 10.0;
/// ... over at least this many motions.
pub const MIN_MOTIONS: usize = 2;
/// Motions longer than this (seconds) are not used: an integration over minutes drifts.
const MAX_MOTION_S: f64 = 60.0;

/// Median misses of the declared and the other unit, and the motions compared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TurnMisses {
    /// Median miss under the declared unit, degrees.
    pub declared_deg: f64,
    /// Median miss under the other unit, degrees.
    pub other_deg: f64,
    /// The motions compared.
    pub motions: usize,
}

/// The angle between two vectors, degrees.
fn angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.normalize()
        .dot(&b.normalize())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Integrates the gyroscope over each motion between consecutive still poses, with the
/// rates as read (`1.0`) and scaled by `other_factor`; `None` when fewer than
/// [`MIN_MOTIONS`] motions turned far enough.
pub(crate) fn turn_misses(log: &Log, analysis: &Analysis, other_factor: f64) -> Option<TurnMisses> {
    let accel = log.stream_for(SensorKind::Accelerometer)?;
    let gyro = log.stream_for(SensorKind::Gyroscope)?;
    let segs = analysis.segmentation.for_sensor(SensorKind::Gyroscope);
    let mut declared = Vec::new();
    let mut other = Vec::new();
    for w in segs.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let (t0, t1) = (a.end_ns, b.start_ns);
        if t1 <= t0 || (t1 - t0) as f64 * 1e-9 > MAX_MOTION_S {
            continue;
        }
        let crosses_excluded = analysis
            .excluded
            .iter()
            .any(|e| e.start_ns < t1 && e.end_ns > t0 && e.stream.is_none_or(|k| k == gyro.kind));
        if crosses_excluded {
            continue;
        }
        let mean_of = |s: &imu_io_oars::Stream, start: i64, end: i64| {
            let r = s.range(start, end);
            let n = r.len();
            (n > 0).then(|| s.samples[r].iter().sum::<Vector3<f64>>() / n as f64)
        };
        let (Some(before), Some(after)) = (
            mean_of(accel, a.start_ns, a.end_ns),
            mean_of(accel, b.start_ns, b.end_ns),
        ) else {
            continue;
        };
        if angle_deg(&before, &after) < MIN_TURN_DEG {
            continue;
        }
        let Some(bias) = mean_of(gyro, a.start_ns, a.end_ns) else {
            continue;
        };
        // The motion with the last still sample before it and the first after, so that
        // the integration spans it whole.
        let r = gyro.range(t0, t1);
        let lo = r.start.saturating_sub(1);
        let hi = (r.end + 1).min(gyro.len());
        if hi < lo + 3 {
            continue;
        }
        let pair = imu_lsq::RotationPair {
            before: before.normalize(),
            after: after.normalize(),
            timestamps_ns: gyro.timestamps_ns[lo..hi].to_vec(),
            samples: gyro.samples[lo..hi].to_vec(),
        };
        for (k, out) in [(1.0, &mut declared), (other_factor, &mut other)] {
            let d = imu_lsq::integrate(&pair, &(Matrix3::identity() * k), &bias);
            out.push(angle_deg(&(d.inverse() * pair.before), &pair.after));
        }
    }
    let motions = declared.len();
    (motions >= MIN_MOTIONS).then(|| TurnMisses {
        declared_deg: median(declared),
        other_deg: median(other),
        motions,
    })
}

/// Refuses a gyroscope declared in rad/s or deg/s whose turns fit the other unit and not
/// the declared one (see the module's account). `log` holds the readings converted to
/// rad/s; `unit` is the unit they were read in.
pub(crate) fn check_gyro_turns(
    source_name: &str,
    log: &Log,
    analysis: &Analysis,
    unit: InputUnit,
) -> Result<(), CalibrateError> {
    let (other, factor) = match unit {
        InputUnit::RadiansPerSecond => (InputUnit::DegreesPerSecond, 1f64.to_radians()),
        InputUnit::DegreesPerSecond => (InputUnit::RadiansPerSecond, 1f64.to_degrees()),
        _ => return Ok(()),
    };
    let Some(m) = turn_misses(log, analysis, factor) else {
        return Ok(());
    };
    if m.declared_deg >= MISS_DECLARED_DEG && m.other_deg <= MISS_OTHER_DEG {
        return Err(CalibrateError::Unit {
            source_name: source_name.to_string(),
            sensor: SensorKind::Gyroscope,
            detail: format!(
                "the gyroscope was read in {unit}, but its turns between the still poses do not match the accelerometer's: integrated in {unit} they miss the gravity direction of the next pose by {:.1} degrees (median of {} motions), in {other} by {:.1}; the data look like {other}: declare the gyroscope's units as {other}",
                m.declared_deg, m.motions, m.other_deg
            ),
            likely: Some(other),
        });
    }
    Ok(())
}
