//! A simulated phone lying still in a sequence of attitudes, with the motion between them,
//! written as an OARS log with its truth.
//!
//! Physics (static poses, rotations about the device's centre, so no linear acceleration):
//! - level frame ENU (x east, y north, z up); the attitude `R` maps body to level;
//! - specific force in the level frame `f^n = (0, 0, g)` (the reaction to gravity), in the
//!   body `a = R^T f^n`;
//! - Earth rate in the level frame at latitude `phi`: `w_ie^n = w_ie (0, cos phi, sin phi)`;
//!   body rate `w = R^T w_ie^n + w_nb`, with `w_nb` the body's own turning rate;
//! - between poses `R(t) = R_k exp(s(t) theta u)` (`u`, `theta`: axis and angle of
//!   `R_k^T R_{k+1}`, `s` a smooth 0-to-1 ramp), so `w_nb = u theta s'(t)` in the body frame;
//! - sensor outputs `l = M a + B + b_rw(t) + e`, white noise `e`, bias random walk `b_rw`,
//!   optional quantisation to counts; each sensor on its own clock (rate, jitter, offset,
//!   dropped samples).

use imu_io_oars::{Event, EventKind, LocationFix, Log, Stream, StreamKind};
use imu_model::nalgebra::{Rotation3, Vector3};
use imu_model::{Calibration, EARTH_RATE_RADPS, ErrorModel};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

/// One sensor's simulated errors and clock.
#[derive(Clone, Debug, Serialize)]
pub struct SensorSim {
    /// True calibration `l = M a + B`.
    #[serde(skip)]
    pub truth: Calibration,
    /// White noise std per axis, output units.
    pub noise: f64,
    /// Bias random walk, output units per sqrt(s).
    pub bias_walk: f64,
    /// Quantisation step (0: none).
    pub quantum: f64,
    /// Nominal rate, Hz.
    pub rate_hz: f64,
    /// Std of each sample period's jitter, as a fraction of the period.
    pub jitter: f64,
    /// Clock offset, ns.
    pub offset_ns: i64,
    /// Probability that a sample is dropped.
    pub drop_probability: f64,
}

/// A scenario: the attitudes and their timing.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Attitudes (body to level).
    pub attitudes: Vec<Rotation3<f64>>,
    /// Still time per attitude, s.
    pub still_s: f64,
    /// Turning time between attitudes, s.
    pub turn_s: f64,
    /// Still time before the first attitude's recording counts (an initial still period), s.
    pub initial_still_s: f64,
}

/// Where and what else.
#[derive(Clone, Debug, Serialize)]
pub struct Site {
    /// Geodetic latitude, deg.
    pub latitude_deg: f64,
    /// Longitude, deg.
    pub longitude_deg: f64,
    /// Ellipsoidal height, m.
    pub height_m: f64,
}

/// Faults to put into the log.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Faults {
    /// A screen-off stretch `(start s, end s)` with noise bursts and a gap.
    pub screen_off: Option<(f64, f64)>,
    /// Mark it in `events`.
    pub mark_screen_off: bool,
    /// NaN rows in the accelerometer.
    pub nan_rows: usize,
    /// Duplicated timestamps in the accelerometer.
    pub duplicate_rows: usize,
}

/// The attitude that puts body axis `axis` (0, 1, 2) up (`sign` +1) or down (-1), with the
/// other axes as in table 2 of method.md (up to yaw, which no magnitude sees).
pub fn face_attitude(axis: usize, sign: f64) -> Rotation3<f64> {
    let up = Vector3::z();
    let mut b = Vector3::zeros();
    b[axis] = sign;
    // The rotation taking body vector b to the level frame's up.
    Rotation3::rotation_between(&b, &up)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

/// The 26 cube attitudes: the body direction that points up is a face, edge or corner.
pub fn cube_attitudes() -> Vec<Rotation3<f64>> {
    let mut v = Vec::new();
    for x in -1i32..=1 {
        for y in -1i32..=1 {
            for z in -1i32..=1 {
                if (x, y, z) == (0, 0, 0) {
                    continue;
                }
                let b = Vector3::new(x as f64, y as f64, z as f64).normalize();
                let r = Rotation3::rotation_between(&b, &Vector3::z()).unwrap_or_else(|| {
                    Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
                });
                v.push(r);
            }
        }
    }
    v
}

/// Tilts an attitude by a random small rotation of `std_deg` per axis (levelling error).
pub fn perturb(r: &Rotation3<f64>, std_deg: f64, rng: &mut ChaCha12Rng) -> Rotation3<f64> {
    if std_deg <= 0.0 {
        return *r;
    }
    let n = Normal::new(0.0, std_deg.to_radians()).unwrap_or_else(|_| unreachable!());
    let e = Rotation3::from_euler_angles(n.sample(rng), n.sample(rng), n.sample(rng));
    e * r
}

fn ramp(u: f64) -> (f64, f64) {
    // s(u) = (1 - cos(pi u)) / 2 and ds/du.
    let u = u.clamp(0.0, 1.0);
    (
        0.5 - 0.5 * (std::f64::consts::PI * u).cos(),
        0.5 * std::f64::consts::PI * (std::f64::consts::PI * u).sin(),
    )
}

/// Attitude and body turning rate at time `t` (s from the start).
pub fn attitude_at(sc: &Scenario, t: f64) -> (Rotation3<f64>, Vector3<f64>) {
    let period = sc.still_s + sc.turn_s;
    let t = (t - sc.initial_still_s).max(0.0);
    let k = ((t / period) as usize).min(sc.attitudes.len() - 1);
    let local = t - k as f64 * period;
    let rk = sc.attitudes[k];
    if local < sc.still_s || k + 1 >= sc.attitudes.len() {
        return (rk, Vector3::zeros());
    }
    let rel = rk.inverse() * sc.attitudes[k + 1];
    let (axis, angle) = rel.axis_angle().unwrap_or((Vector3::x_axis(), 0.0));
    let (s, ds) = ramp((local - sc.still_s) / sc.turn_s);
    let r = rk * Rotation3::from_axis_angle(&axis, s * angle);
    (r, axis.into_inner() * angle * ds / sc.turn_s)
}

/// True specific force and body rate at `t`.
pub fn truth_at(sc: &Scenario, site: &Site, g: f64, t: f64) -> (Vector3<f64>, Vector3<f64>) {
    let (r, w_nb) = attitude_at(sc, t);
    let phi = site.latitude_deg.to_radians();
    let w_ie = Vector3::new(0.0, phi.cos(), phi.sin()) * EARTH_RATE_RADPS;
    let rt = r.inverse();
    (rt * Vector3::new(0.0, 0.0, g), rt * w_ie + w_nb)
}

/// Total duration, s.
pub fn duration(sc: &Scenario) -> f64 {
    sc.initial_still_s + sc.attitudes.len() as f64 * (sc.still_s + sc.turn_s) - sc.turn_s
}

fn simulate(
    sim: &SensorSim,
    duration_s: f64,
    rng: &mut ChaCha12Rng,
    f: impl Fn(f64) -> Vector3<f64>,
) -> (Vec<i64>, Vec<Vector3<f64>>) {
    let period = 1.0 / sim.rate_hz;
    let white = Normal::new(0.0, sim.noise.max(1e-300)).unwrap_or_else(|_| unreachable!());
    let jit =
        Normal::new(0.0, (sim.jitter * period).max(1e-300)).unwrap_or_else(|_| unreachable!());
    let walk = Normal::new(0.0, (sim.bias_walk * period.sqrt()).max(1e-300))
        .unwrap_or_else(|_| unreachable!());
    let mut t = 0.0;
    let mut drift = Vector3::zeros();
    let (mut ts, mut v) = (Vec::new(), Vec::new());
    while t < duration_s {
        let a = f(t);
        drift += Vector3::new(walk.sample(rng), walk.sample(rng), walk.sample(rng));
        let mut l = sim.truth.forward(&a)
            + drift
            + Vector3::new(white.sample(rng), white.sample(rng), white.sample(rng));
        if sim.quantum > 0.0 {
            l = l.map(|x| (x / sim.quantum).round() * sim.quantum);
        }
        if rng.random::<f64>() >= sim.drop_probability {
            ts.push(sim.offset_ns + (t * 1e9).round() as i64);
            v.push(l);
        }
        t += period
            + if sim.jitter > 0.0 {
                jit.sample(rng)
            } else {
                0.0
            }
            .clamp(-0.5 * period, 0.5 * period);
    }
    (ts, v)
}

/// Simulates a log.
pub fn simulate_log(
    sc: &Scenario,
    site: &Site,
    accel: &SensorSim,
    gyro: &SensorSim,
    faults: &Faults,
    seed: u64,
) -> anyhow::Result<Log> {
    let g = imu_model::normal_gravity_mps2(site.latitude_deg, site.height_m)?;
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let dur = duration(sc);
    let (mut ta, mut va) = simulate(accel, dur, &mut rng, |t| truth_at(sc, site, g, t).0);
    let (tg, vg) = simulate(gyro, dur, &mut rng, |t| truth_at(sc, site, g, t).1);
    let mut log = Log::default();
    if let Some((a, b)) = faults.screen_off {
        let (a_ns, b_ns) = ((a * 1e9) as i64, (b * 1e9) as i64);
        let burst = Normal::new(0.0, 2.0).unwrap_or_else(|_| unreachable!());
        let mid = (a_ns + b_ns) / 2;
        let mut keep_t = Vec::with_capacity(ta.len());
        let mut keep_v = Vec::with_capacity(va.len());
        for (t, v) in ta.iter().zip(&va) {
            // A gap of 0.5 s in the middle of the stretch, bursts of heavy noise around it.
            if (mid..mid + 500_000_000).contains(t) {
                continue;
            }
            let mut v = *v;
            if (a_ns..b_ns).contains(t) {
                v += Vector3::new(
                    burst.sample(&mut rng),
                    burst.sample(&mut rng),
                    burst.sample(&mut rng),
                );
            }
            keep_t.push(*t);
            keep_v.push(v);
        }
        ta = keep_t;
        va = keep_v;
        if faults.mark_screen_off {
            log.events.push(Event {
                timestamp_ns: a_ns,
                kind: EventKind::ScreenOff,
            });
            log.events.push(Event {
                timestamp_ns: b_ns,
                kind: EventKind::ScreenOn,
            });
        }
    }
    for k in 0..faults.nan_rows.min(va.len()) {
        let i = (k + 1) * va.len() / (faults.nan_rows + 1);
        va[i].y = f64::NAN;
    }
    for k in 0..faults.duplicate_rows.min(ta.len().saturating_sub(2)) {
        let i = (k + 1) * ta.len() / (faults.duplicate_rows + 1);
        ta.insert(i + 1, ta[i]);
        va.insert(i + 1, va[i]);
    }
    log.streams.insert(
        StreamKind::Accelerometer,
        Stream::new(StreamKind::Accelerometer, ta, va),
    );
    log.streams.insert(
        StreamKind::Gyroscope,
        Stream::new(StreamKind::Gyroscope, tg, vg),
    );
    let fix = Normal::new(0.0, 3.0).unwrap_or_else(|_| unreachable!());
    let mut t = 0.5;
    while t < dur {
        log.location.push(LocationFix {
            timestamp_ns: (t * 1e9) as i64,
            latitude_deg: site.latitude_deg + fix.sample(&mut rng) / 111_320.0,
            longitude_deg: site.longitude_deg + fix.sample(&mut rng) / 90_000.0,
            altitude_m: Some(site.height_m + 2.0 * fix.sample(&mut rng)),
            horizontal_accuracy_m: Some(3.0),
        });
        t += 1.0;
    }
    log.meta.insert("schema_version".into(), "1".into());
    log.meta
        .insert("time_base".into(), "elapsed_realtime_ns".into());
    log.meta
        .insert("app".into(), "imu-calib xtask synth".into());
    log.meta.insert("seed".into(), seed.to_string());
    Ok(log)
}

/// A phone-sized accelerometer truth (biases ~0.07 m/s^2, scale 0.98-0.99, misalignment to
/// 0.024 rad: the order of the study's table 4).
pub fn phone_accel() -> SensorSim {
    SensorSim {
        truth: Calibration::from_params(
            ErrorModel::NineParam,
            &[
                0.0695, 0.0338, 0.0078, 0.9816, 0.9793, 0.9917, 0.0114, 0.0150, -0.0239,
            ],
        )
        .unwrap_or_else(|_| unreachable!()),
        noise: 0.012,
        bias_walk: 0.0,
        quantum: 0.0,
        rate_hz: 100.0,
        jitter: 0.02,
        offset_ns: 0,
        drop_probability: 0.001,
    }
}

/// A phone-sized gyroscope truth (the study's table 5 biases).
pub fn phone_gyro() -> SensorSim {
    SensorSim {
        truth: Calibration::from_params(ErrorModel::BiasOnly, &[1.066e-4, -1.33e-4, 5.49e-5])
            .unwrap_or_else(|_| unreachable!()),
        noise: 4e-4,
        bias_walk: 0.0,
        quantum: 0.0,
        rate_hz: 104.0,
        jitter: 0.02,
        offset_ns: 3_100_000,
        drop_probability: 0.001,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn site() -> Site {
        Site {
            latitude_deg: 35.7,
            longitude_deg: 51.4,
            height_m: 1190.0,
        }
    }

    #[test]
    fn faces_put_the_named_axis_up() {
        for axis in 0..3 {
            for sign in [1.0, -1.0] {
                let sc = Scenario {
                    attitudes: vec![face_attitude(axis, sign)],
                    still_s: 1.0,
                    turn_s: 1.0,
                    initial_still_s: 0.0,
                };
                let (a, w) = truth_at(&sc, &site(), 9.8, 0.5);
                let mut e = Vector3::zeros();
                e[axis] = sign * 9.8;
                assert!((a - e).norm() < 1e-12, "{a} vs {e}");
                // Still: the gyroscope sees Earth rate only.
                assert!((w.norm() - EARTH_RATE_RADPS).abs() < 1e-18);
            }
        }
    }

    #[test]
    fn earth_rate_has_the_latitude_split() {
        // Z up: vertical component w_ie sin(phi).
        let sc = Scenario {
            attitudes: vec![face_attitude(2, 1.0)],
            still_s: 1.0,
            turn_s: 1.0,
            initial_still_s: 0.0,
        };
        let (_, w) = truth_at(&sc, &site(), 9.8, 0.1);
        assert!((w.z - EARTH_RATE_RADPS * 35.7f64.to_radians().sin()).abs() < 1e-18);
    }

    #[test]
    fn integrated_body_rate_carries_one_attitude_to_the_next() {
        let att = cube_attitudes();
        let sc = Scenario {
            attitudes: vec![att[0], att[13], att[25]],
            still_s: 1.0,
            turn_s: 2.0,
            initial_still_s: 0.0,
        };
        // Integrate w_nb (RK4-free: small steps of exact rotation vectors) over the first turn.
        let mut r = sc.attitudes[0];
        let dt = 1e-4;
        let mut t = 1.0;
        while t < 3.0 - 1e-12 {
            let (_, w) = attitude_at(&sc, t + dt / 2.0);
            if let Some(axis) = imu_model::nalgebra::Unit::try_new(w, 1e-15) {
                r *= Rotation3::from_axis_angle(&axis, w.norm() * dt);
            }
            t += dt;
        }
        let err = (r.inverse() * sc.attitudes[1]).angle();
        assert!(err < 1e-6, "{err}");
        let (a, _) = truth_at(&sc, &site(), 9.8, 3.5);
        assert!((a.norm() - 9.8).abs() < 1e-12);
    }
}
