//! Exact squared Euclidean distance transform for segmentation, in whole cells² (which compare
//! exactly), in linear time: a column pass (rows to the nearest closed cell in the same column)
//! and, per row, the lower envelope of parabolas (Meijster, Roerdink & Hesselink 2000) in
//! integer arithmetic.
//!
//! The row pass works run by run: for a cell in a run of open cells, no column beyond the closed
//! cells that end the run can be nearer than those closed cells themselves, so each run is an
//! envelope problem of its own and closed cells cost nothing but the column pass.
//!
//! Columns are independent in the column pass and rows in the row pass: large grids split
//! both across the cores.

use super::bands;

/// Squared Euclidean distance (in cells²) from every cell to the nearest cell where `blocked`
/// is true; cells outside the image count as blocked.
#[cfg(test)]
pub(crate) fn squared_distance(width: usize, height: usize, blocked: &[bool]) -> Vec<u32> {
    let open: Vec<bool> = blocked.iter().map(|b| !b).collect();
    squared_distance_open(width, height, &open)
}

/// Squared Euclidean distance (in cells²) from every cell to the nearest cell where `open` is
/// false (0 on those cells); cells outside the image count as closed.
pub(crate) fn squared_distance_open(width: usize, height: usize, open: &[bool]) -> Vec<u32> {
    squared_distance_into(width, height, open, Vec::new())
}

/// [`squared_distance_open`] into `buffer`'s memory (a buffer that the caller no longer needs:
/// memory in use costs no page faults).
pub(crate) fn squared_distance_into(
    width: usize,
    height: usize,
    open: &[bool],
    buffer: Vec<u32>,
) -> Vec<u32> {
    squared_distance_on(width, height, open, bands::threads(width * height), buffer)
}

/// [`squared_distance_into`] on `threads` threads.
fn squared_distance_on(
    width: usize,
    height: usize,
    open: &[bool],
    threads: usize,
    mut out: Vec<u32>,
) -> Vec<u32> {
    let n = width * height;
    // Every cell is written by the column pass: the buffer's old values can stay (no pass to
    // clear them); the zeros of a grown buffer only matter for bad input.
    out.truncate(n);
    out.resize(n, 0);
    if n == 0 || open.len() != n {
        return out;
    }
    column_pass(&mut out, width, height, open, threads);
    // Row pass, one run of open cells at a time.
    bands::rows(&mut out, width, threads, |_, band| {
        let mut env = Envelope::default();
        for row in band.chunks_exact_mut(width) {
            let mut c = 0;
            while c < width {
                if row[c] == 0 {
                    c += 1;
                    continue;
                }
                let start = c;
                while c < width && row[c] != 0 {
                    c += 1;
                }
                env.run(&mut row[start..c]);
            }
        }
    });
    out
}

/// The column pass: rows from every cell to the nearest closed cell (or the outside) in its
/// column, downwards then upwards; every cell of `out` (`width × height`) is written.
fn column_pass(out: &mut [u32], width: usize, height: usize, open: &[bool], threads: usize) {
    // Column pass, downwards then upwards: rows to the nearest closed cell (or the outside).
    bands::columns(out, width, threads, |c0, strip| {
        let Some(first) = strip.first_mut() else {
            return;
        };
        let cols = first.len();
        for (k, o) in first.iter_mut().enumerate() {
            *o = u32::from(open[c0 + k]);
        }
        for r in 1..height {
            let (prev, cur) = strip[r - 1..=r].split_at_mut(1);
            let f = &open[r * width + c0..r * width + c0 + cols];
            for ((o, &p), &f) in cur[0].iter_mut().zip(prev[0].iter()).zip(f) {
                *o = (p + 1) * u32::from(f);
            }
        }
        for o in strip[height - 1].iter_mut() {
            *o = (*o).min(1);
        }
        for r in (0..height - 1).rev() {
            let (cur, next) = strip[r..=r + 1].split_at_mut(1);
            for (o, &nx) in cur[0].iter_mut().zip(next[0].iter()) {
                *o = (*o).min(nx + 1);
            }
        }
    });
}

/// Per label `0..k` of `labels`: the cell where `open` is true that is farthest from every
/// closed cell (or the outside), with its squared distance in cells² (first in scan order on
/// ties; `(0, usize::MAX)` for a label without open cells). Every run of open cells must carry
/// one label. Like the maximum of [`squared_distance_open`] per label, but a run is skipped
/// when no cell of it can beat its label's best so far (the column distances and the run's
/// length bound it), which skips most of a room once its middle is passed.
///
/// Only the columns `spans[row]` (start, end exclusive) of each row can hold open cells, and
/// only they are stored: the distances live in `buffer`'s memory as the rows' spans one after
/// another, so the cells outside them cost neither a pass nor a page.
pub(crate) fn deepest(
    (width, height): (usize, usize),
    spans: &[(usize, usize)],
    open: &[bool],
    labels: &[u32],
    k: usize,
    buffer: Vec<u32>,
) -> Vec<(u32, usize)> {
    const NONE: usize = usize::MAX;
    let n = width * height;
    let valid = spans.iter().all(|&(lo, hi)| lo <= hi && hi <= width);
    if n == 0 || open.len() != n || labels.len() != n || spans.len() != height || !valid {
        return vec![(0, NONE); k];
    }
    deepest_on(width, spans, open, labels, k, buffer, bands::threads(n))
}

/// One row's part of the packed span distances: its first column and its cells.
type Piece<'a> = (usize, &'a mut [u32]);

/// [`deepest`] on `threads` threads.
fn deepest_on(
    width: usize,
    spans: &[(usize, usize)],
    open: &[bool],
    labels: &[u32],
    k: usize,
    mut out: Vec<u32>,
    threads: usize,
) -> Vec<(u32, usize)> {
    const NONE: usize = usize::MAX;
    let total: usize = spans.iter().map(|&(lo, hi)| hi - lo).sum();
    // The column pass writes every packed cell: old values can stay.
    out.truncate(total);
    out.resize(total, 0);
    let threads = threads.clamp(1, width.max(1));
    let strips = packed_strips(&mut out, spans, width.div_ceil(threads), threads);
    bands::each(strips, |mut pieces| {
        packed_column_pass(&mut pieces, width, open);
    });
    // Merged in band order, so that ties keep the first cell in scan order.
    let found = bands::each(packed_bands(&mut out, spans, threads), |(first, rows)| {
        deepest_in_rows(
            &spans[first..first + rows.len()],
            first,
            rows,
            width,
            labels,
            k,
        )
    });
    let mut best = vec![(0, NONE); k];
    for band in found {
        for (b, x) in best.iter_mut().zip(band) {
            if x.0 > b.0 {
                *b = x;
            }
        }
    }
    best
}

/// The packed span cells `out` cut into `threads` strips of `per` whole columns, each with its
/// piece of every row's span (possibly empty), top to bottom.
fn packed_strips<'a>(
    out: &'a mut [u32],
    spans: &[(usize, usize)],
    per: usize,
    threads: usize,
) -> Vec<Vec<Piece<'a>>> {
    let mut strips: Vec<Vec<Piece>> = (0..threads)
        .map(|_| Vec::with_capacity(spans.len()))
        .collect();
    let mut rest = out;
    for &(lo, hi) in spans {
        let (mut row, tail) = std::mem::take(&mut rest).split_at_mut(hi - lo);
        rest = tail;
        for (t, strip) in strips.iter_mut().enumerate() {
            let (c0, c1) = ((t * per).clamp(lo, hi), ((t + 1) * per).clamp(lo, hi));
            let (piece, after) = std::mem::take(&mut row).split_at_mut(c1 - c0);
            row = after;
            strip.push((c0, piece));
        }
    }
    strips
}

/// The packed span cells `out` cut into up to `threads` bands of whole rows with about equal
/// numbers of cells: per band, its first row and each row's cells.
fn packed_bands<'a>(
    out: &'a mut [u32],
    spans: &[(usize, usize)],
    threads: usize,
) -> Vec<(usize, Vec<&'a mut [u32]>)> {
    let share = out.len().div_ceil(threads.max(1)).max(1);
    let mut bands: Vec<(usize, Vec<&mut [u32]>)> = Vec::with_capacity(threads);
    let mut rest = out;
    let mut cells = 0;
    for (r, &(lo, hi)) in spans.iter().enumerate() {
        if bands.is_empty() || (cells >= share && bands.len() < threads) {
            bands.push((r, Vec::new()));
            cells = 0;
        }
        let (row, tail) = std::mem::take(&mut rest).split_at_mut(hi - lo);
        rest = tail;
        cells += row.len();
        if let Some((_, rows)) = bands.last_mut() {
            rows.push(row);
        }
    }
    bands
}

/// The deepest open cell per label `0..k` in `rows`, the packed span cells (column distances)
/// of the rows from `first` on, whose spans are `spans`.
fn deepest_in_rows(
    spans: &[(usize, usize)],
    first: usize,
    rows: Vec<&mut [u32]>,
    width: usize,
    labels: &[u32],
    k: usize,
) -> Vec<(u32, usize)> {
    const NONE: usize = usize::MAX;
    let mut env = Envelope::default();
    let mut best: Vec<(u32, usize)> = vec![(0, NONE); k];
    for (j, (row, &(lo, _))) in rows.into_iter().zip(spans).enumerate() {
        let base = (first + j) * width + lo;
        let mut c = 0;
        while c < row.len() {
            if row[c] == 0 {
                c += 1;
                continue;
            }
            let start = c;
            let mut tallest = 0;
            while c < row.len() && row[c] != 0 {
                tallest = tallest.max(row[c]);
                c += 1;
            }
            let l = labels[base + start] as usize;
            // No cell is farther than its column distance, nor than half the run (plus one:
            // the closed cells at both ends; outside the span every cell is closed).
            let half = (c - start + 1) as u64 / 2;
            let bound = u64::from(tallest).min(half).pow(2);
            if bound <= u64::from(best[l].0) {
                continue;
            }
            let run = &mut row[start..c];
            env.run(run);
            for (x, &d) in run.iter().enumerate() {
                if d > best[l].0 {
                    best[l] = (d, base + start + x);
                }
            }
        }
    }
    best
}

/// The columns that a piece starting at column `a` with `len` cells shares with the piece
/// `other` starting at column `b`: their range in the first piece's positions, and the shared
/// cells of `other` (an empty range where they share none).
fn shared(a: usize, len: usize, b: usize, other: &[u32]) -> (usize, usize, &[u32]) {
    let (lo, hi) = (a.max(b), (a + len).min(b + other.len()));
    if lo >= hi {
        return (0, 0, &[]);
    }
    (lo - a, hi - a, &other[lo - b..hi - b])
}

/// [`column_pass`] over one strip's pieces of the rows' spans (one piece per row, its first
/// column and cells): rows to the nearest closed cell in the column, downwards then upwards.
/// A cell outside the span of the row above or below is closed, as every cell outside the
/// spans is.
fn packed_column_pass(pieces: &mut [Piece], width: usize, open: &[bool]) {
    for r in 0..pieces.len() {
        let (before, rest) = pieces.split_at_mut(r);
        let (a, cur) = &mut rest[0];
        let (a, len) = (*a, cur.len());
        let f = &open[r * width + a..r * width + a + len];
        // The columns shared with the row above, in this row's own positions.
        let (lo, hi, prev) = match before.last() {
            Some((pa, prev)) => shared(a, len, *pa, prev),
            None => (0, 0, &[][..]),
        };
        for (o, &f) in cur[..lo].iter_mut().zip(&f[..lo]) {
            *o = u32::from(f);
        }
        for ((o, &p), &f) in cur[lo..hi].iter_mut().zip(prev).zip(&f[lo..hi]) {
            *o = (p + 1) * u32::from(f);
        }
        for (o, &f) in cur[hi..].iter_mut().zip(&f[hi..]) {
            *o = u32::from(f);
        }
    }
    for r in (0..pieces.len()).rev() {
        let (head, after) = pieces.split_at_mut(r + 1);
        let (a, cur) = &mut head[r];
        let (a, len) = (*a, cur.len());
        let (lo, hi, next) = match after.first() {
            Some((na, next)) => shared(a, len, *na, next),
            None => (0, 0, &[][..]),
        };
        for o in cur[..lo].iter_mut() {
            *o = (*o).min(1);
        }
        for (o, &nx) in cur[lo..hi].iter_mut().zip(next) {
            *o = (*o).min(nx + 1);
        }
        for o in cur[hi..].iter_mut() {
            *o = (*o).min(1);
        }
    }
}

/// Scratch space of the row pass.
#[derive(Default)]
struct Envelope {
    /// g² per position of the run framed by its two closed cells (0 at both ends).
    f: Vec<i64>,
    /// Positions of the parabolas of the envelope (a stack of `len` entries).
    site: Vec<i64>,
    /// First position where each parabola of the envelope is the lowest.
    from: Vec<i64>,
}

impl Envelope {
    /// Replaces the column distances `g` of one run of open cells (closed or outside cells on
    /// both sides) with the squared Euclidean distances.
    fn run(&mut self, g: &mut [u32]) {
        let m = g.len() + 2;
        self.f.clear();
        self.f.push(0);
        self.f
            .extend(g.iter().map(|&x| i64::from(x) * i64::from(x)));
        self.f.push(0);
        self.site.resize(m, 0);
        self.from.resize(m, 0);
        let f = &self.f[..m];
        let (site, from) = (&mut self.site[..m], &mut self.from[..m]);
        let mi = m as i64;
        // The stack holds `len` parabolas; position 0 (a closed cell) starts it.
        site[0] = 0;
        from[0] = 0;
        let mut len = 1usize;
        for (u, &fu) in f.iter().enumerate().skip(1) {
            let ui = u as i64;
            // Pop the parabolas that parabola u is lower than where they start.
            while len > 0 {
                let (s, t) = (site[len - 1], from[len - 1]);
                let (ds, du) = (t - s, t - ui);
                if ds * ds + f[s as usize] > du * du + fu {
                    len -= 1;
                } else {
                    break;
                }
            }
            if len == 0 {
                site[0] = ui;
                from[0] = 0;
                len = 1;
            } else {
                // First position where parabola u is strictly lower than the top parabola s.
                let s = site[len - 1];
                let num = ui * ui - s * s + fu - f[s as usize];
                let w = 1 + num.div_euclid(2 * (ui - s));
                if w < mi {
                    site[len] = ui;
                    from[len] = w;
                    len += 1;
                }
            }
        }
        // Positions 1..m-1 are the run's cells; walk the envelope from the right.
        let mut k = len - 1;
        for x in (1..m - 1).rev() {
            let xi = x as i64;
            while from[k] > xi {
                k -= 1;
            }
            let s = site[k];
            let d = xi - s;
            g[x - 1] = u32::try_from(d * d + f[s as usize]).unwrap_or(u32::MAX);
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use proptest::prelude::*;

    fn brute(width: usize, height: usize, open: &[bool]) -> Vec<u32> {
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
                        if !open[r2 * width + c2] {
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

    #[test]
    fn threads_do_not_change_the_result() {
        let (w, h) = (301, 207);
        let mut state = 7u64;
        let open: Vec<bool> = (0..w * h)
            .map(|_| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                !(state >> 33).is_multiple_of(13)
            })
            .collect();
        let one = squared_distance_on(w, h, &open, 1, Vec::new());
        for threads in 2..5 {
            // A used buffer of the wrong size changes nothing either.
            let buffer = vec![7; threads * 1000];
            assert_eq!(squared_distance_on(w, h, &open, threads, buffer), one);
        }
    }

    #[test]
    fn deepest_cells_are_the_distance_maxima_per_label() {
        let (w, h) = (97, 61);
        let mut state = 11u64;
        let mut rnd = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(5);
            (state >> 33) as usize
        };
        for round in 0..40 {
            // Rectangles of three labels with obstacles; open runs never mix labels because
            // label borders are closed. Every other round only a slanted band is open, so the
            // rows' spans shift and shrink from row to row.
            let labels: Vec<u32> = (0..w * h).map(|i| 1 + ((i % w) / 33) as u32).collect();
            let band = |i: usize| {
                let (c, r) = (i % w, i / w);
                round % 2 == 0 || (c + 10 >= r + r / 2 && c < 20 + r + (r * r) % 23)
            };
            let open: Vec<bool> = (0..w * h)
                .map(|i| (i % w) % 33 != 0 && rnd() % 17 != 0 && band(i))
                .collect();
            let d = squared_distance_on(w, h, &open, 1, Vec::new());
            let mut want = vec![(0u32, usize::MAX); 5];
            for (i, &x) in d.iter().enumerate() {
                let l = labels[i] as usize;
                if open[i] && x > want[l].0 {
                    want[l] = (x, i);
                }
            }
            // Rows' spans: all columns, or only those with open cells.
            let all = vec![(0, w); h];
            let tight: Vec<(usize, usize)> = open
                .chunks_exact(w)
                .map(|row| match row.iter().position(|&o| o) {
                    Some(lo) => (lo, row.iter().rposition(|&o| o).unwrap_or(lo) + 1),
                    None => (0, 0),
                })
                .collect();
            for spans in [&all, &tight] {
                assert_eq!(deepest((w, h), spans, &open, &labels, 5, Vec::new()), want);
                for threads in 2..5 {
                    let got =
                        deepest_on(w, spans, &open, &labels, 5, vec![7; threads * 100], threads);
                    assert_eq!(got, want);
                }
            }
        }
    }

    proptest! {
        #[test]
        fn matches_brute_force(w in 1usize..14, h in 1usize..14, bits in proptest::collection::vec(any::<u8>(), 196)) {
            let open: Vec<bool> = (0..w * h).map(|i| bits[i] >= 40).collect();
            let blocked: Vec<bool> = open.iter().map(|o| !o).collect();
            prop_assert_eq!(squared_distance_open(w, h, &open), brute(w, h, &open));
            prop_assert_eq!(squared_distance(w, h, &blocked), brute(w, h, &open));
        }
    }
}
