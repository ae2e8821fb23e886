//! `roomtour run MISSION --robots N` (or a world with `robots:`): several simulated robots in
//! one world ([`Fleet`]), each running its own instance of the mission (its own userdata and
//! mission context) on one current-thread runtime and one simulated clock, sharing a
//! [`FleetLedger`] of rooms. The report is the merged mission report plus its `fleet` section.

use std::path::Path;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use roomtour_adapters::sim::{Fleet, SimConfig, World};
use roomtour_behaviors::fleet::DEFAULT_WORK_S_PER_M2;
use roomtour_behaviors::fleet::ledger::{FleetLedger, Pricing};
use roomtour_behaviors::map::{LoadOptions, load_map, load_map_bytes};
use roomtour_behaviors::mission::{DirtLedger, RoomLedger, RoomPlan};
use roomtour_behaviors::states::{FleetSeat, MissionContext, MissionSettings, keys};
use roomtour_core::limits::MAX_MISSION_CELLS;
use roomtour_core::{Controller, Executor, Userdata};

use super::CliError;
use super::run::{
    Args, DEFAULT_MAP, Nav, check_options, check_outputs, load_world, outcome_reason,
    print_summary, write_json,
};
use crate::mission::catalog;
use crate::mission::load::load_with;
use crate::mission::registry::Env;
use crate::output::fleet_report::{FleetReport, FleetRobotReport, Reallocation};
use crate::output::report::{Report, RoomStatus, SimReport, count_found};

/// The built-in map (as in `run`).
const DEFAULT_MAP_YAML: &str = include_str!("../../maps/default-building.yaml");
const DEFAULT_MAP_IMAGE: &[u8] = include_bytes!("../../maps/default-building.pgm");

/// Whether `run` is a fleet run: `--robots` given, or the world names robots. Options a fleet
/// run does not support are refused here (invalid input).
pub fn wanted(args: &Args) -> Result<bool, CliError> {
    let world_names_robots = match &args.world {
        Some(p) if args.robots.is_none() => World::load(p).is_ok_and(|w| !w.robots.is_empty()),
        _ => false,
    };
    if args.robots.is_none() && !world_names_robots {
        return Ok(false);
    }
    if args.robots == Some(0) {
        return Err(CliError::Input(
            "--robots 0: a fleet needs at least one robot".into(),
        ));
    }
    for (flag, given) in [
        ("--nav mock/ros2", args.nav != Nav::Sim),
        ("--journal", args.journal.is_some()),
        ("--trace", args.trace.is_some()),
        ("--viewer", args.viewer.options().is_some()),
        ("--scenario", args.scenario.is_some()),
    ] {
        if given {
            return Err(CliError::Input(format!(
                "{flag} is not supported with several robots (--robots or a world's `robots:`): the fleet runs in the simulator, without journal, trace or viewer"
            )));
        }
    }
    Ok(true)
}

/// What one robot's run left.
struct RobotRun {
    outcome: String,
    reason: Option<String>,
    userdata: Userdata,
}

/// Runs the fleet.
pub fn run(args: &Args) -> Result<(), CliError> {
    // One thread: the robots take turns in a fixed order, so a seed replays exactly.
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start the runtime: {e}")))?;
    runtime.block_on(run_async(args))
}

fn input(e: impl std::fmt::Display) -> CliError {
    CliError::Input(e.to_string())
}

async fn run_async(args: &Args) -> Result<(), CliError> {
    let started = Instant::now();
    check_options(args)?;
    check_outputs(args)?;
    let map_options = LoadOptions {
        max_cells: MAX_MISSION_CELLS,
        ..LoadOptions::default()
    };
    let map = match &args.map {
        Some(path) => load_map(path, &map_options),
        None => load_map_bytes(
            Path::new(DEFAULT_MAP),
            DEFAULT_MAP_YAML,
            DEFAULT_MAP_IMAGE,
            &map_options,
        ),
    }
    .map_err(input)?;
    let world = load_world(args, &map)?;
    let fleet = Fleet::new(
        map.clone(),
        world.clone(),
        SimConfig {
            speed: args.speed.unwrap_or_default(),
            seed: args.seed,
        },
        args.robots,
    )
    .map_err(|e| match &args.world {
        Some(w) => CliError::Input(format!("{}: {e}", w.display())),
        None => input(e),
    })?;
    let (report, userdata) = run_fleet(args, &fleet, &world, started).await?;
    print_summary(&report, None);
    if let Some(p) = &args.report {
        write_json(p, &report)?;
    }
    if let Some(p) = &args.picture {
        crate::output::fleet_picture::draw(p, &map, &userdata, &fleet, &report)
            .map_err(|e| CliError::Failed(format!("picture {}: {e}", p.display())))?;
    }
    if report.outcome == "succeeded" {
        Ok(())
    } else {
        Err(CliError::Failed(match &report.outcome_reason {
            Some(reason) => format!("mission ended with outcome `{}`: {reason}", report.outcome),
            None => format!("mission ended with outcome `{}`", report.outcome),
        }))
    }
}

/// Runs every robot's mission to its end; returns the merged report and userdata (the first
/// robot's plan with the merged room and dirt ledgers).
pub async fn run_fleet(
    args: &Args,
    fleet: &Fleet,
    world: &World,
    started: Instant,
) -> Result<(Report, Userdata), CliError> {
    let link = fleet.link().clone();
    let n = fleet.robots().len();
    let starts: Vec<(f64, f64)> = fleet
        .robots()
        .iter()
        .map(|r| {
            let p = r.pose();
            (p.x, p.y)
        })
        .collect();
    let ledger = Arc::new(FleetLedger::new(
        starts,
        Pricing {
            speed_mps: world.robot.max_linear_m_s,
            work_s_per_m2: DEFAULT_WORK_S_PER_M2,
        },
    ));
    let seed = args.seed.unwrap_or(0);
    let registry = catalog::standard();
    let mut handles = Vec::with_capacity(n);
    let mut controllers: Vec<Controller> = Vec::with_capacity(n);
    for (i, sim) in fleet.robots().iter().enumerate() {
        let robot = sim.robot();
        let settings = MissionSettings {
            robot_radius_m: sim.world().robot.radius_m,
            seed,
            camera: sim.world().robot.camera.model,
        };
        let seat = FleetSeat {
            ledger: ledger.clone(),
            robot: i,
        };
        let env = Env {
            mission: MissionContext::in_fleet(robot.clone(), settings, seat),
            robot,
        };
        let (_, mission) = load_with(&args.mission, &args.include_path, &registry, &env, None)
            .map_err(|d| super::invalid_mission(&args.mission, &d))?;
        let executor = Executor::new(mission.root)
            .with_name(format!("{}/{}", link.names()[i], mission.name))
            .with_userdata(mission.userdata)
            .with_clock(fleet.clock());
        let handle = executor
            .spawn()
            .map_err(|e| CliError::Input(format!("{}: {e}", args.mission.display())))?;
        controllers.push(handle.controller());
        handles.push(handle);
    }
    // A lost robot's rooms go back to auction; its mission is stopped.
    let moves = Arc::new(Mutex::new(Vec::<Reallocation>::new()));
    {
        let ledger = ledger.clone();
        let moves = moves.clone();
        let names = link.names().to_vec();
        link.on_loss(Box::new(move |robot, at_s, poses| {
            let reason = format!("{} lost (failures.robot_loss)", names[robot]);
            for m in ledger.robot_lost(robot, at_s, poses, &reason) {
                moves
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .push(Reallocation {
                        room: m.room,
                        from: names[m.from].clone(),
                        to: names[m.to].clone(),
                        at_s: m.at_s,
                        reason: m.reason,
                    });
            }
            controllers[robot].preempt();
        }));
    }
    let mut tasks = Vec::with_capacity(n);
    for (i, handle) in handles.into_iter().enumerate() {
        let link = link.clone();
        tasks.push(tokio::spawn(async move {
            let finished = handle.await;
            link.finish(i);
            finished
        }));
    }
    let mut runs = Vec::with_capacity(n);
    for (i, task) in tasks.into_iter().enumerate() {
        let finished = task
            .await
            .map_err(|e| CliError::Failed(format!("robot {}: {e}", link.names()[i])))?
            .map_err(|e| {
                CliError::Failed(format!("robot {}: mission aborted: {e}", link.names()[i]))
            })?;
        let outcome = match &finished.outcome {
            Ok(o) => o.to_string(),
            Err(e) => {
                eprintln!("roomtour: {}: the mission failed: {e}", link.names()[i]);
                "error".to_string()
            }
        };
        runs.push(RobotRun {
            outcome,
            reason: outcome_reason(&finished),
            userdata: finished.userdata,
        });
    }
    let moves = moves.lock().unwrap_or_else(PoisonError::into_inner).clone();
    Ok(merge(
        fleet,
        &ledger,
        runs,
        moves,
        started.elapsed().as_secs_f64(),
    ))
}

/// Rank of a room's status when robots' ledgers are merged: the furthest any robot got.
fn rank(s: RoomStatus) -> u8 {
    match s {
        RoomStatus::NotAttempted => 0,
        RoomStatus::Unreachable => 1,
        RoomStatus::Incomplete => 2,
        RoomStatus::Inspected => 3,
    }
}

/// The fleet's report: rooms at the furthest status any robot got them to, the fleet's dirt
/// (every spot any robot found, once), the simulator's fleet ground truth, the outcome of the robots that were not
/// lost (`succeeded` only when all of them succeeded), and the `fleet` section.
fn merge(
    fleet: &Fleet,
    ledger: &FleetLedger,
    runs: Vec<RobotRun>,
    moves: Vec<Reallocation>,
    wall_time_s: f64,
) -> (Report, Userdata) {
    let link = fleet.link();
    let reports: Vec<Report> = runs
        .iter()
        .map(|r| Report::from_userdata(&r.outcome, r.reason.clone(), &r.userdata, None, 0.0))
        .collect();
    let mut rooms = reports.first().map(|r| r.rooms.clone()).unwrap_or_default();
    for room in &mut rooms {
        for r in &reports {
            if let Some(other) = r.rooms.iter().find(|o| o.id == room.id)
                && rank(other.status) > rank(room.status)
            {
                *room = other.clone();
            }
        }
    }
    // The fleet's dirt: every spot any robot found, once, as the robot that last held it
    // left it (a robot whose mission ended while it held a spot settles it here).
    let finds = ledger.finds();
    for (i, run) in runs.iter().enumerate() {
        if let Ok(own) = run.userdata.get_ref::<DirtLedger>("dirt") {
            finds.settle(i, own);
        }
    }
    let fleet_dirt = finds.dirt();
    let mut dirt_userdata = Userdata::new();
    dirt_userdata.insert(&keys::DIRT, fleet_dirt.clone());
    let dirt = Report::from_userdata("", None, &dirt_userdata, None, 0.0).dirt;
    let truth = fleet.report();
    let true_spots: Vec<(f64, f64)> = fleet.robots()[0]
        .ground_truth()
        .dirt
        .iter()
        .map(|d| (d.x, d.y))
        .collect();
    let seen: Vec<(f64, f64)> = dirt.iter().map(|s| (s.x, s.y)).collect();
    let sim = SimReport {
        dirt_total: u32::try_from(truth.dirt_total).unwrap_or(u32::MAX),
        dirt_found: count_found(&true_spots, &seen),
        dirt_cleaned: u32::try_from(truth.dirt_cleaned).unwrap_or(u32::MAX),
        coverage: truth.coverage,
        path_length_m: truth.path_length_m,
        sim_time_s: truth.sim_time_s,
    };
    let finished = ledger.finished();
    let mut robots = Vec::with_capacity(runs.len());
    for (i, (run, report)) in runs.iter().zip(&reports).enumerate() {
        let lost_at_s = link.lost_at_s(i);
        let inspected: Vec<u32> = finished[i]
            .iter()
            .copied()
            .filter(|id| {
                report
                    .rooms
                    .iter()
                    .any(|r| r.id == *id && r.status == RoomStatus::Inspected)
            })
            .collect();
        robots.push(FleetRobotReport {
            name: link.names()[i].clone(),
            outcome: if lost_at_s.is_some() {
                "lost".to_string()
            } else {
                run.outcome.clone()
            },
            rooms: inspected,
            path_length_m: fleet.robots()[i].report().path_length_m,
            busy_s: link.busy_s(i),
            finish_s: lost_at_s.or(link.finished_s(i)).unwrap_or(truth.sim_time_s),
            lost_at_s,
        });
    }
    let makespan_s = robots.iter().map(|r| r.finish_s).fold(0.0, f64::max);
    let failed = runs
        .iter()
        .zip(&robots)
        .find(|(r, rep)| rep.lost_at_s.is_none() && r.outcome != "succeeded");
    let (outcome, outcome_reason) = match failed {
        Some((r, rep)) => (
            r.outcome.clone(),
            Some(format!(
                "{}: {}",
                rep.name,
                r.reason.clone().unwrap_or_else(|| r.outcome.clone())
            )),
        ),
        None if robots.iter().all(|r| r.lost_at_s.is_some()) => (
            "failed".to_string(),
            Some("every robot of the fleet was lost".to_string()),
        ),
        None => ("succeeded".to_string(), None),
    };
    let report = Report {
        outcome,
        outcome_reason,
        rooms: rooms.clone(),
        dirt,
        sim: Some(sim),
        wall_time_s,
        fleet: Some(FleetReport {
            robots,
            makespan_s,
            reallocations: moves,
            overlaps: Some(link.overlaps()),
        }),
    };
    // The picture's userdata: robot 1's plan, every robot's rooms and dirt merged.
    let mut userdata = Userdata::new();
    if let Some(first) = runs.first()
        && let Ok(plan) = first.userdata.get_ref::<RoomPlan>("room_plan")
    {
        userdata.insert(&keys::ROOM_PLAN, plan.clone());
    }
    let mut merged = runs
        .first()
        .and_then(|r| r.userdata.get_ref::<RoomLedger>("rooms").ok().cloned())
        .unwrap_or_default();
    for rec in &mut merged.rooms {
        for run in &runs {
            if let Ok(l) = run.userdata.get_ref::<RoomLedger>("rooms")
                && let Some(other) = l.rooms.iter().find(|o| o.id == rec.id)
                && rank(RoomStatus::of(other.status)) > rank(RoomStatus::of(rec.status))
            {
                *rec = other.clone();
            }
        }
    }
    userdata.insert(&keys::ROOMS, merged);
    userdata.insert(&keys::DIRT, fleet_dirt);
    (report, userdata)
}
