//! Room-graph distance matrix against full-resolution search.
//!
//! For every map given (PNG/PGM or map YAML; a directory: its `*.png` maps, ground-truth
//! segmentations skipped): segment it (default method), inflate it by the default robot radius,
//! and compute the matrix between the start (map origin if free, else room 1's centre) and every
//! room centre three ways: full-resolution Dijkstra per node (the reference), the coarse grid
//! the tour used before (`path_matrix` defaults), and the room graph (`path_matrix_in_rooms`).
//! Prints a Markdown table: CPU seconds of each (process user + sys, all threads), and for the
//! coarse grid and the room graph the max / mean relative error of the finite entries and the
//! entries whose reachability differs.
//!
//! Run: `cargo run --release -p roomtour-behaviors --example room_graph_bench -- MAPS...`.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::path::{Path, PathBuf};

use roomtour_behaviors::inflation::{InflatedMap, InflationOptions};
use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_behaviors::segmentation::{Method, segment};
use roomtour_behaviors::tour::matrix::{
    DistanceMatrix, MatrixOptions, path_matrix, path_matrix_in_rooms,
};

/// CPU seconds (user + sys) of the whole process so far, from /proc/self/stat.
fn cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which is in parentheses and may hold spaces).
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest
        .split_whitespace()
        .map(|x| x.parse().unwrap_or(0.0))
        .collect();
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name.
    (f.get(11).unwrap_or(&0.0) + f.get(12).unwrap_or(&0.0)) / 100.0
}

fn timed<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let t0 = cpu_s();
    let out = f();
    (cpu_s() - t0, out)
}

/// (max relative error, mean relative error, entries whose reachability differs) of `m`
/// against `reference`, over the pairs finite in both.
fn errors(m: &DistanceMatrix, reference: &DistanceMatrix) -> (f64, f64, usize) {
    let (mut max, mut sum, mut n, mut differ) = (0.0f64, 0.0, 0usize, 0usize);
    for i in 0..m.size() {
        for j in i + 1..m.size() {
            let (a, b) = (m.get(i, j), reference.get(i, j));
            if a.is_finite() != b.is_finite() {
                differ += 1;
            } else if a.is_finite() && b > 0.0 {
                let e = (a - b).abs() / b;
                max = max.max(e);
                sum += e;
                n += 1;
            }
        }
    }
    (max, sum / n.max(1) as f64, differ)
}

fn maps(args: &[String]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for a in args {
        let p = Path::new(a);
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .unwrap()
                .filter_map(|e| Some(e.ok()?.path()))
                .filter(|f| f.extension().is_some_and(|x| x == "png"))
                .filter(|f| !f.to_string_lossy().contains("_gt_segmentation"))
                .collect();
            found.sort();
            out.extend(found);
        } else {
            out.push(p.to_path_buf());
        }
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    println!(
        "| map | rooms | full-res CPU s | coarse CPU s | coarse max / mean err | room graph CPU s | \
         room graph max / mean err | reachability differs |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    let (mut worst, mut sum, mut count) = (0.0f64, 0.0, 0usize);
    for path in maps(&args) {
        let grid = load_map(&path, &LoadOptions::default()).unwrap();
        let seg = segment(&grid, Method::default());
        let map = InflatedMap::new(&grid, InflationOptions::default()).unwrap();
        let start = if map.is_free(0.0, 0.0) {
            (0.0, 0.0)
        } else {
            (seg.rooms[0].centre[0], seg.rooms[0].centre[1])
        };
        let mut points = vec![start];
        points.extend(seg.rooms.iter().map(|r| (r.centre[0], r.centre[1])));
        let defaults = MatrixOptions::for_resolution(grid.resolution());
        let fine = MatrixOptions {
            coarse_factor: 1,
            ..defaults
        };
        let (t_full, full) = timed(|| path_matrix(&map, &points, fine).unwrap());
        let (t_coarse, coarse) = timed(|| path_matrix(&map, &points, defaults).unwrap());
        let (t_graph, graph) =
            timed(|| path_matrix_in_rooms(&map, &seg.labels, &points, defaults).unwrap());
        let (cmax, cmean, cdiff) = errors(&coarse.matrix, &full.matrix);
        let (gmax, gmean, gdiff) = errors(&graph.matrix, &full.matrix);
        worst = worst.max(gmax);
        sum += gmean;
        count += 1;
        let name = path.file_stem().unwrap().to_string_lossy();
        println!(
            "| {name} | {} | {t_full:.2} | {t_coarse:.2} | {:.2} % / {:.3} % | {t_graph:.2} | \
             {:.2} % / {:.3} % | {} / {} |",
            seg.rooms.len(),
            100.0 * cmax,
            100.0 * cmean,
            100.0 * gmax,
            100.0 * gmean,
            cdiff,
            gdiff,
        );
    }
    println!(
        "\nRoom graph over {count} maps: max relative error {:.2} %, mean of the maps' means {:.3} %.",
        100.0 * worst,
        100.0 * sum / count.max(1) as f64
    );
}
