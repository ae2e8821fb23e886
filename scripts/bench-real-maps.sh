#!/usr/bin/env bash
# Both shipped missions (inspect-rooms.yaml, clean-building.yaml) on every ipa dev map (with
# and without furniture; release build, --speed max, --dirt 25 --seed 3): wall time, sim/wall,
# peak RSS and what the mission achieved, as a Markdown table.
# Usage: scripts/bench-real-maps.sh [MAP_DIR]   (default: /work/shared/maps/ipa-dev)
set -euo pipefail
cd "$(dirname "$0")/.."
maps=${1:-${ROOMTOUR_MAPS:-/work/shared/maps/ipa-dev}}
cargo build --release -q -p roomtour-missions
work=$(mktemp -d /tmp/roomtour-real.XXXXXX)
trap 'rm -rf "$work"' EXIT
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg); $(nproc) cores"
echo
echo "| map | mission | wall s | CPU s | sim s | sim/wall | sim/CPU | peak RSS MB | rooms inspected | dirt cleaned | coverage | path m | outcome |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for map in "$maps"/*.png; do
  case $map in *_gt_segmentation.png) continue ;; esac
  name=$(basename "$map" .png)
  for mission in inspect-rooms clean-building; do
    /usr/bin/time -f "%e %U %S %M" -o "$work/time" ./target/release/roomtour run \
      "missions/$mission.yaml" --map "$map" --dirt 25 --seed 3 --quiet \
      --report "$work/report.json" >/dev/null || true
    read -r wall user sys rss_kb < "$work/time"
    cpu=$(python3 -c "print(f'{$user + $sys:.2f}')")
    python3 - "$work/report.json" "$name" "$mission" "$wall" "$rss_kb" "$cpu" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
name, mission, wall, rss, cpu = sys.argv[2], sys.argv[3], float(sys.argv[4]), int(sys.argv[5]), float(sys.argv[6])
s = r["sim"]
inspected = sum(x["status"] == "inspected" for x in r["rooms"])
print(f"| {name} | {mission} | {wall:.2f} | {cpu:.2f} | {s['sim_time_s']:.0f} | {s['sim_time_s'] / wall:.0f} | {s['sim_time_s'] / max(cpu, 0.01):.0f} | "
      f"{rss / 1024:.0f} | {inspected}/{len(r['rooms'])} | {s['dirt_cleaned']}/{s['dirt_total']} | "
      f"{s['coverage']:.3f} | {s['path_length_m']:.0f} | {r['outcome']} |")
PY
  done
done
