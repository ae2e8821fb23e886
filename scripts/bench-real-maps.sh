#!/usr/bin/env bash
# The missions on the 20 ipa-dev building maps (coverage planner and `planner: grid`, 3 seeds)
# -> its section of docs/benchmarks.md. Needs the shared folder beside the clone (../shared) or
# SHARED=/path/to/shared. Extra arguments go to scripts/bench_real_maps.py (e.g. --maps office,
# --seeds 1, --missions inspect-rooms, --jobs 2).
set -euo pipefail
cd "$(dirname "$0")/.."
SHARED="${SHARED:-../shared}"
[ -d "$SHARED/maps/ipa-dev" ] || { echo "no $SHARED/maps/ipa-dev (set SHARED=...)" >&2; exit 2; }
cargo build --release -q -p roomtour-missions
exec python3 scripts/bench_real_maps.py --roomtour target/release/roomtour --shared "$SHARED" \
  --out docs/benchmarks.md "$@"
