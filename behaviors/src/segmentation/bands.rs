//! Passes over large grids split across the machine's cores: bands of whole rows, or strips of
//! whole columns, each handled by one scoped thread. Small grids run on the calling thread, as
//! a thread costs more than the pass.

use std::sync::OnceLock;

/// Grids with fewer cells run on one thread.
const MIN_PARALLEL_CELLS: usize = 1 << 18;

/// Threads for a pass over `cells` cells: one per core (at most 4: the passes are memory
/// bound), or 1 for small grids.
pub(crate) fn threads(cells: usize) -> usize {
    static CORES: OnceLock<usize> = OnceLock::new();
    if cells < MIN_PARALLEL_CELLS {
        return 1;
    }
    *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get().min(4)))
}

/// Calls `f(first_row, band)` for bands of whole rows of `data` (rows of `width` cells) on
/// `threads` threads; the bands cover `data` in order, and their results come back in that
/// order. A panic in a band is raised again here.
pub(crate) fn rows<T: Send, R: Send>(
    data: &mut [T],
    width: usize,
    threads: usize,
    f: impl Fn(usize, &mut [T]) -> R + Sync,
) -> Vec<R> {
    let rows = data.len() / width.max(1);
    if threads <= 1 || rows < 2 {
        return vec![f(0, data)];
    }
    let per = rows.div_ceil(threads);
    let bands = data.chunks_mut(per * width).enumerate().collect();
    each(bands, |(k, band)| f(k * per, band))
}

/// Calls `f` on every item, each on a thread of its own (the first on the calling thread);
/// the results come back in the items' order. A panic in one is raised again here.
pub(crate) fn each<I: Send, R: Send>(items: Vec<I>, f: impl Fn(I) -> R + Sync) -> Vec<R> {
    if items.len() <= 1 {
        return items.into_iter().map(f).collect();
    }
    std::thread::scope(|s| {
        let mut all = items.into_iter();
        let first = all.next();
        let others: Vec<_> = all
            .map(|item| {
                let f = &f;
                s.spawn(move || f(item))
            })
            .collect();
        let mut results: Vec<R> = first.map(&f).into_iter().collect();
        for handle in others {
            results.push(
                handle
                    .join()
                    .unwrap_or_else(|e| std::panic::resume_unwind(e)),
            );
        }
        results
    })
}

/// Like [`rows`] over two grids of the same shape at once: `f(first_row, band_a, band_b)`.
pub(crate) fn rows2<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    width: usize,
    threads: usize,
    f: impl Fn(usize, &mut [A], &mut [B]) + Sync,
) {
    let rows = a.len().min(b.len()) / width.max(1);
    if threads <= 1 || rows < 2 {
        f(0, a, b);
        return;
    }
    let per = rows.div_ceil(threads) * width.max(1);
    let bands = a
        .chunks_mut(per)
        .zip(b.chunks_mut(per))
        .enumerate()
        .collect();
    each(bands, |(k, (band_a, band_b))| {
        f(k * per / width.max(1), band_a, band_b)
    });
}

/// Calls `f(first_column, strip)` for strips of whole columns of `data` (rows of `width`
/// cells) on `threads` threads; `strip` holds the strip's part of every row, top to bottom.
pub(crate) fn columns<T: Send>(
    data: &mut [T],
    width: usize,
    threads: usize,
    f: impl Fn(usize, &mut [&mut [T]]) + Sync,
) {
    let threads = threads.clamp(1, width.max(1));
    let per = width.max(1).div_ceil(threads);
    let mut strips: Vec<Vec<&mut [T]>> = (0..threads).map(|_| Vec::new()).collect();
    for row in data.chunks_exact_mut(width.max(1)) {
        for (strip, part) in strips.iter_mut().zip(row.chunks_mut(per)) {
            strip.push(part);
        }
    }
    let strips = strips.into_iter().enumerate().collect();
    each(strips, |(k, mut strip)| f(k * per, &mut strip));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_returns_the_results_in_the_items_order() {
        for n in 0..6 {
            let items: Vec<usize> = (0..n).collect();
            let got = each(items, |i| i * 10);
            assert_eq!(got, (0..n).map(|i| i * 10).collect::<Vec<_>>());
        }
    }

    #[test]
    fn bands_and_strips_cover_every_cell_once_with_its_coordinates() {
        for threads in 1..5 {
            for (w, h) in [(1, 1), (7, 5), (3, 10), (10, 3)] {
                let mut by_rows = vec![usize::MAX; w * h];
                rows(&mut by_rows, w, threads, |r0, band| {
                    for (k, x) in band.iter_mut().enumerate() {
                        *x = r0 * w + k;
                    }
                });
                assert!(by_rows.iter().enumerate().all(|(i, &x)| x == i));
                let (mut a, mut b) = (vec![usize::MAX; w * h], vec![0u8; w * h]);
                rows2(&mut a, &mut b, w, threads, |r0, band_a, band_b| {
                    for (k, (x, y)) in band_a.iter_mut().zip(band_b.iter_mut()).enumerate() {
                        *x = r0 * w + k;
                        *y += 1;
                    }
                });
                assert!(a.iter().enumerate().all(|(i, &x)| x == i));
                assert!(b.iter().all(|&y| y == 1));
                let mut by_cols = vec![usize::MAX; w * h];
                columns(&mut by_cols, w, threads, |c0, strip| {
                    for (r, part) in strip.iter_mut().enumerate() {
                        for (k, x) in part.iter_mut().enumerate() {
                            *x = r * w + c0 + k;
                        }
                    }
                });
                assert!(by_cols.iter().enumerate().all(|(i, &x)| x == i));
            }
        }
    }
}
