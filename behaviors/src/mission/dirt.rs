//! Dirt spots: where detection saw dirt (map frame, merged over detections) and what cleaning
//! made of each.

use serde::{Deserialize, Serialize};

/// What the mission has done with a dirt spot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DirtStatus {
    /// Found, not handled yet.
    #[default]
    Unprocessed,
    /// Cleaned (and, when `verified`, looked at again and not seen any more).
    Cleaned,
    /// Cleaning did not remove it (still seen after the last attempt, or cleaning failed).
    Failed,
    /// No approach pose around it could be reached.
    Unreached,
}

impl DirtStatus {
    /// Whether the mission is finished with the spot.
    pub fn is_done(self) -> bool {
        self != DirtStatus::Unprocessed
    }
}

/// One dirt spot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DirtSpot {
    /// Id, unique within the ledger (1, 2, …, in order of discovery).
    pub id: u32,
    /// Map-frame x, metres (mean of the merged detections).
    pub x: f64,
    /// Map-frame y, metres.
    pub y: f64,
    /// Number of detections merged into it.
    pub detections: u32,
    /// The room it was found in, if known.
    pub room: Option<u32>,
    /// Where the mission stands with it.
    pub status: DirtStatus,
    /// Cleaning attempts made.
    pub attempts: u32,
    /// Whether the status was confirmed by looking at the spot again after cleaning.
    pub verified: bool,
}

/// What [`DirtLedger::observe`] did with a detection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observation {
    /// A new spot was added with this id.
    New(u32),
    /// The detection was merged into the spot with this id.
    Merged(u32),
}

/// Every dirt spot the mission knows of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct DirtLedger {
    /// The spots, in order of discovery.
    pub spots: Vec<DirtSpot>,
}

impl DirtLedger {
    /// Merges one map-frame detection at (`x`, `y`): into the nearest spot closer than
    /// `merge_distance` metres (running mean of the position, weighted by detection count), or
    /// as a new unprocessed spot.
    pub fn observe(
        &mut self,
        x: f64,
        y: f64,
        room: Option<u32>,
        merge_distance: f64,
    ) -> Observation {
        let nearest = self
            .spots
            .iter_mut()
            .map(|s| ((s.x - x).hypot(s.y - y), s))
            .filter(|(d, _)| *d < merge_distance)
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, spot)) = nearest {
            let n = f64::from(spot.detections);
            spot.x = (spot.x * n + x) / (n + 1.0);
            spot.y = (spot.y * n + y) / (n + 1.0);
            spot.detections += 1;
            if spot.room.is_none() {
                spot.room = room;
            }
            return Observation::Merged(spot.id);
        }
        let id = self.spots.iter().map(|s| s.id).max().unwrap_or(0) + 1;
        self.spots.push(DirtSpot {
            id,
            x,
            y,
            detections: 1,
            room,
            status: DirtStatus::Unprocessed,
            attempts: 0,
            verified: false,
        });
        Observation::New(id)
    }

    /// Merges every spot of `other` (e.g. what one detection session collected) into this
    /// ledger, weighting positions by detection count. Returns the ids of the spots that are new.
    pub fn absorb(&mut self, other: &DirtLedger, merge_distance: f64) -> Vec<u32> {
        let mut new = Vec::new();
        for s in &other.spots {
            let nearest = self
                .spots
                .iter_mut()
                .map(|t| ((t.x - s.x).hypot(t.y - s.y), t))
                .filter(|(d, _)| *d < merge_distance)
                .min_by(|a, b| a.0.total_cmp(&b.0));
            match nearest {
                Some((_, t)) => {
                    let (n, m) = (f64::from(t.detections), f64::from(s.detections));
                    t.x = (t.x * n + s.x * m) / (n + m);
                    t.y = (t.y * n + s.y * m) / (n + m);
                    t.detections += s.detections;
                    if t.room.is_none() {
                        t.room = s.room;
                    }
                }
                None => {
                    let id = self.spots.iter().map(|t| t.id).max().unwrap_or(0) + 1;
                    self.spots.push(DirtSpot { id, ..s.clone() });
                    new.push(id);
                }
            }
        }
        new
    }

    /// The spot with id `id`.
    pub fn get(&self, id: u32) -> Option<&DirtSpot> {
        self.spots.iter().find(|s| s.id == id)
    }

    /// The spot with id `id`, to change it.
    pub fn get_mut(&mut self, id: u32) -> Option<&mut DirtSpot> {
        self.spots.iter_mut().find(|s| s.id == id)
    }

    /// Spots not handled yet.
    pub fn unprocessed(&self) -> impl Iterator<Item = &DirtSpot> {
        self.spots.iter().filter(|s| !s.status.is_done())
    }

    /// Number of spots with `status`.
    pub fn count(&self, status: DirtStatus) -> usize {
        self.spots.iter().filter(|s| s.status == status).count()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn observe_merges_close_detections_and_averages() {
        let mut l = DirtLedger::default();
        assert_eq!(l.observe(1.0, 1.0, Some(2), 0.3), Observation::New(1));
        assert_eq!(l.observe(1.2, 1.0, None, 0.3), Observation::Merged(1));
        assert_eq!(l.observe(2.0, 1.0, None, 0.3), Observation::New(2));
        let s = l.get(1).unwrap();
        assert!((s.x - 1.1).abs() < 1e-12 && (s.y - 1.0).abs() < 1e-12);
        assert_eq!(s.detections, 2);
        assert_eq!(s.room, Some(2));
        assert_eq!(l.unprocessed().count(), 2);
    }

    #[test]
    fn absorb_keeps_statuses_and_numbers_new_spots() {
        let mut l = DirtLedger::default();
        l.observe(0.0, 0.0, None, 0.3);
        l.get_mut(1).unwrap().status = DirtStatus::Cleaned;
        let mut session = DirtLedger::default();
        session.observe(0.1, 0.0, None, 0.3);
        session.observe(5.0, 5.0, Some(3), 0.3);
        let new = l.absorb(&session, 0.3);
        assert_eq!(new, [2]);
        assert_eq!(l.get(1).unwrap().status, DirtStatus::Cleaned);
        assert_eq!(l.get(1).unwrap().detections, 2);
        assert!((l.get(1).unwrap().x - 0.05).abs() < 1e-12);
        assert_eq!(l.get(2).unwrap().room, Some(3));
        assert_eq!(l.count(DirtStatus::Unprocessed), 1);
    }
}
