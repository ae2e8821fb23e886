//! Segmentation profile: segments each map N times with each method and prints, per map and
//! method, the median wall-clock time of every phase, the median total, and the thread CPU
//! time per run (which, unlike wall time, does not grow when other processes share the cores).
//!
//! Run: `cargo run --release -p roomtour-behaviors --example segment_bench -- [--runs N]
//! [--method M]... MAP...` (maps: PNG/PGM images at 0.05 m/px or map YAMLs). Prints Markdown.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::path::PathBuf;
use std::time::{Duration, Instant};

use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_behaviors::segmentation::{Method, Params, segment_timed};

/// CPU time this thread has used, from the scheduler (`None` without /proc).
fn thread_cpu() -> Option<Duration> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = s.split_whitespace().next()?.parse().ok()?;
    Some(Duration::from_nanos(ns))
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort_unstable();
    v[v.len() / 2]
}

fn ms(d: Duration) -> String {
    format!("{:.1}", d.as_secs_f64() * 1000.0)
}

fn main() {
    let mut runs = 9usize;
    let mut methods: Vec<Method> = Vec::new();
    let mut maps: Vec<PathBuf> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--runs" => runs = args.next().unwrap().parse().unwrap(),
            "--method" => methods.push(args.next().unwrap().parse().unwrap()),
            _ => maps.push(PathBuf::from(a)),
        }
    }
    if methods.is_empty() {
        methods = Method::ALL.to_vec();
    }
    let params = Params::default();
    for path in &maps {
        let grid = load_map(path, &LoadOptions::default()).unwrap();
        let name = path.file_stem().unwrap().to_string_lossy();
        println!(
            "\n## {name} ({} × {} cells, {runs} runs)\n",
            grid.width(),
            grid.height()
        );
        for &method in &methods {
            let mut phases: Vec<(&'static str, Vec<Duration>)> = Vec::new();
            let mut totals = Vec::new();
            let mut rooms = 0;
            let cpu0 = thread_cpu();
            let wall0 = Instant::now();
            for _ in 0..runs {
                let (seg, times) = segment_timed(&grid, method, &params);
                rooms = seg.rooms.len();
                totals.push(times.total());
                for (k, (name, d)) in times.phases.iter().enumerate() {
                    if phases.len() <= k {
                        phases.push((name, Vec::new()));
                    }
                    phases[k].1.push(*d);
                }
            }
            let wall = wall0.elapsed() / runs as u32;
            let cpu = match (cpu0, thread_cpu()) {
                (Some(a), Some(b)) => ms((b - a) / runs as u32),
                _ => "?".into(),
            };
            let header: Vec<&str> = phases.iter().map(|(n, _)| *n).collect();
            println!(
                "{method}: {rooms} rooms; median total {} ms, mean wall {} ms, CPU {cpu} ms per run",
                ms(median(totals)),
                ms(wall)
            );
            println!("| {} |", header.join(" | "));
            println!("|{}", " --- |".repeat(header.len()));
            let cells: Vec<String> = phases.into_iter().map(|(_, v)| ms(median(v))).collect();
            println!("| {} |\n", cells.join(" | "));
        }
    }
}
