#!/usr/bin/env bash
# Wall time, peak memory and simulated-to-wall time ratio of the default cleaning mission.
# Usage: scripts/bench-missions.sh [MAP WORLD]   (default: the built-in default building)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p roomtour-missions
args=(run missions/clean-building.yaml --quiet --report /tmp/roomtour-bench.json)
if [ $# -ge 1 ]; then args+=(--map "$1"); fi
if [ $# -ge 2 ]; then args+=(--world "$2"); fi
/usr/bin/time -f "%e %M" -o /tmp/roomtour-bench.time ./target/release/roomtour "${args[@]}" >/dev/null || true
read -r wall rss_kb < /tmp/roomtour-bench.time
sim=$(python3 -c 'import json;print(json.load(open("/tmp/roomtour-bench.json"))["sim"]["sim_time_s"])')
python3 -c "import json;print(json.dumps({'wall_s': $wall, 'peak_rss_mb': round($rss_kb/1024,1), 'sim_time_s': $sim, 'sim_to_wall': round($sim/$wall)}))"
