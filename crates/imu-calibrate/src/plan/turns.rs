//! The turns between still poses that the rotation method needs, planned from scratch.

use imu_lsq::DesignCriterion;
use imu_model::ErrorModel;
use imu_model::nalgebra::{Matrix3, Vector3};

use super::{Attitude, attitude};
use crate::CalibrateError;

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
