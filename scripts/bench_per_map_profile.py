#!/usr/bin/env python3
"""Where a mission's CPU time goes, per phase, for two builds side by side: runs
`roomtour run MISSION --map MAP --dirt 25 --seed S --speed max --quiet` under
`perf record --call-graph dwarf` (software clock, so it works without hardware counters), puts
every sample into the first phase whose functions occur in its call chain, and writes the
`per-map-profile` section of docs/benchmarks.md (or prints it with --out -).

Usage: bench_per_map_profile.py --base BIN --new BIN --shared DIR --out FILE
                                [--maps NAME,...] [--missions NAME,...] [--seed S] [--hz N]
CPU seconds are user + system time of the run without perf (best of --repeat runs), so the
table reads the same on a loaded machine; the shares come from the perf samples.
"""
import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from docsection import replace_section  # noqa: E402

# First match wins, in this order (a ray cast inside the planner counts as a ray cast).
PHASES = [
    ("coverage: candidate views (ray casts)",
     r"full_turn|cast_sector|RoomViews::view\b|cast_wedge_codes"),
    ("coverage: bounds, set cover, order, revisits",
     r"RoomViews::(plan|bound|disk|order|view_of|sector_cells|distances_from)"),
    ("coverage: room window and candidates", r"RoomViews::new|RoomArea::new"),
    ("simulated camera frames", r"Camera::frame"),
    ("live coverage grid", r"SeenGrid::observe|MissionContext::observe"),
    ("unseen-floor events, room coverage", r"send_unseen|coverage_of|unseen_|count_seen"),
    ("path search (navigation, tour matrix)",
     r"grid::path::|navigation::plan|SearchGrid|astar|dijkstra"),
    ("segmentation", r"segmentation::"),
    ("tour order", r"behaviors::tour::"),
    ("inflation", r"inflation::"),
    ("simulator set-up (floor, dirt, wagon)",
     r"sim::floor::|Simulator::new|scatter_dirt|add_default_wagon|default_wagon_spot"),
    ("map loading", r"load_map|read_raster"),
]
OTHER = "other (executor, channels, allocation)"


def run_cmd(binary, mission, map_png, seed):
    return [str(binary), "run", str(mission), "--map", str(map_png), "--dirt", "25",
            "--seed", str(seed), "--speed", "max", "--quiet"]


def cpu_seconds(cmd, repeat):
    best = None
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(cmd, check=True, capture_output=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        best = cpu if best is None else min(best, cpu)
    return best


def shares(cmd, hz, work):
    data = Path(tempfile.mktemp(suffix=".perf", dir=work))
    # The re-exec that fixes glibc's mmap threshold would leave perf with the first process.
    env = dict(os.environ, MALLOC_MMAP_THRESHOLD_="131072")
    subprocess.run(["perf", "record", "--no-buildid-cache", "-q", "-e", "cpu-clock", "-F",
                    str(hz), "--call-graph", "dwarf,16384", "-o", str(data)] + cmd,
                   check=True, capture_output=True, env=env)
    out = subprocess.run(["perf", "script", "--no-inline", "-i", str(data), "-F", "comm,ip,sym"],
                         check=True, capture_output=True, text=True).stdout
    data.unlink()
    pats = [(n, re.compile(p)) for n, p in PHASES]
    counts, total = Counter(), 0
    for block in out.split("\n\n"):
        if not block.strip():
            continue
        total += 1
        name = next((n for n, p in pats if p.search(block)), OTHER)
        counts[name] += 1
    return {n: counts[n] / max(total, 1) for n, _ in PHASES + [(OTHER, None)]}, total


def sim_seconds(cmd, work):
    """Simulated seconds of one run (its report's `sim.sim_time_s`)."""
    import json
    report = Path(tempfile.mktemp(suffix=".json", dir=work))
    subprocess.run(cmd + ["--report", str(report)], check=True, capture_output=True)
    sim = json.loads(report.read_text())["sim"]["sim_time_s"]
    report.unlink()
    return sim


def cpu_table(args, repo, work):
    """CPU s and sim/CPU of both builds on every ipa-dev map, one run each."""
    maps = sorted(p for p in (args.shared / "maps" / "ipa-dev").glob("*.png") if "_gt_" not in p.name)
    out = ["### CPU time on every map", "",
           f"One run each, seed {args.seed}; the runs of both builds alternate, so both see the same "
           "load.", "",
           "| mission | map | sim s | CPU s before | CPU s after | sim/CPU before | sim/CPU after | ratio |",
           "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for mission in args.missions.split(","):
        mission_file = repo / "missions" / f"{mission}.yaml"
        for map_png in maps:
            before = run_cmd(args.base, mission_file, map_png, args.seed)
            after = run_cmd(args.new, mission_file, map_png, args.seed)
            sim = sim_seconds(after, work)
            cb, ca = cpu_seconds(before, 1), cpu_seconds(after, 1)
            out.append(f"| {mission} | {map_png.stem} | {sim:.0f} | {cb:.2f} | {ca:.2f} | "
                       f"{sim / cb:.0f} | {sim / ca:.0f} | {cb / ca:.2f}x |")
            print(f"{mission} {map_png.stem}: {cb:.2f} -> {ca:.2f} s CPU", file=sys.stderr, flush=True)
    return out + [""]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--base", required=True, type=Path)
    ap.add_argument("--new", required=True, type=Path)
    ap.add_argument("--shared", required=True, type=Path)
    ap.add_argument("--out", required=True)
    ap.add_argument("--maps", default="Freiburg52_scan_furnitures,office_g_furnitures")
    ap.add_argument("--missions", default="inspect-rooms")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--hz", type=int, default=0, help="perf sampling rate (0: ~600 samples a run)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--base-label", default="", help="what the base build is (default: its file name)")
    ap.add_argument("--new-label", default="", help="what the new build is (default: its file name)")
    ap.add_argument("--all-maps", action="store_true",
                    help="also CPU s and sim/CPU of both builds on every ipa-dev map (one run each)")
    args = ap.parse_args()
    repo = Path(__file__).resolve().parent.parent
    work = Path(tempfile.mkdtemp(prefix="roomtour-profile."))
    load_start = os.getloadavg()
    lines = ["## Per-map profile", "",
             "Made by `scripts/bench_per_map_profile.py` (do not edit by hand): where the CPU time "
             f"of `roomtour run MISSION --map MAP --dirt 25 --seed {args.seed} --speed max` goes, "
             f"before ({args.base_label or args.base.name}) and after ({args.new_label or args.new.name}), "
             "release builds. CPU s: "
             f"user + system time, best of {args.repeat} runs without perf. Phase shares: samples "
             "of `perf record -e cpu-clock --call-graph dwarf`, each counted in the first phase "
             "(in the order below) whose functions are on its call stack; phase seconds are share "
             "x CPU s. Machine: "
             f"{os.cpu_count()} cores shared with other builds, load average {load_start[0]:.1f} "
             "at the start.", ""]
    for mission in args.missions.split(","):
        for name in args.maps.split(","):
            map_png = args.shared / "maps" / "ipa-dev" / f"{name}.png"
            mission_file = repo / "missions" / f"{mission}.yaml"
            cols = {}
            for label, binary in (("before", args.base), ("after", args.new)):
                cmd = run_cmd(binary, mission_file, map_png, args.seed)
                cpu = cpu_seconds(cmd, args.repeat)
                hz = args.hz or max(50, min(4000, int(600 / max(cpu, 0.05))))
                share, samples = shares(cmd, hz, work)
                cols[label] = (cpu, share, samples)
                print(f"{mission} {name} {label}: {cpu:.2f} s CPU, {samples} samples",
                      file=sys.stderr, flush=True)
            (cb, sb, nb), (ca, sa, na) = cols["before"], cols["after"]
            lines += [f"### `{mission}.yaml` on {name}", "",
                      f"CPU {cb:.2f} s -> {ca:.2f} s ({cb / ca:.2f}x); {nb} and {na} samples.", "",
                      "| phase | before % | before s | after % | after s |",
                      "| --- | ---: | ---: | ---: | ---: |"]
            for phase, _ in PHASES + [(OTHER, None)]:
                lines.append(f"| {phase} | {100 * sb[phase]:.1f} | {sb[phase] * cb:.3f} | "
                             f"{100 * sa[phase]:.1f} | {sa[phase] * ca:.3f} |")
            lines.append("")
    if args.all_maps:
        lines += cpu_table(args, repo, work)
    lines.append(f"Load average at the end: {os.getloadavg()[0]:.1f}.")
    body = "\n".join(lines)
    if args.out == "-":
        print(body)
    else:
        replace_section(Path(args.out), "per-map-profile", body)
        print(f"wrote {args.out}", file=sys.stderr)
    os.rmdir(work)


if __name__ == "__main__":
    main()
