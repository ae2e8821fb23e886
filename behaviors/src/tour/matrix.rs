//! Distance matrices: path lengths between the start and the room centres on the inflated map.

use roomtour_robot::grid::path::{CoarseGrid, Passable, SearchGrid, dijkstra_to};

use super::TourError;
pub use super::distance_matrix::DistanceMatrix;
use super::room_graph::room_graph_matrix;
use crate::inflation::InflatedMap;
use crate::segmentation::bands;

/// How [`path_matrix`] searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatrixOptions {
    /// Downsampling factor of the search grid (1 = full resolution). On the coarse grid a block
    /// is passable iff all its cells are; if a node reachable at full resolution is unreachable
    /// on the coarse grid (a door too narrow for the blocks), the matrix is computed again at
    /// full resolution.
    pub coarse_factor: usize,
    /// How far (m) a node may be moved to the nearest free cell of the inflated map (a start
    /// in the inflation zone of a wall, a centre in a tight room).
    pub snap_m: f64,
}

impl MatrixOptions {
    /// Defaults for a map of `resolution` m/cell: coarse blocks of about 0.1 m (any corridor
    /// at least 3 cells wide keeps an aligned pair of cells at factor 2), snapping up to 0.5 m.
    pub fn for_resolution(resolution: f64) -> Self {
        let coarse_factor = if resolution > 0.0 {
            ((0.1 / resolution).floor() as usize).clamp(1, 4)
        } else {
            1
        };
        Self {
            coarse_factor,
            snap_m: 0.5,
        }
    }
}

/// A distance matrix between map-frame points on the inflated map.
#[derive(Debug, Clone, PartialEq)]
pub struct PathMatrix {
    /// Path lengths (m) between the points; infinite where no path exists.
    pub matrix: DistanceMatrix,
    /// The free cell used for each point (`None`: no free cell within the snap distance).
    pub cells: Vec<Option<(usize, usize)>>,
    /// The downsampling factor the lengths were computed with (1 after a fallback).
    pub factor: usize,
}

/// Path lengths between all `points` (map frame), one Dijkstra per point (stopping once the
/// later points are settled) instead of one A* per pair.
pub fn path_matrix(
    map: &InflatedMap,
    points: &[(f64, f64)],
    options: MatrixOptions,
) -> Result<PathMatrix, TourError> {
    let cells = snap_cells(map, points, options.snap_m);
    let factor = options.coarse_factor.max(1);
    if factor > 1 {
        let coarse = CoarseGrid::new(map, factor)?;
        let coarse_cells: Vec<Option<(usize, usize)>> = cells
            .iter()
            .map(|c| c.and_then(|(c, r)| coarse.nearest_passable(c, r, 1)))
            .collect();
        let lengths = matrix_on(&coarse, &coarse_cells, map.resolution() * factor as f64)?;
        if !needs_fine(map, &cells, &lengths)? {
            return Ok(PathMatrix {
                matrix: lengths,
                cells,
                factor,
            });
        }
    }
    let matrix = matrix_on(map, &cells, map.resolution())?;
    Ok(PathMatrix {
        matrix,
        cells,
        factor: 1,
    })
}

/// Path lengths between all `points` (map frame) through the graph of the rooms whose id per
/// map cell is `labels` ([`room_graph_matrix`], at full resolution). Reachability stays exact:
/// if a node the graph cannot reach from node 0 is reachable on the map, the matrix is
/// [`path_matrix`]'s instead.
pub fn path_matrix_in_rooms<L>(
    map: &InflatedMap,
    labels: &[L],
    points: &[(f64, f64)],
    options: MatrixOptions,
) -> Result<PathMatrix, TourError>
where
    L: Copy + Into<u32> + Sync,
{
    let cells = snap_cells(map, points, options.snap_m);
    let matrix = room_graph_matrix(map, labels, &cells, map.resolution())?;
    if needs_fine(map, &cells, &matrix)? {
        return path_matrix(map, points, options);
    }
    Ok(PathMatrix {
        matrix,
        cells,
        factor: 1,
    })
}

/// The free cell of the inflated map nearest to each point, within `snap_m`.
fn snap_cells(
    map: &InflatedMap,
    points: &[(f64, f64)],
    snap_m: f64,
) -> Vec<Option<(usize, usize)>> {
    points
        .iter()
        .map(|&(x, y)| map.nearest_free_cell(x, y, snap_m))
        .collect()
}

/// Whether a node unreachable from node 0 in `coarse` (a coarse grid's or the room graph's
/// lengths) is reachable at full resolution.
fn needs_fine(
    map: &InflatedMap,
    cells: &[Option<(usize, usize)>],
    coarse: &DistanceMatrix,
) -> Result<bool, TourError> {
    let Some(Some(source)) = cells.first().copied() else {
        return Ok(false);
    };
    let lost: Vec<(usize, usize)> = (1..cells.len())
        .filter(|&j| coarse.get(0, j).is_infinite())
        .filter_map(|j| cells[j])
        .collect();
    if lost.is_empty() {
        return Ok(false);
    }
    let tree = dijkstra_to(map, source, &lost)?;
    Ok(lost.iter().any(|&(c, r)| tree.distance(c, r).is_some()))
}

/// The symmetric matrix of path lengths between `cells` on `grid`, scaled by `scale` m/cell.
/// Row `i` is one Dijkstra from node `i` that stops once the later nodes are settled; the rows
/// run on the machine's cores (interleaved, as early rows explore more), with the same result
/// as one after another.
fn matrix_on<P: Passable>(
    grid: &P,
    cells: &[Option<(usize, usize)>],
    scale: f64,
) -> Result<DistanceMatrix, TourError> {
    let grid = SearchGrid::new(grid);
    let n = cells.len();
    let row = |i: usize| -> Result<Vec<(usize, f64)>, TourError> {
        let Some(source) = cells[i] else {
            return Ok(Vec::new());
        };
        let later: Vec<(usize, usize)> = cells[i + 1..].iter().flatten().copied().collect();
        if later.is_empty() {
            return Ok(Vec::new());
        }
        let tree = grid.dijkstra_to(source, &later)?;
        Ok((i + 1..n)
            .filter_map(|j| {
                let (c, r) = cells[j]?;
                Some((j, tree.distance(c, r)? * scale))
            })
            .collect())
    };
    let threads = bands::threads(grid.width() * grid.height()).clamp(1, n.max(1));
    let groups: Vec<Vec<usize>> = (0..threads)
        .map(|t| (t..n).step_by(threads).collect())
        .collect();
    let rows = bands::each(groups, |group| {
        group
            .into_iter()
            .map(|i| row(i).map(|r| (i, r)))
            .collect::<Result<Vec<_>, _>>()
    });
    let mut values = vec![f64::INFINITY; n * n];
    for group in rows {
        for (i, row) in group? {
            for (j, d) in row {
                values[i * n + j] = d;
                values[j * n + i] = d;
            }
        }
    }
    DistanceMatrix::new(n, values)
}
