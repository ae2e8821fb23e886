//! What the robots of a fleet found, known to all of them: the markers any robot saw and the
//! dirt spots any robot found, each spot claimed by one robot at a time (the one going for it)
//! and settled once.
//!
//! Every robot merges what its detection collected here ([`FleetFinds::absorb`]) and mirrors
//! the fleet's spots into its own `dirt` userdata, so the ids are the fleet's. A claim is held
//! from the moment a robot picks a spot until it asks for the next one (it then reports what it
//! made of the spot, [`FleetFinds::settle`]), or until it stops or is lost
//! ([`FleetFinds::release`]).

use std::collections::BTreeMap;
use std::sync::{Mutex, MutexGuard, PoisonError};

use crate::mission::{DirtLedger, MarkerList};

#[derive(Debug, Default)]
struct FindsState {
    dirt: DirtLedger,
    markers: MarkerList,
    /// Spot id → the robot (index) that holds it.
    claims: BTreeMap<u32, usize>,
}

/// The fleet's markers and dirt (see the module documentation).
#[derive(Debug, Default)]
pub struct FleetFinds {
    state: Mutex<FindsState>,
}

impl FleetFinds {
    fn lock(&self) -> MutexGuard<'_, FindsState> {
        // Every update keeps the state consistent before it can panic.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Merges what one robot's detection collected (`dirt`, `markers`, merged within
    /// `dirt_merge_m` / `marker_merge_m`) into the fleet's; returns the ids of the spots new to
    /// the fleet.
    pub fn absorb(
        &self,
        dirt: &DirtLedger,
        dirt_merge_m: f64,
        markers: &MarkerList,
        marker_merge_m: f64,
    ) -> Vec<u32> {
        let mut s = self.lock();
        s.markers.absorb(markers, marker_merge_m);
        s.dirt.absorb(dirt, dirt_merge_m)
    }

    /// Every marker any robot saw.
    pub fn markers(&self) -> MarkerList {
        self.lock().markers.clone()
    }

    /// Every spot any robot found, with the fleet's status of each.
    pub fn dirt(&self) -> DirtLedger {
        self.lock().dirt.clone()
    }

    /// The fleet's spots as robot `robot` should see them: the fleet's, except that the spots
    /// it holds keep what `own` (its userdata) says of them, not yet settled.
    pub fn mirror(&self, robot: usize, own: &DirtLedger) -> DirtLedger {
        let s = self.lock();
        let mut out = s.dirt.clone();
        for spot in &mut out.spots {
            if s.claims.get(&spot.id) == Some(&robot)
                && let Some(mine) = own.get(spot.id)
            {
                *spot = mine.clone();
            }
        }
        out
    }

    /// Robot `robot` claims spot `id`; `false` when another robot holds it or the fleet is done
    /// with it.
    pub fn claim(&self, robot: usize, id: u32) -> bool {
        let mut s = self.lock();
        let open = s.dirt.get(id).is_some_and(|d| !d.status.is_done());
        match s.claims.get(&id) {
            Some(&holder) => holder == robot,
            None if open => {
                s.claims.insert(id, robot);
                true
            }
            None => false,
        }
    }

    /// The spots robots other than `robot` hold now.
    pub fn held_by_others(&self, robot: usize) -> Vec<u32> {
        self.lock()
            .claims
            .iter()
            .filter(|(_, r)| **r != robot)
            .map(|(id, _)| *id)
            .collect()
    }

    /// Robot `robot` is finished with the spots it holds: each takes the status, attempts and
    /// verification `own` (its userdata) gives it, and the claims are released.
    pub fn settle(&self, robot: usize, own: &DirtLedger) {
        let mut s = self.lock();
        let held: Vec<u32> = s
            .claims
            .iter()
            .filter(|(_, r)| **r == robot)
            .map(|(id, _)| *id)
            .collect();
        for id in held {
            s.claims.remove(&id);
            if let (Some(mine), Some(spot)) = (own.get(id), s.dirt.get_mut(id)) {
                spot.status = mine.status;
                spot.attempts = mine.attempts;
                spot.verified = mine.verified;
            }
        }
    }

    /// Robot `robot` stopped (lost, or its mission ended): the spots it holds are free again,
    /// as the fleet last knew them.
    pub fn release(&self, robot: usize) {
        self.lock().claims.retain(|_, r| *r != robot);
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use roomtour_robot::Pose2D;

    use super::FleetFinds;
    use crate::mission::{DirtLedger, DirtStatus, MarkerList};

    fn found(points: &[(f64, f64)]) -> DirtLedger {
        let mut l = DirtLedger::default();
        for &(x, y) in points {
            l.observe(x, y, None, 0.3);
        }
        l
    }

    #[test]
    fn finds_of_all_robots_are_merged_once() {
        let finds = FleetFinds::default();
        let mut wagon = MarkerList::default();
        wagon.observe("marker/wagon", Pose2D::new(1.0, 1.0, 0.0), 3, 0.5);
        assert_eq!(finds.absorb(&found(&[(1.0, 1.0)]), 0.3, &wagon, 0.5), [1]);
        // Robot 2 sees the same spot and a new one, and no marker.
        let new = finds.absorb(
            &found(&[(1.1, 1.0), (5.0, 5.0)]),
            0.3,
            &MarkerList::default(),
            0.5,
        );
        assert_eq!(new, [2]);
        assert_eq!(finds.dirt().spots.len(), 2);
        assert!(finds.markers().find("marker/wagon").is_some());
    }

    #[test]
    fn a_spot_is_held_by_one_robot_and_settled_once() {
        let finds = FleetFinds::default();
        finds.absorb(
            &found(&[(1.0, 1.0), (5.0, 5.0)]),
            0.3,
            &MarkerList::default(),
            0.5,
        );
        assert!(finds.claim(0, 1));
        assert!(!finds.claim(1, 1), "robot 2 may not take robot 1's spot");
        assert_eq!(finds.held_by_others(1), [1]);
        // Robot 1 cleaned it: settled, free, and nobody can take it again.
        let mut own = finds.mirror(0, &DirtLedger::default());
        own.get_mut(1).unwrap().status = DirtStatus::Cleaned;
        assert_eq!(
            finds.mirror(0, &own).get(1).unwrap().status,
            DirtStatus::Cleaned
        );
        assert_eq!(
            finds.mirror(1, &own).get(1).unwrap().status,
            DirtStatus::Unprocessed
        );
        finds.settle(0, &own);
        assert_eq!(finds.dirt().get(1).unwrap().status, DirtStatus::Cleaned);
        assert!(!finds.claim(1, 1));
        assert!(finds.held_by_others(1).is_empty());
    }

    #[test]
    fn a_stopped_robot_s_spot_is_free_again() {
        let finds = FleetFinds::default();
        finds.absorb(&found(&[(1.0, 1.0)]), 0.3, &MarkerList::default(), 0.5);
        assert!(finds.claim(1, 1));
        finds.release(1);
        assert!(finds.claim(0, 1));
        assert_eq!(finds.dirt().get(1).unwrap().status, DirtStatus::Unprocessed);
    }
}
