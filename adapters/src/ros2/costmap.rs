//! Nav2's costmaps as live obstacles: every costmap topic ([`Ros2Config::costmaps`]) is one
//! layer of the mission's inflated map ([`LiveMap`]), replaced by each full costmap and each
//! `*_updates` patch. Lethal cells become obstacles (inflated by the robot radius), inscribed
//! cells block as they are; a costmap in another frame than the map (the local one rolls in
//! `odom`) goes through the tf buffer. Nothing waits for a costmap: one that is silent for
//! [`Deadlines::costmap_silence`](super::Deadlines::costmap_silence) is reported once, and the
//! mission goes on with what it last said.
//!
//! [`Ros2Config::costmaps`]: super::Ros2Config::costmaps

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use nalgebra::{Isometry2, Point2, Vector2};
use roomtour_robot::Pose2D;
use roomtour_robot::live_map::{LiveMap, ObstacleLayer};
use tracing::{info, warn};

use super::config::CostThresholds;
use super::drops::DropCounter;
use super::geometry::yaw_of;
use super::map::MAX_MAP_CELLS;
use super::messages::{OccupancyGridMsg, OccupancyGridUpdate};
use super::tf::TfBuffer;

/// The layer of one costmap message: cells from `thresholds.lethal` on are obstacles, from
/// `thresholds.inscribed` on blocked; `map_from_costmap` places the costmap's frame in the
/// map frame. Unknown (-1) and lower costs add nothing.
pub fn layer_from_costmap(
    msg: &OccupancyGridMsg,
    thresholds: CostThresholds,
    map_from_costmap: &Isometry2<f64>,
) -> Result<ObstacleLayer, String> {
    let info = &msg.info;
    let (width, height) = (info.width as usize, info.height as usize);
    check_size(width, height, msg.data.len())?;
    let res = f64::from(info.resolution);
    if !(res.is_finite() && res > 0.0) {
        return Err(format!(
            "costmap info.resolution = {res}, expected a positive number of metres per cell"
        ));
    }
    let o = &info.origin;
    let yaw = yaw_of(&o.orientation).ok_or_else(|| {
        format!(
            "costmap info.origin.orientation {:?} is not a rotation",
            o.orientation
        )
    })?;
    if !(o.position.x.is_finite() && o.position.y.is_finite()) {
        return Err(format!(
            "costmap info.origin.position ({}, {}) is not finite",
            o.position.x, o.position.y
        ));
    }
    let to_map = map_from_costmap * Isometry2::new(Vector2::new(o.position.x, o.position.y), yaw);
    let mut layer = ObstacleLayer {
        cell_radius_m: res / 2.0,
        ..ObstacleLayer::default()
    };
    for (i, &v) in msg.data.iter().enumerate() {
        if v < thresholds.inscribed && v < thresholds.lethal {
            continue;
        }
        let (x, y) = (i % width, i / width);
        let p = to_map * Point2::new((x as f64 + 0.5) * res, (y as f64 + 0.5) * res);
        if v >= thresholds.lethal {
            layer.obstacles.push((p.x, p.y));
        } else {
            layer.blocked.push((p.x, p.y));
        }
    }
    Ok(layer)
}

/// Writes `update`'s window into `grid` (the costmap it patches).
pub fn apply_update(
    grid: &mut OccupancyGridMsg,
    update: &OccupancyGridUpdate,
) -> Result<(), String> {
    let (gw, gh) = (grid.info.width as usize, grid.info.height as usize);
    let (uw, uh) = (update.width as usize, update.height as usize);
    check_size(uw, uh, update.data.len())
        .map_err(|e| format!("update: {}", e.trim_start_matches("costmap ")))?;
    let inside = usize::try_from(update.x)
        .ok()
        .zip(usize::try_from(update.y).ok())
        .filter(|&(x, y)| x + uw <= gw && y + uh <= gh);
    let Some((x0, y0)) = inside else {
        return Err(format!(
            "update window x={} y={} {uw} × {uh} does not fit the {gw} × {gh} costmap",
            update.x, update.y
        ));
    };
    if grid.data.len() != gw * gh {
        return Err(format!(
            "the costmap being updated holds {} cells, not {gw} × {gh}",
            grid.data.len()
        ));
    }
    for row in 0..uh {
        let to = (y0 + row) * gw + x0;
        grid.data[to..to + uw].copy_from_slice(&update.data[row * uw..(row + 1) * uw]);
    }
    Ok(())
}

/// Checks a grid's size against its data and the largest map accepted.
fn check_size(width: usize, height: usize, len: usize) -> Result<(), String> {
    let expected = width
        .checked_mul(height)
        .filter(|n| *n <= MAX_MAP_CELLS)
        .ok_or_else(|| {
            format!("costmap width × height = {width} × {height} exceeds {MAX_MAP_CELLS} cells")
        })?;
    if len == expected {
        Ok(())
    } else {
        Err(format!(
            "costmap data holds {len} cells, but width × height = {width} × {height} = {expected}"
        ))
    }
}

/// `map_frame ← frame` in the plane, from tf (the latest transforms); the identity for the
/// map frame itself or an empty frame id.
pub fn map_from_frame(
    tf: &TfBuffer,
    map_frame: &str,
    frame: &str,
) -> Result<Isometry2<f64>, String> {
    if frame.is_empty() || frame == map_frame {
        return Ok(Isometry2::identity());
    }
    let t = tf
        .lookup(map_frame, frame, 0.0)
        .map_err(|e| format!("no transform {map_frame} <- {frame}: {e}"))?;
    let p = Pose2D::from_isometry3(&t);
    Ok(Isometry2::new(Vector2::new(p.x, p.y), p.yaw))
}

/// What one costmap topic has said.
#[derive(Default)]
struct Source {
    /// The latest full costmap, patched by the updates since.
    grid: Option<OccupancyGridMsg>,
    /// Its layer, as last converted.
    layer: Option<ObstacleLayer>,
    /// When the last message (full or update) came.
    heard: Option<Instant>,
    /// Whether its silence has been reported (until it speaks again).
    reported_silent: bool,
    /// Messages that could not be used.
    refused: Arc<DropCounter>,
}

/// The costmap layers and the live map they go to, shared by the costmap subscriptions, the
/// inflated-map services and the mission. Layers received before the mission's map exists are
/// kept and applied when it is attached ([`Costmaps::attach`]).
pub struct Costmaps {
    state: Mutex<State>,
    thresholds: CostThresholds,
    map_frame: String,
    started: Instant,
}

struct State {
    map: Option<Arc<dyn LiveMap>>,
    sources: BTreeMap<String, Source>,
}

impl std::fmt::Debug for Costmaps {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let sources: Vec<String> = self.lock().sources.keys().cloned().collect();
        f.debug_struct("Costmaps")
            .field("sources", &sources)
            .finish_non_exhaustive()
    }
}

impl Costmaps {
    /// Layers for the costmap topics `sources`, in `map_frame`, blocking by `thresholds`.
    pub fn new(sources: &[String], thresholds: CostThresholds, map_frame: &str) -> Self {
        Self {
            state: Mutex::new(State {
                map: None,
                sources: sources
                    .iter()
                    .map(|s| (s.clone(), Source::default()))
                    .collect(),
            }),
            thresholds,
            map_frame: map_frame.to_owned(),
            started: Instant::now(),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        // A panic while holding the lock leaves whole values behind (each is replaced in one
        // step): keep going with them.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Makes `map` the live map the costmaps feed (and the services answer from), and puts the
    /// layers received so far into it.
    pub fn attach(&self, map: Arc<dyn LiveMap>) {
        let mut state = self.lock();
        for (name, source) in &state.sources {
            if let Some(layer) = &source.layer
                && let Err(e) = map.set_layer(name, layer)
            {
                warn!(topic = %name, error = %e, "costmap layer refused");
            }
        }
        state.map = Some(map);
    }

    /// The live map, once attached.
    pub fn map(&self) -> Option<Arc<dyn LiveMap>> {
        self.lock().map.clone()
    }

    /// The map frame layers are placed in.
    pub fn map_frame(&self) -> &str {
        &self.map_frame
    }

    /// A full costmap arrived on `source`.
    pub fn on_costmap(&self, source: &str, msg: OccupancyGridMsg, tf: &Mutex<TfBuffer>) {
        let mut state = self.lock();
        let map = state.map.clone();
        let Some(s) = state.sources.get_mut(source) else {
            return;
        };
        self.heard(source, s);
        s.grid = Some(msg);
        self.convert(source, s, map.as_deref(), tf);
    }

    /// An update arrived on `source`'s `*_updates` topic.
    pub fn on_update(&self, source: &str, update: &OccupancyGridUpdate, tf: &Mutex<TfBuffer>) {
        let mut state = self.lock();
        let map = state.map.clone();
        let Some(s) = state.sources.get_mut(source) else {
            return;
        };
        self.heard(source, s);
        let Some(grid) = s.grid.as_mut() else {
            s.refused.record(
                "costmap updates",
                source,
                1,
                "no full costmap yet to apply it to",
            );
            return;
        };
        if let Err(e) = apply_update(grid, update) {
            s.refused.record("costmap updates", source, 1, &e);
            return;
        }
        self.convert(source, s, map.as_deref(), tf);
    }

    fn heard(&self, source: &str, s: &mut Source) {
        if s.reported_silent {
            info!(topic = %source, "costmap arriving again");
        }
        s.heard = Some(Instant::now());
        s.reported_silent = false;
    }

    /// Converts `s`'s costmap into its layer and hands it to the map.
    fn convert(
        &self,
        source: &str,
        s: &mut Source,
        map: Option<&dyn LiveMap>,
        tf: &Mutex<TfBuffer>,
    ) {
        let Some(grid) = &s.grid else {
            return;
        };
        let placed = {
            let tf = tf.lock().unwrap_or_else(PoisonError::into_inner);
            map_from_frame(&tf, &self.map_frame, &grid.header.frame_id)
        };
        let layer = placed.and_then(|m| layer_from_costmap(grid, self.thresholds, &m));
        match layer {
            Ok(layer) => {
                if let Some(map) = map
                    && let Err(e) = map.set_layer(source, &layer)
                {
                    s.refused.record("costmaps", source, 1, &e.to_string());
                }
                s.layer = Some(layer);
            }
            // The last good layer stays: a costmap that cannot be placed now says nothing new.
            Err(e) => s.refused.record("costmaps", source, 1, &e),
        }
    }

    /// Reports, once each, the costmaps silent for `silence` (none since start, or none since
    /// the last); returns their names.
    pub fn report_silent(&self, silence: Duration) -> Vec<String> {
        let now = Instant::now();
        let mut out = Vec::new();
        for (name, s) in &mut self.lock().sources {
            let since = s.heard.unwrap_or(self.started);
            if !s.reported_silent && now.duration_since(since) >= silence {
                s.reported_silent = true;
                if s.heard.is_some() {
                    warn!(topic = %name, seconds = silence.as_secs_f64(), "costmap silent; keeping its last obstacles, not waiting for it");
                } else {
                    warn!(topic = %name, seconds = silence.as_secs_f64(), "no costmap yet; the mission goes on without its obstacles");
                }
                out.push(name.clone());
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::ros2::geometry::quaternion_of_yaw;
    use crate::ros2::messages::{Header, MapMetaData, Point, Pose};
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    use roomtour_robot::grid::BitSet;
    use roomtour_robot::live_map::{BlockedGrid, LiveMapError};

    /// A 4 × 3 costmap of 0.5 m cells at (10, 20) in `frame`, all free.
    fn costmap(frame: &str) -> OccupancyGridMsg {
        OccupancyGridMsg {
            header: Header {
                frame_id: frame.into(),
                ..Header::default()
            },
            info: MapMetaData {
                resolution: 0.5,
                width: 4,
                height: 3,
                origin: Pose {
                    position: Point {
                        x: 10.0,
                        y: 20.0,
                        z: 0.0,
                    },
                    orientation: quaternion_of_yaw(0.0),
                },
                ..MapMetaData::default()
            },
            data: vec![0; 12],
        }
    }

    #[test]
    fn lethal_cells_are_obstacles_and_inscribed_ones_blocked() {
        let mut m = costmap("map");
        m.data[0] = 100; // x 0, y 0
        m.data[6] = 99; // x 2, y 1
        m.data[7] = 98; // below both thresholds
        m.data[11] = -1; // unknown adds nothing
        let layer =
            layer_from_costmap(&m, CostThresholds::default(), &Isometry2::identity()).unwrap();
        assert_eq!(layer.cell_radius_m, 0.25);
        assert_eq!(layer.obstacles, vec![(10.25, 20.25)]);
        assert_eq!(layer.blocked, vec![(11.25, 20.75)]);
        // Lower thresholds take more cells.
        let lower = CostThresholds {
            lethal: 99,
            inscribed: 98,
        };
        let layer = layer_from_costmap(&m, lower, &Isometry2::identity()).unwrap();
        assert_eq!(layer.obstacles.len(), 2);
        assert_eq!(layer.blocked, vec![(11.75, 20.75)]);
    }

    #[test]
    fn a_costmap_in_another_frame_is_placed_through_tf() {
        let mut tf = TfBuffer::new(10.0);
        // map ← odom: 1 m along x, turned a quarter.
        let map_from_odom = Isometry3::from_parts(
            Translation3::new(1.0, 0.0, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2),
        );
        tf.set_transform("map", "odom", 0.0, map_from_odom, true)
            .unwrap();
        let mut m = costmap("odom");
        m.info.origin.position.x = 0.0;
        m.info.origin.position.y = 0.0;
        m.data[0] = 100;
        let place = map_from_frame(&tf, "map", "odom").unwrap();
        let layer = layer_from_costmap(&m, CostThresholds::default(), &place).unwrap();
        // Cell (0, 0) centre (0.25, 0.25) in odom → (1 - 0.25, 0.25) in map.
        let (x, y) = layer.obstacles[0];
        assert!(
            (x - 0.75).abs() < 1e-9 && (y - 0.25).abs() < 1e-9,
            "{x}, {y}"
        );
        assert_eq!(
            map_from_frame(&tf, "map", "").unwrap(),
            Isometry2::identity()
        );
        let e = map_from_frame(&tf, "map", "base_link").unwrap_err();
        assert!(e.contains("map <- base_link"), "{e}");
    }

    #[test]
    fn updates_patch_their_window_and_bad_ones_are_refused() {
        let mut m = costmap("map");
        let up = OccupancyGridUpdate {
            x: 1,
            y: 1,
            width: 2,
            height: 2,
            data: vec![100, 0, 99, 100],
            ..OccupancyGridUpdate::default()
        };
        apply_update(&mut m, &up).unwrap();
        assert_eq!(m.data, vec![0, 0, 0, 0, 0, 100, 0, 0, 0, 99, 100, 0]);
        let clear = OccupancyGridUpdate {
            data: vec![0; 4],
            ..up.clone()
        };
        apply_update(&mut m, &clear).unwrap();
        assert!(m.data.iter().all(|&v| v == 0));
        for (bad, needle) in [
            (OccupancyGridUpdate { x: 3, ..up.clone() }, "does not fit"),
            (
                OccupancyGridUpdate {
                    y: -1,
                    ..up.clone()
                },
                "does not fit",
            ),
            (
                OccupancyGridUpdate {
                    data: vec![0; 3],
                    ..up.clone()
                },
                "holds 3 cells",
            ),
        ] {
            let e = apply_update(&mut m, &bad).unwrap_err();
            assert!(e.contains(needle), "{e}");
        }
    }

    #[test]
    fn bad_costmaps_give_clear_errors() {
        let id = Isometry2::identity();
        let t = CostThresholds::default();
        let mut m = costmap("map");
        m.data.pop();
        assert!(
            layer_from_costmap(&m, t, &id)
                .unwrap_err()
                .contains("holds 11 cells")
        );
        let mut m = costmap("map");
        m.info.resolution = f32::NAN;
        assert!(
            layer_from_costmap(&m, t, &id)
                .unwrap_err()
                .contains("resolution")
        );
        let mut m = costmap("map");
        m.info.width = u32::MAX;
        m.info.height = u32::MAX;
        assert!(
            layer_from_costmap(&m, t, &id)
                .unwrap_err()
                .contains("exceeds")
        );
    }

    /// A live map recording the layers it is given.
    #[derive(Default)]
    struct Recorder(Mutex<Vec<(String, ObstacleLayer)>>);

    impl LiveMap for Recorder {
        fn set_layer(&self, source: &str, layer: &ObstacleLayer) -> Result<(), LiveMapError> {
            self.0.lock().unwrap().push((source.into(), layer.clone()));
            Ok(())
        }
        fn check_points(&self, points: &[(f64, f64)]) -> Vec<bool> {
            vec![true; points.len()]
        }
        fn blocked_grid(&self) -> BlockedGrid {
            BlockedGrid {
                width: 0,
                height: 0,
                resolution: 1.0,
                origin: Pose2D::default(),
                blocked: BitSet::new(0),
            }
        }
        fn revision(&self) -> u64 {
            0
        }
    }

    #[test]
    fn layers_before_the_map_are_applied_on_attach_and_updates_replace_them() {
        let tf = Mutex::new(TfBuffer::new(10.0));
        let topics = vec!["global_costmap/costmap".to_owned()];
        let c = Costmaps::new(&topics, CostThresholds::default(), "map");
        let mut m = costmap("map");
        m.data[0] = 100;
        c.on_costmap(&topics[0], m, &tf);
        // Unknown topics are ignored.
        c.on_costmap("other", costmap("map"), &tf);
        let rec = Arc::new(Recorder::default());
        c.attach(rec.clone());
        assert_eq!(rec.0.lock().unwrap().len(), 1);
        assert_eq!(rec.0.lock().unwrap()[0].1.obstacles.len(), 1);
        let clear = OccupancyGridUpdate {
            width: 1,
            height: 1,
            data: vec![0],
            ..OccupancyGridUpdate::default()
        };
        c.on_update(&topics[0], &clear, &tf);
        let got = rec.0.lock().unwrap().clone();
        assert_eq!(got.len(), 2);
        assert!(got[1].1.obstacles.is_empty(), "the update cleared it");
        // A costmap in an unknown frame keeps the last layer.
        c.on_costmap(&topics[0], costmap("nowhere"), &tf);
        assert_eq!(rec.0.lock().unwrap().len(), 2);
    }

    #[test]
    fn silence_is_reported_once_until_the_costmap_speaks_again() {
        let tf = Mutex::new(TfBuffer::new(10.0));
        let topics = vec!["a".to_owned(), "b".to_owned()];
        let c = Costmaps::new(&topics, CostThresholds::default(), "map");
        c.on_costmap("a", costmap("map"), &tf);
        assert_eq!(
            c.report_silent(Duration::from_secs(60)),
            Vec::<String>::new()
        );
        assert_eq!(c.report_silent(Duration::ZERO), vec!["a", "b"]);
        assert!(c.report_silent(Duration::ZERO).is_empty(), "once");
        c.on_costmap("a", costmap("map"), &tf);
        assert_eq!(c.report_silent(Duration::ZERO), vec!["a"]);
    }
}
