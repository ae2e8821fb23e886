//! The fleet ledger: the rooms of one building shared by the robots of a fleet, each running
//! its own mission. The first robot that asks for a room allocates them all ([`allocate`],
//! from the robots' starts, with the path-distance matrix on the inflated map and a work
//! estimate per room); each robot then takes the next room of *its* share, and a room is
//! claimed by one robot at a time. When a robot is lost ([`FleetLedger::robot_lost`]) the rooms
//! it had not finished are auctioned again among the robots still working, from where they
//! stand, and each move is recorded. What the robots find (markers, dirt) is shared in
//! [`FleetFinds`].

use std::collections::{BTreeMap, VecDeque};
use std::sync::{Mutex, MutexGuard, PoisonError};

use roomtour_robot::Pose2D;

use super::finds::FleetFinds;
use super::{FleetProblem, allocate, exact};
use crate::inflation::InflatedMap;
use crate::mission::RoomPlan;
use crate::tour::matrix::{MatrixOptions, path_matrix};

/// One room moved from one robot to another.
#[derive(Debug, Clone, PartialEq)]
pub struct RoomMove {
    /// The room's id.
    pub room: u32,
    /// The robot that had it (index).
    pub from: usize,
    /// The robot that got it (index).
    pub to: usize,
    /// When (simulated s).
    pub at_s: f64,
    /// Why.
    pub reason: String,
}

/// How the rooms are priced for the allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pricing {
    /// The robots' driving speed, m/s.
    pub speed_mps: f64,
    /// Work time per m² of a room's floor, s.
    pub work_s_per_m2: f64,
}

struct Rooms {
    ids: Vec<u32>,
    centres: Vec<(f64, f64)>,
    work_s: Vec<f64>,
}

#[derive(Default)]
struct LedgerState {
    rooms: Option<Rooms>,
    queues: Vec<VecDeque<u32>>,
    /// The room each robot works on now.
    current: Vec<Option<u32>>,
    /// Rooms finished, and by whom.
    done: BTreeMap<u32, usize>,
    /// Each robot's finished rooms, in order.
    finished: Vec<Vec<u32>>,
    /// Robots out of the room loop: lost, or told there is nothing left.
    out: Vec<bool>,
    moves: Vec<RoomMove>,
    /// The inflated map the rooms were allocated on (for the re-auction).
    map: Option<std::sync::Arc<InflatedMap>>,
}

/// The rooms shared by a fleet (see the module documentation).
pub struct FleetLedger {
    starts: Vec<(f64, f64)>,
    pricing: Pricing,
    state: Mutex<LedgerState>,
    finds: FleetFinds,
}

impl std::fmt::Debug for FleetLedger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FleetLedger")
            .field("robots", &self.starts.len())
            .finish_non_exhaustive()
    }
}

impl FleetLedger {
    /// A ledger for robots starting at `starts` (map frame, m), priced by `pricing`.
    pub fn new(starts: Vec<(f64, f64)>, pricing: Pricing) -> Self {
        let n = starts.len();
        Self {
            starts,
            pricing,
            state: Mutex::new(LedgerState {
                queues: vec![VecDeque::new(); n],
                current: vec![None; n],
                finished: vec![Vec::new(); n],
                out: vec![false; n],
                ..LedgerState::default()
            }),
            finds: FleetFinds::default(),
        }
    }

    /// The markers and dirt the fleet's robots found.
    pub fn finds(&self) -> &FleetFinds {
        &self.finds
    }

    fn lock(&self) -> MutexGuard<'_, LedgerState> {
        // Every update keeps the ledger consistent before it can panic.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Robot `robot` is done with its current room (inspected or found unreachable) and asks
    /// for the next one of its share, which it then holds; `None` when its share is empty or it
    /// is lost. The first call allocates every room of `plan` on `map`.
    pub fn next_room(
        &self,
        robot: usize,
        plan: &RoomPlan,
        map: &std::sync::Arc<InflatedMap>,
    ) -> Option<u32> {
        let mut s = self.lock();
        if s.rooms.is_none() {
            self.allocate_all(&mut s, plan, map);
        }
        if robot >= s.queues.len() {
            return None;
        }
        if let Some(room) = s.current[robot].take() {
            s.done.insert(room, robot);
            s.finished[robot].push(room);
        }
        if s.out[robot] {
            return None;
        }
        while let Some(room) = s.queues[robot].pop_front() {
            let taken = s.done.contains_key(&room) || s.current.contains(&Some(room));
            if !taken {
                s.current[robot] = Some(room);
                return Some(room);
            }
        }
        s.out[robot] = true;
        None
    }

    fn allocate_all(
        &self,
        s: &mut LedgerState,
        plan: &RoomPlan,
        map: &std::sync::Arc<InflatedMap>,
    ) {
        let rooms: Vec<_> = plan
            .rooms
            .iter()
            .filter(|r| !plan.unreachable.contains(&r.id))
            .collect();
        let rooms = Rooms {
            ids: rooms.iter().map(|r| r.id).collect(),
            centres: rooms.iter().map(|r| r.centre).collect(),
            work_s: rooms
                .iter()
                .map(|r| r.area_m2 * self.pricing.work_s_per_m2)
                .collect(),
        };
        let robots: Vec<usize> = (0..self.starts.len()).collect();
        let all: Vec<usize> = (0..rooms.ids.len()).collect();
        let queues = self.split(map, &rooms, &robots, &self.starts, &all);
        for (r, q) in robots.iter().zip(queues) {
            s.queues[*r] = q.into_iter().map(|i| rooms.ids[i]).collect();
        }
        s.rooms = Some(rooms);
        s.map = Some(map.clone());
    }

    /// Splits rooms `which` (indices into `rooms`) among `robots` standing at `at`; falls back
    /// to plan order on robot `robots[0]` when the matrix cannot be made.
    fn split(
        &self,
        map: &InflatedMap,
        rooms: &Rooms,
        robots: &[usize],
        at: &[(f64, f64)],
        which: &[usize],
    ) -> Vec<Vec<usize>> {
        let mut points: Vec<(f64, f64)> = at.to_vec();
        points.extend(which.iter().map(|&i| rooms.centres[i]));
        let work: Vec<f64> = which.iter().map(|&i| rooms.work_s[i]).collect();
        let options = MatrixOptions::for_resolution(map.resolution());
        let problem = path_matrix(map, &points, options).ok().and_then(|pm| {
            FleetProblem::new(pm.matrix, robots.len(), work, self.pricing.speed_mps).ok()
        });
        let mut out = vec![Vec::new(); robots.len()];
        match problem {
            Some(p) => {
                let a = allocate(&p, exact::MAX_ROOMS);
                for (k, t) in a.tours.into_iter().enumerate() {
                    out[k] = t.rooms.into_iter().map(|i| which[i]).collect();
                }
                // Rooms no robot reaches stay in the first robot's share: it reports them.
                out[0].extend(a.unreachable.into_iter().map(|i| which[i]));
            }
            None => out[0] = which.to_vec(),
        }
        out
    }

    /// Robot `robot` is lost at `at_s`: the room it was in and the rest of its share go back
    /// to auction among the robots still working, from `poses` (every robot's pose; `None`
    /// for robots out of the world); the dirt spots it held are free again. Returns the moves.
    pub fn robot_lost(
        &self,
        robot: usize,
        at_s: f64,
        poses: &[Option<Pose2D>],
        reason: &str,
    ) -> Vec<RoomMove> {
        self.finds.release(robot);
        let mut s = self.lock();
        if robot >= s.out.len() {
            return Vec::new();
        }
        s.out[robot] = true;
        let mut orphans: Vec<u32> = s.current[robot].take().into_iter().collect();
        orphans.extend(s.queues[robot].drain(..));
        let (Some(rooms), Some(map)) = (s.rooms.as_ref(), s.map.clone()) else {
            return Vec::new();
        };
        let survivors: Vec<usize> = (0..s.out.len())
            .filter(|&r| !s.out[r] && poses.get(r).copied().flatten().is_some())
            .collect();
        if orphans.is_empty() || survivors.is_empty() {
            return Vec::new();
        }
        let index = |id: u32| rooms.ids.iter().position(|&x| x == id);
        // The survivors' remaining shares and the orphans, auctioned again together.
        let mut which: Vec<usize> = Vec::new();
        for &r in &survivors {
            which.extend(s.queues[r].iter().filter_map(|&id| index(id)));
        }
        which.extend(orphans.iter().filter_map(|&id| index(id)));
        let at: Vec<(f64, f64)> = survivors
            .iter()
            .map(|&r| poses[r].map_or(self.starts[r], |p| (p.x, p.y)))
            .collect();
        let queues = self.split(&map, rooms, &survivors, &at, &which);
        let ids = rooms.ids.clone();
        let mut moves = Vec::new();
        for (k, q) in queues.into_iter().enumerate() {
            let to = survivors[k];
            for &i in &q {
                if orphans.contains(&ids[i]) {
                    moves.push(RoomMove {
                        room: ids[i],
                        from: robot,
                        to,
                        at_s,
                        reason: reason.to_string(),
                    });
                }
            }
            s.queues[to] = q.into_iter().map(|i| ids[i]).collect();
        }
        moves.sort_by_key(|m| m.room);
        s.moves.extend(moves.iter().cloned());
        moves
    }

    /// Each robot's finished rooms, in the order it finished them.
    pub fn finished(&self) -> Vec<Vec<u32>> {
        self.lock().finished.clone()
    }

    /// The room each robot holds now.
    pub fn current(&self) -> Vec<Option<u32>> {
        self.lock().current.clone()
    }

    /// Every room moved so far, in order.
    pub fn moves(&self) -> Vec<RoomMove> {
        self.lock().moves.clone()
    }

    /// Each robot's share as allocated now (rooms not yet taken).
    pub fn shares(&self) -> Vec<Vec<u32>> {
        self.lock()
            .queues
            .iter()
            .map(|q| q.iter().copied().collect())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use std::sync::Arc;

    use roomtour_robot::Pose2D;
    use roomtour_robot::grid::{Cell, OccupancyGrid};

    use super::{FleetLedger, Pricing};
    use crate::inflation::{InflatedMap, InflationOptions};
    use crate::mission::{BoxM, PlannedRoom, RoomLabels, RoomPlan};

    /// An open 20 m × 4 m hall with six "rooms" along it (centres 1.5, 4.5, ... 16.5 m).
    fn hall() -> (RoomPlan, Arc<InflatedMap>) {
        let mut map = OccupancyGrid::filled(200, 40, Cell::Free, 0.1, Pose2D::default()).unwrap();
        for (c, r) in (0..200).flat_map(|c| (0..40).map(move |r| (c, r))) {
            if c == 0 || r == 0 || c == 199 || r == 39 {
                map.set(c, r, Cell::Occupied);
            }
        }
        let rooms = (0..6)
            .map(|i| PlannedRoom {
                id: i + 1,
                centre: (1.5 + 3.0 * f64::from(i), 2.0),
                area_m2: 12.0,
                bbox: BoxM {
                    min_x: 3.0 * f64::from(i),
                    min_y: 0.0,
                    max_x: 3.0 * f64::from(i) + 3.0,
                    max_y: 4.0,
                },
                neighbours: Vec::new(),
            })
            .collect();
        let labels = RoomLabels::new(200, 40, *map.transform(), vec![0; 200 * 40]).unwrap();
        let plan = RoomPlan {
            rooms,
            unreachable: Vec::new(),
            tour_length_m: 0.0,
            start: Pose2D::default(),
            method: "test".into(),
            labels,
        };
        let inflated = InflatedMap::new(&map, InflationOptions::default()).unwrap();
        (plan, Arc::new(inflated))
    }

    const PRICING: Pricing = Pricing {
        speed_mps: 0.5,
        work_s_per_m2: 1.0,
    };

    #[test]
    fn each_room_goes_to_one_robot_once() {
        let (plan, map) = hall();
        // One robot at each end of the hall: each takes the rooms on its side.
        let ledger = FleetLedger::new(vec![(1.0, 2.0), (19.0, 2.0)], PRICING);
        let mut got = vec![Vec::new(), Vec::new()];
        loop {
            let a = ledger.next_room(0, &plan, &map);
            let b = ledger.next_room(1, &plan, &map);
            got[0].extend(a);
            got[1].extend(b);
            if a.is_none() && b.is_none() {
                break;
            }
        }
        let mut all: Vec<u32> = got.concat();
        all.sort_unstable();
        assert_eq!(all, vec![1, 2, 3, 4, 5, 6], "{got:?}");
        assert!(got[0].iter().all(|&id| id <= 3), "{got:?}");
        assert!(got[1].iter().all(|&id| id >= 4), "{got:?}");
        assert_eq!(ledger.finished(), got);
        assert!(ledger.moves().is_empty());
    }

    #[test]
    fn a_lost_robot_s_rooms_are_auctioned_again() {
        let (plan, map) = hall();
        let ledger = FleetLedger::new(vec![(1.0, 2.0), (19.0, 2.0)], PRICING);
        let first = ledger.next_room(1, &plan, &map).unwrap();
        let poses = [Some(Pose2D::new(5.0, 2.0, 0.0)), None];
        let moves = ledger.robot_lost(1, 30.0, &poses, "r2 lost");
        // Robot 2's room in hand and the rest of its share went to robot 1.
        assert_eq!(moves.len(), 3, "{moves:?}");
        assert!(moves.iter().any(|m| m.room == first));
        assert!(
            moves
                .iter()
                .all(|m| m.from == 1 && m.to == 0 && m.at_s == 30.0)
        );
        assert_eq!(ledger.next_room(1, &plan, &map), None);
        let mut rest = Vec::new();
        while let Some(id) = ledger.next_room(0, &plan, &map) {
            rest.push(id);
        }
        rest.sort_unstable();
        assert_eq!(rest, vec![1, 2, 3, 4, 5, 6]);
        // The lost robot finished nothing.
        assert!(ledger.finished()[1].is_empty());
    }
}
