//! Which attitude next: the MP planner of [`imu_lsq::greedy_design`] in a phone's terms.
//!
//! Directions are in the device frame of Android's sensor API (x towards the right edge,
//! y towards the top edge, z out of the screen). A still accelerometer reads the reaction
//! to gravity, so the direction of an attitude is the axis that points up.

use imu_lsq::{DesignCriterion, greedy_design, pose_information};
use imu_model::nalgebra::{DMatrix, Matrix3, Vector3};
use imu_model::{Calibration, ErrorModel, SensorKind};

use crate::{CalibrateError, Recording, Warning, WarningCode};

mod attitudes;
mod text;
mod turns;

pub use attitudes::{Attitude, Hold, attitude, candidate_attitudes};
pub use text::GroupTargets;
pub use turns::{PlannedTurn, TurnPlan, plan_turns};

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
    if let Some(rec) = recording {
        let mut poses = Vec::new();
        let mut stats = Vec::new();
        for (k, (p, seg)) in rec
            .poses(SensorKind::Accelerometer)
            .into_iter()
            .zip(rec.segments(SensorKind::Accelerometer))
            .enumerate()
            .filter(|(_, (_, seg))| until_ns.is_none_or(|u| seg.end_ns <= u))
        {
            // A pose whose readings do not scatter (a stuck sensor, or readings quantised
            // coarser than their noise) gives its mean no covariance to weigh it by.
            match p.statistics() {
                Ok(st) if st.covariance_of_mean.cholesky().is_some() => {
                    poses.push(p);
                    stats.push(st);
                }
                _ => {
                    let t0 = rec.time_origin_ns();
                    warnings.push(Warning::new(
                        WarningCode::PoseLeftOut,
                        format!(
                            "pose {} ({:.2}-{:.2} s): its readings do not scatter (a stuck sensor, or readings coarser than their noise), so it gives no information to plan with; it is left out",
                            k + 1,
                            (seg.start_ns - t0) as f64 * 1e-9,
                            (seg.end_ns - t0) as f64 * 1e-9
                        ),
                    ));
                }
            }
        }
        if request.gravity_mps2.is_none()
            && let Some(lg) = imu_io_oars::local_gravity(&rec.log.location)?
        {
            g = lg.value_mps2;
        }
        if noise.is_none() && !stats.is_empty() {
            let var: f64 = stats
                .iter()
                .map(|s| s.covariance.trace() / 3.0)
                .sum::<f64>()
                / stats.len() as f64;
            noise = Some(var.sqrt());
        }
        // The plan is made in SI-sized units, the readings over the sensor's scale (the
        // fitted M's, else the rough sphere of the means), so that the prior and the test
        // for an undetermined parameter mean the same in every unit (m/s^2 or counts);
        // the stds come back in the readings' units.
        let mut fit = None;
        if poses.len() >= model.param_count() {
            let mut s = imu_lsq::Setup::new(SensorKind::Accelerometer, g);
            s.model = model;
            s.input = imu_lsq::InputKind::Mean;
            match imu_lsq::mp(&poses, &s, &imu_lsq::MpOptions::default()) {
                Ok(r) => fit = Some(r.calibration),
                Err(e) => warnings.push(Warning::new(
                    WarningCode::PosesDoNotFitYet,
                    format!(
                        "the poses so far do not fit yet ({e}); planning around the nominal sensor"
                    ),
                )),
            }
        }
        if let Some(f) = fit {
            scale = f.m.determinant().abs().cbrt();
            estimate = f;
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
