#!/usr/bin/env python3
"""The missions on real building maps: runs inspect-rooms.yaml and clean-building.yaml on the
20 ipa-dev maps (with and without furniture), with several seeds, with the coverage planner
(the default) and with `planner: grid` side by side, and writes its section of
docs/benchmarks.md.

Usage: bench_real_maps.py --roomtour BIN --shared DIR --out FILE [--seeds N] [--maps SUBSTR]
                          [--missions NAMES] [--planners NAMES] [--dirt N] [--jobs N]
Each run: `roomtour run MISSION --map MAP --dirt 25 --seed S --quiet --report R` under
/usr/bin/time (wall time, peak RSS). Ground truth comes from the report's `sim` section.
"""
import argparse
import concurrent.futures
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from docsection import replace_section  # noqa: E402

MISSIONS = ["inspect-rooms", "clean-building"]
PLANNERS = ["coverage", "grid"]


def grid_missions(src: Path, dst: Path) -> Path:
    """A copy of the missions folder whose InspectRoom states use `planner: grid`."""
    shutil.copytree(src, dst)
    patched = 0
    for f in dst.rglob("*.yaml"):
        text = f.read_text()
        out, n = re.subn(r"(behavior: InspectRoom\n(\s+)params: \{)", r"\1planner: grid, ", text)
        if n == 0:
            out, n = re.subn(r"(behavior: InspectRoom\n)(\s+)(transitions:)",
                             r"\1\2params: {planner: grid}\n\2\3", text)
        if n:
            f.write_text(out)
            patched += n
    if patched == 0:
        sys.exit("bench_real_maps: found no InspectRoom state to switch to `planner: grid`")
    return dst


def run_one(binary, mission, map_png, seed, dirt, work):
    report = Path(tempfile.mktemp(suffix=".json", dir=work))
    timing = Path(tempfile.mktemp(suffix=".time", dir=work))
    cmd = ["/usr/bin/time", "-f", "%e %M %U %S", "-o", str(timing), str(binary), "run", str(mission),
           "--map", str(map_png), "--dirt", str(dirt), "--seed", str(seed), "--quiet",
           "--report", str(report)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall, rss_kb, user, system = timing.read_text().split()[-4:]
    result = {"wall": float(wall), "rss_mb": int(rss_kb) / 1024.0, "exit": proc.returncode,
              "cpu": float(user) + float(system)}
    if report.exists():
        r = json.loads(report.read_text())
        s = r.get("sim") or {}
        result.update(
            outcome=r["outcome"], reason=r.get("outcome_reason"),
            coverage=s.get("coverage", 0.0), found=s.get("dirt_found", 0),
            cleaned=s.get("dirt_cleaned", 0), total=s.get("dirt_total", 0),
            path=s.get("path_length_m", 0.0), sim=s.get("sim_time_s", 0.0))
    else:
        result.update(outcome=f"exit {proc.returncode}", reason=proc.stderr.strip()[-200:],
                      coverage=0.0, found=0, cleaned=0, total=0, path=0.0, sim=0.0)
    return result


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--roomtour", required=True, type=Path)
    ap.add_argument("--shared", required=True, type=Path)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--dirt", type=int, default=25)
    ap.add_argument("--maps", default="", help="only maps whose name contains this")
    ap.add_argument("--missions", default=",".join(MISSIONS))
    ap.add_argument("--planners", default=",".join(PLANNERS))
    ap.add_argument("--jobs", type=int, default=1, help="runs at once (1 keeps wall times honest)")
    args = ap.parse_args()
    repo = Path(__file__).resolve().parent.parent
    maps_dir = args.shared / "maps" / "ipa-dev"
    maps = sorted(p for p in maps_dir.glob("*.png")
                  if "_gt_" not in p.name and args.maps in p.name)
    missions = args.missions.split(",")
    planners = args.planners.split(",")
    work = Path(tempfile.mkdtemp(prefix="roomtour-realmaps."))
    dirs = {"coverage": repo / "missions"}
    if "grid" in planners:
        dirs["grid"] = grid_missions(repo / "missions", work / "missions-grid")
    load_start = os.getloadavg()
    jobs = [(m, p, mp, s) for m in missions for mp in maps for p in planners
            for s in range(1, args.seeds + 1)]
    results = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = {pool.submit(run_one, args.roomtour, dirs[p] / f"{m}.yaml", mp, s, args.dirt,
                               work): (m, p, mp.stem, s) for (m, p, mp, s) in jobs}
        for n, fut in enumerate(concurrent.futures.as_completed(futures), 1):
            key = futures[fut]
            results[key] = r = fut.result()
            print(f"[{n}/{len(jobs)}] {key[0]} {key[1]} {key[2]} seed {key[3]}: {r['outcome']} "
                  f"coverage {r['coverage']:.3f} dirt {r['found']}/{r['cleaned']}/{r['total']} "
                  f"{r['wall']:.1f} s {r['rss_mb']:.0f} MB", file=sys.stderr, flush=True)
    load_end = os.getloadavg()
    shutil.rmtree(work, ignore_errors=True)

    lines = ["## Missions on real maps", "",
             "Made by `scripts/bench-real-maps.sh` (do not edit by hand): `roomtour run MISSION "
             f"--map MAP --dirt {args.dirt} --seed S` on the ipa-dev maps (0.05 m/px, no world file: "
             "dirt scattered, default tool wagon), release build, `--speed max`, seeds 1.."
             f"{args.seeds}, the coverage planner (default) and `planner: grid` side by side. "
             f"Machine: {os.cpu_count()} cores, {args.jobs} run(s) at a time, load average "
             f"{load_start[0]:.1f} at the start and {load_end[0]:.1f} at the end.", "",
             "Per map: coverage is the simulator's (reachable floor the camera saw), mean and "
             "minimum over the seeds; dirt found/cleaned/total, path and simulated time are sums "
             "over the seeds; wall time and CPU time (user + system) are means; sim/wall and "
             "sim/CPU the smallest over the seeds; RSS the largest; `ok` counts runs that ended "
             "`succeeded`. On a machine shared with other work wall time grows with the load "
             "while CPU time does not: sim/CPU is what sim/wall would be on an idle machine (the "
             "process waits for little besides the CPU).", ""]
    totals = {}
    for m in missions:
        lines += [f"### `{m}.yaml`", "",
                  "| map | planner | coverage mean | coverage min | dirt found/cleaned/total | "
                  "path m | sim s | wall s | sim/wall | CPU s | sim/CPU | peak RSS MB | ok |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        agg = defaultdict(lambda: defaultdict(float))
        for mp in maps:
            for p in planners:
                rs = [results[(m, p, mp.stem, s)] for s in range(1, args.seeds + 1)]
                cov = [r["coverage"] for r in rs]
                found, cleaned, total = (sum(r[k] for r in rs) for k in ("found", "cleaned", "total"))
                path, sim = sum(r["path"] for r in rs), sum(r["sim"] for r in rs)
                wall = sum(r["wall"] for r in rs)
                rss = max(r["rss_mb"] for r in rs)
                ok = sum(r["outcome"] == "succeeded" for r in rs)
                ratio = min(r["sim"] / r["wall"] if r["wall"] > 0 else 0 for r in rs)
                cpu = sum(r["cpu"] for r in rs)
                cpu_ratio = min(r["sim"] / r["cpu"] if r["cpu"] > 0 else 0 for r in rs)
                lines.append(
                    f"| {mp.stem} | {p} | {sum(cov) / len(cov):.3f} | {min(cov):.3f} | "
                    f"{found}/{cleaned}/{total} | {path:.0f} | {sim:.0f} | {wall / len(rs):.2f} | "
                    f"{ratio:.0f} | {cpu / len(rs):.2f} | {cpu_ratio:.0f} | {rss:.0f} | {ok}/{len(rs)} |")
                a = agg[p]
                a["cov_sum"] += sum(cov)
                a["runs"] += len(rs)
                a["cov_min"] = min(a.get("cov_min", 1.0), min(cov))
                a["map_cov_min"] = min(a.get("map_cov_min", 1.0), min(cov))
                for k, v in (("found", found), ("cleaned", cleaned), ("total", total),
                             ("path", path), ("sim", sim), ("wall", wall), ("ok", ok),
                             ("cpu", cpu)):
                    a[k] += v
                a["rss"] = max(a.get("rss", 0.0), rss)
                a["ratio_min"] = min(a.get("ratio_min", 1e18), ratio)
                a["cpu_ratio_min"] = min(a.get("cpu_ratio_min", 1e18), cpu_ratio)
                for r in rs:
                    if r["outcome"] != "succeeded":
                        a.setdefault("failures", []).append(f"{mp.stem}: {r['outcome']} ({r['reason']})")
        for p in planners:
            a = agg[p]
            lines.append(
                f"| **total** | **{p}** | **{a['cov_sum'] / a['runs']:.3f}** | **{a['cov_min']:.3f}** | "
                f"**{a['found']:.0f}/{a['cleaned']:.0f}/{a['total']:.0f}** | **{a['path']:.0f}** | "
                f"**{a['sim']:.0f}** | **{a['wall'] / a['runs']:.2f}** | **{a['ratio_min']:.0f}** (min) | "
                f"**{a['cpu'] / a['runs']:.2f}** | **{a['cpu_ratio_min']:.0f}** (min) | "
                f"**{a['rss']:.0f}** | **{a['ok']:.0f}/{a['runs']:.0f}** |")
        lines.append("")
        for p in planners:
            for f in agg[p].get("failures", [])[:20]:
                lines.append(f"- {p}, not succeeded: {f}")
        if any(agg[p].get("failures") for p in planners):
            lines.append("")
        totals[m] = agg

    lines += ["### Targets", "", "| target | measured | met |", "| --- | --- | --- |"]

    def target(name, measured, met):
        lines.append(f"| {name} | {measured} | {'yes' if met else 'no'} |")

    if "coverage" in planners:
        for m in missions:
            a = totals[m]["coverage"]
            mean = a["cov_sum"] / a["runs"]
            target(f"`{m}`: coverage >= 0.97 on every map, >= 0.99 mean",
                   f"min {a['cov_min']:.3f}, mean {mean:.3f}", a["cov_min"] >= 0.97 and mean >= 0.99)
            if a["total"]:
                target(f"`{m}`: dirt found >= 99 % of all spots", f"{a['found']:.0f}/{a['total']:.0f} = "
                       f"{100 * a['found'] / a['total']:.1f} %", a["found"] >= 0.99 * a["total"])
            if m == "clean-building" and a["total"]:
                target(f"`{m}`: dirt cleaned >= 98 % of all spots",
                       f"{a['cleaned']:.0f}/{a['total']:.0f} = {100 * a['cleaned'] / a['total']:.1f} %",
                       a["cleaned"] >= 0.98 * a["total"])
                target(f"`{m}` ends `succeeded` on every map and seed", f"{a['ok']:.0f}/{a['runs']:.0f}",
                       a["ok"] == a["runs"])
            if "grid" in planners:
                g = totals[m]["grid"]
                target(f"`{m}`: path no longer than `planner: grid` (sum)",
                       f"{a['path']:.0f} m vs {g['path']:.0f} m = {a['path'] / max(g['path'], 1e-9):.3f} x",
                       a["path"] <= g["path"])
            target(f"`{m}`: every map >= 2000x real time", f"slowest {a['ratio_min']:.0f}x",
                   a["ratio_min"] >= 2000)
            target(f"`{m}`: every map >= 2000x per CPU second (idle-machine equivalent)",
                   f"slowest {a['cpu_ratio_min']:.0f}x", a["cpu_ratio_min"] >= 2000)
            target(f"`{m}`: peak RSS <= 80 MB on every map", f"{a['rss']:.0f} MB", a["rss"] <= 80)
    lines.append("")
    replace_section(args.out, "real-maps", "\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
