//! Squared Euclidean distances for segmentation, from the shared exact transform in
//! [`roomtour_core::grid::distance`] (whole squared cell distances compare exactly).

use roomtour_core::grid::distance::distance_to_mask;

/// Squared Euclidean distance (in cells²) from every cell to the nearest cell where `blocked`
/// is true; cells outside the image count as blocked.
///
/// The shared transform treats the outside as open, so the mask is framed by one blocked cell
/// when any free cell lies on the image edge (segmentation frames are already padded).
pub(crate) fn squared_distance(width: usize, height: usize, blocked: &[bool]) -> Vec<u32> {
    let edge_free = (0..width).any(|c| !blocked[c] || !blocked[(height - 1) * width + c])
        || (0..height).any(|r| !blocked[r * width] || !blocked[r * width + width - 1]);
    let (w, h, framed);
    let mask: &[bool] = if edge_free {
        (w, h) = (width + 2, height + 2);
        let mut m = vec![true; w * h];
        for r in 0..height {
            m[(r + 1) * w + 1..(r + 1) * w + 1 + width]
                .copy_from_slice(&blocked[r * width..(r + 1) * width]);
        }
        framed = m;
        &framed
    } else {
        (w, h) = (width, height);
        blocked
    };
    let Ok(field) = distance_to_mask(w, h, mask) else {
        // The mask has exactly w × h cells by construction.
        return vec![0; width * height];
    };
    let values = field.values();
    let mut out = Vec::with_capacity(width * height);
    let (dx, dy) = if edge_free { (1, 1) } else { (0, 0) };
    for r in 0..height {
        let row = &values[(r + dy) * w + dx..(r + dy) * w + dx + width];
        // Distances are square roots of whole numbers; squaring and rounding restores them.
        out.extend(row.iter().map(|&d| {
            let d = f64::from(d);
            (d * d).round().min(f64::from(u32::MAX)) as u32
        }));
    }
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use proptest::prelude::*;

    fn brute(width: usize, height: usize, blocked: &[bool]) -> Vec<u32> {
        let mut out = vec![0; width * height];
        for r in 0..height {
            for c in 0..width {
                let (ri, ci) = (r as i64, c as i64);
                let b = (ri + 1)
                    .min(height as i64 - ri)
                    .min(ci + 1)
                    .min(width as i64 - ci);
                let mut best = b * b;
                for r2 in 0..height {
                    for c2 in 0..width {
                        if blocked[r2 * width + c2] {
                            let (dr, dc) = (ri - r2 as i64, ci - c2 as i64);
                            best = best.min(dr * dr + dc * dc);
                        }
                    }
                }
                out[r * width + c] = best as u32;
            }
        }
        out
    }

    proptest! {
        #[test]
        fn matches_brute_force(w in 1usize..14, h in 1usize..14, bits in proptest::collection::vec(any::<u8>(), 196)) {
            let blocked: Vec<bool> = (0..w * h).map(|i| bits[i] < 40).collect();
            prop_assert_eq!(squared_distance(w, h, &blocked), brute(w, h, &blocked));
        }
    }
}
