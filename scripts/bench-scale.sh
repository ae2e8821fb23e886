#!/usr/bin/env bash
# Scale benchmark: the whole cleaning mission (missions/clean-building.yaml, release build,
# --speed max) on office_g and on synthetic office buildings of 1×, 3× and 10× office_g's free
# floor area (make_office_building --area-of), so the growth of wall time and memory with the
# building is visible. Writes a Markdown table (cells, rooms, wall and CPU time, simulated
# time, sim/wall, sim/CPU, peak RSS, growth against office_g, what the mission achieved) into
# the `scale` section of docs/benchmarks.md and prints it.
# Usage: [ROOMTOUR_SKIP_BUILD=1] scripts/bench-scale.sh [TIMES...]   (default: 1 3 10; needs /work/shared or
#        ROOMTOUR_MAPS pointing at the ipa dev maps for office_g)
set -euo pipefail
cd "$(dirname "$0")/.."
maps=${ROOMTOUR_MAPS:-/work/shared/maps/ipa-dev}
office_g="$maps/office_g.png"
[[ -f $office_g ]] || { echo "no $office_g (set ROOMTOUR_MAPS)" >&2; exit 2; }
times=("$@")
[[ ${#times[@]} -gt 0 ]] || times=(1 3 10)
# ROOMTOUR_SKIP_BUILD=1: measure the binaries already in target/release.
if [[ -z ${ROOMTOUR_SKIP_BUILD:-} ]]; then
  cargo build --release -q -p roomtour-missions
  cargo build --release -q -p roomtour-behaviors --example make_office_building
fi
work=$(mktemp -d /tmp/roomtour-scale.XXXXXX)
trap 'rm -rf "$work"' EXIT
: > "$work/table.md"

# NAME ARGS... : one table row; the first row (office_g) is the base of the growth ratios.
row() {
  local name=$1
  shift
  /usr/bin/time -f "%e %U %S %M" -o "$work/time" ./target/release/roomtour run \
    missions/clean-building.yaml --quiet --report "$work/report.json" "$@" >/dev/null || true
  read -r wall user sys rss_kb < "$work/time"
  python3 - "$work/report.json" "$name" "$wall" "$user" "$sys" "$rss_kb" "$cells" "$work/base" \
    >> "$work/table.md" <<'PY'
import json, os, sys
r = json.load(open(sys.argv[1]))
name, wall, user, sys_s, rss_kb, cells, base = sys.argv[2:9]
wall, cpu, rss = float(wall), float(user) + float(sys_s), int(rss_kb) / 1024
if not os.path.exists(base):
    open(base, "w").write(f"{wall} {cpu} {rss}")
bw, bc, br = map(float, open(base).read().split())
s = r["sim"]
inspected = sum(x["status"] == "inspected" for x in r["rooms"])
print(f"| {name} | {cells} | {inspected}/{len(r['rooms'])} | {wall:.2f} | {cpu:.2f} | "
      f"{s['sim_time_s']:.0f} | {s['sim_time_s'] / wall:.0f} | {s['sim_time_s'] / max(cpu, 0.01):.0f} | "
      f"{rss:.0f} | {wall / bw:.2f} / {cpu / bc:.2f} / {rss / br:.2f} | "
      f"{s['dirt_cleaned']}/{s['dirt_total']} | {s['coverage']:.3f} | {r['outcome']} |")
PY
}

size_of() { # PNG : its size in cells
  python3 -c "import struct,sys; d=open(sys.argv[1],'rb').read(24); w,h=struct.unpack('>II',d[16:24]); print(f'{w}x{h} = {w*h/1e6:.1f} M')" "$1"
}

load_start=$(cut -d' ' -f1 /proc/loadavg)
cells=$(size_of "$office_g")
row "office_g (--dirt 25 --seed 3)" --map "$office_g" --dirt 25 --seed 3
for k in "${times[@]}"; do
  dir="$work/x$k"
  ./target/release/examples/make_office_building "$dir" --area-of "$office_g" --times "$k" > "$work/made"
  cells=$(size_of "$dir/office-building.png")
  row "${k}× office_g floor: $(cut -d: -f1 "$work/made")" \
    --map "$dir/office-building.yaml" --world "$dir/office-building-world.yaml"
done
load_end=$(cut -d' ' -f1 /proc/loadavg)

body="## Building scale: the cleaning mission on 1×, 3× and 10× office_g's floor

Made by \`scripts/bench-scale.sh\` (do not edit by hand): \`roomtour run missions/clean-building.yaml\`,
release build, \`--speed max\`, on office_g (\`--dirt 25 --seed 3\`, default tool wagon) and on
synthetic office buildings (\`make_office_building --area-of office_g.png --times K\`, with their
own world files: a dirt spot in every office). Machine: $(nproc) cores, one run at a time, load
average $load_start at the start and $load_end at the end. Other work on the same cores inflates
wall time, so **sim/CPU** (simulated seconds per CPU second, user + sys) is the figure that
compares between runs; on a quiet machine sim/wall approaches it. The growth column divides
wall time, CPU time and peak RSS by office_g's.

Where the CPU goes (before this change, 4afa797, release, \`perf record\` flat profile; the
call stacks do not unwind here, so functions are grouped by what they serve). office_g
clean-building, 3.6 CPU s:

| phase | share of CPU |
| --- | --- |
| coverage planning (ray casting \`cast_wedge_codes\`/\`cast_fov\`, \`RoomArea::new\`, seen-cell bitsets) | 27 % |
| path search (tour matrix, navigation plans, nearest-by-path; \`search_core\`, heap, A*) | 25 % |
| simulated camera (\`Camera::frame\`) | 8 % |
| distance transforms (inflation, clearance) | 6 % |
| simulator floor set-up (start, reachable floor, dirt, wagon spot) | 6 % |
| allocation, page faults, copies | 6 % |

Of office_g's 25 % path search, the tour's distance matrix (35 nodes, coarse grid) is 0.3 CPU s
(\`roomtour plan\`). On the synthetic buildings the matrix is what grows: one search per room over
the whole map, so its cost is rooms × cells, quadratic in the floor area. From
\`ROOM_GRAPH_MIN_ROOMS\` (64) rooms on, the matrix comes from the room graph
(\`behaviors/src/tour/room_graph.rs\`; its accuracy: the room-graph table at the end of
the building-scale section).

Round 4 (branch scale4, after main a1a83e3 with InspectRoom max_poses 4000). Where the 10×
mission's CPU went before (\`perf record\`, flat): the tour heuristic's 2-opt/Or-opt 27.5 %
(every kick swept all pairs, O(rooms²) per sweep), the room-graph rows 12 % plus their heap
~5 %, malloc/free 17 %, serde JSON of userdata writes ~6 %, navigation and nearest-by-path
searches ~7 %, coverage planning and the camera ~10 %. Changes: from
\`NEIGHBOUR_SEARCH_MIN_NODES\` (200) nodes the heuristic's 2-opt and Or-opt try only each
room's 12 nearest rooms and only around the nodes a kick or move touched
(\`tour/neighbour_search.rs\`; below 200 nodes the full sweeps and their tours are kept); the
room-graph rows reuse stamped Dijkstra state and a bucket queue (Dial: every edge is at least
one cell, so the lengths are the same), and a region drops the edges that a path through
another of its nodes is as short as (lengths unchanged to 1e-13 m). \`roomtour plan\` on the
10× building: 91.1 CPU s before → 42.5 (heuristic) → 26.2 (bucket rows) → 17.2 (edges dropped);
the same tour length (12524.3 m, the tour now runs the other way round); 3×: 5.35 → 2.6 CPU s,
same length (3742.7 m).

Whole mission by hand, one binary after the other (before a1a83e3 / after this branch),
load average 7–11 (other engineers' builds), so wall time is inflated up to 3×; CPU s =
user + sys:

| building | CPU s before | after | wall s before | after | peak RSS MB before | after | report |
| --- | --- | --- | --- | --- | --- | --- | --- |
| office_g | 5.24 | 4.57 | 14.2 | 12.1 | 74 | 75 | same |
| 1× | 4.05 | 4.14 | 10.0 | 10.7 | 51 | 53 | same |
| 3× | 20.3 | 16.6 | 31.3 | 45.6 | 97 | 97 | same rooms/dirt/coverage, path −0.9 % |
| 10× | 166.2 | 99.4 | 300 | 217 | 267 | 257 | same rooms/dirt/coverage (1291/1291, 1293/1293, 0.989), path +0.4 % |

10× / office_g: CPU 31.7 → 21.8, RSS 3.6 → 3.4. What the 10× mission spends its CPU on now:
malloc/free 29 % and serde JSON of userdata writes ~9 % (every write of the \`rooms\` and
\`dirt\` ledgers is turned into JSON for the event listeners, even with \`--quiet\`:
O(rooms) per write, O(rooms²) per mission — core \`Context::set_value\` and the follower of
\`roomtour run\`), navigation and nearest-by-path searches ~19 %, coverage planning and the
camera ~16 %, the room-graph rows 9.6 %.

| building | cells | rooms inspected | wall s | CPU s | sim s | sim/wall | sim/CPU | peak RSS MB | wall / CPU / RSS vs office_g | dirt cleaned | coverage | outcome |
| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |
$(cat "$work/table.md")"
python3 - "$body" <<'PY'
import sys
from pathlib import Path
sys.path.insert(0, "scripts")
from docsection import replace_section
replace_section(Path("docs/benchmarks.md"), "scale", sys.argv[1])
PY
echo "$body"
