#!/usr/bin/env python3
"""Scores every roomtour segmentation method and the OpenCV baseline (morph_ref.py) on the
ipa-dev maps, with and without furniture, and writes its section of docs/benchmarks.md.

Usage: eval_segmentation.py --roomtour BIN --shared DIR --out FILE [--work DIR]
The shared folder holds maps/ipa-dev and tools/{segeval,morph_ref}.py.
"""
import argparse
import importlib.util
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from docsection import replace_section  # noqa: E402

METHODS = ["voronoi", "distance-tree", "distance", "morphological"]
DEFAULT = "voronoi"


def load_segeval(shared):
    spec = importlib.util.spec_from_file_location("segeval", shared / "tools" / "segeval.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def run_roomtour(binary, map_png, method, labels, js):
    subprocess.run(
        [binary, "segment", str(map_png), "--method", method, "--labels", str(labels), "--json", str(js)],
        check=True, stdout=subprocess.DEVNULL)
    with open(js) as f:
        report = json.load(f)
    return report["timing_ms"]["segment"], len(report["rooms"])


def run_baseline(shared, map_png, labels):
    out = subprocess.run(
        [sys.executable, str(shared / "tools" / "morph_ref.py"), str(map_png), str(labels)],
        check=True, capture_output=True, text=True).stdout.split()
    return float(out[0]) * 1000.0, int(out[1])


def peak_memory(binary, map_png, method):
    """Peak resident memory (MB) and wall time of one `roomtour segment` process."""
    r = subprocess.run(["/usr/bin/time", "-v", binary, "segment", str(map_png), "--method", method],
                       capture_output=True, text=True, check=True)
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr).group(1))
    return rss / 1024.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--roomtour", required=True)
    ap.add_argument("--shared", required=True, type=Path)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--work", type=Path)
    ap.add_argument("--repeat", type=int, default=3, help="runs per roomtour method and map (fastest counts)")
    ap.add_argument("--quick", action="store_true", help="development: one run, no baseline, no file written")
    ap.add_argument("--methods", help="development (with --quick): comma-separated methods to run")
    args = ap.parse_args()
    methods = args.methods.split(",") if args.quick and args.methods else METHODS
    if args.quick:
        args.repeat = 1
    maps_dir = args.shared / "maps" / "ipa-dev"
    segeval = load_segeval(args.shared)
    work = args.work or Path(tempfile.mkdtemp(prefix="roomtour-eval-"))
    work.mkdir(parents=True, exist_ok=True)
    load_before = os.getloadavg()[0]
    names = sorted(p.name[: -len("_gt_segmentation.png")] for p in maps_dir.glob("*_gt_segmentation.png"))
    columns = methods + ([] if args.quick else ["baseline"])
    results = {}  # (variant, name, column) -> (p, r, ms, segments)
    for variant in ["", "_furnitures"]:
        for name in names:
            gt = segeval.gt_rooms(str(maps_dir / f"{name}_gt_segmentation.png"))
            map_png = maps_dir / f"{name}{variant}.png"
            for col in columns:
                labels = work / f"{name}{variant}.{col}.png"
                if col == "baseline":
                    # The same treatment as roomtour's: the fastest of the runs (the baseline's
                    # own time varies by a third from one run to the next).
                    ms = min(run_baseline(args.shared, map_png, labels)[0] for _ in range(args.repeat))
                else:
                    runs = [run_roomtour(args.roomtour, map_png, col, labels, work / f"{name}{variant}.{col}.json")
                            for _ in range(args.repeat)]
                    ms = min(t for t, _ in runs)
                p, r, ns, ng = segeval.score(gt, segeval.seg_labels(str(labels)))
                results[(variant, name, col)] = (p, r, ms, ns, ng)
                print(f"{name}{variant:12s} {col:14s} P {p:.3f} R {r:.3f} {ms:9.1f} ms  {ns}/{ng}", flush=True)

    if args.quick:
        for variant in ["", "_furnitures"]:
            for col in columns:
                v = [results[(variant, n, col)] for n in names]
                print(f"MEAN{variant:12s} {col:14s} P {statistics.mean(x[0] for x in v):.4f} "
                      f"R {statistics.mean(x[1] for x in v):.4f} {sum(x[2] for x in v):.0f} ms")
        return
    office_g = maps_dir / "office_g.png"
    memory = {m: peak_memory(args.roomtour, office_g, m) for m in METHODS} if office_g.exists() else {}

    load_after = os.getloadavg()[0]
    lines = ["## Segmentation", "",
             "Made by `scripts/eval-segmentation.sh` (do not edit by hand). Maps: the ten ipa-dev maps of the",
             "room segmentation benchmark of Bormann et al. (ICRA 2016), 0.05 m/px, scored with `segeval.py`",
             "(precision P and recall R, per-segment / per-room averages against the ground truth; the",
             "furnished maps are scored against the same unfurnished ground truth). `ms` is the time of the",
             "segmentation alone (no file I/O): for roomtour the fastest of "
             f"{args.repeat} runs of the release binary (`timing_ms.segment` of `--json`), for the baseline",
             f"the fastest of {args.repeat} times `morph_ref.py` (OpenCV + numpy port of the morphological method) prints. Machine: "
             f"{os.cpu_count()} cores, load average {load_before:.1f} at the start and {load_after:.1f} at the end",
             "(other builds running on the same cores inflate every wall-clock figure, the baseline's too).", ""]
    summary = {}
    for variant, title in [("", "Without furniture"), ("_furnitures", "With furniture")]:
        lines += [f"### {title}", ""]
        head = "| map | " + " | ".join(f"{c} P | {c} R | {c} ms" for c in columns) + " |"
        lines += [head, "|" + " --- |" * (1 + 3 * len(columns))]
        for name in names:
            row = [name]
            for col in columns:
                p, r, ms, ns, ng = results[(variant, name, col)]
                row += [f"{p:.3f}", f"{r:.3f}", f"{ms:.1f}"]
            lines.append("| " + " | ".join(row) + " |")
        row = ["**mean**"]
        for col in columns:
            ps = [results[(variant, n, col)][0] for n in names]
            rs = [results[(variant, n, col)][1] for n in names]
            ts = [results[(variant, n, col)][2] for n in names]
            summary[(variant, col)] = (statistics.mean(ps), statistics.mean(rs), sum(ts))
            row += [f"**{statistics.mean(ps):.3f}**", f"**{statistics.mean(rs):.3f}**", f"**{sum(ts):.1f}** (total)"]
        lines.append("| " + " | ".join(row) + " |")
        lines.append("")

    lines += ["### Targets", "", "| target | measured | met |", "| --- | --- | --- |"]

    def target(text, value, ok):
        lines.append(f"| {text} | {value} | {'yes' if ok else '**no**'} |")

    mp, mr, mt = summary[("", "morphological")]
    target("morphological P >= 0.89, R >= 0.97 (no furniture)", f"P {mp:.3f}, R {mr:.3f}", mp >= 0.89 and mr >= 0.97)
    dp, dr, _ = summary[("", DEFAULT)]
    target(f"default ({DEFAULT}) P >= 0.93, R >= 0.95 (no furniture)", f"P {dp:.3f}, R {dr:.3f}", dp >= 0.93 and dr >= 0.95)
    fp, fr, _ = summary[("_furnitures", DEFAULT)]
    target(f"default ({DEFAULT}) P >= 0.92, R >= 0.88 (furniture)", f"P {fp:.3f}, R {fr:.3f}", fp >= 0.92 and fr >= 0.88)
    for variant, label in [("", "no furniture"), ("_furnitures", "furniture")]:
        _, _, mt = summary[(variant, "morphological")]
        _, _, bt = summary[(variant, "baseline")]
        target(f"morphological total time <= 0.1 x baseline ({label})",
               f"{mt:.0f} ms vs {bt:.0f} ms = {mt / bt:.3f} x", mt <= 0.1 * bt)
    if ("", "office_g", DEFAULT) in results:
        t = results[("", "office_g", DEFAULT)][2]
        target(f"office_g ({DEFAULT}) < 50 ms", f"{t:.1f} ms", t < 50)
        tm = results[("", "office_g", "morphological")][2]
        lines.append(f"| office_g (morphological), for reference | {tm:.1f} ms | |")
    for m, mb in memory.items():
        if m == DEFAULT:
            target(f"office_g peak memory ({m}, whole process incl. loading) < 150 MB", f"{mb:.0f} MB", mb < 150)
        else:
            lines.append(f"| office_g peak memory ({m}), for reference | {mb:.0f} MB | |")
    lines.append("")
    replace_section(args.out, "segmentation", "\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
