#!/usr/bin/env python3
"""Fleet split on the benchmark maps: `roomtour plan MAP --robots K` for K = 1..4 on every map
of ../shared/maps/ipa-dev, all robots starting at the same place (the plan's default start).
Prints per map the planned makespan (s), its ratio to one robot, the total path of all robots
and the solver, and the mean ratio per K; writes the `fleet-plan` section of
docs/benchmarks.md with --out.

These are planned figures (path lengths / speed + work per m²), not simulated missions.

usage: bench_fleet_plan.py --roomtour BIN [--shared DIR] [--out docs/benchmarks.md]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from devmaps import dev_maps  # noqa: E402
from docsection import replace_section  # noqa: E402

ROBOTS = [1, 2, 3, 4]


def plan(binary, map_png, robots, out):
    """The plan JSON and CPU seconds of one `roomtour plan` run."""
    cmd = [binary, "plan", map_png, "--robots", str(robots), "--json", out]
    t0 = os.times()
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    t1 = os.times()
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {done.stderr.strip()}")
    cpu = (t1.children_user - t0.children_user) + (t1.children_system - t0.children_system)
    with open(out) as f:
        return json.load(f), cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--roomtour", required=True)
    ap.add_argument("--shared", default="../shared")
    ap.add_argument("--out", help="write the fleet-plan section of this Markdown file")
    args = ap.parse_args()
    maps = dev_maps(args.shared)
    load0 = os.getloadavg()[0]
    rows, ratios = [], {k: [] for k in ROBOTS}
    with tempfile.TemporaryDirectory() as tmp:
        for m in maps:
            cells = [m.stem]
            for k in ROBOTS:
                rep, cpu = plan(args.roomtour, str(m), k, os.path.join(tmp, "p.json"))
                if k == 1:
                    rooms = len(rep["rooms"])
                    cells.append(str(rooms))
                    cells.append(f"{rep['tour_length_m']:.0f}")
                    continue
                f = rep["fleet"]
                ratios[k].append(f["ratio_to_one_robot"])
                travel = sum(r["travel_m"] for r in f["robots"])
                cells.append(f"{f['makespan_s']:.0f} s, {f['ratio_to_one_robot']:.3f}, "
                             f"{travel:.0f} m, {f['solver']}, {cpu:.2f} CPU s")
            rows.append(cells)
            print(" | ".join(cells), flush=True)
    load1 = os.getloadavg()[0]
    head = ("| map | rooms | 1 robot: tour m | " + " | ".join(
        f"{k} robots: makespan, ratio, total path, solver, CPU" for k in ROBOTS[1:]) + " |")
    sep = "| " + " | ".join(["---"] * (3 + len(ROBOTS) - 1)) + " |"
    table = [head, sep] + ["| " + " | ".join(r) + " |" for r in rows]
    means = ", ".join(f"{k} robots {sum(v) / len(v):.3f} (worst {max(v):.3f})"
                      for k, v in ratios.items() if v)
    body = f"""## Fleet split: the rooms of each benchmark map among 1–4 robots

Made by `scripts/bench_fleet_plan.py --roomtour target/release/roomtour --shared ../shared --out
docs/benchmarks.md` on {time.strftime('%Y-%m-%d')}: `roomtour plan MAP --robots K`, all robots at
the plan's default start, speed 0.5 m/s, work 1 s per m² of floor (the defaults). The ratio is the
planned makespan over one robot's time for every room (the ideal is 1/K). **Planned, not
simulated**: several robots in one simulated world are not built yet. Load average {load0:.1f}
at the start, {load1:.1f} at the end (2 cores).

Mean makespan ratio: {means}.

""" + "\n".join(table)
    print(body)
    if args.out:
        replace_section(Path(args.out), "fleet-plan", body)


if __name__ == "__main__":
    main()
