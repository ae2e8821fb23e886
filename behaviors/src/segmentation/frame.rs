//! The working frame of a segmentation: the grid cropped to the bounding box of its free cells
//! and padded with a one-cell frame of non-free cells, so that every free cell has all eight
//! neighbours inside the frame (no bounds checks in the inner loops) and maps with large
//! unknown margins cost only their building's extent.

use roomtour_core::grid::OccupancyGrid;

/// A cropped, padded copy of a grid's free space.
pub(crate) struct Frame {
    /// Padded width.
    pub w: usize,
    /// Padded height.
    pub h: usize,
    /// Image column of frame column 1 (frame column 0 is padding).
    pub col0: usize,
    /// Image row of frame row 1.
    pub row0: usize,
    /// Free cells; the padding is never free.
    pub free: Vec<bool>,
    /// Whether each cell lies on the padding (outside the crop).
    pub pad: Vec<bool>,
    /// Index offsets of the 8 neighbours in ipa's order (-1,-1) (-1,0) (-1,1) (0,-1) (0,1)
    /// (1,-1) (1,0) (1,1) (row, column).
    pub nb: [isize; 8],
}

impl Frame {
    /// The frame of `grid`; `None` if the grid has no free cell.
    pub(crate) fn new(grid: &OccupancyGrid) -> Option<Frame> {
        let (gw, gh) = (grid.width(), grid.height());
        let cells = grid.cells();
        let (mut c0, mut r0, mut c1, mut r1) = (usize::MAX, usize::MAX, 0, 0);
        for r in 0..gh {
            let row = &cells[r * gw..(r + 1) * gw];
            let Some(first) = row.iter().position(|c| c.is_free()) else {
                continue;
            };
            // A row with a first free cell also has a last one.
            let last = row.iter().rposition(|c| c.is_free()).unwrap_or(first);
            c0 = c0.min(first);
            c1 = c1.max(last);
            r0 = r0.min(r);
            r1 = r1.max(r);
        }
        if c0 == usize::MAX {
            return None;
        }
        // One non-free margin cell of the image where there is one, then the padding.
        let (c0, r0) = (c0.saturating_sub(1), r0.saturating_sub(1));
        let (c1, r1) = ((c1 + 1).min(gw - 1), (r1 + 1).min(gh - 1));
        let (w, h) = (c1 - c0 + 3, r1 - r0 + 3);
        let mut free = vec![false; w * h];
        let mut pad = vec![true; w * h];
        for r in r0..=r1 {
            let src = &cells[r * gw + c0..=r * gw + c1];
            let base = (r - r0 + 1) * w + 1;
            for (k, c) in src.iter().enumerate() {
                free[base + k] = c.is_free();
                pad[base + k] = false;
            }
        }
        let wi = w as isize;
        Some(Frame {
            w,
            h,
            col0: c0,
            row0: r0,
            free,
            pad,
            nb: [-wi - 1, -wi, -wi + 1, -1, 1, wi - 1, wi, wi + 1],
        })
    }

    /// Image (column, row) of frame cell `i` (which must not be padding).
    pub(crate) fn image_cell(&self, i: usize) -> (usize, usize) {
        (i % self.w - 1 + self.col0, i / self.w - 1 + self.row0)
    }

    /// Copies frame labels into a full-size label grid of `gw × gh` cells.
    pub(crate) fn paste(&self, labels: &[u32], gw: usize, gh: usize) -> Vec<u32> {
        let mut out = vec![0u32; gw * gh];
        let cw = (self.w - 2).min(gw.saturating_sub(self.col0));
        for fr in 1..self.h - 1 {
            let r = fr - 1 + self.row0;
            if r >= gh {
                break;
            }
            let src = &labels[fr * self.w + 1..fr * self.w + 1 + cw];
            out[r * gw + self.col0..r * gw + self.col0 + cw].copy_from_slice(src);
        }
        out
    }
}
