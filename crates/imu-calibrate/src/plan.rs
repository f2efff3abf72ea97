//! Which attitude next: the MP planner of [`imu_lsq::greedy_design`] in a phone's terms.
//!
//! Directions are in the device frame of Android's sensor API (x towards the right edge,
//! y towards the top edge, z out of the screen). A still accelerometer reads the reaction
//! to gravity, so the direction of an attitude is the axis that points up.

use imu_lsq::{DesignCriterion, greedy_design, pose_information};
use imu_model::nalgebra::{DMatrix, Matrix3, Vector3};
use imu_model::{Calibration, ErrorModel, SensorKind};

use crate::{CalibrateError, Recording, Warning, WarningCode};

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
    /// Predicted std of every parameter from what is recorded so far, in the readings'
    /// units (the prior's, about [`Plan::readings_per_si`], where nothing is determined
    /// yet).
    pub std_now: Vec<f64>,
    /// The poses to record next, in order.
    pub next: Vec<PlannedPose>,
    /// Whether the targets (if any) are met at the end of the plan.
    pub targets_met: Option<bool>,
    /// The readings' units per SI unit, the scale the plan was made at: |det M|^(1/3) of the
    /// fit so far (about 1 for readings in m/s^2, the sensor's counts per m/s^2 for raw
    /// counts), before a fit the radius of the sphere the pose means lie on over gravity,
    /// and 1 for a plan from scratch. The stds are in the readings' units: for counts, a bias's in counts, a
    /// scale's or misalignment's in counts per m/s^2.
    pub readings_per_si: f64,
}

impl Plan {
    /// Whether a predicted std says its parameter is determined: below a tenth of the
    /// prior's (0.1 m/s^2 for a bias, 10 % for a scale or misalignment, in SI units).
    ///
    /// ```
    /// use imu_calibrate::plan::{plan, PlanSettings};
    /// use imu_calibrate::nalgebra::{Matrix3, Vector3};
    /// use imu_calibrate::{Calibration, ErrorModel};
    /// let ideal = Calibration { m: Matrix3::identity(), b: Vector3::zeros() };
    /// let p = plan(&ideal, &[], &PlanSettings::new(ErrorModel::NineParam, 9.81, 0.01, 500, 12)).unwrap();
    /// assert!(p.std_now.iter().all(|s| !p.is_determined(*s))); // nothing recorded
    /// assert!(p.next[11].std.iter().all(|s| p.is_determined(*s)));
    /// ```
    pub fn is_determined(&self, std: f64) -> bool {
        std <= UNDETERMINED_FRACTION * self.readings_per_si
    }
}

/// A predicted std above this fraction of the prior's (1 in SI units) leaves its parameter
/// undetermined.
const UNDETERMINED_FRACTION: f64 = 0.1;

/// A pose recorded so far, as the planner sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct RecordedPose {
    /// Its "up": the mean reading, corrected by the estimate so far.
    pub up: Vector3<f64>,
    /// The covariance of its mean, in the readings' units.
    pub mean_covariance: Matrix3<f64>,
}

impl RecordedPose {
    /// A recorded pose.
    pub fn new(up: Vector3<f64>, mean_covariance: Matrix3<f64>) -> Self {
        Self {
            up,
            mean_covariance,
        }
    }
}

/// What a plan is asked for besides the recording: the model, what is known of the site
/// and the sensor, and how many poses or which targets.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct PlanRequest {
    /// The error model.
    pub model: ErrorModel,
    /// Local gravity, m/s^2 (`None`: the recording's location fixes, else standard).
    pub gravity_mps2: Option<f64>,
    /// The std of one sample per axis (`None`: the recorded poses' own scatter, else
    /// 0.01 m/s^2).
    pub sample_noise: Option<f64>,
    /// Samples per planned pose.
    pub samples_per_pose: usize,
    /// At most this many further poses.
    pub poses: usize,
    /// Leave out the attitudes that need a jig.
    pub avoid_hard: bool,
    /// Target std per parameter, in the model's order (`None`: D-optimal).
    pub targets: Option<Vec<f64>>,
}

impl PlanRequest {
    /// 12 poses of 500 samples (5 s at 100 Hz), D-optimal, gravity and noise from the
    /// recording.
    pub fn new(model: ErrorModel) -> Self {
        Self {
            model,
            gravity_mps2: None,
            sample_noise: None,
            samples_per_pose: 500,
            poses: 12,
            avoid_hard: false,
            targets: None,
        }
    }
}

/// A plan after the poses of a recording.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct PlanAfter {
    /// The plan.
    pub plan: Plan,
    /// The poses it counted as recorded.
    pub recorded: usize,
    /// What the user should know (the poses so far did not fit yet).
    pub warnings: Vec<Warning>,
}

/// Plans the next accelerometer poses after those of `recording` that end by `until_ns`
/// (all of them with `None`; from scratch without a recording): gravity from the request,
/// else the recording's location, else standard; the sample noise from the request, else
/// the poses' own scatter; the sensor as MP on the pose means so far estimates it (the
/// sphere the pose means lie on until enough poses fit).
///
/// ```
/// use imu_calibrate::plan::{plan_after, PlanRequest};
/// use imu_calibrate::{ErrorModel, Recording, SensorKind};
/// # let (t, v) = imu_calibrate::doc_support::attitudes();
/// let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
/// let mut req = PlanRequest::new(ErrorModel::NineParam);
/// req.poses = 4;
/// let after = plan_after(Some(&rec), None, &req)?;
/// assert_eq!(after.recorded, 14);
/// assert_eq!(after.plan.next.len(), 4);
/// // Fourteen poses of 500 samples determine every parameter well below the prior.
/// assert!(after.plan.std_now.iter().all(|s| *s < 1e-2));
/// # Ok::<(), imu_calibrate::CalibrateError>(())
/// ```
pub fn plan_after(
    recording: Option<&Recording>,
    until_ns: Option<i64>,
    request: &PlanRequest,
) -> Result<PlanAfter, CalibrateError> {
    let model = request.model;
    let mut estimate = Calibration {
        m: Matrix3::identity(),
        b: Vector3::zeros(),
    };
    let mut recorded = Vec::new();
    let mut warnings = Vec::new();
    let mut noise = request.sample_noise;
    let mut g = request
        .gravity_mps2
        .unwrap_or(imu_model::STANDARD_GRAVITY_MPS2);
    let mut scale = 1.0;
    let mut fitted = false;
    if let Some(rec) = recording {
        let poses: Vec<_> = rec
            .poses(SensorKind::Accelerometer)
            .into_iter()
            .zip(rec.segments(SensorKind::Accelerometer))
            .filter(|(_, seg)| until_ns.is_none_or(|u| seg.end_ns <= u))
            .map(|(p, _)| p)
            .collect();
        if request.gravity_mps2.is_none()
            && let Some(lg) = imu_io_oars::local_gravity(&rec.log.location)?
        {
            g = lg.value_mps2;
        }
        let stats = poses
            .iter()
            .map(|p| p.statistics())
            .collect::<Result<Vec<_>, _>>()?;
        if noise.is_none() && !stats.is_empty() {
            let var: f64 = stats
                .iter()
                .map(|s| s.covariance.trace() / 3.0)
                .sum::<f64>()
                / stats.len() as f64;
            noise = Some(var.sqrt());
        }
        if poses.len() >= model.param_count() {
            let mut s = imu_lsq::Setup::new(SensorKind::Accelerometer, g);
            s.model = model;
            s.input = imu_lsq::InputKind::Mean;
            match imu_lsq::mp(&poses, &s, &imu_lsq::MpOptions::default()) {
                Ok(r) => {
                    estimate = r.calibration;
                    fitted = true;
                }
                Err(e) => warnings.push(Warning::new(
                    WarningCode::PosesDoNotFitYet,
                    format!(
                        "the poses so far do not fit yet ({e}); planning around the nominal sensor"
                    ),
                )),
            }
        }
        // The plan is made in SI-sized units, the readings over the sensor's scale (the
        // fitted M's, else the rough sphere of the means), so that the prior and the test
        // for an undetermined parameter mean the same in every unit (m/s^2 or counts);
        // the stds come back in the readings' units.
        if fitted {
            scale = estimate.m.determinant().abs().cbrt();
        } else if !stats.is_empty() {
            let means: Vec<Vector3<f64>> = stats.iter().map(|st| st.mean).collect();
            // The nominal sensor until MP fits: the sphere the means lie on (its centre
            // the bias, its radius over gravity the scale), no misalignment.
            let (b, k) = rough_sphere(&means, g);
            scale = k;
            estimate = Calibration {
                m: Matrix3::identity() * k,
                b,
            };
        }
        if !(scale.is_finite() && scale > 0.0) {
            scale = 1.0;
        }
        let c = estimate.corrector()?;
        for st in &stats {
            recorded.push(RecordedPose::new(
                c.correct(&st.mean),
                st.covariance_of_mean / (scale * scale),
            ));
        }
    }
    let nominal = Calibration {
        m: estimate.m / scale,
        b: estimate.b / scale,
    };
    let mut s = PlanSettings::new(
        model,
        g,
        noise.unwrap_or(0.01 * scale) / scale,
        request.samples_per_pose,
        request.poses,
    );
    s.avoid_hard = request.avoid_hard;
    s.targets = request
        .targets
        .as_ref()
        .map(|t| t.iter().map(|v| v / scale).collect());
    let mut p = plan(&nominal, &recorded, &s)?;
    for v in p
        .std_now
        .iter_mut()
        .chain(p.next.iter_mut().flat_map(|n| n.std.iter_mut()))
    {
        *v *= scale;
    }
    p.readings_per_si = scale;
    Ok(PlanAfter {
        plan: p,
        recorded: recorded.len(),
        warnings,
    })
}

/// The centre and the radius over `g` of the sphere through the readings `means`, by linear
/// least squares (|y|^2 = 2 y.b + c, radius^2 = c + |b|^2); with fewer than four means or
/// where they leave the sphere undetermined, the origin and the median |y| over `g`.
fn rough_sphere(means: &[Vector3<f64>], g: f64) -> (Vector3<f64>, f64) {
    let mut norms: Vec<f64> = means.iter().map(|y| y.norm() / g).collect();
    norms.sort_by(f64::total_cmp);
    let fallback = (
        Vector3::zeros(),
        norms.get(norms.len() / 2).copied().unwrap_or(1.0),
    );
    if means.len() < 4 {
        return fallback;
    }
    let a = DMatrix::from_fn(
        means.len(),
        4,
        |i, j| if j < 3 { 2.0 * means[i][j] } else { 1.0 },
    );
    let rhs = imu_model::nalgebra::DVector::from_iterator(
        means.len(),
        means.iter().map(|y| y.norm_squared()),
    );
    let svd = a.svd(true, true);
    let sv = &svd.singular_values;
    if sv.min() <= 1e-9 * sv.max() {
        return fallback;
    }
    let Ok(x) = svd.solve(&rhs, 0.0) else {
        return fallback;
    };
    let b = Vector3::new(x[0], x[1], x[2]);
    let r2 = x[3] + b.norm_squared();
    if !(r2.is_finite() && r2 > 0.0) {
        return fallback;
    }
    (b, r2.sqrt() / g)
}

/// Plans the next poses after `recorded` (the poses recorded so far, at `estimate`; empty
/// for a session from scratch).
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
    recorded: &[RecordedPose],
    s: &PlanSettings,
) -> Result<Plan, CalibrateError> {
    let u = s.model.param_count();
    let mut n = DMatrix::<f64>::zeros(u, u);
    for p in recorded {
        n += pose_information(s.model, estimate, s.reference, &p.up, &p.mean_covariance)?;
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
        readings_per_si: 1.0,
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
