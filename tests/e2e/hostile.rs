//! The hostile-input corpus (tests/data/hostile/, made by scripts/make-hostile-corpus.sh): every
//! case exits with status 2 and a message naming the file, without a panic, within
//! [`CASE_SECONDS`] and [`CASE_MEMORY_KB`] of address space, quotes nothing it must not, and
//! leaves a journal given with `--journal` byte for byte as it was.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::{exits, quiet_run, repo, scratch};

/// Wall-time bound of one case.
const CASE_SECONDS: u64 = 20;
/// Address-space bound of one case (`ulimit -v`), KiB: 1 GiB.
const CASE_MEMORY_KB: u64 = 1024 * 1024;
/// Longest stderr a refusal may print, bytes (messages quote only short excerpts).
const MAX_STDERR: usize = 8 * 1024;

/// What a run of the binary left.
struct Run {
    code: Option<i32>,
    stderr: String,
    stdout: String,
    took: Duration,
}

/// Runs `roomtour ARGS` under the memory bound, killed after the time bound.
fn run_bounded(args: &[String]) -> Run {
    let mut cmd = Command::new("sh");
    cmd.arg("-c")
        .arg(format!("ulimit -v {CASE_MEMORY_KB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_roomtour"))
        .args(args)
        .current_dir(repo())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let start = Instant::now();
    let mut child = cmd.spawn().unwrap();
    // Read the pipes on threads so that a chatty child never blocks on a full pipe.
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let out_t = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = out.read_to_end(&mut s);
        s
    });
    let err_t = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = err.read_to_end(&mut s);
        s
    });
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > Duration::from_secs(CASE_SECONDS) {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let took = start.elapsed();
    Run {
        code: status.and_then(|s| s.code()),
        stdout: String::from_utf8_lossy(&out_t.join().unwrap()).into_owned(),
        stderr: String::from_utf8_lossy(&err_t.join().unwrap()).into_owned(),
        took,
    }
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

#[cfg(unix)]
fn link(target: &str, path: &Path) {
    std::os::unix::fs::symlink(target, path).unwrap();
}

/// A P5 map of `w` × `h` free cells (only the header and `data` bytes of pixels when
/// `data` is given: the size check reads no further).
fn free_pgm(path: &Path, w: usize, h: usize, data: Option<usize>) {
    let mut bytes = format!("P5\n{w} {h}\n255\n").into_bytes();
    bytes.resize(bytes.len() + data.unwrap_or(w * h), 254);
    std::fs::write(path, bytes).unwrap();
}

/// The inputs that cannot live in git, made in `s`.
fn runtime_fixtures(s: &Path) {
    mkfifo(&s.join("fifo.yaml"));
    std::fs::write(
        s.join("fifo-include.yaml"),
        "version: 1\noutcomes: [succeeded, failed]\ninitial: A\nstates:\n  A:\n    include: fifo.yaml\n    transitions: {succeeded: succeeded, failed: failed}\n",
    )
    .unwrap();
    link("/dev/zero", &s.join("zero-mission.yaml"));
    link("/dev/zero", &s.join("zero.yaml"));
    link("/dev/zero", &s.join("zero.pgm"));
    std::fs::write(
        s.join("zero-image.yaml"),
        "image: zero.pgm\nresolution: 0.05\n",
    )
    .unwrap();
    free_pgm(&s.join("free-4000.pgm"), 4000, 4000, None);
    free_pgm(&s.join("free-10000.pgm"), 10000, 10000, Some(1 << 20));
    let huge = s.join("huge-journal");
    std::fs::create_dir_all(&huge).unwrap();
    let mut j = String::from(
        "{\"roomtour_journal\":1,\"mission\":\"0\",\"map\":\"0\",\"world\":\"0\"}\n{\"seq\":0,\"key\":\"",
    );
    j.push_str(&"x".repeat(20 << 20));
    j.push_str("\n{\"seq\":1,\"key\":\"rooms\",\"value\":1}\n");
    std::fs::write(huge.join("journal.jsonl"), j).unwrap();
    let fifo_journal = s.join("fifo-journal");
    std::fs::create_dir_all(&fifo_journal).unwrap();
    mkfifo(&fifo_journal.join("journal.jsonl"));
}

/// Every file under `dir` with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.clone(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn the_hostile_corpus_is_refused_cleanly() {
    let s = scratch("hostile");
    runtime_fixtures(&s);
    let corpus = repo().join("tests/data/hostile");
    // A real journal that no refused run may touch.
    let journal = s.join("journal");
    exits(
        quiet_run("missions/inspect-rooms.yaml")
            .args(["--nav", "mock"])
            .arg("--journal")
            .arg(&journal),
        0,
    );
    let journal_before = snapshot(&journal);
    let corpus_journals = snapshot(&corpus.join("journals"));
    assert!(journal_before.iter().any(|(_, b)| b.len() > 100));

    let cases = std::fs::read_to_string(corpus.join("cases.tsv")).unwrap();
    let mut failures = Vec::new();
    let mut n = 0;
    let mut slowest = (Duration::ZERO, String::new());
    for line in cases
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let cols: Vec<&str> = line.split('\t').collect();
        let [name, expect, forbid, args] = cols[..] else {
            panic!("cases.tsv: bad line {line:?}");
        };
        n += 1;
        let mut argv: Vec<String> = args
            .split(' ')
            .map(|a| {
                a.replace("$H", &corpus.display().to_string())
                    .replace("$S", &s.display().to_string())
            })
            .collect();
        if argv[0] == "run" && !argv.iter().any(|a| a == "--journal") {
            argv.push("--journal".into());
            argv.push(journal.display().to_string());
        }
        let r = run_bounded(&argv);
        if r.took > slowest.0 {
            slowest = (r.took, name.to_string());
        }
        let mut problems = Vec::new();
        if r.code != Some(2) {
            problems.push(format!("exit status {:?}, expected 2", r.code));
        }
        if r.stderr.contains("panicked") {
            problems.push("panicked".into());
        }
        if !r.stderr.contains(expect) {
            problems.push(format!("stderr lacks {expect:?}"));
        }
        if forbid != "-" && (r.stderr.contains(forbid) || r.stdout.contains(forbid)) {
            problems.push(format!("output quotes {forbid:?}"));
        }
        if r.stderr.len() > MAX_STDERR {
            problems.push(format!("{} bytes of stderr", r.stderr.len()));
        }
        if snapshot(&journal) != journal_before {
            problems.push("the journal changed".into());
        }
        if !problems.is_empty() {
            let shown: String = r.stderr.chars().take(2000).collect();
            failures.push(format!(
                "{name}: {} (took {:.1} s)\n  args: {}\n  stderr: {shown}",
                problems.join("; "),
                r.took.as_secs_f64(),
                argv.join(" ")
            ));
        }
    }
    assert_eq!(snapshot(&corpus.join("journals")), corpus_journals);
    assert!(n >= 50, "only {n} cases");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    eprintln!(
        "{n} hostile cases refused; slowest {} in {:.2} s",
        slowest.1,
        slowest.0.as_secs_f64()
    );
}

#[test]
fn the_corpus_is_what_the_script_makes() {
    let s = scratch("corpus-script");
    let made = s.join("hostile");
    let status = Command::new("bash")
        .arg(repo().join("scripts/make-hostile-corpus.sh"))
        .arg(&made)
        .status()
        .unwrap();
    assert!(status.success());
    let strip = |v: Vec<(PathBuf, Vec<u8>)>, root: &Path| -> Vec<(PathBuf, Vec<u8>)> {
        v.into_iter()
            .map(|(p, b)| (p.strip_prefix(root).unwrap().to_path_buf(), b))
            .collect()
    };
    let corpus = repo().join("tests/data/hostile");
    assert!(
        strip(snapshot(&made), &made) == strip(snapshot(&corpus), &corpus),
        "tests/data/hostile differs from what scripts/make-hostile-corpus.sh makes: run it"
    );
}

#[test]
fn an_all_free_4000_square_map_is_planned_within_bounds() {
    // 16 million cells: inside `plan`'s limit, so it must stay within the corpus's bounds.
    let s = scratch("plan-4000");
    let map = s.join("free-4000.pgm");
    free_pgm(&map, 4000, 4000, None);
    let r = run_bounded(&["plan".into(), map.display().to_string()]);
    assert_eq!(
        r.code,
        Some(0),
        "took {:.1} s\n{}\n{}",
        r.took.as_secs_f64(),
        r.stdout,
        r.stderr
    );
}
