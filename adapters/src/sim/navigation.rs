//! Simulated navigation: plan a [`Route`] (see [`super::route`]) and follow its legs turning on the spot and driving straight at the robot's top speeds on the simulated
//! clock, one short step at a time (a camera frame, a feedback message and a cancellation check
//! per step). When a blocked area appears or clears on the way, the robot replans.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use async_trait::async_trait;
use rand::Rng;
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_robot::{NavError, NavFeedback, Pose2D};
use tokio_util::sync::CancellationToken;

use super::report::Ending;
use super::route::{Route, SIM_FAILURE_CODE, plan, route_length};
use super::{Shared, SimState};

/// Headings closer than this count as equal, rad.
const ANGLE_EPS: f64 = 1e-9;

/// Drives the simulated robot to goal poses.
pub struct SimNavigator {
    shared: Arc<Shared>,
}

impl SimNavigator {
    pub(crate) fn new(shared: Arc<Shared>) -> Self {
        Self { shared }
    }
}

#[async_trait]
impl Action for SimNavigator {
    type Goal = Pose2D;
    type Feedback = NavFeedback;
    type Output = Pose2D;
    type Error = NavError;

    async fn run(
        &self,
        goal: Pose2D,
        feedback: FeedbackSender<NavFeedback>,
        cancel: CancellationToken,
    ) -> ActionEnd<Pose2D, NavError> {
        let Ok(_body) = self.shared.take_body(&cancel).await else {
            return self.finish(ActionEnd::Canceled);
        };
        let planned = {
            let mut state = self.shared.lock();
            state.recorder.navigation.goals += 1;
            plan(&mut state, goal).map(|route| {
                let length = route_length(state.pose, &route);
                let fail_at = self.draw_failure(&mut state, length);
                (route, fail_at)
            })
        };
        let end = match planned {
            Ok((route, fail_at)) => self.drive(goal, route, fail_at, &feedback, &cancel).await,
            Err(reason) => ActionEnd::Aborted(reason),
        };
        self.finish(end)
    }
}

impl SimNavigator {
    /// Whether this goal fails, and after how many metres.
    fn draw_failure(&self, state: &mut SimState, length: f64) -> Option<f64> {
        let p = self.shared.failures.navigation;
        (p > 0.0 && state.rng.gen_bool(p)).then(|| state.rng.gen_range(0.0..1.0) * length)
    }

    fn finish(&self, end: ActionEnd<Pose2D, NavError>) -> ActionEnd<Pose2D, NavError> {
        let ending = match &end {
            ActionEnd::Succeeded(_) => Ending::Succeeded,
            ActionEnd::Aborted(_) => Ending::Aborted,
            ActionEnd::Canceled => Ending::Canceled,
        };
        self.shared.lock().recorder.navigation.count(ending);
        end
    }

    async fn drive(
        &self,
        goal: Pose2D,
        mut route: Route,
        fail_at: Option<f64>,
        feedback: &FeedbackSender<NavFeedback>,
        cancel: &CancellationToken,
    ) -> ActionEnd<Pose2D, NavError> {
        let cfg = &self.shared.robot;
        let mut travelled = 0.0;
        let mut way = super::give_way::GiveWay::default();
        if let Some(m) = &self.shared.member {
            m.link.set_route(m.index, route.iter().copied().collect());
        }
        loop {
            if let Some(at) = fail_at
                && travelled >= at
            {
                return ActionEnd::Aborted(NavError::Failed {
                    code: SIM_FAILURE_CODE,
                    message: format!("simulated failure: robot stuck after {travelled:.2} m"),
                });
            }
            let pose = self.shared.lock().pose;
            let (next, moved, reached) = match route.front() {
                Some(&(wx, wy)) => {
                    let (dx, dy) = (wx - pose.x, wy - pose.y);
                    let dist = dx.hypot(dy);
                    if dist < 1e-9 {
                        route.pop_front();
                        continue;
                    }
                    let heading = dy.atan2(dx);
                    let turn = wrap(heading - pose.yaw);
                    if turn.abs() > ANGLE_EPS {
                        (turned(pose, turn, cfg.step_rad), 0.0, false)
                    } else {
                        let d = dist.min(cfg.step_m);
                        let at = if d >= dist {
                            (wx, wy)
                        } else {
                            (pose.x + d * heading.cos(), pose.y + d * heading.sin())
                        };
                        (Pose2D::new(at.0, at.1, heading), d, d >= dist)
                    }
                }
                None => {
                    if let Some(m) = &self.shared.member
                        && let Some(w) = way.at_route_end(&self.shared, m, pose, goal, &mut route)
                    {
                        match w {
                            super::give_way::Way::Wait(dt) => {
                                if self.shared.step(dt, pose, cancel).await.is_err() {
                                    m.link.set_route(m.index, Vec::new());
                                    return ActionEnd::Canceled;
                                }
                            }
                            super::give_way::Way::GiveUp(reason) => {
                                m.link.set_route(m.index, Vec::new());
                                return ActionEnd::Aborted(reason);
                            }
                            super::give_way::Way::Go | super::give_way::Way::Replanned => {}
                        }
                        continue;
                    }
                    let turn = wrap(goal.yaw - pose.yaw);
                    if turn.abs() <= ANGLE_EPS {
                        if let Some(m) = &self.shared.member {
                            m.link.set_route(m.index, Vec::new());
                        }
                        return ActionEnd::Succeeded(pose);
                    }
                    (turned(pose, turn, cfg.step_rad), 0.0, false)
                }
            };
            if let Some(m) = &self.shared.member {
                // Another robot's disc in the way: wait, plan around it, or give up.
                match way.check(&self.shared, m, pose, next, goal, &mut route) {
                    super::give_way::Way::Go => {}
                    super::give_way::Way::Wait(dt) => {
                        if self.shared.step(dt, pose, cancel).await.is_err() {
                            m.link.set_route(m.index, Vec::new());
                            return ActionEnd::Canceled;
                        }
                        continue;
                    }
                    super::give_way::Way::Replanned => continue,
                    super::give_way::Way::GiveUp(reason) => {
                        m.link.set_route(m.index, Vec::new());
                        return ActionEnd::Aborted(reason);
                    }
                }
            }
            let dt = moved / cfg.max_linear_m_s
                + wrap(next.yaw - pose.yaw).abs() / cfg.max_angular_rad_s;
            let Ok(changed) = self.shared.step(dt, next, cancel).await else {
                if let Some(m) = &self.shared.member {
                    m.link.set_route(m.index, Vec::new());
                }
                return ActionEnd::Canceled;
            };
            travelled += moved;
            if reached {
                route.pop_front();
            }
            if changed {
                // The map changed under the robot: plan again from where it is.
                match plan(&mut self.shared.lock(), goal) {
                    Ok(r) => route = r,
                    Err(reason) => return ActionEnd::Aborted(reason),
                }
            }
            let distance_remaining = route_length(next, &route);
            feedback.send(NavFeedback {
                pose: next,
                distance_remaining,
                eta_s: distance_remaining / cfg.max_linear_m_s,
            });
        }
    }
}

/// `pose` turned towards `turn` by at most `max_step`.
fn turned(pose: Pose2D, turn: f64, max_step: f64) -> Pose2D {
    let step = turn.clamp(-max_step, max_step);
    Pose2D::new(pose.x, pose.y, wrap(pose.yaw + step))
}

/// An angle in (-π, π].
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

#[cfg(test)]
mod tests {
    use super::wrap;
    use std::f64::consts::PI;

    #[test]
    fn wraps_angles() {
        assert!((wrap(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap(-PI) - PI).abs() < 1e-12);
        assert!((wrap(0.5) - 0.5).abs() < 1e-12);
        assert!((wrap(-0.5 - 2.0 * PI) + 0.5).abs() < 1e-12);
    }
}
