//! The generalized Voronoi diagram of the free space on the grid: the ridge of the distance map.
//!
//! A point of the diagram has two or more nearest obstacle points, so the distance map is a
//! tent across the diagram there. On the grid, a cell is on the ridge if along one of the four
//! lines through it (row, column, two diagonals) its clearance is at least that of both
//! neighbours and more than one of them. Plateaus along a line (a corridor's length) do not
//! count, so the ridge is the centre line (two cells wide where the width is even), not a band.

/// Whether each cell of a `w`-wide padded frame lies on the diagram of the cells where `open`
/// is true, given their squared distance map `d2` (0 on closed cells).
pub(super) fn ridge(w: usize, open: &[bool], d2: &[u32]) -> Vec<bool> {
    let wi = w as isize;
    let lines = [1, wi, wi + 1, wi - 1];
    open.iter()
        .enumerate()
        .map(|(i, &o)| {
            // Open cells are never on the padding ring: both neighbours exist.
            o && lines.iter().any(|&s| {
                let (a, b, d) = (
                    d2[i.wrapping_add_signed(-s)],
                    d2[i.wrapping_add_signed(s)],
                    d2[i],
                );
                d >= a && d >= b && (d > a || d > b)
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::segmentation::edt;

    /// A padded frame of `w × h` with the given free rectangles (col0, row0, col1, row1 inclusive).
    fn frame(w: usize, h: usize, rects: &[(usize, usize, usize, usize)]) -> Vec<bool> {
        let mut open = vec![false; w * h];
        for &(c0, r0, c1, r1) in rects {
            for r in r0..=r1 {
                for c in c0..=c1 {
                    open[r * w + c] = true;
                }
            }
        }
        open
    }

    #[test]
    fn a_corridor_has_its_centre_line_as_ridge() {
        // Free rows 1..=7 (odd width: one centre row, 4), columns 1..=28.
        let (w, h) = (30, 9);
        let open = frame(w, h, &[(1, 1, 28, 7)]);
        let blocked: Vec<bool> = open.iter().map(|o| !o).collect();
        let d2 = edt::squared_distance(w, h, &blocked);
        let ridge = ridge(w, &open, &d2);
        // Away from the corridor's ends only the centre row is ridge.
        for c in 6..24 {
            for r in 1..=7 {
                assert_eq!(ridge[r * w + c], r == 4, "cell ({c}, {r})");
            }
        }
    }

    #[test]
    fn two_rooms_and_a_door_have_one_connected_ridge_through_the_door() {
        // Two 15 × 15 rooms, a 1-cell wall at column 17 with a 5-cell door in rows 6..=10.
        let (w, h) = (35, 18);
        let open = frame(w, h, &[(1, 1, 16, 16), (18, 1, 33, 16), (17, 6, 17, 10)]);
        let blocked: Vec<bool> = open.iter().map(|o| !o).collect();
        let d2 = edt::squared_distance(w, h, &blocked);
        let ridge = ridge(w, &open, &d2);
        // The door's middle cell is on the ridge, its edges are not.
        assert!(ridge[8 * w + 17]);
        assert!(!ridge[6 * w + 17] && !ridge[10 * w + 17]);
        // The ridge connects the two rooms' centres (8-connected).
        let (labels, _) = crate::segmentation::components::label_components(w, h, &ridge);
        assert_ne!(labels[8 * w + 8], 0);
        assert_eq!(labels[8 * w + 8], labels[8 * w + 25]);
    }
}
