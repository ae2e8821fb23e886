//! Exact Euclidean distance transform (Felzenszwalb & Huttenlocher's lower envelope of
//! parabolas, two separable passes, linear time).
//!
//! Private to segmentation until the shared transform in `roomtour_core::grid` lands.

/// Squared Euclidean distance (in cells²) from every cell to the nearest cell where `blocked`
/// is true; cells outside the image count as blocked.
pub(crate) fn squared_distance(width: usize, height: usize, blocked: &[bool]) -> Vec<u32> {
    let mut out = vec![0u32; width * height];
    let n = width.max(height);
    let mut f = vec![0i64; n];
    let mut d = vec![0i64; n];
    let mut v = vec![0usize; n];
    let mut z = vec![0f64; n + 1];
    // Columns: distance along the column to a blocked cell or the image border.
    for c in 0..width {
        for r in 0..height {
            f[r] = if blocked[r * width + c] {
                0
            } else {
                let b = (r as i64 + 1).min((height - r) as i64);
                b * b
            };
        }
        envelope(&f[..height], &mut d[..height], &mut v, &mut z);
        for r in 0..height {
            out[r * width + c] = d[r].min(u32::MAX as i64) as u32;
        }
    }
    // Rows: combine with the column distances (and the left/right border).
    for r in 0..height {
        let row = &mut out[r * width..(r + 1) * width];
        for c in 0..width {
            let b = (c as i64 + 1).min((width - c) as i64);
            f[c] = i64::from(row[c]).min(b * b);
        }
        envelope(&f[..width], &mut d[..width], &mut v, &mut z);
        for c in 0..width {
            row[c] = d[c].min(u32::MAX as i64) as u32;
        }
    }
    out
}

/// `d[q] = min_p (q - p)² + f[p]` in linear time.
fn envelope(f: &[i64], d: &mut [i64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    let inter = |q: usize, p: usize| -> f64 {
        let (qf, pf) = (q as f64, p as f64);
        ((f[q] as f64 + qf * qf) - (f[p] as f64 + pf * pf)) / (2.0 * (qf - pf))
    };
    for q in 1..n {
        let mut s = inter(q, v[k]);
        while s <= z[k] {
            // k > 0 here: z[0] is -inf, so the loop cannot run past the first parabola.
            k -= 1;
            s = inter(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, out) in d.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q as i64 - p as i64;
        *out = dq * dq + f[p];
    }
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
                // Border: the nearest outside cell.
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
        fn matches_brute_force(w in 1usize..12, h in 1usize..12, seed in proptest::collection::vec(any::<bool>(), 144)) {
            let blocked: Vec<bool> = (0..w * h).map(|i| seed[i] && seed[(i * 7) % 144]).collect();
            prop_assert_eq!(squared_distance(w, h, &blocked), brute(w, h, &blocked));
        }
    }
}
