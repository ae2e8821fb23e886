//! roomtour's Voronoi segmentation, after ipa_room_segmentation's Voronoi method (Thrun &
//! Bücken 1996): rooms are cut apart along the narrow passages of the generalized Voronoi
//! diagram of the free space.
//!
//! 1. The diagram is the ridge of the Euclidean distance map ([`diagram`]): cells whose
//!    clearance is a local maximum across some line through them, the centre line of every
//!    corridor, door and room.
//! 2. Critical points ([`critical`]) are diagram cells where the clearance along the diagram is
//!    a local minimum and that look like a door: the clearance lies between half the narrowest
//!    and half the widest door, the two nearest obstacle points lie on roughly opposite sides,
//!    and on both sides of the passage the free space widens to `depth_ratio` times the
//!    clearance (and by `min_depth_gain_m`) within `side_reach_m`. Of critical points whose
//!    clearance discs overlap (the same passage) only the narrowest is kept.
//! 3. Each critical point is joined to its two nearest obstacle points by straight separation
//!    lines; the connected parts of the free space left between the lines are the regions, and
//!    the line cells go to the region they touch first (wavefront growth).
//! 4. Merging (shared with the other distance-based methods, see `merge`): regions under the
//!    minimum room area join a neighbour, regions joined by a border longer than any door become
//!    one, and ill-shaped regions (more than `max_border_share` of their outline shared with one
//!    neighbour, e.g. a piece of corridor between two cuts) join that neighbour.
//!
//! Every step is linear in the cells except the per-critical-point work, which is bounded by the
//! door size and `side_reach_m` (a disc of a few thousand cells, usually left early).

mod critical;
mod diagram;

use super::components;
use super::frame::Frame;
use super::wavefront;

/// Parameters of the Voronoi method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoronoiParams {
    /// Narrowest opening that can be a door between two rooms (m); narrower gaps are never cut.
    pub min_door_width_m: f64,
    /// Widest opening that can be a door between two rooms (m).
    pub max_door_width_m: f64,
    /// How many times wider than the door both sides must become.
    pub depth_ratio: f64,
    /// How much wider than the door (in clearance) both sides must become (m).
    pub min_depth_gain_m: f64,
    /// How far from the door (m) the free space on each side must have widened.
    pub side_reach_m: f64,
    /// Smallest angle (degrees) at the critical point between its two nearest obstacle points.
    pub min_opposition_deg: f64,
    /// A region sharing more than this fraction of its outline with one neighbour joins it.
    pub max_border_share: f64,
}

impl Default for VoronoiParams {
    fn default() -> Self {
        Self {
            min_door_width_m: 0.4,
            max_door_width_m: 1.5,
            depth_ratio: 1.5,
            min_depth_gain_m: 0.25,
            side_reach_m: 1.5,
            min_opposition_deg: 110.0,
            max_border_share: 0.3,
        }
    }
}

/// Region labels 1.. for every cell where `open` is true (0 elsewhere) of a padded frame, given
/// the squared distance map `d2` of `open`.
pub(crate) fn regions(
    frame: &Frame,
    open: &[bool],
    d2: &[u32],
    resolution: f64,
    params: &VoronoiParams,
) -> Vec<u32> {
    let ridge = diagram::ridge(frame.w, open, d2);
    let cut = critical::separation_cells(frame, open, d2, &ridge, resolution, params);
    let mask: Vec<bool> = open.iter().zip(&cut).map(|(&o, &c)| o && !c).collect();
    let (mut labels, _) = components::label_components(frame.w, frame.h, &mask);
    wavefront::grow(&frame.nb, open, &mut labels);
    labels
}
