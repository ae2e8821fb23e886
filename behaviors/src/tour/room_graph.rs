//! Path lengths between many points through a graph of the rooms, instead of one map-wide
//! search per point.
//!
//! The map is cut into *regions*: the free cells of one room within one square tile of
//! [`TILE_CELLS`] (so a corridor system that the segmentation made one room, with hundreds of
//! doors, costs what its tiles cost). The nodes are the points themselves and *portals*: pairs
//! of 4-adjacent free cells of two regions (a door, the seam between two rooms of a corridor, a
//! tile edge). Along each region boundary, portals closer than [`PORTAL_SPACING_CELLS`] share
//! one node. Within every region, searches confined to its free cells give the lengths between
//! its nodes (computed once); a portal's two cells are joined by one step. The length between
//! two points is then a Dijkstra on this small graph.
//!
//! Every edge is a real path on the map, so a graph length is never shorter than the
//! full-resolution one, and a room unreachable on the map stays unreachable. It can be a little
//! longer: a path is forced through portal nodes (at most [`PORTAL_SPACING_CELLS`] cells off its
//! own crossing) and crosses boundaries by straight steps. `examples/room_graph_bench.rs`
//! measures the difference on the dev maps (docs/benchmarks.md, `room-graph`).

use std::cmp::Ordering;
use std::collections::HashMap;

use roomtour_robot::grid::path::{Passable, SearchGrid};

use super::TourError;
use super::distance_matrix::DistanceMatrix;
use crate::segmentation::bands;

/// Portal cells on the same room boundary within this Chebyshev distance (cells) of a chosen
/// portal are represented by it. Larger: fewer nodes (faster), paths a little longer.
pub const PORTAL_SPACING_CELLS: usize = 4;

/// Side of the tiles (cells) that cut rooms into regions: large enough that few paths cross
/// many tile edges, small enough that a region's searches stay cheap.
pub const TILE_CELLS: usize = 128;

/// A region: room label in the high half, tile index (row-major) in the low half.
type Region = u64;

/// The region of cell (`col`, `row`) with room `label` on a map `tiles_x` tiles wide.
fn region(label: u32, col: usize, row: usize, tiles_x: usize) -> Region {
    (u64::from(label) << 32) | (row / TILE_CELLS * tiles_x + col / TILE_CELLS) as u64
}

/// The free cells of one room inside its bounding box, as a grid of its own.
struct RoomWindow<'a, P, L> {
    map: &'a P,
    labels: &'a [L],
    label: u32,
    /// Top-left cell of the window on the map.
    origin: (usize, usize),
    size: (usize, usize),
}

impl<P: Passable, L: Copy + Into<u32>> Passable for RoomWindow<'_, P, L> {
    fn width(&self) -> usize {
        self.size.0
    }
    fn height(&self) -> usize {
        self.size.1
    }
    fn is_passable(&self, col: usize, row: usize) -> bool {
        let (c, r) = (self.origin.0 + col, self.origin.1 + row);
        self.map.is_passable(c, r) && self.labels[r * self.map.width() + c].into() == self.label
    }
}

/// A step between two 4-adjacent free cells of different regions, stored from the smaller
/// region.
#[derive(Debug, Clone, Copy)]
struct Crossing {
    rooms: (Region, Region),
    from: usize,
    to: usize,
}

/// The graph: a node per distinct cell, undirected weighted edges (lengths in cells).
#[derive(Default)]
struct Graph {
    node_of: HashMap<usize, u32>,
    cells: Vec<usize>,
    rooms: Vec<Region>,
    edges: Vec<Vec<(u32, f64)>>,
}

impl Graph {
    fn node(&mut self, cell: usize, room: Region) -> u32 {
        *self.node_of.entry(cell).or_insert_with(|| {
            self.cells.push(cell);
            self.rooms.push(room);
            self.edges.push(Vec::new());
            (self.cells.len() - 1) as u32
        })
    }

    fn link(&mut self, a: u32, b: u32, length: f64) {
        self.edges[a as usize].push((b, length));
        self.edges[b as usize].push((a, length));
    }
}

/// The symmetric matrix of path lengths between `cells` on `map`, scaled by `scale` m/cell,
/// through the graph of the rooms given by `labels` (one per map cell, image order; free cells
/// labelled 0 form a region of their own). Entries are infinite where the graph has no path.
pub fn room_graph_matrix<P, L>(
    map: &P,
    labels: &[L],
    cells: &[Option<(usize, usize)>],
    scale: f64,
) -> Result<DistanceMatrix, TourError>
where
    P: Passable + Sync,
    L: Copy + Into<u32> + Sync,
{
    let (w, h) = (map.width(), map.height());
    if labels.len() != w * h {
        return Err(TourError::LabelsSize {
            width: w,
            height: h,
            got: labels.len(),
        });
    }
    let tiles_x = w.div_ceil(TILE_CELLS);
    let region_of = |i: usize| region(labels[i].into(), i % w, i / w, tiles_x);
    let crossings = scan(map, labels);
    let mut graph = Graph::default();
    let points: Vec<Option<u32>> = cells
        .iter()
        .map(|c| c.map(|(c, r)| r * w + c))
        .map(|i| i.filter(|&i| map.is_passable(i % w, i / w)))
        .map(|i| i.map(|i| graph.node(i, region_of(i))))
        .collect();
    for x in portals(crossings, w) {
        let a = graph.node(x.from, x.rooms.0);
        let b = graph.node(x.to, x.rooms.1);
        graph.link(a, b, 1.0);
    }
    for (a, b, d) in within_rooms(map, labels, &graph) {
        graph.link(a, b, d);
    }
    let n = cells.len();
    let threads = bands::threads(w * h).clamp(1, n.max(1));
    let groups: Vec<Vec<usize>> = (0..threads)
        .map(|t| (t..n).step_by(threads).collect())
        .collect();
    let at = points_at(&graph, &points);
    let rows = bands::each(groups, |group| {
        let mut search = RowSearch::new(&graph);
        group
            .into_iter()
            .map(|i| (i, search.row(&graph, &points, &at, i)))
            .collect::<Vec<_>>()
    });
    let mut values = vec![f64::INFINITY; n * n];
    for (i, row) in rows.into_iter().flatten() {
        for (j, d) in row {
            values[i * n + j] = d * scale;
            values[j * n + i] = d * scale;
        }
    }
    DistanceMatrix::new(n, values)
}

/// One pass over the map: every step between free cells of two regions.
fn scan<P: Passable, L: Copy + Into<u32>>(map: &P, labels: &[L]) -> Vec<Crossing> {
    let (w, h) = (map.width(), map.height());
    let tiles_x = w.div_ceil(TILE_CELLS);
    let mut crossings = Vec::new();
    for r in 0..h {
        for c in 0..w {
            if !map.is_passable(c, r) {
                continue;
            }
            let i = r * w + c;
            let ra = region(labels[i].into(), c, r, tiles_x);
            // Right and down neighbours: every adjacent pair once.
            for (nc, nr) in [(c + 1, r), (c, r + 1)] {
                if nc >= w || nr >= h || !map.is_passable(nc, nr) {
                    continue;
                }
                let j = nr * w + nc;
                let rb = region(labels[j].into(), nc, nr, tiles_x);
                match ra.cmp(&rb) {
                    Ordering::Less => crossings.push(Crossing {
                        rooms: (ra, rb),
                        from: i,
                        to: j,
                    }),
                    Ordering::Greater => crossings.push(Crossing {
                        rooms: (rb, ra),
                        from: j,
                        to: i,
                    }),
                    Ordering::Equal => {}
                }
            }
        }
    }
    crossings
}

/// The crossings kept as graph nodes: per pair of regions, in map order, a crossing unless one
/// already kept lies within [`PORTAL_SPACING_CELLS`] of it.
fn portals(mut crossings: Vec<Crossing>, width: usize) -> Vec<Crossing> {
    crossings.sort_unstable_by_key(|x| (x.rooms, x.from));
    let near = |a: usize, b: usize| {
        let (ac, ar, bc, br) = (a % width, a / width, b % width, b / width);
        ac.abs_diff(bc).max(ar.abs_diff(br)) <= PORTAL_SPACING_CELLS
    };
    let mut kept: Vec<Crossing> = Vec::new();
    let mut pair_start = 0;
    for x in crossings {
        if kept.get(pair_start).is_none_or(|k| k.rooms != x.rooms) {
            pair_start = kept.len();
        }
        if !kept[pair_start..].iter().any(|k| near(k.from, x.from)) {
            kept.push(x);
        }
    }
    kept
}

/// The lengths (cells) between the nodes of each region, by searches confined to the region's
/// free cells; regions are shared out over the cores.
fn within_rooms<P, L>(map: &P, labels: &[L], graph: &Graph) -> Vec<(u32, u32, f64)>
where
    P: Passable + Sync,
    L: Copy + Into<u32> + Sync,
{
    let (w, h) = (map.width(), map.height());
    let tiles_x = w.div_ceil(TILE_CELLS);
    let mut order: Vec<u32> = (0..graph.rooms.len() as u32).collect();
    order.sort_by_key(|&n| graph.rooms[n as usize]);
    let work: Vec<(Region, Vec<u32>)> = order
        .chunk_by(|&a, &b| graph.rooms[a as usize] == graph.rooms[b as usize])
        .filter(|nodes| nodes.len() > 1)
        .map(|nodes| (graph.rooms[nodes[0] as usize], nodes.to_vec()))
        .collect();
    let threads = bands::threads(w * h).clamp(1, work.len().max(1));
    let mut groups: Vec<Vec<(Region, Vec<u32>)>> = vec![Vec::new(); threads];
    for (k, item) in work.into_iter().enumerate() {
        groups[k % threads].push(item);
    }
    bands::each(groups, |group| {
        let mut edges = Vec::new();
        for (key, nodes) in group {
            let from = edges.len();
            let tile = (key & u64::from(u32::MAX)) as usize;
            let (c0, r0) = (tile % tiles_x * TILE_CELLS, tile / tiles_x * TILE_CELLS);
            let window = RoomWindow {
                map,
                labels,
                label: (key >> 32) as u32,
                origin: (c0, r0),
                size: (TILE_CELLS.min(w - c0), TILE_CELLS.min(h - r0)),
            };
            let grid = SearchGrid::new(&window);
            let local = |n: u32| {
                let i = graph.cells[n as usize];
                (i % w - c0, i / w - r0)
            };
            // A room's free cells may fall apart into pieces (two door sides labelled 0, say):
            // one search from a node settles its piece and tells which nodes share it, so
            // the searches after it only target nodes they can reach and stop early.
            let mut pending = nodes;
            while let Some((&a, rest)) = pending.split_first() {
                let Ok(piece) = grid.dijkstra(local(a)) else {
                    // The node's cell is a free cell of this room inside its box, so the search
                    // cannot fail; a failure would only drop this node's edges.
                    pending = rest.to_vec();
                    continue;
                };
                let (mut same, others): (Vec<u32>, Vec<u32>) = rest.iter().partition(|&&b| {
                    let (c, r) = local(b);
                    piece.distance(c, r).is_some()
                });
                for &b in &same {
                    let (c, r) = local(b);
                    if let Some(d) = piece.distance(c, r) {
                        edges.push((a, b, d));
                    }
                }
                drop(piece);
                while let Some((&b, later)) = same.split_first() {
                    let targets: Vec<(usize, usize)> = later.iter().map(|&n| local(n)).collect();
                    if targets.is_empty() {
                        break;
                    }
                    if let Ok(tree) = grid.dijkstra_to(local(b), &targets) {
                        for (&n, &(c, r)) in later.iter().zip(&targets) {
                            if let Some(d) = tree.distance(c, r) {
                                edges.push((b, n, d));
                            }
                        }
                    }
                    same = later.to_vec();
                }
                pending = others;
            }
            drop_implied(&mut edges, from);
        }
        edges
    })
    .into_iter()
    .flatten()
    .collect()
}

/// Slack (cells) within which a path through a third node counts as long as a direct edge
/// (the sums of 1 and √2 steps may differ in their last bits).
const IMPLIED_SLACK: f64 = 1e-9;

/// Drops the edges of one region (`edges[from..]`, all pairs of its nodes) that a path
/// through another of its nodes is as short as. Lengths through the graph stay the same (to
/// [`IMPLIED_SLACK`] per dropped edge): the path of a dropped edge runs over two shorter
/// edges, each kept or dropped for the same reason. In an open room many nodes lie on a
/// shortest path between two others, so the rows relax far fewer edges.
fn drop_implied(edges: &mut Vec<(u32, u32, f64)>, from: usize) {
    let region = &edges[from..];
    if region.len() < 3 {
        return;
    }
    let mut nodes: Vec<u32> = region.iter().flat_map(|&(a, b, _)| [a, b]).collect();
    nodes.sort_unstable();
    nodes.dedup();
    let k = nodes.len();
    // Every end of an edge is in `nodes`, so the search always finds it.
    let index = |n: u32| nodes.binary_search(&n).unwrap_or_else(|i| i);
    let mut d = vec![f64::INFINITY; k * k];
    for &(a, b, len) in region {
        let (i, j) = (index(a), index(b));
        d[i * k + j] = len;
        d[j * k + i] = len;
    }
    let kept: Vec<(u32, u32, f64)> = region
        .iter()
        .filter(|&&(a, b, len)| {
            let (i, j) = (index(a), index(b));
            !(0..k).any(|c| c != i && c != j && d[i * k + c] + d[c * k + j] <= len + IMPLIED_SLACK)
        })
        .copied()
        .collect();
    edges.truncate(from);
    edges.extend(kept);
}

/// The points at each graph node, in point order (several points may share a node's cell).
fn points_at(graph: &Graph, points: &[Option<u32>]) -> Vec<Vec<usize>> {
    let mut at = vec![Vec::new(); graph.cells.len()];
    for (j, p) in points.iter().enumerate() {
        if let Some(node) = p {
            at[*node as usize].push(j);
        }
    }
    at
}

/// Dijkstra state kept from one row to the next: a node's length counts only when its stamp
/// is the current row's, so a row neither allocates nor clears a graph-sized array.
///
/// The queue is a ring of buckets one cell of length wide (Dial's algorithm): every edge is at
/// least 1 long (a crossing is one step; the other edges join distinct cells of a region), so
/// once the search reaches bucket k no node in it can still improve another node of it, and
/// all of them are final — each queue step is O(1) instead of a heap's O(log n), with the
/// same lengths.
struct RowSearch {
    dist: Vec<f64>,
    stamp: Vec<u32>,
    done: Vec<u32>,
    row: u32,
    buckets: Vec<Vec<u32>>,
}

impl RowSearch {
    fn new(graph: &Graph) -> Self {
        let nodes = graph.cells.len();
        let longest = graph
            .edges
            .iter()
            .flatten()
            .map(|&(_, len)| len)
            .fold(1.0, f64::max);
        // An edge leads at most ceil(longest) buckets ahead of the current one.
        let ring = longest.ceil() as usize + 2;
        Self {
            dist: vec![f64::INFINITY; nodes],
            stamp: vec![0; nodes],
            done: vec![0; nodes],
            row: 0,
            buckets: vec![Vec::new(); ring],
        }
    }

    fn dist(&self, u: u32) -> f64 {
        if self.stamp[u as usize] == self.row {
            self.dist[u as usize]
        } else {
            f64::INFINITY
        }
    }

    fn reach(&mut self, u: u32, d: f64) {
        self.stamp[u as usize] = self.row;
        self.dist[u as usize] = d;
        let ring = self.buckets.len();
        self.buckets[d as usize % ring].push(u);
    }

    /// Lengths (cells) from point `i` to the later points: Dijkstra on the graph that stops
    /// once they are all settled.
    fn row(
        &mut self,
        graph: &Graph,
        points: &[Option<u32>],
        at: &[Vec<usize>],
        i: usize,
    ) -> Vec<(usize, f64)> {
        let Some(source) = points[i] else {
            return Vec::new();
        };
        let mut wanted = points[i + 1..].iter().flatten().count();
        let mut out = Vec::with_capacity(wanted);
        self.row = self.row.wrapping_add(1);
        if self.row == 0 {
            // The stamps wrapped round: old ones could look current.
            self.stamp.fill(0);
            self.done.fill(0);
            self.row = 1;
        }
        for b in &mut self.buckets {
            b.clear();
        }
        self.reach(source, 0.0);
        let mut queued = 1usize;
        let mut current = Vec::new();
        let mut k = 0usize;
        while queued > 0 && wanted > 0 {
            let ring = self.buckets.len();
            std::mem::swap(&mut current, &mut self.buckets[k % ring]);
            queued -= current.len();
            for &u in &current {
                if self.done[u as usize] == self.row {
                    continue;
                }
                self.done[u as usize] = self.row;
                let d = self.dist[u as usize];
                for &j in at[u as usize].iter().filter(|&&j| j > i) {
                    out.push((j, d));
                    wanted -= 1;
                }
                for &(v, len) in &graph.edges[u as usize] {
                    let nd = d + len;
                    if nd < self.dist(v) {
                        self.reach(v, nd);
                        queued += 1;
                    }
                }
            }
            current.clear();
            k += 1;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use roomtour_robot::Pose2D;
    use roomtour_robot::grid::path::dijkstra;
    use roomtour_robot::grid::{Cell, OccupancyGrid};

    /// A 30 × 16 map: rooms A (columns 1–9), B (11–19) and C (21–28) in rows 1–10, walls
    /// between them with 1-cell doors at `doors`, and room D (rows 12–14) behind a wall without
    /// a door. Labels: 1 A, 2 B, 3 C, 4 D; a door cell takes the label `door_label` gives it.
    fn building(
        doors: &[(usize, usize)],
        door_label: impl Fn(usize, usize) -> u32,
    ) -> (OccupancyGrid, Vec<u32>) {
        let (w, h) = (30, 16);
        let mut g = OccupancyGrid::filled(w, h, Cell::Occupied, 0.05, Pose2D::default()).unwrap();
        let mut labels = vec![0u32; w * h];
        for r in 1..h - 1 {
            for c in 1..w - 1 {
                let room = match (c, r) {
                    (_, 11) | (10, _) | (20, _) if r <= 11 => None,
                    (_, 12..) => Some(4),
                    (..=9, _) => Some(1),
                    (11..=19, _) => Some(2),
                    _ => Some(3),
                };
                if let Some(room) = room {
                    g.set(c, r, Cell::Free);
                    labels[r * w + c] = room;
                }
            }
        }
        for &(c, r) in doors {
            g.set(c, r, Cell::Free);
            labels[r * w + c] = door_label(c, r);
        }
        (g, labels)
    }

    fn exact(g: &OccupancyGrid, cells: &[Option<(usize, usize)>]) -> DistanceMatrix {
        let n = cells.len();
        DistanceMatrix::from_fn(n, |i, j| {
            let tree = dijkstra(g, cells[i].unwrap()).unwrap();
            let (c, r) = cells[j].unwrap();
            tree.distance(c, r).unwrap_or(f64::INFINITY)
        })
        .unwrap()
    }

    fn points() -> Vec<Option<(usize, usize)>> {
        [(5, 5), (15, 5), (25, 5), (2, 9), (18, 9), (5, 13)]
            .into_iter()
            .map(Some)
            .collect()
    }

    /// A free `w` × `h` hall with a one-cell wall around it.
    fn walled_hall(w: usize, h: usize) -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(w, h, Cell::Free, 0.05, Pose2D::default()).unwrap();
        for r in 0..h {
            for c in 0..w {
                if r == 0 || c == 0 || r == h - 1 || c == w - 1 {
                    g.set(c, r, Cell::Occupied);
                }
            }
        }
        g
    }

    /// Every graph length is at least the full search's and at most `crossings` short
    /// detours (one per region boundary crossed) longer.
    fn assert_within_detours(graph: &DistanceMatrix, full: &DistanceMatrix, crossings: f64) {
        let detour = 2.0 * std::f64::consts::SQRT_2 * PORTAL_SPACING_CELLS as f64;
        for i in 0..full.size() {
            for j in 0..full.size() {
                let (a, b) = (graph.get(i, j), full.get(i, j));
                assert!(
                    a >= b - 1e-9 && a <= b + crossings * detour,
                    "({i}, {j}): {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn lengths_through_doors_equal_the_full_search() {
        // Two doors between A and B (the lower one is shorter from (2, 9) to (18, 9)), one
        // between B and C: B is a room with three doors, A one with two.
        let doors = [(10, 2), (10, 9), (20, 6)];
        for door_label in [|c: usize, _| if c == 10 { 1 } else { 2 }, |_, _| 0] {
            let (g, labels) = building(&doors, door_label);
            let cells = points();
            let graph = room_graph_matrix(&g, &labels, &cells, 1.0).unwrap();
            let full = exact(&g, &cells);
            for i in 0..cells.len() {
                for j in 0..cells.len() {
                    let (a, b) = (graph.get(i, j), full.get(i, j));
                    assert!(
                        a == b || (a - b).abs() < 1e-9,
                        "({i}, {j}): graph {a}, full search {b}"
                    );
                }
            }
            assert!(full.get(3, 4).is_finite());
        }
    }

    #[test]
    fn a_room_without_a_door_stays_unreachable() {
        let (g, labels) = building(&[(10, 2), (20, 6)], |c, _| if c == 10 { 1 } else { 2 });
        let cells = points();
        let m = room_graph_matrix(&g, &labels, &cells, 0.05).unwrap();
        for i in 0..5 {
            assert!(m.get(i, 5).is_infinite() && m.get(5, i).is_infinite());
        }
        assert!((m.get(0, 2) - exact(&g, &cells).get(0, 2) * 0.05).abs() < 1e-9);
    }

    #[test]
    fn an_open_boundary_costs_at_most_a_short_detour_per_crossing() {
        // One free hall split into three rooms by labels only: every column is a crossing.
        let (w, h) = (60, 30);
        let g = walled_hall(w, h);
        let mut labels = vec![0u32; w * h];
        for r in 0..h {
            for c in 0..w {
                labels[r * w + c] = 1 + (c / 20) as u32 + 3 * (r / 15) as u32;
            }
        }
        let cells: Vec<Option<(usize, usize)>> = [(3, 3), (57, 26), (30, 2), (10, 27), (45, 14)]
            .into_iter()
            .map(Some)
            .collect();
        let graph = room_graph_matrix(&g, &labels, &cells, 1.0).unwrap();
        // At most four crossings on these routes.
        assert_within_detours(&graph, &exact(&g, &cells), 4.0);
    }

    #[test]
    fn a_room_longer_than_a_tile_is_searched_tile_by_tile() {
        // One corridor room of 2.5 tiles: paths along it cross two tile edges.
        let (w, h) = (TILE_CELLS * 5 / 2, 12);
        let g = walled_hall(w, h);
        let labels = vec![1u16; w * h];
        let cells: Vec<Option<(usize, usize)>> =
            [(2, 5), (w - 3, 5), (w / 2, 2), (TILE_CELLS - 1, 9)]
                .into_iter()
                .map(Some)
                .collect();
        let graph = room_graph_matrix(&g, &labels, &cells, 1.0).unwrap();
        let full = exact(&g, &cells);
        assert_within_detours(&graph, &full, 2.0);
        // End to end, the detours are a small part of the length.
        assert!(graph.get(0, 1) <= full.get(0, 1) * 1.01);
    }

    #[test]
    fn only_edges_a_third_node_makes_as_short_are_dropped() {
        // Region nodes 7–10 (edges from index 1; the edge before belongs to another region):
        // 7–9 (7) is as long as 7–8–9 (3 + 4) and 9–10 (5) as 9–8–10 (4 + 1), so both go;
        // every other edge is shorter than any way round through a third node.
        let mut edges = vec![(1, 2, 5.0), (7, 8, 3.0), (8, 9, 4.0), (7, 9, 7.0)];
        edges.extend([(7, 10, 3.0), (8, 10, 1.0), (9, 10, 5.0)]);
        drop_implied(&mut edges, 1);
        assert_eq!(
            edges,
            vec![
                (1, 2, 5.0),
                (7, 8, 3.0),
                (8, 9, 4.0),
                (7, 10, 3.0),
                (8, 10, 1.0)
            ]
        );
    }

    #[test]
    fn labels_of_the_wrong_size_are_refused() {
        let (g, _) = building(&[], |_, _| 0);
        let err = room_graph_matrix(&g, &[0u16; 3], &points(), 1.0).unwrap_err();
        assert!(matches!(err, TourError::LabelsSize { got: 3, .. }));
    }
}
