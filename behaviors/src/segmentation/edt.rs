//! Exact Euclidean distance transform (Meijster, Roerdink & Hesselink 2000): a column pass as
//! two row-major sweeps, then a lower envelope of parabolas per row; linear time, integer
//! arithmetic.
//!
//! Private to segmentation until the shared transform in `roomtour_core::grid` lands.

/// Squared Euclidean distance (in cells²) from every cell to the nearest cell where `blocked`
/// is true; cells outside the image count as blocked.
pub(crate) fn squared_distance(width: usize, height: usize, blocked: &[bool]) -> Vec<u32> {
    let (w, h) = (width, height);
    // Phase 1: vertical distance to the nearest blocked cell (or the image edge), per column.
    let mut g = vec![0u32; w * h];
    for r in 0..h {
        for c in 0..w {
            let i = r * w + c;
            g[i] = if blocked[i] {
                0
            } else if r == 0 {
                1
            } else {
                g[i - w] + 1
            };
        }
    }
    for r in (0..h).rev() {
        for c in 0..w {
            let i = r * w + c;
            let below = if r + 1 == h { 1 } else { g[i + w] + 1 };
            if below < g[i] {
                g[i] = below;
            }
        }
    }
    // Phase 2: per row, d(x) = min_i (x - i)² + g(i)². Blocked cells inside a blocked run are
    // never nearer than the run's ends, so only run ends (and free cells) are sites; the
    // outside cells left and right of the row are blocked run ends too.
    let mut out = vec![0u32; w * h];
    let mut pos: Vec<i64> = Vec::with_capacity(w + 2);
    let mut val: Vec<i64> = Vec::with_capacity(w + 2);
    let mut env: Vec<usize> = Vec::with_capacity(w + 2); // indices into pos/val
    let mut start: Vec<i64> = Vec::with_capacity(w + 2); // first x where env[k] is lowest
    for r in 0..h {
        let row = &g[r * w..(r + 1) * w];
        if row.iter().all(|&v| v == 0) {
            continue;
        }
        pos.clear();
        val.clear();
        pos.push(-1);
        val.push(0);
        for c in 0..w {
            let v = row[c];
            let site = v != 0 || (c > 0 && row[c - 1] != 0) || (c + 1 < w && row[c + 1] != 0);
            if site {
                pos.push(c as i64);
                val.push(i64::from(v) * i64::from(v));
            }
        }
        pos.push(w as i64);
        val.push(0);
        // Lower envelope of the parabolas y = (x - pos)² + val.
        env.clear();
        start.clear();
        for k in 0..pos.len() {
            loop {
                let Some(&top) = env.last() else {
                    env.push(k);
                    start.push(i64::MIN);
                    break;
                };
                // First integer x from which parabola k is strictly lower than `top`.
                let (p, q) = (pos[top], pos[k]);
                let num = q * q - p * p + val[k] - val[top];
                let x = num.div_euclid(2 * (q - p)) + 1;
                if x <= *start.last().unwrap_or(&i64::MIN) {
                    env.pop();
                    start.pop();
                    continue;
                }
                env.push(k);
                start.push(x);
                break;
            }
        }
        let mut k = 0;
        let orow = &mut out[r * w..(r + 1) * w];
        for (c, o) in orow.iter_mut().enumerate() {
            if row[c] == 0 {
                continue;
            }
            let x = c as i64;
            while k + 1 < env.len() && start[k + 1] <= x {
                k += 1;
            }
            let e = env[k];
            let d = (x - pos[e]) * (x - pos[e]) + val[e];
            *o = d.min(i64::from(u32::MAX)) as u32;
        }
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
