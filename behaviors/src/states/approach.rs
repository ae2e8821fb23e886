//! Reaching a target from around it (a dirt spot, the tool wagon): drive to perimeter poses
//! facing it, free ones first, until one is reached.

use roomtour_core::Context;
use roomtour_robot::Pose2D;

use super::context::MissionContext;
use super::drive::{DriveEnd, drive, robot_pose};
use crate::inflation::InflatedMap;
use crate::inspection::perimeter_poses;
use crate::mission::GoalPurpose;

/// How to approach a target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Approach {
    /// Circle radius around the target, metres.
    pub radius_m: f64,
    /// Candidate poses on the circle.
    pub candidates: usize,
    /// Candidates tried (free ones, nearest the robot's side first) before giving up.
    pub attempts: usize,
}

/// How an approach ended.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ApproachEnd {
    /// Reached this pose.
    Reached(Pose2D),
    /// No candidate was free or every attempt failed; the number of goals sent.
    Unreached(usize),
    /// Navigation is gone (fatal), preempted, or the map could not be read.
    Stopped(DriveEnd),
}

impl std::fmt::Display for ApproachEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ApproachEnd::Reached(p) => write!(f, "reached ({:.2}, {:.2})", p.x, p.y),
            ApproachEnd::Unreached(0) => write!(f, "no free pose around it"),
            ApproachEnd::Unreached(n) => write!(f, "none of {n} poses around it was reached"),
            ApproachEnd::Stopped(end) => write!(f, "{end}"),
        }
    }
}

/// The free candidate poses facing `target`, in the order to try them.
pub(crate) fn candidates(
    map: &InflatedMap,
    target: (f64, f64),
    from: Option<Pose2D>,
    approach: Approach,
) -> Vec<Pose2D> {
    perimeter_poses(
        map,
        target,
        approach.radius_m,
        approach.candidates,
        from.map(|p| (p.x, p.y)),
    )
    .map(|poses| {
        poses
            .into_iter()
            .filter(|p| p.free)
            .map(|p| p.pose)
            .collect()
    })
    .unwrap_or_default()
}

/// Drives to a pose facing `target` on a circle around it.
pub(crate) async fn approach(
    mission: &MissionContext,
    ctx: &Context<'_>,
    map: &InflatedMap,
    target: (f64, f64),
    approach: Approach,
    purpose: GoalPurpose,
) -> ApproachEnd {
    let from = robot_pose(mission).await;
    let poses = candidates(map, target, from, approach);
    let mut sent = 0;
    for pose in poses.into_iter().take(approach.attempts) {
        ctx.pause_point().await;
        sent += 1;
        match drive(mission, ctx, pose, purpose).await {
            DriveEnd::Reached(p) => return ApproachEnd::Reached(p),
            end @ DriveEnd::Preempted => return ApproachEnd::Stopped(end),
            end if end.is_fatal() => return ApproachEnd::Stopped(end),
            DriveEnd::Failed(_) => {}
        }
    }
    ApproachEnd::Unreached(sent)
}
