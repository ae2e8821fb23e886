//! Fiducial markers seen during the mission (e.g. the one on the tool wagon), map frame.

use roomtour_robot::Pose2D;
use serde::{Deserialize, Serialize};

/// One marker, merged over its detections.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// The detection label (e.g. `"marker/7"`).
    pub label: String,
    /// Mean pose in the map frame (heading: circular mean).
    pub pose: Pose2D,
    /// Number of detections merged into it.
    pub detections: u32,
}

/// Every marker the mission has seen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct MarkerList {
    /// The markers, in order of discovery.
    pub markers: Vec<Marker>,
}

impl MarkerList {
    /// Merges `count` detections with mean `pose` of marker `label`: into the marker of the same
    /// label closer than `merge_distance`, else as a new marker. Returns whether it is new.
    pub fn observe(&mut self, label: &str, pose: Pose2D, count: u32, merge_distance: f64) -> bool {
        let existing = self
            .markers
            .iter_mut()
            .filter(|m| m.label == label && m.pose.distance(&pose) < merge_distance)
            .min_by(|a, b| a.pose.distance(&pose).total_cmp(&b.pose.distance(&pose)));
        match existing {
            Some(m) => {
                let (n, k) = (f64::from(m.detections), f64::from(count));
                let sin = n * m.pose.yaw.sin() + k * pose.yaw.sin();
                let cos = n * m.pose.yaw.cos() + k * pose.yaw.cos();
                m.pose = Pose2D::new(
                    (m.pose.x * n + pose.x * k) / (n + k),
                    (m.pose.y * n + pose.y * k) / (n + k),
                    sin.atan2(cos),
                );
                m.detections += count;
                false
            }
            None => {
                self.markers.push(Marker {
                    label: label.to_owned(),
                    pose,
                    detections: count,
                });
                true
            }
        }
    }

    /// Merges every marker of `other` into this list.
    pub fn absorb(&mut self, other: &MarkerList, merge_distance: f64) {
        for m in &other.markers {
            self.observe(&m.label, m.pose, m.detections, merge_distance);
        }
    }

    /// The most often seen marker labelled `label`.
    pub fn find(&self, label: &str) -> Option<&Marker> {
        self.markers
            .iter()
            .filter(|m| m.label == label)
            .max_by_key(|m| m.detections)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn merges_by_label_and_distance_with_circular_heading() {
        let mut l = MarkerList::default();
        let a = 3.1;
        assert!(l.observe("marker/1", Pose2D::new(1.0, 1.0, a), 1, 0.5));
        assert!(!l.observe("marker/1", Pose2D::new(1.2, 1.0, -a), 1, 0.5));
        assert!(l.observe("marker/2", Pose2D::new(1.0, 1.0, 0.0), 1, 0.5));
        assert!(l.observe("marker/1", Pose2D::new(9.0, 1.0, 0.0), 3, 0.5));
        let m = &l.markers[0];
        assert_eq!(m.detections, 2);
        assert!((m.pose.x - 1.1).abs() < 1e-12);
        // Mean of 3.1 and -3.1 is pi, not 0.
        assert!((m.pose.yaw.abs() - std::f64::consts::PI).abs() < 1e-9);
        assert_eq!(l.find("marker/1").unwrap().pose.x, 9.0);
    }
}
