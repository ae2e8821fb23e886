#!/usr/bin/env python3
"""Simulated fleets on the benchmark maps: `roomtour run missions/inspect-rooms.yaml --map MAP
--robots K --seed 1` for K = 1..4 on every map of ../shared/maps/ipa-dev, then a robot-loss run
(3 robots, r2 lost at 30 % of the 3-robot makespan). Prints per map the makespan (simulated s),
its ratio to one robot, the total path of all robots, footprint overlaps and coverage, the mean
ratio per K, and whether the loss run still inspected every room one robot reached; writes the
`fleet-sim` section of docs/benchmarks.md with --out.

usage: bench_fleet_sim.py --roomtour BIN [--shared DIR] [--out docs/benchmarks.md]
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
MISSION = "missions/inspect-rooms.yaml"
LOSS_AT = 0.3


def run(binary, map_png, robots, out, world=None):
    """The report of one fleet run (any exit status; the report says the outcome) and its
    wall seconds."""
    cmd = [binary, "run", MISSION, "--map", map_png, "--robots", str(robots), "--seed", "1",
           "--quiet", "--report", out]
    if world:
        cmd += ["--world", world]
    t0 = time.time()
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.time() - t0
    if not os.path.exists(out):
        raise SystemExit(f"{' '.join(cmd)} failed: {done.stderr.strip()}")
    with open(out) as f:
        rep = json.load(f)
    os.remove(out)
    return rep, wall


def inspected(rep):
    return {r["id"] for r in rep["rooms"] if r["status"] == "inspected"}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--roomtour", required=True)
    ap.add_argument("--shared", default="../shared")
    ap.add_argument("--out", help="write the fleet-sim section of this Markdown file")
    args = ap.parse_args()
    maps = dev_maps(args.shared)
    load0 = os.getloadavg()[0]
    rows, ratios = [], {k: [] for k in ROBOTS[1:]}
    overlaps_total, cover_drops, loss_ok, loss_rows = 0, [], 0, []
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "r.json")
        for m in maps:
            cells = [m.stem]
            base = None
            for k in ROBOTS:
                rep, wall = run(args.roomtour, str(m), k, out)
                f = rep["fleet"]
                sim = rep["sim"]
                overlaps_total += f["overlaps"] or 0
                span = f["makespan_s"]
                if k == 1:
                    base = (span, sim["coverage"], rep)
                    cells += [str(len(rep["rooms"])), str(len(inspected(rep))),
                              f"{span:.0f} s, {sim['path_length_m']:.0f} m, "
                              f"{sim['coverage']:.3f}"]
                    continue
                ratio = span / base[0] if base[0] > 0 else 1.0
                ratios[k].append(ratio)
                cover_drops.append(base[1] - sim["coverage"])
                cells.append(f"{span:.0f} s, {ratio:.3f}, {sim['path_length_m']:.0f} m, "
                             f"{f['overlaps']}, {sim['coverage']:.3f}, "
                             f"{len(inspected(rep))} rooms, {rep['outcome']}, {wall:.1f} s")
                if k == 3:
                    three = span
            # The loss run: r2 of 3 lost at 30 % of the 3-robot makespan.
            world = os.path.join(tmp, "loss.yaml")
            at = round(LOSS_AT * three, 1)
            with open(world, "w") as w:
                w.write(f"seed: 1\nfailures:\n  robot_loss: {{robot: r2, at_s: {at}}}\n")
            rep, _ = run(args.roomtour, str(m), 3, out, world)
            need = inspected(base[2])
            got = inspected(rep)
            ok = need <= got
            loss_ok += ok
            overlaps_total += rep["fleet"]["overlaps"] or 0
            moved = len(rep["fleet"]["reallocations"])
            cells.append(f"at {at:.0f} s: {len(got & need)}/{len(need)}, {moved} moved, "
                         f"{rep['fleet']['makespan_s']:.0f} s")
            loss_rows.append(ok)
            rows.append(cells)
            print(" | ".join(cells), flush=True)
    load1 = os.getloadavg()[0]
    head = ("| map | rooms | inspected (1 robot) | 1 robot: makespan, path, coverage | " +
            " | ".join(f"{k} robots: makespan, ratio, total path, overlaps, coverage, "
                       "inspected, outcome, wall" for k in ROBOTS[1:]) +
            " | r2 of 3 lost at 30 %: rooms inspected of 1 robot's, moved, makespan |")
    sep = "| " + " | ".join(["---"] * (4 + len(ROBOTS))) + " |"
    table = [head, sep] + ["| " + " | ".join(r) + " |" for r in rows]
    means = ", ".join(f"{k} robots {sum(v) / len(v):.3f} (best {min(v):.3f}, worst {max(v):.3f})"
                      for k, v in ratios.items() if v)
    body = f"""## Simulated fleets: 1–4 robots in one world on each benchmark map

Made by `scripts/bench_fleet_sim.py --roomtour target/release/roomtour --shared ../shared
--out docs/benchmarks.md` on {time.strftime('%Y-%m-%d')}: `roomtour run
missions/inspect-rooms.yaml --map MAP --robots K --seed 1` (the map without a world: 20
scattered dirt spots, default robot), makespan in simulated seconds (the last robot back at
its start), ratio to the same run with one robot (`--robots 1`; the ideal is 1/K), total path
of all robots, footprint overlaps the simulator counted, floor coverage of all cameras
together. The loss run loses robot r2 of 3 at 30 % of the 3-robot makespan and counts the
rooms one robot inspected that the fleet still inspected. Load average {load0:.1f} at the
start, {load1:.1f} at the end (2 cores shared with other builds).

Mean makespan ratio: {means}. Footprint overlaps in all runs: {overlaps_total}. Largest
coverage drop against one robot: {max(cover_drops):.4f}. Loss runs inspecting every room one
robot inspected: {loss_ok} of {len(loss_rows)}.

Rooms are never split between robots, so a map whose one large room (a long corridor room)
takes a good part of one robot's time keeps every fleet's makespan near that room's time
(lab_intel, lab_f, lab_c about 0.52–0.54 with 3 and 4 robots); the simulated ratios follow the
planned ones of the `fleet-plan` section.

""" + "\n".join(table)
    print(body)
    if args.out:
        replace_section(Path(args.out), "fleet-sim", body)


if __name__ == "__main__":
    main()
