//! Critical points of the Voronoi diagram (door-like narrow passages) and their separation
//! lines.

use super::VoronoiParams;
use crate::segmentation::frame::Frame;

/// Slack (cells) on the distance of the second nearest obstacle point: a ridge cell lies up to
/// half a cell off the true diagram, so its opposite obstacle may be that much farther.
const OPPOSITE_SLACK: f64 = 1.5;

/// The cells of the separation lines of every critical point of the diagram `ridge` of the
/// cells where `open` is true (squared distance map `d2`).
pub(super) fn separation_cells(
    frame: &Frame,
    open: &[bool],
    d2: &[u32],
    ridge: &[bool],
    resolution: f64,
    params: &VoronoiParams,
) -> Vec<bool> {
    let n = open.len();
    let min_half = params.min_door_width_m / resolution / 2.0;
    let max_half = params.max_door_width_m / resolution / 2.0;
    let (lo, hi) = (
        (min_half * min_half).ceil() as u32,
        (max_half * max_half) as u32,
    );
    // Candidates: ridge cells of door-like clearance that are a local minimum of clearance
    // among their ridge neighbours (plateaus give several; all but one are dropped below).
    let mut candidates: Vec<u32> = (0..n)
        .filter(|&i| {
            ridge[i]
                && (lo..=hi).contains(&d2[i])
                && frame.nb.iter().all(|&o| {
                    let j = i.wrapping_add_signed(o);
                    !ridge[j] || d2[j] >= d2[i]
                })
        })
        .map(|i| i as u32)
        .collect();
    candidates.sort_by_key(|&i| (d2[i as usize], i));

    let mut search = Search::new(frame.w, frame.h, open, d2, resolution, params);
    let mut cut = vec![false; n];
    // Accepted critical points in buckets of the widest door's size, to find the same passage
    // quickly: a candidate closer to an accepted point than the larger of their clearances.
    let bucket = (2.0 * max_half).ceil().max(1.0) as usize;
    let bw = frame.w / bucket + 1;
    let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); bw * (frame.h / bucket + 1)];
    for &p in &candidates {
        let p = p as usize;
        let (pc, pr) = (p % frame.w, p / frame.w);
        let tp = f64::from(d2[p]).sqrt();
        let (bc, br) = (pc / bucket, pr / bucket);
        let overlaps = (br.saturating_sub(1)..=br + 1).any(|r| {
            (bc.saturating_sub(1)..=bc + 1).any(|c| {
                buckets.get(r * bw + c).is_some_and(|b| {
                    b.iter().any(|&q| {
                        let q = q as usize;
                        let (dc, dr) = (
                            (q % frame.w) as f64 - pc as f64,
                            (q / frame.w) as f64 - pr as f64,
                        );
                        let tq = f64::from(d2[q]).sqrt();
                        dc * dc + dr * dr < tp.max(tq) * tp.max(tq)
                    })
                })
            })
        });
        if overlaps {
            continue;
        }
        if let Some(line) = search.door_at(p) {
            for &c in &line {
                cut[c as usize] = true;
            }
            if let Some(b) = buckets.get_mut(br * bw + bc) {
                b.push(p as u32);
            }
        }
    }
    cut
}

/// Scratch state of the per-candidate tests.
struct Search<'a> {
    w: usize,
    h: usize,
    open: &'a [bool],
    d2: &'a [u32],
    /// Per cell: `2 × stamp` if on the current candidate's lines, `2 × stamp + 1` if reached.
    mark: Vec<u32>,
    stamp: u32,
    queue: Vec<(u32, u8)>,
    reach2: f64,
    min_gain: f64,
    ratio: f64,
    max_cos: f64,
}

impl<'a> Search<'a> {
    fn new(
        w: usize,
        h: usize,
        open: &'a [bool],
        d2: &'a [u32],
        resolution: f64,
        params: &VoronoiParams,
    ) -> Self {
        let reach = params.side_reach_m / resolution;
        Search {
            w,
            h,
            open,
            d2,
            mark: vec![0; open.len()],
            stamp: 0,
            queue: Vec::new(),
            reach2: reach * reach,
            min_gain: params.min_depth_gain_m / resolution,
            ratio: params.depth_ratio,
            max_cos: params.min_opposition_deg.to_radians().cos(),
        }
    }

    /// If `p` is a critical point, the open cells of its two separation lines.
    fn door_at(&mut self, p: usize) -> Option<Vec<u32>> {
        let (f1, f2) = self.nearest_pair(p)?;
        let mut line = Vec::new();
        for f in [f1, f2] {
            line4(
                (p % self.w, p / self.w),
                (f % self.w, f / self.w),
                |c, r| {
                    let i = r * self.w + c;
                    if self.open[i] {
                        line.push(i as u32);
                    }
                },
            );
        }
        self.widens_on_both_sides(p, f1, f2, &line).then_some(line)
    }

    /// The nearest obstacle cell of `p` and the nearest one on the opposite side (at least
    /// `min_opposition_deg` away, seen from `p`, and about as near).
    fn nearest_pair(&self, p: usize) -> Option<(usize, usize)> {
        let (pc, pr) = ((p % self.w) as isize, (p / self.w) as isize);
        let t2 = self.d2[p];
        let limit = f64::from(t2).sqrt() + OPPOSITE_SLACK;
        let r = limit.ceil() as isize;
        let (c0, c1) = ((pc - r).max(0), (pc + r).min(self.w as isize - 1));
        let (r0, r1) = ((pr - r).max(0), (pr + r).min(self.h as isize - 1));
        let mut near: Vec<(i64, isize, isize)> = Vec::new();
        for rr in r0..=r1 {
            for cc in c0..=c1 {
                let (dc, dr) = (cc - pc, rr - pr);
                let q2 = (dc * dc + dr * dr) as i64;
                if (q2 as f64) <= limit * limit && !self.open[rr as usize * self.w + cc as usize] {
                    near.push((q2, dc, dr));
                }
            }
        }
        let &(n1, c1, r1) = near.iter().min_by_key(|x| x.0)?;
        let (_, c2, r2) = near
            .iter()
            .filter(|&&(q2, dc, dr)| {
                let dot = (dc * c1 + dr * r1) as f64;
                dot <= self.max_cos * ((q2 * n1) as f64).sqrt()
            })
            .min_by_key(|x| x.0)?;
        let cell = |dc: isize, dr: isize| ((pr + dr) as usize) * self.w + (pc + dc) as usize;
        Some((cell(c1, r1), cell(*c2, *r2)))
    }

    /// Whether the free space on both sides of the lines `p`–`f1`, `p`–`f2` (cells `line`)
    /// widens enough within the side reach: a breadth-first search from both sides at once.
    fn widens_on_both_sides(&mut self, p: usize, f1: usize, f2: usize, line: &[u32]) -> bool {
        self.stamp += 1;
        let (on_line, reached) = (2 * self.stamp, 2 * self.stamp + 1);
        let t = f64::from(self.d2[p]).sqrt();
        let target = (self.ratio * t).max(t + self.min_gain);
        let target2 = (target * target).ceil() as u32;
        let w = self.w;
        let (pc, pr) = ((p % w) as f64, (p / w) as f64);
        let angle = |i: usize| ((i / w) as f64 - pr).atan2((i % w) as f64 - pc);
        let (a1, a2) = (angle(f1), angle(f2));
        // Side 0: the arc turning counter-clockwise from the ray to f1 to the ray to f2.
        let span = (a2 - a1).rem_euclid(std::f64::consts::TAU);
        let side_of = |i: usize| u8::from((angle(i) - a1).rem_euclid(std::f64::consts::TAU) > span);
        for &c in line {
            self.mark[c as usize] = on_line;
        }
        self.queue.clear();
        let wi = w as isize;
        let nb = [-wi - 1, -wi, -wi + 1, -1, 1, wi - 1, wi, wi + 1];
        for &c in line {
            for &o in &nb {
                let j = (c as usize).wrapping_add_signed(o);
                if self.open[j] && self.mark[j] != on_line && self.mark[j] != reached {
                    self.mark[j] = reached;
                    self.queue.push((j as u32, side_of(j)));
                }
            }
        }
        let mut best = [0u32; 2];
        let mut head = 0;
        while head < self.queue.len() {
            let (i, side) = self.queue[head];
            head += 1;
            let i = i as usize;
            let s = side as usize;
            best[s] = best[s].max(self.d2[i]);
            if best[0] >= target2 && best[1] >= target2 {
                return true;
            }
            for &o in &nb {
                // Open cells are never on the padding ring: every neighbour exists.
                let j = i.wrapping_add_signed(o);
                if !self.open[j] || self.mark[j] == on_line || self.mark[j] == reached {
                    continue;
                }
                let (dc, dr) = ((j % w) as f64 - pc, (j / w) as f64 - pr);
                if dc * dc + dr * dr <= self.reach2 {
                    self.mark[j] = reached;
                    self.queue.push((j as u32, side));
                }
            }
        }
        false
    }
}

/// Visits the cells of a 4-connected line from `a` to `b` (both included): a Bresenham line
/// with the corner cell added at every diagonal step, so 8-connected regions cannot leak
/// through it.
fn line4(a: (usize, usize), b: (usize, usize), mut visit: impl FnMut(usize, usize)) {
    let (mut c, mut r) = (a.0 as isize, a.1 as isize);
    let (c1, r1) = (b.0 as isize, b.1 as isize);
    let (dc, dr) = ((c1 - c).abs(), -(r1 - r).abs());
    let (sc, sr) = (if c < c1 { 1 } else { -1 }, if r < r1 { 1 } else { -1 });
    let mut err = dc + dr;
    loop {
        visit(c as usize, r as usize);
        if c == c1 && r == r1 {
            break;
        }
        let e2 = 2 * err;
        let step_c = e2 >= dr;
        let step_r = e2 <= dc;
        if step_c && step_r {
            // Diagonal step: visit the corner first.
            visit((c + sc) as usize, r as usize);
        }
        if step_c {
            err += dr;
            c += sc;
        }
        if step_r {
            err += dc;
            r += sr;
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn lines_are_four_connected_and_end_at_both_points() {
        for (a, b) in [
            ((0, 0), (7, 3)),
            ((5, 9), (0, 0)),
            ((3, 3), (3, 8)),
            ((2, 6), (9, 6)),
        ] {
            let mut cells = Vec::new();
            line4(a, b, |c, r| cells.push((c as isize, r as isize)));
            assert_eq!(cells[0], (a.0 as isize, a.1 as isize));
            assert_eq!(*cells.last().unwrap(), (b.0 as isize, b.1 as isize));
            for k in 1..cells.len() {
                let (p, q) = (cells[k - 1], cells[k]);
                assert_eq!(
                    (p.0 - q.0).abs() + (p.1 - q.1).abs(),
                    1,
                    "{a:?} -> {b:?}: {cells:?}"
                );
            }
        }
    }
}
