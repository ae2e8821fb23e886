#!/usr/bin/env python3
"""Issue 13's figures on the 20 ipa-dev maps: CPU s, sim/CPU and peak RSS of two roomtour
binaries (a baseline and the one under test), run one after the other on each map and mission,
with their reports compared. Prints a markdown table for docs/benchmarks.md.

usage: bench_dev_maps.py --before BIN --after BIN [--shared DIR] [--maps office_g,...]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

MISSIONS = ["inspect-rooms", "clean-building"]
# Issue 13's targets.
MIN_SIM_PER_CPU = 2000
MAX_RSS_MB = 80


def measured(binary, mission, map_png, report):
    """CPU s, peak RSS MB and report of one run, via /usr/bin/time for the RSS of this run."""
    with tempfile.NamedTemporaryFile("r", suffix=".time") as t:
        cmd = ["/usr/bin/time", "-f", "%U %S %M", "-o", t.name, binary, "run",
               f"missions/{mission}.yaml", "--map", map_png, "--dirt", "25", "--seed", "3",
               "--quiet", "--speed", "max", "--report", report]
        subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
        user, sys_s, rss_kb = t.read().split()
    with open(report) as f:
        rep = json.load(f)
    rep.pop("wall_time_s", None)
    return float(user) + float(sys_s), int(rss_kb) / 1024, rep


def meaning(rep):
    """What a report says: rooms inspected, dirt cleaned / total, floor coverage."""
    sim = rep.get("sim") or {}
    inspected = sum(r["status"] == "inspected" for r in rep.get("rooms", []))
    return (rep.get("outcome"), inspected, sim.get("dirt_cleaned"), sim.get("dirt_total"),
            round(sim.get("coverage") or 0.0, 3))


def difference(before, after):
    """'same', or how the reports differ: in meaning (rooms, dirt, coverage) or only in the
    path the robot took (path length change)."""
    if before == after:
        return "same"
    b, a = meaning(before), meaning(after)
    bl = (before.get("sim") or {}).get("path_length_m") or 0.0
    al = (after.get("sim") or {}).get("path_length_m") or 0.0
    path = f"path {100 * (al - bl) / bl:+.1f} %" if bl else "path ?"
    if a == b:
        return f"same rooms/dirt/coverage, {path}"
    return (f"DIFFERENT: {b[1]}→{a[1]} rooms, dirt {b[2]}→{a[2]}/{a[3]}, "
            f"coverage {b[4]}→{a[4]}, {path}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", required=True)
    ap.add_argument("--after", required=True)
    ap.add_argument("--shared", default="../shared")
    ap.add_argument("--maps", default="", help="comma-separated name filters")
    a = ap.parse_args()
    folder = os.path.join(a.shared, "maps", "ipa-dev")
    maps = sorted(m[:-4] for m in os.listdir(folder)
                  if m.endswith(".png") and "_gt_" not in m)
    if a.maps:
        maps = [m for m in maps if any(f in m for f in a.maps.split(","))]
    print("| map | mission | CPU s before | after | sim/CPU before | after | "
          "peak RSS MB before | after | report |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    same = slow = big = 0
    with tempfile.TemporaryDirectory() as tmp:
        for m in maps:
            png = os.path.join(folder, m + ".png")
            for mission in MISSIONS:
                b_cpu, b_rss, b_rep = measured(a.before, mission, png, f"{tmp}/b.json")
                cpu, rss, rep = measured(a.after, mission, png, f"{tmp}/a.json")
                sim = rep.get("sim", {}).get("sim_time_s", 0.0)
                b_sim = b_rep.get("sim", {}).get("sim_time_s", 0.0)
                ratio = sim / cpu if cpu > 0 else 0.0
                b_ratio = b_sim / b_cpu if b_cpu > 0 else 0.0
                identical = meaning(rep) == meaning(b_rep)
                same += identical
                slow += ratio < MIN_SIM_PER_CPU
                big += rss > MAX_RSS_MB
                print(f"| {m} | {mission} | {b_cpu:.2f} | {cpu:.2f} | {b_ratio:.0f} | "
                      f"{ratio:.0f} | {b_rss:.0f} | {rss:.0f} | "
                      f"{difference(b_rep, rep)} |", flush=True)
    n = len(maps) * len(MISSIONS)
    print(f"\nsame rooms, dirt and coverage: {same}/{n}; below {MIN_SIM_PER_CPU}x per CPU s after: "
          f"{slow}/{n}; above {MAX_RSS_MB} MB after: {big}/{n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
