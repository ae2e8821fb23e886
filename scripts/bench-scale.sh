#!/usr/bin/env bash
# Scale benchmark: the whole cleaning mission (missions/clean-building.yaml, release build,
# --speed max) on office_g and on synthetic office buildings of 1×, 3× and 10× office_g's free
# floor area (make_office_building --area-of), so the growth of wall time and memory with the
# building is visible. Prints a Markdown table: cells, rooms, wall time, simulated time,
# sim/wall, peak RSS, and what the mission achieved.
# Usage: scripts/bench-scale.sh [TIMES...]   (default: 1 3 10; needs /work/shared or
#        ROOMTOUR_MAPS pointing at the ipa dev maps for office_g)
set -euo pipefail
cd "$(dirname "$0")/.."
maps=${ROOMTOUR_MAPS:-/work/shared/maps/ipa-dev}
office_g="$maps/office_g.png"
[[ -f $office_g ]] || { echo "no $office_g (set ROOMTOUR_MAPS)" >&2; exit 2; }
times=("$@")
[[ ${#times[@]} -gt 0 ]] || times=(1 3 10)
cargo build --release -q -p roomtour-missions
cargo build --release -q -p roomtour-behaviors --example make_office_building
work=$(mktemp -d /tmp/roomtour-scale.XXXXXX)
trap 'rm -rf "$work"' EXIT

row() { # NAME ARGS... : one table row
  local name=$1
  shift
  /usr/bin/time -f "%e %U %S %M" -o "$work/time" ./target/release/roomtour run \
    missions/clean-building.yaml --quiet --report "$work/report.json" "$@" >/dev/null || true
  read -r wall user sys rss_kb < "$work/time"
  cpu=$(python3 -c "print(f'{$user + $sys:.2f}')")
  python3 - "$work/report.json" "$name" "$wall" "$rss_kb" "$cells" "$cpu" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
name, wall, rss, cells, cpu = sys.argv[2], float(sys.argv[3]), int(sys.argv[4]), sys.argv[5], float(sys.argv[6])
s = r["sim"]
inspected = sum(x["status"] == "inspected" for x in r["rooms"])
print(f"| {name} | {cells} | {inspected}/{len(r['rooms'])} | {wall:.2f} | {cpu:.2f} | {s['sim_time_s']:.0f} | "
      f"{s['sim_time_s'] / wall:.0f} | {s['sim_time_s'] / max(cpu, 0.01):.0f} | {rss / 1024:.0f} | {s['dirt_cleaned']}/{s['dirt_total']} | "
      f"{s['coverage']:.3f} | {r['outcome']} |")
PY
}

echo "load average: $(cut -d' ' -f1-3 /proc/loadavg); $(nproc) cores"
echo
echo "| building | cells | rooms inspected | wall s | CPU s | sim s | sim/wall | sim/CPU | peak RSS MB | dirt cleaned | coverage | outcome |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
cells=$(python3 -c "import struct,sys; d=open(sys.argv[1],'rb').read(24); w,h=struct.unpack('>II',d[16:24]); print(f'{w}x{h} = {w*h/1e6:.1f} M')" "$office_g")
row "office_g (--dirt 25 --seed 3)" --map "$office_g" --dirt 25 --seed 3
for k in "${times[@]}"; do
  dir="$work/x$k"
  ./target/release/examples/make_office_building "$dir" --area-of "$office_g" --times "$k" > "$work/made"
  png="$dir/office-building.png"
  cells=$(python3 -c "import struct,sys; d=open(sys.argv[1],'rb').read(24); w,h=struct.unpack('>II',d[16:24]); print(f'{w}x{h} = {w*h/1e6:.1f} M')" "$png")
  row "${k}× office_g floor: $(cut -d: -f1 "$work/made")" \
    --map "$dir/office-building.yaml" --world "$dir/office-building-world.yaml"
done
