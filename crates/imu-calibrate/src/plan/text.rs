//! Plans as text, and targets as users write them: the poses to record next (or the turns
//! to make), each with the worst predicted std of every parameter group once it is
//! recorded; `bias=0.002,scale=5e-4` as per-parameter targets.

use std::str::FromStr;

use imu_model::ErrorModel;

use super::{Hold, Plan, TurnPlan};
use crate::CalibrateError;

/// A target std for each group of parameters (bias, scale, misalignment), in the readings'
/// units; a group without one never stops a plan.
///
/// ```
/// use imu_calibrate::plan::GroupTargets;
/// use imu_calibrate::ErrorModel;
/// let t: GroupTargets = "bias=0.002, scale=5e-4".parse()?;
/// let per = t.per_parameter(ErrorModel::NineParam);
/// assert_eq!(&per[..4], &[0.002, 0.002, 0.002, 5e-4]);
/// assert_eq!(per[8], f64::MAX);
/// assert!("bias=1,bias=2".parse::<GroupTargets>().is_err());
/// # Ok::<(), imu_calibrate::CalibrateError>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct GroupTargets {
    /// The biases'.
    pub bias: Option<f64>,
    /// The scale factors'.
    pub scale: Option<f64>,
    /// The misalignments'.
    pub misalignment: Option<f64>,
}

impl FromStr for GroupTargets {
    type Err = CalibrateError;

    /// `group=value` pairs separated by commas, each group (`bias`, `scale`,
    /// `misalignment`) at most once, each value positive and finite.
    fn from_str(spec: &str) -> Result<Self, Self::Err> {
        let bad = |m: String| CalibrateError::InvalidInput(format!("target std: {m}"));
        let mut t = Self::default();
        for part in spec.split(',') {
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| bad(format!("`{part}` is not group=value")))?;
            let (k, v) = (k.trim(), v.trim());
            let v: f64 = v
                .parse()
                .map_err(|_| bad(format!("`{v}` is not a number")))?;
            if !(v > 0.0 && v.is_finite()) {
                return Err(bad(format!("{k} must be positive and finite, got {v}")));
            }
            let slot = match k {
                "bias" => &mut t.bias,
                "scale" => &mut t.scale,
                "misalignment" => &mut t.misalignment,
                other => {
                    return Err(bad(format!(
                        "unknown group `{other}`; use bias, scale, misalignment"
                    )));
                }
            };
            if slot.replace(v).is_some() {
                return Err(bad(format!("`{k}` given twice; give each group once")));
            }
        }
        Ok(t)
    }
}

impl GroupTargets {
    /// One target per parameter of `model`, in its order (`f64::MAX` for a group without
    /// a target: the planner's criterion needs finite ones).
    pub fn per_parameter(&self, model: ErrorModel) -> Vec<f64> {
        model
            .param_names()
            .iter()
            .map(|n| {
                match &n[..1] {
                    "b" => self.bias,
                    "s" => self.scale,
                    _ => self.misalignment,
                }
                .unwrap_or(f64::MAX)
            })
            .collect()
    }
}

impl Hold {
    /// How the attitude is held, in a word or two (`flat`, `on edge`, `tilted`, `JIG`).
    pub fn word(self) -> &'static str {
        match self {
            Hold::Flat => "flat",
            Hold::OnEdge => "on edge",
            Hold::Tilted => "tilted",
            Hold::OnCorner => "JIG",
        }
    }
}

/// The largest std of the parameters whose names start with `prefix`.
fn worst(names: &[&str], std: &[f64], prefix: char) -> f64 {
    names
        .iter()
        .zip(std)
        .filter(|(n, _)| n.starts_with(prefix))
        .map(|(_, s)| *s)
        .fold(0.0, f64::max)
}

impl Plan {
    /// The worst of `std` in each group (bias, scale, misalignment), in three columns,
    /// `undetermined` where [`Plan::is_determined`] says so.
    pub fn group_worst(&self, std: &[f64]) -> String {
        let f = |v: f64| {
            if !self.is_determined(v) {
                "undetermined".to_string()
            } else {
                format!("{v:.2e}")
            }
        };
        format!(
            "{:>12} {:>12} {:>12}",
            f(worst(&self.names, std, 'b')),
            f(worst(&self.names, std, 's')),
            f(worst(&self.names, std, 'm'))
        )
    }

    /// The poses to record next as a table (numbered from `recorded + 1`): each attitude
    /// in words, its up axis, how it is held and the worst stds once it is recorded.
    pub fn table(&self, recorded: usize) -> String {
        let mut s = format!(
            "  # {:<58} {:>24}  {:<9} {:>12} {:>12} {:>12}\n",
            "attitude", "up axis (x y z)", "hold", "bias", "scale", "misalign."
        );
        for (k, pose) in self.next.iter().enumerate() {
            let u = pose.attitude.up;
            s += &format!(
                "{:>3} {:<58} {:>7.3} {:>7.3} {:>7.3}  {:<9} {}\n",
                recorded + k + 1,
                pose.attitude.words,
                u[0],
                u[1],
                u[2],
                pose.attitude.hold.word(),
                self.group_worst(&pose.std)
            );
        }
        s
    }
}

impl TurnPlan {
    /// A turn's std above this leaves its entry of `M` undetermined.
    const UNDETERMINED: f64 = 0.1;

    /// The turns as a table: each turn and the pose it ends in, in words, with the worst
    /// std of the scales and misalignments once it is made.
    pub fn table(&self) -> String {
        let w = |std: &[f64], prefix: char| {
            let v = worst(&self.names, std, prefix);
            if v > Self::UNDETERMINED {
                "undetermined".to_string()
            } else {
                format!("{v:.2e}")
            }
        };
        let mut s = format!(
            "  # {:<64} {:<58} {:>12} {:>12}\n",
            "turn", "then hold", "scale", "misalign."
        );
        for (k, t) in self.turns.iter().enumerate() {
            s += &format!(
                "{:>3} {:<64} {:<58} {:>12} {:>12}\n",
                k + 1,
                t.words,
                t.then.words,
                w(&t.std, 's'),
                w(&t.std, 'm')
            );
        }
        s
    }

    /// After how many turns every scale and misalignment is determined, if within the plan.
    pub fn determined_after(&self) -> Option<usize> {
        self.turns
            .iter()
            .position(|t| t.std.iter().all(|s| *s <= Self::UNDETERMINED))
            .map(|k| k + 1)
    }
}
