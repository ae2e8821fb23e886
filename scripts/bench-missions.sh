#!/usr/bin/env bash
# The whole cleaning mission (missions/clean-building.yaml) in the simulator at --speed max:
# wall time, CPU time, peak memory, simulated time and the simulated-to-wall ratio, on the
# built-in default building and on a generated 30-office building (make_office_building).
# Usage: scripts/bench-missions.sh [RUNS]   (RUNS per building, default 3; the median is shown)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
cargo build --release -q -p roomtour-missions
cargo build --release -q -p roomtour-behaviors --example make_office_building
work=$(mktemp -d /tmp/roomtour-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT
./target/release/examples/make_office_building "$work" >/dev/null

bench() { # NAME ARGS... : one table row (median of $runs runs by wall time)
  local name=$1
  shift
  local rows=()
  for i in $(seq "$runs"); do
    /usr/bin/time -f "%e %U %S %M" -o "$work/time" ./target/release/roomtour run \
      missions/clean-building.yaml --quiet --report "$work/report.json" "$@" >/dev/null || true
    read -r wall user sys rss_kb < "$work/time"
    rows+=("$(python3 - "$work/report.json" "$wall" "$user" "$sys" "$rss_kb" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
wall, user, sys_, rss = float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
s = r["sim"]
inspected = sum(x["status"] == "inspected" for x in r["rooms"])
print(f"{wall:.2f} {user + sys_:.2f} {rss / 1024:.0f} {s['sim_time_s']:.0f} {s['sim_time_s'] / wall:.0f} "
      f"{inspected}/{len(r['rooms'])} {s['dirt_found']}/{s['dirt_cleaned']}/{s['dirt_total']} {r['outcome']}")
EOF
)")
  done
  local median
  median=$(printf '%s\n' "${rows[@]}" | sort -n | sed -n "$(( (runs + 1) / 2 ))p")
  # shellcheck disable=SC2086
  printf '| %s | %s | %s | %s | %s | %s | %s | %s | %s |\n' "$name" $median
}

echo "load average: $(cut -d' ' -f1-3 /proc/loadavg), $runs runs each, median by wall time"
echo
echo "| building | wall s | CPU s | peak RSS MB | sim s | sim/wall | rooms inspected | dirt found/cleaned/total | outcome |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
bench "default (built in)"
bench "30 offices (make_office_building)" --map "$work/office-building.yaml" --world "$work/office-building-world.yaml"
