//! The mission behaviours against the mock robot: outcomes, skip and unreachable logic, and
//! cancellation in the middle of a robot action.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::time::Duration;

use common::*;
use roomtour_adapters::mock::Reply;
use roomtour_behaviors::inflation::LiveObstacle;
use roomtour_behaviors::mission::{
    DirtLedger, DirtSpot, DirtStatus, Marker, MarkerList, PoseStatus, RoomLedger, RoomStatus,
};
use roomtour_behaviors::states::*;
use roomtour_core::{Executor, Outcome, Userdata};
use roomtour_robot::{CleanError, NavError, Pose2D, RobotError, ToolError};

fn nav_fail() -> NavError {
    NavError::Failed {
        code: 1,
        message: "scripted".into(),
    }
}

fn ledger(ran: &Ran) -> RoomLedger {
    ran.userdata.get(&keys::ROOMS).unwrap()
}

mod go_to_next_room {
    use super::*;

    fn state(ctx: &std::sync::Arc<MissionContext>) -> GoToNextUnprocessedRoom {
        GoToNextUnprocessedRoom::new(GoToNextUnprocessedRoomParams::default(), ctx.clone()).unwrap()
    }

    #[tokio::test]
    async fn enters_rooms_in_plan_order_then_no_rooms_left() {
        let (mock, ctx) = setup();
        let ran = run(state(&ctx), planned_userdata()).await;
        assert_eq!(ran.outcome, "succeeded");
        assert_eq!(ran.userdata.get(&keys::CURRENT_ROOM).unwrap(), 2);
        let goal = mock.navigator.goals()[0];
        assert_eq!((goal.x, goal.y), (7.5, 3.0), "the room's centre first");
        let l = ledger(&ran);
        assert_eq!(l.get(2).unwrap().status, RoomStatus::Visiting);
        assert_eq!(l.get(2).unwrap().entry_attempts, 1);
        assert_eq!(ran.count("room_entered"), 1);
        assert!(ran.count("goal") >= 1 && ran.count("robot_pose") >= 1);

        // Room 2 done: the next run goes to room 1, then nothing is left.
        let mut l = l;
        l.get_mut(2).unwrap().status = RoomStatus::Inspected;
        let ud = ran.userdata.clone();
        let mut ud = ud;
        ud.insert(&keys::ROOMS, l);
        let ran = run(state(&ctx), ud).await;
        assert_eq!(ran.userdata.get(&keys::CURRENT_ROOM).unwrap(), 1);
        let mut l = ledger(&ran);
        l.get_mut(1).unwrap().status = RoomStatus::Inspected;
        let mut ud = ran.userdata;
        ud.insert(&keys::ROOMS, l);
        let ran = run(state(&ctx), ud).await;
        assert_eq!(ran.outcome, "no_rooms_left");
        assert_eq!(mock.navigator.call_count(), 2);
    }

    #[tokio::test]
    async fn tries_five_random_free_locations_inside_then_marks_unreachable() {
        let (mock, ctx) = setup();
        // Nothing in room 2 (x > 5) can be reached.
        mock.navigator
            .on_goal(|g| g.x > 5.0, Reply::fail(nav_fail()));
        let ran = run(state(&ctx), planned_userdata()).await;
        assert_eq!(ran.outcome, "succeeded");
        assert_eq!(ran.userdata.get(&keys::CURRENT_ROOM).unwrap(), 1);
        let l = ledger(&ran);
        assert_eq!(l.get(2).unwrap().status, RoomStatus::Unreachable);
        assert_eq!(l.get(2).unwrap().entry_attempts, 6);
        assert_eq!(ran.count("room_unreachable"), 1);
        let goals = mock.navigator.goals();
        assert_eq!(goals.len(), 7);
        let plan = two_room_plan();
        let random: Vec<Pose2D> = goals[1..6].to_vec();
        for g in &random {
            assert_eq!(plan.labels.at(g.x, g.y), 2, "{g:?} lies in room 2");
        }
        for (i, a) in random.iter().enumerate() {
            for b in &random[i + 1..] {
                assert!(a.distance(b) > 1e-9, "locations are distinct");
            }
        }
    }

    #[tokio::test]
    async fn random_locations_replay_with_the_same_seed() {
        let (mock_a, ctx_a) = setup();
        let (mock_b, ctx_b) = setup();
        for m in [&mock_a, &mock_b] {
            m.navigator.set_default(Reply::fail(nav_fail()));
        }
        let a = run(state(&ctx_a), planned_userdata()).await;
        let b = run(state(&ctx_b), planned_userdata()).await;
        assert_eq!(a.outcome, "no_rooms_left");
        assert_eq!(mock_a.navigator.goals(), mock_b.navigator.goals());
        let l = ledger(&a);
        assert!(l.rooms.iter().all(|r| r.status == RoomStatus::Unreachable));
        assert_eq!(b.count("room_unreachable"), 2);
    }

    #[tokio::test]
    async fn a_random_location_that_works_enters_the_room() {
        let (mock, ctx) = setup();
        mock.navigator.push(Reply::fail(nav_fail()));
        mock.navigator.push(Reply::fail(nav_fail()));
        let ran = run(state(&ctx), planned_userdata()).await;
        assert_eq!(ran.outcome, "succeeded");
        let rec = ledger(&ran).get(2).unwrap().clone();
        assert_eq!(rec.status, RoomStatus::Visiting);
        assert_eq!(rec.entry_attempts, 3);
        let at = rec.entered_at.unwrap();
        assert_eq!(two_room_plan().labels.at(at.x, at.y), 2);
    }

    #[tokio::test]
    async fn lost_navigation_aborts_without_marking_rooms() {
        let (mock, ctx) = setup();
        mock.navigator
            .set_default(Reply::fail(NavError::ServerLost("gone".into())));
        let ran = run(state(&ctx), planned_userdata()).await;
        assert_eq!(ran.outcome, "aborted");
        assert_eq!(mock.navigator.call_count(), 1);
        assert_eq!(ledger(&ran).get(2).unwrap().status, RoomStatus::Pending);
    }

    #[tokio::test]
    async fn preempt_cancels_the_goal_in_flight() {
        let (mock, ctx) = setup();
        mock.navigator.set_default(Reply::hang());
        let exec = Executor::new(machine(state(&ctx))).with_userdata(planned_userdata());
        let handle = exec.spawn().unwrap();
        until_called(1, || mock.navigator.call_count()).await;
        preempted(handle).await;
        let calls = mock.navigator.calls();
        assert_eq!(calls.len(), 1);
        assert!(matches!(
            calls[0].end,
            Some(roomtour_core::action::ActionEnd::Canceled)
        ));
    }
}

mod inspect_room {
    use super::*;

    /// The grid planner: these tests pin its poses (the coverage planner is in coverage.rs).
    fn state(ctx: &std::sync::Arc<MissionContext>) -> InspectRoom {
        let params = InspectRoomParams {
            planner: Planner::Grid,
            ..InspectRoomParams::default()
        };
        InspectRoom::new(params, ctx.clone()).unwrap()
    }

    #[tokio::test]
    async fn visits_every_pose_cheapest_next_and_marks_the_room_inspected() {
        let (mock, ctx) = setup();
        let ran = run(state(&ctx), in_room(1)).await;
        assert_eq!(ran.outcome, "succeeded");
        let rec = ledger(&ran).get(1).unwrap().clone();
        assert_eq!(rec.status, RoomStatus::Inspected);
        // A 4.8 × 5.8 m room, 1.5 m grid: 3 × 3 poses.
        assert_eq!(rec.poses_planned(), 9);
        assert_eq!(rec.poses_reached(), 9);
        let goals = mock.navigator.goals();
        assert_eq!(goals.len(), 9);
        // Cheapest next: every step goes to the nearest pose still to do.
        let mut at = Pose2D::new(2.0, 3.0, 0.0);
        let mut left: Vec<Pose2D> = goals.clone();
        for g in &goals {
            let nearest = left
                .iter()
                .map(|p| p.distance(&at))
                .fold(f64::INFINITY, f64::min);
            assert!(
                g.distance(&at) <= nearest + 0.15,
                "{g:?} is a nearest pose from {at:?}"
            );
            left.retain(|p| p.distance(g) > 1e-9);
            at = *g;
        }
        for g in &goals {
            assert_eq!(two_room_plan().labels.at(g.x, g.y), 1);
        }
        assert_eq!(ran.count("inspection_planned"), 1);
        assert_eq!(ran.count("inspection_pose"), 9);
        assert_eq!(ran.count("room_inspected"), 1);
    }

    #[tokio::test]
    async fn skips_poses_the_live_map_shows_blocked() {
        let (mock, ctx) = setup();
        let map = ctx.inflated().await.unwrap();
        // A box on the floor over the west column of poses.
        for y in [1.0, 2.0, 3.0, 4.0, 5.0] {
            map.add_obstacle(LiveObstacle {
                x: 0.9,
                y,
                radius: 0.6,
            })
            .unwrap();
        }
        let ran = run(state(&ctx), in_room(1)).await;
        assert_eq!(ran.outcome, "succeeded");
        let rec = ledger(&ran).get(1).unwrap().clone();
        let blocked: Vec<_> = rec
            .poses
            .iter()
            .filter(|p| p.status == PoseStatus::SkippedBlocked)
            .collect();
        assert!(!blocked.is_empty());
        for g in mock.navigator.goals() {
            assert!(
                blocked.iter().all(|b| b.pose.distance(&g) > 1e-6),
                "blocked pose {g:?} was sent"
            );
        }
        assert_eq!(
            rec.poses_reached() + blocked.len(),
            rec.poses_planned(),
            "every other pose was reached"
        );
        assert_eq!(rec.status, RoomStatus::Inspected);
    }

    #[tokio::test]
    async fn skips_poses_navigation_cannot_reach_after_retrying() {
        let (mock, ctx) = setup();
        mock.navigator
            .on_goal(|g| g.y > 4.0, Reply::fail(nav_fail()));
        let ran = run(state(&ctx), in_room(1)).await;
        let rec = ledger(&ran).get(1).unwrap().clone();
        let skipped = rec.count(PoseStatus::SkippedUnreachable);
        assert!(skipped >= 3, "the northern row is skipped ({skipped})");
        let failed = mock.navigator.goals().iter().filter(|g| g.y > 4.0).count();
        assert_eq!(failed, 2 * skipped, "one retry each (default retries: 1)");
        assert_eq!(rec.poses_reached() + skipped, rec.poses_planned());
        assert_eq!(rec.status, RoomStatus::Inspected);
    }

    #[tokio::test]
    async fn a_goal_the_robot_finds_blocked_becomes_a_live_obstacle() {
        let (mock, ctx) = setup();
        // The robot says the pose nearest the north-west corner is blocked.
        mock.navigator.on_goal(
            |g| g.x < 2.0 && g.y > 4.0,
            Reply::fail(NavError::GoalBlocked { x: 1.05, y: 4.45 }),
        );
        let ran = run(state(&ctx), in_room(1)).await;
        let rec = ledger(&ran).get(1).unwrap().clone();
        assert_eq!(rec.count(PoseStatus::SkippedBlocked), 1);
        assert_eq!(rec.count(PoseStatus::SkippedUnreachable), 0);
        let sent = mock
            .navigator
            .goals()
            .iter()
            .filter(|g| g.x < 2.0 && g.y > 4.0)
            .count();
        assert_eq!(sent, 1, "not tried again once the map knows");
        let map = ctx.inflated().await.unwrap();
        assert!(!map.snapshot().is_free(1.05, 4.45));
    }

    #[tokio::test]
    async fn preempt_mid_goal_keeps_progress_and_a_rerun_carries_on() {
        let (mock, ctx) = setup();
        // Three poses succeed, the fourth hangs.
        for _ in 0..3 {
            mock.navigator.push(Reply::succeed());
        }
        mock.navigator.push(Reply::hang());
        let exec = Executor::new(machine(state(&ctx))).with_userdata(in_room(1));
        let handle = exec.spawn().unwrap();
        until_called(4, || mock.navigator.call_count()).await;
        let finished = preempted(handle).await;
        let l: RoomLedger = finished.userdata.get(&keys::ROOMS).unwrap();
        let rec = l.get(1).unwrap();
        assert_eq!(rec.poses_reached(), 3);
        assert_eq!(rec.status, RoomStatus::Visiting);
        assert!(matches!(
            mock.navigator.calls()[3].end,
            Some(roomtour_core::action::ActionEnd::Canceled)
        ));
        // Running again finishes the other six poses only.
        let ran = run(state(&ctx), finished.userdata).await;
        assert_eq!(ran.outcome, "succeeded");
        assert_eq!(mock.navigator.call_count(), 4 + 6);
        assert_eq!(ledger(&ran).get(1).unwrap().poses_reached(), 9);
    }

    #[tokio::test]
    async fn bad_parameters_are_refused_with_the_field() {
        let (_, ctx) = setup();
        let e = InspectRoom::new(
            InspectRoomParams {
                step_m: -1.0,
                ..Default::default()
            },
            ctx,
        )
        .err()
        .unwrap();
        assert_eq!(e.field, "step_m");
    }
}

mod detection {
    use super::*;

    fn on(ctx: &std::sync::Arc<MissionContext>) -> DetectionOn {
        DetectionOn::new(DetectionOnParams::default(), ctx.clone()).unwrap()
    }

    fn off(ctx: &std::sync::Arc<MissionContext>) -> DetectionOff {
        DetectionOff::new(DetectionOffParams::default(), ctx.clone()).unwrap()
    }

    #[tokio::test]
    async fn collects_merges_and_loses_nothing_sent_before_off() {
        let (mock, ctx) = setup();
        let ran = run(on(&ctx), Userdata::new()).await;
        assert_eq!(ran.outcome, "succeeded");
        assert!(mock.detector.is_enabled());
        // 900 detections (under the mock channel's 1024), right before switching off.
        for i in 0..300 {
            let jitter = (i % 5) as f64 * 0.02;
            assert!(mock.detector.emit(detection_at("dirt", 3.0 + jitter, 2.0)));
            assert!(mock.detector.emit(detection_at("dirt", 8.0, 4.0 - jitter)));
            assert!(mock.detector.emit(detection_at("marker/wagon", 1.0, 5.0)));
        }
        mock.detector.emit(detection_at("person", 5.0, 5.0));
        let ran = run(off(&ctx), Userdata::new()).await;
        assert_eq!(ran.outcome, "succeeded");
        assert!(!mock.detector.is_enabled());
        let dirt: DirtLedger = ran.userdata.get(&keys::DIRT).unwrap();
        assert_eq!(dirt.spots.len(), 2);
        assert_eq!(dirt.spots[0].detections + dirt.spots[1].detections, 600);
        assert!((dirt.spots[0].x - 3.04).abs() < 1e-9);
        assert!(
            dirt.spots
                .iter()
                .all(|s| s.status == DirtStatus::Unprocessed)
        );
        let markers: MarkerList = ran.userdata.get(&keys::MARKERS).unwrap();
        let wagon = markers.find("marker/wagon").unwrap();
        assert_eq!(wagon.detections, 300);
        assert!((wagon.pose.x - 1.0).abs() < 1e-9 && (wagon.pose.y - 5.0).abs() < 1e-9);
        let stopped = ran
            .domain()
            .into_iter()
            .find(|(n, _)| n == "detection_stopped")
            .unwrap()
            .1;
        assert_eq!(stopped["detections"], 901);
        assert_eq!(stopped["lost"], 0);
        assert_eq!(ran.count("dirt_found"), 2);
        assert_eq!(ran.count("marker_found"), 1);
    }

    #[tokio::test]
    async fn a_second_session_merges_into_the_known_spots() {
        let (mock, ctx) = setup();
        run(on(&ctx), Userdata::new()).await;
        mock.detector.emit(detection_at("dirt", 3.0, 2.0));
        let first = run(off(&ctx), Userdata::new()).await;
        let mut dirt: DirtLedger = first.userdata.get(&keys::DIRT).unwrap();
        dirt.spots[0].status = DirtStatus::Cleaned;
        run(on(&ctx), Userdata::new()).await;
        mock.detector.emit(detection_at("dirt", 3.1, 2.0));
        mock.detector.emit(detection_at("dirt", 6.0, 2.0));
        let second = run(off(&ctx), Userdata::new().with(&keys::DIRT, dirt)).await;
        let dirt: DirtLedger = second.userdata.get(&keys::DIRT).unwrap();
        assert_eq!(dirt.spots.len(), 2);
        assert_eq!(dirt.get(1).unwrap().status, DirtStatus::Cleaned);
        assert_eq!(dirt.get(1).unwrap().detections, 2);
        assert_eq!(dirt.get(2).unwrap().status, DirtStatus::Unprocessed);
    }

    #[tokio::test]
    async fn a_failing_detector_aborts_detection_on() {
        let (mock, ctx) = setup();
        mock.detector
            .fail_next_toggle(RobotError::Unavailable("camera unplugged".into()));
        let ran = run(on(&ctx), Userdata::new()).await;
        assert_eq!(ran.outcome, "aborted");
        assert!(!ctx.detection().is_running());
    }

    #[tokio::test]
    async fn preempting_the_machine_ends_the_collector() {
        let (mock, ctx) = setup();
        mock.navigator.set_default(Reply::hang());
        // DETECT then GO (which hangs): preempting the machine ends the collector as well.
        let machine = roomtour_core::StateMachine::builder("M")
            .outcomes(["done"])
            .add(
                "DETECT",
                on(&ctx),
                [("succeeded", "GO"), ("aborted", "done")],
            )
            .add(
                "GO",
                GoToNextUnprocessedRoom::new(Default::default(), ctx.clone()).unwrap(),
                [
                    ("succeeded", "done"),
                    ("no_rooms_left", "done"),
                    ("aborted", "done"),
                ],
            )
            .build()
            .unwrap();
        let handle = Executor::new(machine)
            .with_userdata(planned_userdata())
            .spawn()
            .unwrap();
        while mock.navigator.call_count() == 0 {
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
        assert!(ctx.detection().is_running());
        handle.preempt();
        let finished = handle.await.unwrap();
        assert_eq!(finished.outcome.unwrap(), Outcome::PREEMPTED);
        // The collector saw the cancellation and ended.
        tokio::time::timeout(Duration::from_secs(2), async {
            while ctx.detection().is_running() {
                tokio::time::sleep(Duration::from_millis(1)).await;
            }
        })
        .await
        .unwrap();
        mock.detector.emit(detection_at("dirt", 3.0, 2.0));
        let ran = run(off(&ctx), Userdata::new()).await;
        assert_eq!(ran.outcome, "succeeded");
        let dirt: DirtLedger = ran.userdata.get(&keys::DIRT).unwrap();
        assert!(
            dirt.spots.is_empty(),
            "nothing is collected after the preempt"
        );
    }
}

fn spot(id: u32, x: f64, y: f64) -> DirtSpot {
    DirtSpot {
        id,
        x,
        y,
        detections: 3,
        room: None,
        status: DirtStatus::Unprocessed,
        attempts: 0,
        verified: false,
    }
}

mod dirt {
    use super::*;

    fn go(ctx: &std::sync::Arc<MissionContext>) -> GoToNextUnprocessedDirt {
        GoToNextUnprocessedDirt::new(Default::default(), ctx.clone()).unwrap()
    }

    fn with_dirt(spots: Vec<DirtSpot>) -> Userdata {
        Userdata::new().with(&keys::DIRT, DirtLedger { spots })
    }

    #[tokio::test]
    async fn approaches_the_nearest_spot_facing_it() {
        let (mock, ctx) = setup();
        // The robot is at (2, 3); spot 2 is nearer by path than spot 1 behind the wall.
        let ran = run(
            go(&ctx),
            with_dirt(vec![spot(1, 6.0, 3.0), spot(2, 1.0, 1.5)]),
        )
        .await;
        assert_eq!(ran.outcome, "succeeded");
        assert_eq!(ran.userdata.get(&keys::CURRENT_DIRT).unwrap(), 2);
        let g = mock.navigator.goals()[0];
        assert!(
            ((g.x - 1.0).hypot(g.y - 1.5) - 0.6).abs() < 1e-6,
            "on the 0.6 m circle"
        );
        let facing = (1.5 - g.y).atan2(1.0 - g.x);
        assert!((facing - g.yaw).abs() < 1e-6, "facing the spot");
    }

    #[tokio::test]
    async fn a_spot_no_pose_reaches_is_unreached_and_the_next_is_tried() {
        let (mock, ctx) = setup();
        mock.navigator
            .on_goal(|g| g.x < 2.0, Reply::fail(nav_fail()));
        let ran = run(
            go(&ctx),
            with_dirt(vec![spot(1, 6.0, 3.0), spot(2, 1.0, 1.5)]),
        )
        .await;
        assert_eq!(ran.outcome, "succeeded");
        assert_eq!(ran.userdata.get(&keys::CURRENT_DIRT).unwrap(), 1);
        let dirt: DirtLedger = ran.userdata.get(&keys::DIRT).unwrap();
        assert_eq!(dirt.get(2).unwrap().status, DirtStatus::Unreached);
        assert_eq!(ran.count("dirt_unreached"), 1);
        // Three attempts at spot 2, then one at spot 1.
        assert_eq!(mock.navigator.call_count(), 4);
    }

    #[tokio::test]
    async fn no_dirt_left_when_every_spot_is_done() {
        let (mock, ctx) = setup();
        let mut s = spot(1, 3.0, 3.0);
        s.status = DirtStatus::Cleaned;
        let ran = run(go(&ctx), with_dirt(vec![s])).await;
        assert_eq!(ran.outcome, "no_dirt_left");
        let ran = run(go(&ctx), Userdata::new()).await;
        assert_eq!(ran.outcome, "no_dirt_left");
        assert_eq!(mock.navigator.call_count(), 0);
    }

    #[tokio::test]
    async fn clean_marks_cleaned_or_failed() {
        let (mock, ctx) = setup();
        let ud = with_dirt(vec![spot(1, 3.0, 3.0)]).with(&keys::CURRENT_DIRT, 1);
        let clean = || Clean::new(CleanParams::default(), ctx.clone()).unwrap();
        let ran = run(clean(), ud.clone()).await;
        assert_eq!(ran.outcome, "succeeded");
        let d: DirtLedger = ran.userdata.get(&keys::DIRT).unwrap();
        assert_eq!(d.get(1).unwrap().status, DirtStatus::Cleaned);
        assert_eq!(d.get(1).unwrap().attempts, 1);
        let goal = mock.cleaner.goals()[0];
        assert_eq!((goal.x, goal.y), (3.0, 3.0));

        mock.cleaner
            .push(Reply::fail(CleanError::Failed("brush stuck".into())));
        let ran = run(clean(), ud).await;
        assert_eq!(ran.outcome, "aborted");
        let d: DirtLedger = ran.userdata.get(&keys::DIRT).unwrap();
        assert_eq!(d.get(1).unwrap().status, DirtStatus::Failed);
        assert_eq!(ran.count("dirt_failed"), 1);
    }

    #[tokio::test]
    async fn clean_is_cancelled_by_preempt() {
        let (mock, ctx) = setup();
        mock.cleaner.set_default(Reply::hang());
        let ud = with_dirt(vec![spot(1, 3.0, 3.0)]).with(&keys::CURRENT_DIRT, 1);
        let handle = Executor::new(machine(Clean::new(CleanParams::default(), ctx).unwrap()))
            .with_userdata(ud)
            .spawn()
            .unwrap();
        until_called(1, || mock.cleaner.call_count()).await;
        preempted(handle).await;
        assert!(matches!(
            mock.cleaner.calls()[0].end,
            Some(roomtour_core::action::ActionEnd::Canceled)
        ));
    }

    fn verify(ctx: &std::sync::Arc<MissionContext>) -> GoToInspectLocation {
        GoToInspectLocation::new(Default::default(), ctx.clone()).unwrap()
    }

    fn cleaned_spot() -> Userdata {
        let mut s = spot(1, 3.0, 3.0);
        s.status = DirtStatus::Cleaned;
        s.attempts = 1;
        with_dirt(vec![s]).with(&keys::CURRENT_DIRT, 1)
    }

    #[tokio::test]
    async fn looking_again_and_seeing_nothing_verifies_the_spot() {
        let (mock, ctx) = setup();
        let ran = run(verify(&ctx), cleaned_spot()).await;
        assert_eq!(ran.outcome, "cleaned");
        let d: DirtLedger = ran.userdata.get(&keys::DIRT).unwrap();
        assert!(d.get(1).unwrap().verified);
        assert_eq!(d.get(1).unwrap().status, DirtStatus::Cleaned);
        let g = mock.navigator.goals()[0];
        assert!(((g.x - 3.0).hypot(g.y - 3.0) - 1.2).abs() < 1e-6);
        // Detection was switched on to look and off again.
        assert_eq!(mock.detector.toggles(), [true, false]);
    }

    /// Emits a dirt detection at (3, 3) while the look goal is being driven.
    async fn seen_while_driving(mock: &roomtour_adapters::mock::MockRobot) {
        mock.navigator
            .push(Reply::succeed().after(Duration::from_millis(50)));
        let m = mock.clone();
        let before = m.navigator.call_count();
        tokio::spawn(async move {
            while m.navigator.call_count() == before {
                tokio::time::sleep(Duration::from_millis(1)).await;
            }
            assert!(m.detector.emit(detection_at("dirt", 3.05, 3.0)));
        });
    }

    #[tokio::test]
    async fn still_seen_goes_back_to_unprocessed_then_fails() {
        let (mock, ctx) = setup();
        seen_while_driving(&mock).await;
        let ran = run(verify(&ctx), cleaned_spot()).await;
        assert_eq!(ran.outcome, "dirty");
        let mut d: DirtLedger = ran.userdata.get(&keys::DIRT).unwrap();
        assert_eq!(d.get(1).unwrap().status, DirtStatus::Unprocessed);
        // Second attempt: still there, now it has failed.
        d.get_mut(1).unwrap().attempts = 2;
        d.get_mut(1).unwrap().status = DirtStatus::Cleaned;
        seen_while_driving(&mock).await;
        let ran = run(
            verify(&ctx),
            Userdata::new()
                .with(&keys::DIRT, d)
                .with(&keys::CURRENT_DIRT, 1),
        )
        .await;
        assert_eq!(ran.outcome, "dirty");
        let d: DirtLedger = ran.userdata.get(&keys::DIRT).unwrap();
        assert_eq!(d.get(1).unwrap().status, DirtStatus::Failed);
        assert_eq!(ran.count("dirt_failed"), 1);
    }
}

mod change_tool {
    use super::*;

    fn params(marker: Option<&str>, wagon: Option<[f64; 2]>) -> ChangeToolParams {
        serde_json::from_value(serde_json::json!({
            "tool": "vacuum",
            "wagon_marker": marker,
            "wagon": wagon,
        }))
        .unwrap()
    }

    fn markers() -> MarkerList {
        MarkerList {
            markers: vec![Marker {
                label: "marker/wagon".into(),
                pose: Pose2D::new(1.0, 5.0, 0.0),
                detections: 4,
            }],
        }
    }

    #[tokio::test]
    async fn drives_to_the_wagon_marker_and_changes_the_tool() {
        let (mock, ctx) = setup();
        let state = ChangeTool::new(params(Some("marker/wagon"), None), ctx).unwrap();
        let ran = run(state, Userdata::new().with(&keys::MARKERS, markers())).await;
        assert_eq!(ran.outcome, "succeeded");
        assert_eq!(ran.userdata.get(&keys::TOOL).unwrap(), "vacuum");
        let g = mock.navigator.goals()[0];
        assert!(((g.x - 1.0).hypot(g.y - 5.0) - 0.7).abs() < 1e-6);
        assert_eq!(mock.tools.goals(), ["vacuum"]);
        assert_eq!(ran.count("tool_changed"), 1);
    }

    #[tokio::test]
    async fn falls_back_to_the_given_position_when_the_marker_was_never_seen() {
        let (mock, ctx) = setup();
        let state = ChangeTool::new(params(Some("marker/other"), Some([8.0, 1.0])), ctx).unwrap();
        let ran = run(state, Userdata::new().with(&keys::MARKERS, markers())).await;
        assert_eq!(ran.outcome, "succeeded");
        let g = mock.navigator.goals()[0];
        assert!(((g.x - 8.0).hypot(g.y - 1.0) - 0.7).abs() < 1e-6);
    }

    #[tokio::test]
    async fn unknown_wagon_or_failed_change_aborts() {
        let (mock, ctx) = setup();
        let state = ChangeTool::new(params(Some("marker/other"), None), ctx.clone()).unwrap();
        let ran = run(state, Userdata::new().with(&keys::MARKERS, markers())).await;
        assert_eq!(ran.outcome, "aborted");
        assert_eq!(mock.navigator.call_count(), 0);

        mock.tools
            .push(Reply::fail(ToolError::UnknownTool("vacuum".into())));
        let state = ChangeTool::new(params(None, Some([8.0, 1.0])), ctx.clone()).unwrap();
        let ran = run(state, Userdata::new()).await;
        assert_eq!(ran.outcome, "aborted");
        assert!(ran.userdata.get(&keys::TOOL).is_err());

        // Neither a marker nor a position: refused when built.
        let e = ChangeTool::new(params(None, None), ctx).err().unwrap();
        assert_eq!(e.field, "wagon");
    }

    #[test]
    fn params_refuse_unknown_fields() {
        let e = serde_json::from_value::<ChangeToolParams>(serde_json::json!({
            "tool": "vacuum", "wagon": [1.0, 2.0], "speed": 3
        }))
        .unwrap_err();
        assert!(e.to_string().contains("unknown field `speed`"), "{e}");
    }
}

mod go_to_start {
    use super::*;
    use roomtour_core::State;

    fn state(ctx: &std::sync::Arc<MissionContext>, params: GoToStartParams) -> GoToStart {
        GoToStart::new(params, ctx.clone()).unwrap()
    }

    #[tokio::test]
    async fn drives_back_to_the_plans_start_pose() {
        let (mock, ctx) = setup();
        let ran = run(state(&ctx, GoToStartParams::default()), planned_userdata()).await;
        assert_eq!(ran.outcome, "succeeded");
        let goals = mock.navigator.goals();
        assert_eq!(goals.len(), 1);
        assert_eq!((goals[0].x, goals[0].y), (2.0, 3.0), "room_plan's start");
        assert_eq!(ran.count("returned"), 1);
        assert_eq!(ran.count("return_failed"), 0);
    }

    #[tokio::test]
    async fn tries_poses_next_to_the_start_then_reports_the_failure() {
        let (mock, ctx) = setup();
        // The start itself is taken; a spot next to it is fine.
        mock.navigator.on_goal(
            |g| (g.x - 2.0).hypot(g.y - 3.0) < 1e-6,
            Reply::fail(nav_fail()),
        );
        let ran = run(state(&ctx, GoToStartParams::default()), planned_userdata()).await;
        assert_eq!(ran.outcome, "succeeded");
        let goals = mock.navigator.goals();
        assert_eq!(goals.len(), 2);
        assert!(((goals[1].x - 2.0).hypot(goals[1].y - 3.0) - 0.5).abs() < 1e-6);

        // Nothing around the given pose can be reached: aborted, and said so.
        let (mock, ctx) = setup();
        mock.navigator.set_default(Reply::fail(nav_fail()));
        let params = GoToStartParams {
            pose: Some([7.0, 2.0, 0.0]),
            attempts: 2,
            ..GoToStartParams::default()
        };
        let ran = run(state(&ctx, params), Userdata::new()).await;
        assert_eq!(ran.outcome, "aborted");
        assert_eq!(
            mock.navigator.call_count(),
            3,
            "the pose and two next to it"
        );
        assert_eq!(ran.count("return_failed"), 1);
        assert_eq!(ran.count("returned"), 0);
    }

    #[test]
    fn parameters_are_checked() {
        let (_, ctx) = setup();
        let bad = GoToStartParams {
            tolerance_m: 0.0,
            ..GoToStartParams::default()
        };
        assert_eq!(
            GoToStart::new(bad, ctx.clone()).err().unwrap().field,
            "tolerance_m"
        );
        let bad = GoToStartParams {
            pose: Some([f64::NAN, 0.0, 0.0]),
            ..GoToStartParams::default()
        };
        assert_eq!(
            GoToStart::new(bad, ctx.clone()).err().unwrap().field,
            "pose"
        );
        let given = GoToStartParams {
            pose: Some([1.0, 2.0, 0.0]),
            ..GoToStartParams::default()
        };
        assert!(
            GoToStart::new(given, ctx.clone())
                .unwrap()
                .input_keys()
                .is_empty()
        );
        let default = GoToStart::new(GoToStartParams::default(), ctx).unwrap();
        assert_eq!(default.input_keys()[0].name(), "room_plan");
    }
}
