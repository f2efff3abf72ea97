//! Which attitude next: the MP planner of [`imu_lsq::greedy_design`] in a phone's terms.
//!
//! Directions are in the device frame of Android's sensor API (x towards the right edge,
//! y towards the top edge, z out of the screen). A still accelerometer reads the reaction
//! to gravity, so the direction of an attitude is the axis that points up.

use imu_lsq::{DesignCriterion, greedy_design, pose_information};
use imu_model::nalgebra::{DMatrix, Matrix3, Vector3};
use imu_model::{Calibration, ErrorModel};

use crate::CalibrateError;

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

/// What [`plan`] is asked for.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct PlanSettings {
    /// The error model.
    pub model: ErrorModel,
    /// The reference magnitude (local gravity), in the sensor's units.
    pub reference: f64,
    /// Covariance of one pose's mean (the sample noise squared over the samples per pose).
    pub mean_covariance: Matrix3<f64>,
    /// At most this many further poses.
    pub poses: usize,
    /// Target std per parameter (stop when every one is met; the criterion is then the
    /// worst std relative to its target), or `None` (D-optimal, `poses` of them).
    pub targets: Option<Vec<f64>>,
    /// Leave out the attitudes that need a jig.
    pub avoid_hard: bool,
    /// The targets count as met only once the session holds this many poses more than the
    /// model has unknowns (default 3): without redundancy MP has no sigma0, no variance
    /// test and no w-test that could catch a bad pose, and it takes a few to say which.
    pub min_redundancy: usize,
}

impl PlanSettings {
    /// Settings for `model` with sample noise `noise` (std per axis, the sensor's units),
    /// `samples` per pose and reference `reference`: `poses` further poses, D-optimal.
    pub fn new(
        model: ErrorModel,
        reference: f64,
        noise: f64,
        samples: usize,
        poses: usize,
    ) -> Self {
        Self {
            model,
            reference,
            mean_covariance: Matrix3::identity() * (noise * noise / samples.max(1) as f64),
            poses,
            targets: None,
            avoid_hard: false,
            min_redundancy: 3,
        }
    }
}

/// One planned pose.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PlannedPose {
    /// The attitude to record.
    pub attitude: Attitude,
    /// Predicted std of every parameter once it is recorded.
    pub std: Vec<f64>,
}

/// A plan: the predicted std now and the next poses.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Plan {
    /// Parameter names, in the order of the stds.
    pub names: Vec<&'static str>,
    /// Predicted std of every parameter from what is recorded so far (the prior's scale,
    /// about 1, where nothing is determined yet).
    pub std_now: Vec<f64>,
    /// The poses to record next, in order.
    pub next: Vec<PlannedPose>,
    /// Whether the targets (if any) are met at the end of the plan.
    pub targets_met: Option<bool>,
}

/// Plans the next poses after `recorded` (the up directions and mean covariances of the
/// poses recorded so far, at `estimate`; empty for a session from scratch).
///
/// ```
/// use imu_calibrate::plan::{plan, PlanSettings};
/// use imu_calibrate::nalgebra::{Matrix3, Vector3};
/// use imu_calibrate::{Calibration, ErrorModel};
/// let ideal = Calibration { m: Matrix3::identity(), b: Vector3::zeros() };
/// let s = PlanSettings::new(ErrorModel::NineParam, 9.81, 0.01, 500, 12);
/// let p = plan(&ideal, &[], &s).unwrap();
/// assert_eq!(p.next.len(), 12);
/// assert!(p.next[11].std.iter().all(|v| *v < 1e-3));
/// ```
pub fn plan(
    estimate: &Calibration,
    recorded: &[(Vector3<f64>, Matrix3<f64>)],
    s: &PlanSettings,
) -> Result<Plan, CalibrateError> {
    let u = s.model.param_count();
    let mut n = DMatrix::<f64>::zeros(u, u);
    for (dir, cov) in recorded {
        n += pose_information(s.model, estimate, s.reference, dir, cov)?;
    }
    let std_now = imu_lsq::predicted_std(&n, 1.0)?;
    let attitudes = candidate_attitudes(s.avoid_hard);
    let dirs: Vec<Vector3<f64>> = attitudes.iter().map(|a| Vector3::from(a.up)).collect();
    let criterion = match &s.targets {
        Some(t) => DesignCriterion::WorstStd(t.clone()),
        None => DesignCriterion::DOptimal,
    };
    let met = |std: &[f64], poses: usize| {
        poses >= u + s.min_redundancy
            && s.targets
                .as_ref()
                .is_some_and(|t| std.iter().zip(t).all(|(a, b)| a <= b))
    };
    let already = met(&std_now, recorded.len());
    // The stop rule sees the poses one at a time, in order.
    let planned = std::cell::Cell::new(recorded.len());
    let steps = if already {
        Vec::new()
    } else {
        greedy_design(
            s.model,
            estimate,
            s.reference,
            &s.mean_covariance,
            &n,
            &dirs,
            s.poses,
            &criterion,
            |std| {
                planned.set(planned.get() + 1);
                met(std, planned.get())
            },
        )?
    };
    let targets_met = s.targets.as_ref().map(|_| {
        steps
            .last()
            .map_or(already, |last| met(&last.std, recorded.len() + steps.len()))
    });
    Ok(Plan {
        names: s.model.param_names().to_vec(),
        std_now,
        next: steps
            .into_iter()
            .map(|st| PlannedPose {
                attitude: attitudes[st.candidate].clone(),
                std: st.std,
            })
            .collect(),
        targets_met,
    })
}

/// One planned turn for the rotation method.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PlannedTurn {
    /// The axis turned about, device frame (x, y or z).
    pub axis: [f64; 3],
    /// The angle, degrees, right-handed about `axis`.
    pub angle_deg: f64,
    /// The turn in words.
    pub words: String,
    /// The attitude it ends in: the still pose to hold next.
    pub then: Attitude,
    /// Predicted std of every `M` entry (the model's scale and misalignment parameters)
    /// once it is recorded.
    pub std: Vec<f64>,
}

/// A plan of turns: the first attitude and the turns after it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TurnPlan {
    /// Names of the `M` entries, in the order of the stds.
    pub names: Vec<&'static str>,
    /// The attitude to start in.
    pub start: Attitude,
    /// The turns, each from the pose the one before ended in.
    pub turns: Vec<PlannedTurn>,
    /// Whether the targets (if any) are met at the end.
    pub targets_met: Option<bool>,
}

/// Plans up to `count` turns for the gyroscope's rotation method (`--method rotations`),
/// starting flat, screen up: quarter and half turns about the device axes, chosen
/// D-optimally (or by the worst std against `targets`, one per `M` entry) by
/// [`imu_lsq::greedy_turns`] at a nominal gyroscope.
///
/// ```
/// use imu_calibrate::plan::plan_turns;
/// use imu_calibrate::ErrorModel;
/// use imu_lsq::TurnNoise;
/// let noise = TurnNoise::new(0.01, 500, 9.81, 0.003, 100.0);
/// let p = plan_turns(ErrorModel::NineParam, &noise, 8, None).unwrap();
/// assert_eq!(p.turns.len(), 8);
/// assert!(p.turns[0].words.starts_with("turn "));
/// assert!(p.turns[7].std.iter().all(|s| *s < 5e-3));
/// ```
pub fn plan_turns(
    model: ErrorModel,
    noise: &imu_lsq::TurnNoise,
    count: usize,
    targets: Option<&[f64]>,
) -> Result<TurnPlan, CalibrateError> {
    let names: Vec<&'static str> = model.param_names()[3.min(model.param_count())..].to_vec();
    let criterion = match targets {
        Some(t) => DesignCriterion::WorstStd(t.to_vec()),
        None => DesignCriterion::DOptimal,
    };
    // The rotation method needs u/2 + 1 turns (two constraints each), which leaves a
    // redundancy of at least 2 for its sigma0: the targets count from there.
    let fewest = names.len().div_ceil(2) + 1;
    let met = |std: &[f64], turns: usize| {
        turns >= fewest && targets.is_some_and(|t| std.iter().zip(t).all(|(a, b)| a <= b))
    };
    let start = Vector3::z();
    let done = std::cell::Cell::new(0usize);
    let steps = imu_lsq::greedy_turns(
        model,
        &Matrix3::identity(),
        &start,
        count,
        noise,
        &criterion,
        |std| {
            done.set(done.get() + 1);
            met(std, done.get())
        },
    )?;
    let targets_met = targets.map(|_| steps.last().is_some_and(|s| met(&s.std, steps.len())));
    let turns = steps
        .into_iter()
        .map(|s| {
            let a = s.turn.axis;
            let (name, edge) = if a.x.abs() > 0.5 {
                ("x (left-right)", "right edge")
            } else if a.y.abs() > 0.5 {
                ("y (bottom-top)", "top edge")
            } else {
                ("z (through the screen)", "front, out of the screen")
            };
            let deg = s.turn.angle_rad.to_degrees();
            PlannedTurn {
                axis: [a.x, a.y, a.z],
                angle_deg: deg,
                words: format!(
                    "turn {deg:+.0} degrees about {name}, right hand, thumb to the {edge}"
                ),
                then: attitude(&s.turn.up_after()),
                std: s.std,
            }
        })
        .collect();
    Ok(TurnPlan {
        names,
        start: attitude(&start),
        turns,
        targets_met,
    })
}
