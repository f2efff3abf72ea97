//! A guided recording: the planner and the [`PoseWatcher`] together. A front end feeds the
//! recording as it grows; the session says which pose was kept, too short or disturbed,
//! what to record next, and when it is complete (the targets met with enough redundancy,
//! or the poses asked for recorded): the stop rule is here, not in a front end.
//!
//! ```
//! use imu_calibrate::follow::FollowOptions;
//! use imu_calibrate::plan::PlanRequest;
//! use imu_calibrate::session::{GuidedSession, SessionEvent};
//! use imu_calibrate::{ErrorModel, Recording, SensorKind};
//! # let (t, v) = imu_calibrate::doc_support::attitudes();
//! let mut req = PlanRequest::new(ErrorModel::NineParam);
//! req.poses = 10;
//! let (mut session, first) = GuidedSession::new(req, FollowOptions::default())?;
//! assert!(matches!(first[0], SessionEvent::Next { pose: 1, .. }));
//! // The whole recording at once (a logger's file read again as it grows works the same).
//! let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
//! let events = session.update(&rec)?;
//! assert!(session.is_complete());
//! assert!(matches!(events.last(), Some(SessionEvent::Complete { poses: 10, .. })));
//! let report = session.calibrate(&rec)?;
//! assert_eq!(report.best().unwrap().method, imu_calibrate::Method::Mp);
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use serde::Serialize;

use crate::follow::{FollowOptions, PoseEvent, PoseWatcher};
use crate::live::LiveRecording;
use crate::plan::{Attitude, Plan, PlanRequest, plan_after};
use crate::{
    CalibrateError, CalibrationReport, Gravity, InputKind, Method, Recording, SensorKind, Settings,
    Warning,
};

/// What a guided session says.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
#[non_exhaustive]
pub enum SessionEvent {
    /// The pose to record next (again, after one too short).
    Next {
        /// Its number.
        pose: usize,
        /// The attitude.
        attitude: Attitude,
        /// Predicted std of every parameter once it is recorded.
        std: Vec<f64>,
        /// The parameters' names.
        names: Vec<&'static str>,
    },
    /// The session is complete.
    Complete {
        /// The poses kept.
        poses: usize,
        /// Predicted std of every parameter from them.
        std: Vec<f64>,
        /// The parameters' names.
        names: Vec<&'static str>,
        /// Whether the targets were met (else: the poses asked for were recorded).
        targets_met: bool,
    },
    /// A pose was kept, too short or disturbed (serialised as the watcher's event).
    #[serde(untagged)]
    Pose(PoseEvent),
}

/// A guided recording in progress.
#[derive(Clone, Debug)]
pub struct GuidedSession {
    request: PlanRequest,
    watcher: PoseWatcher,
    plan: Plan,
    complete: bool,
    warnings: Vec<Warning>,
}

impl GuidedSession {
    /// A session from scratch, and its first events (the first pose to record, or complete
    /// at once when nothing is asked for).
    pub fn new(
        request: PlanRequest,
        options: FollowOptions,
    ) -> Result<(Self, Vec<SessionEvent>), CalibrateError> {
        let after = plan_after(None, None, &request)?;
        let mut s = Self {
            request,
            watcher: PoseWatcher::new(options),
            plan: after.plan,
            complete: false,
            warnings: after.warnings,
        };
        let first = s.after_kept(0)?;
        Ok((s, vec![first]))
    }

    /// The events since the last update, from `rec`: the whole recording so far, analysed
    /// (a new [`Recording`] each time, as it grows). Nothing once complete.
    pub fn update(&mut self, rec: &Recording) -> Result<Vec<SessionEvent>, CalibrateError> {
        if self.complete {
            return Ok(Vec::new());
        }
        let events = self.watcher.update(rec);
        self.respond(events, rec)
    }

    /// The events since the last update, from a recording being made: as
    /// [`GuidedSession::update`] on the whole recording so far, in time that follows the
    /// pose in progress rather than the recording ([`PoseWatcher::update_live`]; the whole
    /// recording is analysed again, and planned on, when a pose ends).
    pub fn update_live(
        &mut self,
        live: &mut LiveRecording,
    ) -> Result<Vec<SessionEvent>, CalibrateError> {
        if self.complete {
            return Ok(Vec::new());
        }
        let events = self.watcher.update_live(live)?;
        let finished = events
            .iter()
            .any(|e| matches!(e, PoseEvent::Kept { .. } | PoseEvent::TooShort { .. }));
        if finished {
            // Analysed whole already by the watcher: no second analysis.
            return self.respond(events, live.whole()?);
        }
        Ok(events.into_iter().map(SessionEvent::Pose).collect())
    }

    /// The session's events after the watcher's, planning on `rec` after a kept pose.
    fn respond(
        &mut self,
        events: Vec<PoseEvent>,
        rec: &Recording,
    ) -> Result<Vec<SessionEvent>, CalibrateError> {
        let mut out = Vec::new();
        for e in events {
            let next = match &e {
                PoseEvent::Kept { pose, end_ns, .. } => {
                    let after = plan_after(Some(rec), Some(*end_ns), &self.request)?;
                    self.plan = after.plan;
                    self.warnings.extend(after.warnings);
                    Some(self.after_kept(*pose)?)
                }
                PoseEvent::TooShort { pose, .. } => self.next(*pose),
                _ => None,
            };
            out.push(SessionEvent::Pose(e));
            out.extend(next);
            if self.complete {
                break;
            }
        }
        Ok(out)
    }

    /// After `kept` poses: complete, or the next pose.
    fn after_kept(&mut self, kept: usize) -> Result<SessionEvent, CalibrateError> {
        let by_count = self.request.targets.is_none() && kept >= self.request.poses;
        let met = self.plan.targets_met == Some(true) && self.plan.next.is_empty();
        if met || by_count {
            self.complete = true;
            return Ok(SessionEvent::Complete {
                poses: kept,
                std: self.plan.std_now.clone(),
                names: self.plan.names.clone(),
                targets_met: met,
            });
        }
        // The planner proposes a pose whenever the stop rule is unmet and a pose is asked
        // for; without one the session cannot go on, and must not say it is complete.
        self.next(kept + 1).ok_or_else(|| {
            CalibrateError::InvalidInput(format!(
                "after {kept} poses the planner proposes no further pose and the targets are not met: ask for more poses"
            ))
        })
    }

    fn next(&self, pose: usize) -> Option<SessionEvent> {
        let n = self.plan.next.first()?;
        Some(SessionEvent::Next {
            pose,
            attitude: n.attitude.clone(),
            std: n.std.clone(),
            names: self.plan.names.clone(),
        })
    }

    /// Whether the session is complete.
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// Poses kept so far.
    pub fn kept(&self) -> usize {
        self.watcher.kept()
    }

    /// The current plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// What the planner found worth saying since the last call (poses that do not fit
    /// yet).
    pub fn take_warnings(&mut self) -> Vec<Warning> {
        std::mem::take(&mut self.warnings)
    }

    /// The calibration the session was for: MP on the pose means of the whole recording
    /// with the request's model and gravity. Fails when it could not run.
    pub fn calibrate(&self, rec: &Recording) -> Result<CalibrationReport, CalibrateError> {
        let mut s = Settings::new(SensorKind::Accelerometer);
        s.methods = vec![Method::Mp];
        s.inputs = vec![InputKind::Mean];
        s.error_model = Some(self.request.model);
        if let Some(g) = self.request.gravity_mps2 {
            s.gravity = Gravity::Given(g);
        }
        crate::calibrate(rec, &s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ErrorModel;

    /// Targets any pose meets: complete once the poses exceed the unknowns by the
    /// redundancy MP needs to test them (9 + 3), not before, and every kept pose before it
    /// is followed by the next one to record.
    #[test]
    fn loose_targets_complete_only_with_redundancy() {
        let (t, v) = crate::doc_support::attitudes();
        let rec =
            Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default()).unwrap();
        let mut req = PlanRequest::new(ErrorModel::NineParam);
        req.targets = Some(vec![1.0; 9]);
        req.poses = 20;
        let (mut session, _) = GuidedSession::new(req, FollowOptions::default()).unwrap();
        let events = session.update(&rec).unwrap();
        let kept = events
            .iter()
            .filter(|e| matches!(e, SessionEvent::Pose(PoseEvent::Kept { .. })))
            .count();
        let nexts: Vec<usize> = events
            .iter()
            .filter_map(|e| match e {
                SessionEvent::Next { pose, .. } => Some(*pose),
                _ => None,
            })
            .collect();
        assert_eq!(kept, 12);
        assert_eq!(nexts, (2..=12).collect::<Vec<_>>());
        assert!(matches!(
            events.last(),
            Some(SessionEvent::Complete {
                poses: 12,
                targets_met: true,
                ..
            })
        ));
        assert!(
            session.update(&rec).unwrap().is_empty(),
            "nothing once complete"
        );
    }

    /// Targets asked for with no pose to reach them: an error, not a session "complete"
    /// with the targets unmet.
    #[test]
    fn no_pose_to_reach_the_targets_is_an_error() {
        let mut req = PlanRequest::new(ErrorModel::NineParam);
        req.targets = Some(vec![1e-6; 9]);
        req.poses = 0;
        let err = GuidedSession::new(req, FollowOptions::default()).unwrap_err();
        assert!(
            err.to_string().contains("proposes no further pose"),
            "{err}"
        );
    }
}
