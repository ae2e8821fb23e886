//! Detections in the map frame: transformed through their chain of transforms, filtered by
//! label, and merged when two of the same label lie closer than a distance — a running average
//! of position and of orientation (quaternions sign-aligned, weighted by count, normalised).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use roomtour_robot::Detection;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors of detection handling.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum DetectionError {
    /// The merge distance is negative or not finite.
    #[error("merge distance must be a finite number of metres >= 0, got {0}")]
    BadDistance(f64),
    /// A detection's pose (after the transforms) is not finite.
    #[error("detection {label:?} at stamp {stamp} has a non-finite pose in the map frame")]
    NonFinite {
        /// Its label.
        label: String,
        /// Its stamp.
        stamp: f64,
    },
}

/// The detection's pose in the map frame: `to_map[0] * to_map[1] * … * pose`.
pub fn to_map(d: &Detection) -> Isometry3<f64> {
    d.to_map.iter().rev().fold(d.pose, |acc, t| t * acc)
}

/// Which labels to keep.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LabelFilter {
    /// Every label.
    #[default]
    Any,
    /// Labels equal to one of these.
    Exact(Vec<String>),
    /// Labels starting with this (e.g. `"marker/"`).
    Prefix(String),
}

impl LabelFilter {
    /// Whether `label` passes.
    pub fn matches(&self, label: &str) -> bool {
        match self {
            LabelFilter::Any => true,
            LabelFilter::Exact(l) => l.iter().any(|x| x == label),
            LabelFilter::Prefix(p) => label.starts_with(p.as_str()),
        }
    }
}

/// One merged object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MergedDetection {
    /// The label.
    pub label: String,
    /// Average pose in the map frame.
    pub pose: Isometry3<f64>,
    /// How many detections were merged into it.
    pub count: u32,
    /// Stamp of the first detection.
    pub first_stamp: f64,
    /// Stamp of the latest detection.
    pub last_stamp: f64,
    /// Sum of the merged (sign-aligned) orientation quaternions; `pose.rotation` is this sum
    /// normalised, so the running average equals the batch average, weighted by count.
    pub rotation_sum: Quaternion<f64>,
}

impl MergedDetection {
    /// Folds one more map-frame pose into the average.
    fn absorb(&mut self, pose: &Isometry3<f64>, stamp: f64) {
        let n = f64::from(self.count);
        let t =
            self.pose.translation.vector * (n / (n + 1.0)) + pose.translation.vector / (n + 1.0);
        let mut q = *pose.rotation.quaternion();
        if self.pose.rotation.quaternion().dot(&q) < 0.0 {
            q = -q;
        }
        self.rotation_sum += q;
        // Aligned with the current average, q cannot shrink the sum's projection onto it, so
        // the sum never vanishes; the fallback is unreachable but costs nothing.
        let rotation =
            UnitQuaternion::try_new(self.rotation_sum, 1e-12).unwrap_or(self.pose.rotation);
        self.pose = Isometry3::from_parts(Translation3::from(t), rotation);
        self.count += 1;
        self.first_stamp = self.first_stamp.min(stamp);
        self.last_stamp = self.last_stamp.max(stamp);
    }
}

/// Weighted average of two rotations: `b` is sign-aligned with `a` (q and −q are the same
/// rotation), the quaternions are summed with weights `wa`, `wb` and normalised.
pub fn average_rotation(
    a: &UnitQuaternion<f64>,
    wa: f64,
    b: &UnitQuaternion<f64>,
    wb: f64,
) -> UnitQuaternion<f64> {
    let qa = a.quaternion();
    let mut qb = *b.quaternion();
    if qa.dot(&qb) < 0.0 {
        qb = -qb;
    }
    let sum: Quaternion<f64> = qa * wa + qb * wb;
    // Opposite rotations with equal weights cancel only after sign alignment failed, which
    // cannot happen (aligned dot >= 0); a zero sum then means both weights were zero.
    UnitQuaternion::try_new(sum, 1e-12).unwrap_or(*a)
}

/// Collects detections of the labels of a filter, merging those closer than a distance.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionMerger {
    filter: LabelFilter,
    merge_distance: f64,
    merged: Vec<MergedDetection>,
}

impl DetectionMerger {
    /// A merger keeping labels that pass `filter` and merging same-label detections closer
    /// than `merge_distance` metres (to the current average).
    pub fn new(filter: LabelFilter, merge_distance: f64) -> Result<Self, DetectionError> {
        if !(merge_distance.is_finite() && merge_distance >= 0.0) {
            return Err(DetectionError::BadDistance(merge_distance));
        }
        Ok(Self {
            filter,
            merge_distance,
            merged: Vec::new(),
        })
    }

    /// Adds a detection; returns the index of the object it went into (new or merged), or
    /// `None` if the filter dropped it.
    pub fn add(&mut self, d: &Detection) -> Result<Option<usize>, DetectionError> {
        if !self.filter.matches(&d.label) {
            return Ok(None);
        }
        let pose = to_map(d);
        let finite = pose.translation.vector.iter().all(|v| v.is_finite())
            && pose.rotation.coords.iter().all(|v| v.is_finite());
        if !finite {
            return Err(DetectionError::NonFinite {
                label: d.label.clone(),
                stamp: d.stamp,
            });
        }
        let p: Vector3<f64> = pose.translation.vector;
        let nearest = self
            .merged
            .iter()
            .enumerate()
            .filter(|(_, m)| m.label == d.label)
            .map(|(i, m)| (i, (m.pose.translation.vector - p).norm()))
            .filter(|(_, dist)| *dist < self.merge_distance)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, _)) = nearest {
            self.merged[i].absorb(&pose, d.stamp);
            return Ok(Some(i));
        }
        self.merged.push(MergedDetection {
            label: d.label.clone(),
            pose,
            count: 1,
            first_stamp: d.stamp,
            last_stamp: d.stamp,
            rotation_sum: *pose.rotation.quaternion(),
        });
        Ok(Some(self.merged.len() - 1))
    }

    /// The merged objects, in order of first sighting.
    pub fn merged(&self) -> &[MergedDetection] {
        &self.merged
    }

    /// The merged objects, consuming the merger.
    pub fn into_merged(self) -> Vec<MergedDetection> {
        self.merged
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use nalgebra::Point3;
    use proptest::prelude::*;

    fn iso(x: f64, y: f64, z: f64, roll: f64, pitch: f64, yaw: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(roll, pitch, yaw),
        )
    }

    fn det(label: &str, pose: Isometry3<f64>, to_map: Vec<Isometry3<f64>>) -> Detection {
        Detection {
            label: label.into(),
            pose,
            frame_id: "camera".into(),
            stamp: 1.0,
            to_map,
        }
    }

    fn arb_iso() -> impl Strategy<Value = Isometry3<f64>> {
        (
            -5.0f64..5.0,
            -5.0f64..5.0,
            -2.0f64..2.0,
            -3.0f64..3.0,
            -1.5f64..1.5,
            -3.0f64..3.0,
        )
            .prop_map(|(x, y, z, r, p, w)| iso(x, y, z, r, p, w))
    }

    #[test]
    fn chain_composes_outermost_first() {
        // map←base: robot at (2, 0) facing +y; base←camera: 0.5 m ahead, 1 m up.
        let map_base = iso(2.0, 0.0, 0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let base_cam = iso(0.5, 0.0, 1.0, 0.0, 0.0, 0.0);
        let d = det(
            "dirt",
            iso(1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            vec![map_base, base_cam],
        );
        let p = to_map(&d).translation.vector;
        assert!((p - Vector3::new(2.0, 1.5, 1.0)).norm() < 1e-12, "{p}");
        assert_eq!(to_map(&det("x", base_cam, vec![])), base_cam);
    }

    #[test]
    fn filter_and_merge() {
        let mut m = DetectionMerger::new(LabelFilter::Prefix("marker/".into()), 0.5).unwrap();
        let at = |x: f64| det("marker/1", iso(x, 0.0, 0.0, 0.0, 0.0, 0.0), vec![]);
        assert_eq!(
            m.add(&det("dirt", iso(0.0, 0.0, 0.0, 0.0, 0.0, 0.0), vec![]))
                .unwrap(),
            None
        );
        assert_eq!(m.add(&at(1.0)).unwrap(), Some(0));
        assert_eq!(m.add(&at(1.4)).unwrap(), Some(0));
        assert_eq!(
            m.add(&at(2.0)).unwrap(),
            Some(1),
            "0.8 from the average 1.2"
        );
        let other = det("marker/2", iso(1.1, 0.0, 0.0, 0.0, 0.0, 0.0), vec![]);
        assert_eq!(
            m.add(&other).unwrap(),
            Some(2),
            "another label is never merged"
        );
        let o = &m.merged()[0];
        assert_eq!(o.count, 2);
        assert!((o.pose.translation.x - 1.2).abs() < 1e-12);
        assert!(DetectionMerger::new(LabelFilter::Any, -1.0).is_err());
        let exact = LabelFilter::Exact(vec!["dirt".into()]);
        assert!(exact.matches("dirt") && !exact.matches("dirt2"));
        let bad = det("marker/1", iso(f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0), vec![]);
        assert!(matches!(m.add(&bad), Err(DetectionError::NonFinite { .. })));
    }

    #[test]
    fn orientation_average_aligns_signs_and_weights() {
        let a = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.2);
        let b = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.6);
        // The same rotation as b, with the opposite quaternion sign.
        let b_neg = UnitQuaternion::new_unchecked(-*b.quaternion());
        let avg = average_rotation(&a, 1.0, &b_neg, 1.0);
        assert!((avg.angle_to(&UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4))).abs() < 1e-9);
        // Weighted 3:1 lies between, nearer a.
        let w = average_rotation(&a, 3.0, &b, 1.0).euler_angles().2;
        assert!(w > 0.2 && w < 0.4, "{w}");
    }

    proptest! {
        #[test]
        fn to_map_applies_the_chain_in_order(
            chain in proptest::collection::vec(arb_iso(), 0..4),
            pose in arb_iso(),
            pt in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
        ) {
            let d = det("x", pose, chain.clone());
            let p = Point3::new(pt.0, pt.1, pt.2);
            // Apply innermost (last) transform first by hand.
            let mut q = pose * p;
            for t in chain.iter().rev() {
                q = t * q;
            }
            prop_assert!((to_map(&d) * p - q).norm() < 1e-9);
            // And back: the inverse chain returns the sensor-frame point.
            let back = to_map(&d).inverse() * q;
            prop_assert!((back - p).norm() < 1e-9);
        }

        #[test]
        fn merging_copies_of_a_pose_returns_it(
            pose in arb_iso(),
            signs in proptest::collection::vec(any::<bool>(), 1..8),
        ) {
            let mut m = DetectionMerger::new(LabelFilter::Any, 0.1).unwrap();
            for neg in &signs {
                let rot = if *neg {
                    UnitQuaternion::new_unchecked(-*pose.rotation.quaternion())
                } else {
                    pose.rotation
                };
                let p = Isometry3::from_parts(pose.translation, rot);
                prop_assert_eq!(m.add(&det("a", p, vec![])).unwrap(), Some(0));
            }
            let o = &m.merged()[0];
            prop_assert_eq!(o.count as usize, signs.len());
            prop_assert!(o.pose.rotation.angle_to(&pose.rotation) < 1e-6);
            prop_assert!((o.pose.translation.vector - pose.translation.vector).norm() < 1e-9);
            prop_assert!((o.pose.rotation.norm() - 1.0).abs() < 1e-12);
        }

        #[test]
        fn running_average_equals_batch_average(
            xs in proptest::collection::vec((-0.02f64..0.02, -0.02f64..0.02, -0.3f64..0.3), 1..10),
        ) {
            // Small rotations about z: the count-weighted running average equals the
            // normalised sum of all (aligned) quaternions, and the mean position.
            let mut m = DetectionMerger::new(LabelFilter::Any, 1.0).unwrap();
            let mut sum = Quaternion::new(0.0, 0.0, 0.0, 0.0);
            let mut mean = Vector3::zeros();
            for &(x, y, yaw) in &xs {
                let p = iso(x, y, 0.0, 0.0, 0.0, yaw);
                m.add(&det("a", p, vec![])).unwrap();
                sum += *p.rotation.quaternion();
                mean += p.translation.vector / xs.len() as f64;
            }
            let o = &m.merged()[0];
            let batch = UnitQuaternion::new_normalize(sum);
            prop_assert!(o.pose.rotation.angle_to(&batch) < 1e-9);
            prop_assert!((o.pose.translation.vector - mean).norm() < 1e-12);
        }
    }
}
