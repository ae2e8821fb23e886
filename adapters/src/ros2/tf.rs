//! A tf2 buffer: the frame tree of `/tf` and `/tf_static`, with time-stamped lookups.
//!
//! As in tf2, every frame has at most one parent, so the tree is keyed by child frame. Each
//! dynamic edge keeps a time-ordered history bounded by the buffer's window (and by
//! [`MAX_SAMPLES_PER_EDGE`] and [`MAX_SAMPLES_TOTAL`]); a static edge keeps its one transform
//! forever. A lookup of `target ← source` at a stamp walks both frames up to their common
//! ancestor, interpolating each dynamic edge at the stamp (linear in translation, slerp in
//! rotation). Lookups never wait: a stamp outside an edge's history is a
//! [`TfError::Extrapolation`].

use std::collections::{HashMap, VecDeque};

use nalgebra::{Isometry3, Translation3};
use thiserror::Error;

use super::geometry::rotation_of;
use super::messages::{TfMessage, TransformStamped};

/// How long a dynamic edge's history reaches back from its newest transform, in seconds
/// (tf2's default buffer length).
pub const DEFAULT_WINDOW_S: f64 = 10.0;

/// At most this many transforms are kept per dynamic edge, whatever the window: a publisher
/// at an absurd rate cannot grow the buffer without bound.
pub const MAX_SAMPLES_PER_EDGE: usize = 10_000;

/// At most this many frames are kept; transforms that would add more are refused.
pub const MAX_FRAMES: usize = 4_096;

/// At most this many transforms (64 bytes each, 16 MiB) are kept over all edges, plus the
/// newest of each edge: beyond it, the edge being written gives up its oldest ones, so many
/// fast frames shorten their histories instead of growing the buffer.
pub const MAX_SAMPLES_TOTAL: usize = 262_144;

/// Why a transform could not be stored or looked up.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum TfError {
    /// No transform mentions this frame.
    #[error("unknown frame {frame:?}")]
    UnknownFrame {
        /// The frame asked for.
        frame: String,
    },
    /// Both frames are known but lie in different trees.
    #[error("no tf chain connects {target:?} and {from:?}")]
    NoPath {
        /// The target frame.
        target: String,
        /// The source frame.
        from: String,
    },
    /// The stamp is outside the history of an edge on the chain.
    #[error(
        "extrapolation into the {direction} on {parent:?} <- {child:?}: stamp {stamp:.3} s, \
         history {earliest:.3}..{latest:.3} s"
    )]
    Extrapolation {
        /// `past` or `future`.
        direction: &'static str,
        /// The edge's parent frame.
        parent: String,
        /// The edge's child frame.
        child: String,
        /// The stamp asked for, in seconds.
        stamp: f64,
        /// The oldest transform of the edge, in seconds.
        earliest: f64,
        /// The newest transform of the edge, in seconds.
        latest: f64,
    },
    /// A transform was refused on the way in.
    #[error("transform {parent:?} <- {child:?} refused: {reason}")]
    Refused {
        /// The parent frame.
        parent: String,
        /// The child frame.
        child: String,
        /// Why.
        reason: String,
    },
}

/// One `parent ← child` edge of the tree.
#[derive(Debug, Clone)]
struct Edge {
    parent: String,
    /// Static edges hold one transform valid at every stamp.
    is_static: bool,
    /// `(stamp s, parent_from_child)`, oldest first.
    samples: VecDeque<(f64, Isometry3<f64>)>,
}

impl Edge {
    /// `parent_from_child` at `stamp`.
    fn at(&self, child: &str, stamp: f64) -> Result<Isometry3<f64>, TfError> {
        let (Some(&(t0, first)), Some(&(t1, last))) = (self.samples.front(), self.samples.back())
        else {
            // Edges are only created with a sample, and pruning always keeps the newest.
            return Err(TfError::UnknownFrame {
                frame: child.to_owned(),
            });
        };
        if self.is_static {
            return Ok(last);
        }
        let out_of = |direction| TfError::Extrapolation {
            direction,
            parent: self.parent.clone(),
            child: child.to_owned(),
            stamp,
            earliest: t0,
            latest: t1,
        };
        if stamp < t0 {
            return Err(out_of("past"));
        }
        if stamp > t1 {
            return Err(out_of("future"));
        }
        if stamp == t0 {
            return Ok(first);
        }
        // First sample at or after the stamp; it exists and is not the first (t0 < stamp <= t1).
        let hi = self.samples.partition_point(|&(t, _)| t < stamp);
        let (ta, a) = self.samples[hi - 1];
        let (tb, b) = self.samples[hi];
        let s = if tb > ta {
            (stamp - ta) / (tb - ta)
        } else {
            1.0
        };
        Ok(interpolate(&a, &b, s))
    }

    /// The newest stamp, or `None` for a static edge (valid at every stamp).
    fn latest(&self) -> Option<f64> {
        if self.is_static {
            None
        } else {
            self.samples.back().map(|&(t, _)| t)
        }
    }
}

/// The pose `s` of the way from `a` to `b`: linear in translation, slerp in rotation.
fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, s: f64) -> Isometry3<f64> {
    let t = a.translation.vector.lerp(&b.translation.vector, s);
    // `try_slerp` is `None` only for (nearly) opposite rotations, where any path is as good.
    let r = a
        .rotation
        .try_slerp(&b.rotation, s, 1e-9)
        .unwrap_or(if s < 0.5 { a.rotation } else { b.rotation });
    Isometry3::from_parts(Translation3::from(t), r)
}

/// The frame tree and its transform histories.
#[derive(Debug, Clone)]
pub struct TfBuffer {
    window_s: f64,
    /// Edges by child frame.
    edges: HashMap<String, Edge>,
    /// Transforms over all edges.
    samples_total: usize,
}

impl Default for TfBuffer {
    fn default() -> Self {
        Self::new(DEFAULT_WINDOW_S)
    }
}

impl TfBuffer {
    /// An empty buffer keeping `window_s` seconds of history per dynamic edge.
    pub fn new(window_s: f64) -> Self {
        Self {
            window_s,
            edges: HashMap::new(),
            samples_total: 0,
        }
    }

    /// Stores `parent_from_child` at `stamp` (seconds). A static transform replaces the edge's
    /// transform for all time; a dynamic one joins its history, which drops what falls out of
    /// the window. A child that changes parent starts a new history, as in tf2.
    pub fn set_transform(
        &mut self,
        parent: &str,
        child: &str,
        stamp: f64,
        parent_from_child: Isometry3<f64>,
        is_static: bool,
    ) -> Result<(), TfError> {
        let refuse = |reason: &str| TfError::Refused {
            parent: parent.to_owned(),
            child: child.to_owned(),
            reason: reason.to_owned(),
        };
        if parent.is_empty() || child.is_empty() {
            return Err(refuse("empty frame id"));
        }
        if parent == child {
            return Err(refuse("a frame cannot be its own parent"));
        }
        let t = &parent_from_child.translation.vector;
        let q = parent_from_child.rotation.coords;
        if !(stamp.is_finite() && t.iter().chain(q.iter()).all(|v| v.is_finite())) {
            return Err(refuse("non-finite stamp, translation or rotation"));
        }
        if self.would_cycle(parent, child) {
            return Err(refuse("it would close a cycle in the tree"));
        }
        let new_frames = [parent, child].iter().filter(|f| !self.is_known(f)).count();
        // Counting the frames is O(frames): only worth it when this adds one.
        if new_frames > 0 && self.frame_count() + new_frames > MAX_FRAMES {
            return Err(refuse(&format!("more than {MAX_FRAMES} frames")));
        }
        let edge = self.edges.entry(child.to_owned()).or_insert_with(|| Edge {
            parent: parent.to_owned(),
            is_static,
            samples: VecDeque::new(),
        });
        let before = edge.samples.len();
        if edge.parent != parent || edge.is_static != is_static || is_static {
            edge.parent = parent.to_owned();
            edge.is_static = is_static;
            edge.samples.clear();
        }
        let samples = &mut edge.samples;
        if samples
            .back()
            .is_some_and(|&(newest, _)| stamp < newest - self.window_s)
        {
            // Older than the window reaches: nothing a lookup could use.
            return Ok(());
        }
        let at = samples.partition_point(|&(t, _)| t < stamp);
        if samples.get(at).is_some_and(|&(t, _)| t == stamp) {
            samples[at].1 = parent_from_child;
        } else {
            samples.insert(at, (stamp, parent_from_child));
        }
        let newest = samples.back().map_or(stamp, |&(t, _)| t);
        while samples.len() > MAX_SAMPLES_PER_EDGE
            || samples
                .front()
                .is_some_and(|&(t, _)| t < newest - self.window_s)
        {
            samples.pop_front();
        }
        // The other edges hold `samples_total - before`; this one keeps at least its newest.
        let others = self.samples_total - before;
        while samples.len() > 1 && others + samples.len() > MAX_SAMPLES_TOTAL {
            samples.pop_front();
        }
        self.samples_total = others + samples.len();
        Ok(())
    }

    /// Stores every transform of a `/tf` (`is_static` false) or `/tf_static` message; returns
    /// why each refused one was refused (empty when all were stored).
    pub fn add_message(&mut self, msg: &TfMessage, is_static: bool) -> Vec<TfError> {
        msg.transforms
            .iter()
            .filter_map(|t| self.add_stamped(t, is_static).err())
            .collect()
    }

    fn add_stamped(&mut self, t: &TransformStamped, is_static: bool) -> Result<(), TfError> {
        let (parent, child) = (t.header.frame_id.as_str(), t.child_frame_id.as_str());
        let rotation = rotation_of(&t.transform.rotation).ok_or_else(|| TfError::Refused {
            parent: parent.to_owned(),
            child: child.to_owned(),
            reason: "the rotation is not a unit quaternion".into(),
        })?;
        let v = &t.transform.translation;
        let parent_from_child = Isometry3::from_parts(Translation3::new(v.x, v.y, v.z), rotation);
        self.set_transform(
            parent,
            child,
            t.header.stamp.as_secs_f64(),
            parent_from_child,
            is_static,
        )
    }

    /// Whether any transform mentions `frame`.
    pub fn is_known(&self, frame: &str) -> bool {
        self.edges.contains_key(frame) || self.edges.values().any(|e| e.parent == frame)
    }

    fn frame_count(&self) -> usize {
        let mut frames: Vec<&str> = self.edges.keys().map(String::as_str).collect();
        frames.extend(self.edges.values().map(|e| e.parent.as_str()));
        frames.sort_unstable();
        frames.dedup();
        frames.len()
    }

    /// Whether making `parent` the parent of `child` closes a cycle (`child` is an ancestor
    /// of `parent`, or the same frame).
    fn would_cycle(&self, parent: &str, child: &str) -> bool {
        self.ancestors(parent).iter().any(|f| f == child)
    }

    /// `frame` and its ancestors up to its root, nearest first. The tree is acyclic
    /// ([`TfBuffer::set_transform`] refuses cycles), so the walk ends.
    fn ancestors(&self, frame: &str) -> Vec<String> {
        let mut out = vec![frame.to_owned()];
        let mut at = frame;
        while let Some(edge) = self.edges.get(at) {
            out.push(edge.parent.clone());
            at = &edge.parent;
        }
        out
    }

    /// `target_from_source` at `stamp` seconds. A stamp of 0 means "the latest time every
    /// dynamic edge on the chain has" (tf2's `Time(0)`).
    pub fn lookup(
        &self,
        target: &str,
        source: &str,
        stamp: f64,
    ) -> Result<Isometry3<f64>, TfError> {
        self.lookup_stamped(target, source, stamp).map(|(_, t)| t)
    }

    /// [`TfBuffer::lookup`] with the stamp it was answered at (the latest common time for a
    /// stamp of 0; 0 when the whole chain is static).
    pub fn lookup_stamped(
        &self,
        target: &str,
        source: &str,
        stamp: f64,
    ) -> Result<(f64, Isometry3<f64>), TfError> {
        for frame in [target, source] {
            if !self.is_known(frame) {
                return Err(TfError::UnknownFrame {
                    frame: frame.to_owned(),
                });
            }
        }
        let up_source = self.ancestors(source);
        let up_target = self.ancestors(target);
        let Some((i_source, common)) = up_source
            .iter()
            .enumerate()
            .find(|(_, f)| up_target.contains(f))
        else {
            return Err(TfError::NoPath {
                target: target.to_owned(),
                from: source.to_owned(),
            });
        };
        let i_target = up_target.iter().position(|f| f == common).unwrap_or(0);
        let chain_source = &up_source[..i_source];
        let chain_target = &up_target[..i_target];
        let stamp = if stamp == 0.0 {
            self.latest_common(chain_source.iter().chain(chain_target))
        } else {
            stamp
        };
        let common_from_source = self.compose(chain_source, stamp)?;
        let common_from_target = self.compose(chain_target, stamp)?;
        Ok((stamp, common_from_target.inverse() * common_from_source))
    }

    /// `ancestor_from_frame` along `chain` (a frame followed by its ancestors, the ancestor's
    /// own edge excluded).
    fn compose(&self, chain: &[String], stamp: f64) -> Result<Isometry3<f64>, TfError> {
        let mut out = Isometry3::identity();
        for child in chain {
            // Every frame of an ancestor walk except the root has an edge.
            let edge = self.edges.get(child).ok_or_else(|| TfError::UnknownFrame {
                frame: child.clone(),
            })?;
            out = edge.at(child, stamp)? * out;
        }
        Ok(out)
    }

    /// The latest stamp all dynamic edges of `children` have, or 0 when all are static.
    fn latest_common<'a>(&self, children: impl Iterator<Item = &'a String>) -> f64 {
        children
            .filter_map(|c| self.edges.get(c).and_then(Edge::latest))
            .reduce(f64::min)
            .unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use nalgebra::{Point3, UnitQuaternion, Vector3};
    use std::f64::consts::FRAC_PI_2;

    fn iso(x: f64, y: f64, z: f64, yaw: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        )
    }

    /// The optical frame convention: z forward, x right, y down.
    fn optical() -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_euler_angles(-FRAC_PI_2, 0.0, -FRAC_PI_2),
        )
    }

    fn close(a: Point3<f64>, b: Point3<f64>) {
        assert!((a - b).norm() < 1e-9, "{a} vs {b}");
    }

    #[test]
    fn a_chain_of_four_frames_composes() {
        let mut tf = TfBuffer::default();
        tf.set_transform("map", "odom", 0.0, iso(1.0, 0.0, 0.0, 0.0), true)
            .unwrap();
        tf.set_transform(
            "odom",
            "base_link",
            5.0,
            iso(2.0, 1.0, 0.0, FRAC_PI_2),
            false,
        )
        .unwrap();
        tf.set_transform(
            "base_link",
            "camera_link",
            0.0,
            iso(0.2, 0.0, 0.5, 0.0),
            true,
        )
        .unwrap();
        tf.set_transform("camera_link", "camera_optical", 0.0, optical(), true)
            .unwrap();
        // 1 m in front of the camera (optical z) is 1.2 m ahead of the base, which faces +y.
        let map_from_optical = tf.lookup("map", "camera_optical", 5.0).unwrap();
        close(
            map_from_optical * Point3::new(0.0, 0.0, 1.0),
            Point3::new(3.0, 2.2, 0.5),
        );
        // The reverse lookup is the inverse, and a sibling lookup meets at the common ancestor.
        let back = tf.lookup("camera_optical", "map", 5.0).unwrap();
        close(
            back * Point3::new(3.0, 2.2, 0.5),
            Point3::new(0.0, 0.0, 1.0),
        );
        let base_from_optical = tf.lookup("base_link", "camera_optical", 5.0).unwrap();
        close(
            base_from_optical * Point3::new(0.0, 0.0, 1.0),
            Point3::new(1.2, 0.0, 0.5),
        );
        assert_eq!(
            tf.lookup("odom", "odom", 5.0).unwrap(),
            Isometry3::identity()
        );
    }

    #[test]
    fn dynamic_edges_interpolate_between_stamps() {
        let mut tf = TfBuffer::default();
        tf.set_transform("odom", "base_link", 10.0, iso(0.0, 0.0, 0.0, 0.0), false)
            .unwrap();
        tf.set_transform(
            "odom",
            "base_link",
            12.0,
            iso(2.0, 4.0, 0.0, FRAC_PI_2),
            false,
        )
        .unwrap();
        let mid = tf.lookup("odom", "base_link", 11.5).unwrap();
        assert!((mid.translation.vector - Vector3::new(1.5, 3.0, 0.0)).norm() < 1e-9);
        let yaw = mid.rotation.euler_angles().2;
        assert!((yaw - 0.75 * FRAC_PI_2).abs() < 1e-9, "{yaw}");
        // Out-of-order arrivals land in place.
        tf.set_transform("odom", "base_link", 11.0, iso(5.0, 0.0, 0.0, 0.0), false)
            .unwrap();
        let at = tf.lookup("odom", "base_link", 10.5).unwrap();
        assert!((at.translation.vector.x - 2.5).abs() < 1e-9);
        // Time 0 is the latest transform.
        let (at, latest) = tf.lookup_stamped("odom", "base_link", 0.0).unwrap();
        assert!((latest.translation.vector.y - 4.0).abs() < 1e-9);
        assert_eq!(at, 12.0);
    }

    #[test]
    fn static_edges_hold_at_every_stamp_beside_dynamic_ones() {
        let mut tf = TfBuffer::new(2.0);
        tf.set_transform("base_link", "laser", 0.0, iso(0.1, 0.0, 0.3, 0.0), true)
            .unwrap();
        for i in 0..=100 {
            let t = f64::from(i) * 0.1;
            tf.set_transform("odom", "base_link", t, iso(t, 0.0, 0.0, 0.0), false)
                .unwrap();
        }
        // The static mount is valid at 9.5 s though it was set at 0 s...
        let p = tf.lookup("odom", "laser", 9.55).unwrap() * Point3::origin();
        close(p, Point3::new(9.65, 0.0, 0.3));
        // ...while the dynamic edge only keeps its 2 s window.
        let err = tf.lookup("odom", "laser", 7.0).unwrap_err();
        assert!(
            matches!(&err, TfError::Extrapolation { direction: "past", child, .. } if child == "base_link"),
            "{err}"
        );
        assert!(tf.edges["base_link"].samples.len() <= 21);
        assert_eq!(tf.samples_total, tf.edges["base_link"].samples.len() + 1);
        // A static edge set again replaces its transform.
        tf.set_transform("base_link", "laser", 0.0, iso(0.2, 0.0, 0.3, 0.0), true)
            .unwrap();
        let p = tf.lookup("base_link", "laser", 123.0).unwrap() * Point3::origin();
        close(p, Point3::new(0.2, 0.0, 0.3));
    }

    #[test]
    fn the_total_history_is_bounded_and_every_edge_keeps_its_newest() {
        let mut tf = TfBuffer::new(1e6);
        // More edges at their per-edge cap than the total allows.
        let (per_edge, frames) = (
            MAX_SAMPLES_PER_EDGE,
            MAX_SAMPLES_TOTAL / MAX_SAMPLES_PER_EDGE + 4,
        );
        for frame in 0..frames {
            let child = format!("f{frame}");
            for i in 0..per_edge {
                let t = i as f64;
                tf.set_transform("root", &child, t, iso(t, 0.0, 0.0, 0.0), false)
                    .unwrap();
            }
        }
        let held: usize = tf.edges.values().map(|e| e.samples.len()).sum();
        assert_eq!(held, tf.samples_total);
        assert!(held <= MAX_SAMPLES_TOTAL + frames, "{held}");
        assert!(held > MAX_SAMPLES_TOTAL - per_edge, "{held}");
        assert!(tf.edges[&format!("f{}", frames - 1)].samples.len() < per_edge);
        // Every edge still answers at its newest stamp; the last written gave up its oldest.
        let newest = (per_edge - 1) as f64;
        for frame in 0..frames {
            let at = tf.lookup("root", &format!("f{frame}"), newest).unwrap();
            assert_eq!(at.translation.vector.x, newest);
        }
        // A static edge set again is counted once.
        tf.set_transform("f0", "s", 0.0, Isometry3::identity(), true)
            .unwrap();
        tf.set_transform("f0", "s", 0.0, Isometry3::identity(), true)
            .unwrap();
        let held: usize = tf.edges.values().map(|e| e.samples.len()).sum();
        assert_eq!(held, tf.samples_total);
    }

    #[test]
    fn extrapolation_unknown_frames_and_cycles_are_refused() {
        let mut tf = TfBuffer::default();
        tf.set_transform("map", "odom", 1.0, iso(0.0, 0.0, 0.0, 0.0), false)
            .unwrap();
        tf.set_transform("map", "odom", 2.0, iso(1.0, 0.0, 0.0, 0.0), false)
            .unwrap();
        let err = tf.lookup("map", "odom", 2.5).unwrap_err();
        assert!(
            matches!(
                err,
                TfError::Extrapolation {
                    direction: "future",
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("future"), "{err}");
        let err = tf.lookup("map", "odom", 0.5).unwrap_err();
        assert!(matches!(
            err,
            TfError::Extrapolation {
                direction: "past",
                ..
            }
        ));
        assert_eq!(
            tf.lookup("map", "lidar", 1.5).unwrap_err(),
            TfError::UnknownFrame {
                frame: "lidar".into()
            }
        );
        tf.set_transform("world", "other", 0.0, Isometry3::identity(), true)
            .unwrap();
        assert!(matches!(
            tf.lookup("map", "other", 1.5).unwrap_err(),
            TfError::NoPath { .. }
        ));
        let err = tf
            .set_transform("odom", "map", 1.0, Isometry3::identity(), false)
            .unwrap_err();
        assert!(err.to_string().contains("cycle"), "{err}");
        // Message quaternions that are not rotations are refused by name.
        let mut msg = TfMessage::default();
        msg.transforms.push(TransformStamped::default());
        msg.transforms[0].header.frame_id = "map".into();
        msg.transforms[0].child_frame_id = "bad".into();
        msg.transforms[0].transform.rotation.w = 0.0;
        let errs = tf.add_message(&msg, true);
        assert!(errs[0].to_string().contains("\"bad\""), "{errs:?}");
        assert!(!tf.is_known("bad"));
        let mut nan = Isometry3::identity();
        nan.translation.vector.x = f64::NAN;
        assert!(tf.set_transform("map", "x", 1.0, nan, false).is_err());
    }
}
