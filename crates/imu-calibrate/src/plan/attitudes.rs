//! The attitudes a planner can ask for, in a phone's words: which axis is up, how hard it
//! is to hold.

use imu_model::nalgebra::Vector3;

/// How hard an attitude is to hold without a jig.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Hold {
    /// Lying on its back or its screen.
    Flat,
    /// Standing on one edge, leaning against a wall or a book.
    OnEdge,
    /// Lying on its back or its screen on a slope (a wedge, or a book under one side), the
    /// named edge or corner highest.
    Tilted,
    /// Standing on a corner, the screen vertical: needs a jig.
    OnCorner,
}

impl Hold {
    /// Whether the attitude needs a jig ([`Hold::OnCorner`]).
    pub fn is_hard(self) -> bool {
        self == Hold::OnCorner
    }
}

/// A candidate attitude: the up axis in the device frame, in words, and how it is held.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Attitude {
    /// Unit vector of the axis that points up (the accelerometer's reading direction).
    pub up: [f64; 3],
    /// The attitude as a person with the phone in hand would do it.
    pub words: String,
    /// How hard it is to hold.
    pub hold: Hold,
}

/// The 26 attitudes of a cube's faces, edges and corners (without the 4 that stand the
/// phone on a corner when `avoid_hard`). The other corners of the cube are the phone lying
/// on a 55-degree slope with one of its corners highest.
///
/// ```
/// use imu_calibrate::plan::candidate_attitudes;
/// let all = candidate_attitudes(false);
/// assert_eq!(all.len(), 26);
/// assert_eq!(candidate_attitudes(true).len(), 22);
/// assert!(all.iter().any(|a| a.words == "flat, screen up"));
/// ```
pub fn candidate_attitudes(avoid_hard: bool) -> Vec<Attitude> {
    let mut out = Vec::new();
    for z in [1i32, -1, 0] {
        for y in [1i32, 0, -1] {
            for x in [0i32, 1, -1] {
                if (x, y, z) == (0, 0, 0) {
                    continue;
                }
                let a = attitude(&Vector3::new(x as f64, y as f64, z as f64));
                if !(avoid_hard && a.hold.is_hard()) {
                    out.push(a);
                }
            }
        }
    }
    out
}

/// The attitude whose up axis is `up` (device frame, any length).
///
/// ```
/// use imu_calibrate::plan::{attitude, Hold};
/// use imu_calibrate::nalgebra::Vector3;
/// let a = attitude(&Vector3::new(0.0, 1.0, 1.0));
/// assert_eq!(a.words, "screen up, top edge raised 45 degrees");
/// assert_eq!(a.hold, Hold::Tilted);
/// assert_eq!(attitude(&Vector3::new(0.0, 1.0, 0.0)).words, "standing on its bottom edge, top edge up");
/// assert_eq!(attitude(&Vector3::new(1.0, 1.0, -1.0)).hold, Hold::Tilted);
/// assert_eq!(attitude(&Vector3::new(1.0, 1.0, 0.0)).hold, Hold::OnCorner);
/// ```
pub fn attitude(up: &Vector3<f64>) -> Attitude {
    let u = up.normalize();
    let tilt = u.z.abs().clamp(0.0, 1.0).acos().to_degrees();
    let horizontal = (u.x * u.x + u.y * u.y).sqrt();
    // Which edge or corner of the phone is highest: 0 top, 90 right, 180 bottom, -90 left.
    let azimuth = u.x.atan2(u.y).to_degrees();
    let sector = (((azimuth + 360.0 + 22.5) % 360.0) / 45.0) as usize % 8;
    let names = [
        "top edge",
        "top-right corner",
        "right edge",
        "bottom-right corner",
        "bottom edge",
        "bottom-left corner",
        "left edge",
        "top-left corner",
    ];
    let high = names[sector];
    let low = names[(sector + 4) % 8];
    let on_edge = sector.is_multiple_of(2);
    let (words, hold) = if horizontal < 0.17 {
        let side = if u.z > 0.0 { "up" } else { "down" };
        (format!("flat, screen {side}"), Hold::Flat)
    } else if u.z.abs() < 0.17 {
        let hold = if on_edge {
            Hold::OnEdge
        } else {
            Hold::OnCorner
        };
        (format!("standing on its {low}, {high} up"), hold)
    } else {
        let side = if u.z > 0.0 { "up" } else { "down" };
        (
            format!("screen {side}, {high} raised {tilt:.0} degrees"),
            Hold::Tilted,
        )
    };
    Attitude {
        up: [u.x, u.y, u.z],
        words,
        hold,
    }
}
