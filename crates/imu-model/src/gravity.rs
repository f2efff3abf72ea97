//! Reference magnitudes: WGS84 normal gravity and Earth's rotation rate (method.md 5.4).

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::ModelError;

/// Earth's rotation rate, rad/s (WGS84 `omega_ie`).
pub const EARTH_RATE_RADPS: f64 = 7.292115e-5;

/// Standard gravity, m/s^2: only a fallback when the site is unknown.
pub const STANDARD_GRAVITY_MPS2: f64 = 9.80665;

/// The WGS84 constants of Somigliana's formula, as method.md section 5.4 gives them.
pub mod wgs84 {
    /// Normal gravity at the equator, m/s^2.
    pub const GAMMA_EQUATOR_MPS2: f64 = 9.780_325_335_9;
    /// Somigliana's constant `k`.
    pub const K: f64 = 0.001_931_852_652_41;
    /// First eccentricity squared.
    pub const E2: f64 = 0.006_694_379_990_13;
    /// Semi-major axis, m.
    pub const A_M: f64 = 6_378_137.0;
    /// Flattening.
    pub const F: f64 = 1.0 / 298.257_223_563;
    /// `m = omega^2 a^2 b / GM`.
    pub const M: f64 = 0.003_449_786_506_84;
}

/// WGS84 normal gravity at geodetic latitude `latitude_deg` and ellipsoidal height
/// `height_m`, m/s^2:
///
/// ```text
/// g0(phi)   = ge (1 + k sin^2 phi) / sqrt(1 - e^2 sin^2 phi)
/// g(phi, h) = g0(phi) [1 - 2/a (1 + f + m - 2 f sin^2 phi) h + 3 h^2 / a^2]
/// ```
///
/// ```
/// use imu_model::normal_gravity_mps2;
/// assert!((normal_gravity_mps2(0.0, 0.0).unwrap() - 9.7803253359).abs() < 1e-10);
/// assert!((normal_gravity_mps2(90.0, 0.0).unwrap() - 9.8321849378).abs() < 1e-9);
/// assert!((normal_gravity_mps2(35.7, 1190.0).unwrap() - 9.7943).abs() < 1e-4);
/// assert!(normal_gravity_mps2(91.0, 0.0).is_err());
/// ```
pub fn normal_gravity_mps2(latitude_deg: f64, height_m: f64) -> Result<f64, ModelError> {
    if !(latitude_deg.is_finite() && height_m.is_finite() && latitude_deg.abs() <= 90.0) {
        return Err(ModelError::InvalidPosition {
            latitude_deg,
            height_m,
        });
    }
    use wgs84::*;
    let s2 = latitude_deg.to_radians().sin().powi(2);
    let g0 = GAMMA_EQUATOR_MPS2 * (1.0 + K * s2) / (1.0 - E2 * s2).sqrt();
    let h = height_m;
    Ok(g0 * (1.0 - 2.0 / A_M * (1.0 + F + M - 2.0 * F * s2) * h + 3.0 * h * h / (A_M * A_M)))
}

/// Where a reference magnitude (gravity or Earth rate) came from.
///
/// ```
/// use imu_model::ReferenceSource;
/// let s = ReferenceSource::Location { fixes: 612, latitude_deg: 35.7025, height_m: 1190.0 };
/// assert_eq!(s.to_string(), "location: 612 fixes, lat 35.7025, h 1190 m");
/// let one = ReferenceSource::Location { fixes: 1, latitude_deg: 35.7025, height_m: 1190.0 };
/// assert_eq!(one.to_string(), "location: 1 fix, lat 35.7025, h 1190 m");
/// assert!(ReferenceSource::StandardGravity.is_fallback());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
#[non_exhaustive]
pub enum ReferenceSource {
    /// WGS84 normal gravity at a position taken from location fixes.
    Location {
        /// Number of fixes behind the position.
        fixes: usize,
        /// Central geodetic latitude, degrees.
        latitude_deg: f64,
        /// Central ellipsoidal height, m.
        height_m: f64,
    },
    /// WGS84 normal gravity at a position the user gave.
    Position {
        /// Geodetic latitude, degrees.
        latitude_deg: f64,
        /// Ellipsoidal height, m.
        height_m: f64,
    },
    /// A value the user gave.
    Given,
    /// Standard gravity, because nothing better was known.
    StandardGravity,
    /// Earth's rotation rate.
    EarthRate,
    /// No magnitude: the gravity directions of a calibrated accelerometer (the gyroscope's
    /// rotations between still poses).
    AccelerometerDirections,
    /// No magnitude: whole turns of known angle (2 pi) about each axis.
    KnownTurns,
}

impl ReferenceSource {
    /// True when the magnitude is a fallback the user should be warned about.
    pub fn is_fallback(&self) -> bool {
        matches!(self, Self::StandardGravity)
    }
}

impl fmt::Display for ReferenceSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Location {
                fixes,
                latitude_deg,
                height_m,
            } => {
                let plural = if *fixes == 1 { "" } else { "es" };
                write!(
                    f,
                    "location: {fixes} fix{plural}, lat {latitude_deg:.4}, h {height_m:.0} m"
                )
            }
            Self::Position {
                latitude_deg,
                height_m,
            } => {
                write!(f, "position: lat {latitude_deg:.4}, h {height_m:.0} m")
            }
            Self::Given => f.write_str("given"),
            Self::StandardGravity => {
                f.write_str("standard gravity 9.80665 (fallback: site unknown)")
            }
            Self::EarthRate => f.write_str("Earth rotation rate 7.292115e-5 rad/s"),
            Self::AccelerometerDirections => {
                f.write_str("gravity directions of the calibrated accelerometer")
            }
            Self::KnownTurns => f.write_str("whole turns of known angle (2 pi) about each axis"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equator_and_pole_closed_form() {
        assert!((normal_gravity_mps2(0.0, 0.0).unwrap() - 9.780_325_335_9).abs() < 1e-10);
        assert!((normal_gravity_mps2(90.0, 0.0).unwrap() - 9.832_184_937_8).abs() < 1e-10);
        assert!((normal_gravity_mps2(-90.0, 0.0).unwrap() - 9.832_184_937_8).abs() < 1e-10);
    }

    #[test]
    fn agrees_with_geopotential_crate() {
        use geopotential::normal::WGS84;
        for lat in [-75.0, -33.3, 0.0, 12.5, 35.7, 51.5, 66.0, 89.0] {
            for h in [-400.0, 0.0, 1190.0, 4800.0, 12_000.0] {
                let ours = normal_gravity_mps2(lat, h).unwrap();
                let theirs = WGS84.gamma_at(f64::to_radians(lat), h);
                // geopotential derives ge, k, e2 and m from WGS84's four defining constants;
                // the printed constants of method.md agree with them to about 1e-9 m/s^2.
                assert!(
                    (ours - theirs).abs() < 1e-8,
                    "lat {lat} h {h}: {ours} vs {theirs}"
                );
            }
        }
    }

    #[test]
    fn bad_positions_are_errors() {
        assert!(normal_gravity_mps2(f64::NAN, 0.0).is_err());
        assert!(normal_gravity_mps2(0.0, f64::INFINITY).is_err());
        assert!(normal_gravity_mps2(-90.5, 0.0).is_err());
    }
}
