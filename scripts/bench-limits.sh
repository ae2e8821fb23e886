#!/usr/bin/env bash
# Peak memory and wall time of roomtour at and beyond its input limits (README "Limits and
# guarantees"): the default mission, an all-free 4000 x 4000 map (planned; refused by `run`),
# a 10000 x 10000 map (refused by both), and, when /work/shared is there, a mission on the
# largest real building map (office_g, 4.74 million cells; cut after $OFFICE_G_SECONDS s, 600
# by default, since only its peak memory is wanted). Prints a Markdown table and writes it to
# its section of docs/benchmarks.md (between the `limits` markers).
#   scripts/bench-limits.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p roomtour-missions >/dev/null
bin=target/release/roomtour
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pgm() { # FILE W H: a P5 map of free cells
  { printf 'P5\n%d %d\n255\n' "$2" "$3"; head -c $(($2 * $3)) /dev/zero | tr '\0' '\376'; } > "$1"
}
pgm "$tmp/free-4000.pgm" 4000 4000
pgm "$tmp/free-10000.pgm" 10000 10000
{
echo "## Input limits"
echo
echo "\`scripts/bench-limits.sh\` ($(date -u +%F), load $(cut -d' ' -f1 /proc/loadavg) on $(nproc) cores): peak RSS and wall time of the release"
echo "build at and past the map limits (README \"Limits and guarantees\")."
echo
echo "| command | map cells | exit | wall s | peak RSS MB |"
echo "| --- | --- | --- | --- | --- |"
measure() { # LABEL CELLS ARGS...
  local label=$1 cells=$2
  shift 2
  local code=0
  /usr/bin/time -f '%e %M' -o "$tmp/time" "$@" >/dev/null 2>"$tmp/err" || code=$?
  read -r wall kb < <(tail -n 1 "$tmp/time")
  echo "| $label | $cells | $code | $wall | $((kb / 1024)) |"
}
measure "run missions/clean-building.yaml (default building)" 420000 \
  $bin run missions/clean-building.yaml --quiet
measure "plan free-4000.pgm" 16000000 $bin plan "$tmp/free-4000.pgm"
measure "run inspect-rooms --map free-4000.pgm (refused)" 16000000 \
  $bin run missions/inspect-rooms.yaml --quiet --map "$tmp/free-4000.pgm"
measure "plan free-10000.pgm (refused)" 100000000 $bin plan "$tmp/free-10000.pgm"
office=/work/shared/maps/ipa-dev/office_g_furnitures.png
if [ -f "$office" ]; then
  measure "run inspect-rooms --map office_g_furnitures.png (cut after ${OFFICE_G_SECONDS:-600} s)" 4743700 \
    timeout -s INT "${OFFICE_G_SECONDS:-600}" $bin run missions/inspect-rooms.yaml --quiet --map "$office"
fi
} | tee "$tmp/section"
# Replace this script's section of docs/benchmarks.md.
awk -v f="$tmp/section" '
  /<!-- begin limits -->/ { print; while ((getline l < f) > 0) print l; skip = 1; next }
  /<!-- end limits -->/ { skip = 0 }
  !skip' docs/benchmarks.md > "$tmp/bench.md" && cp "$tmp/bench.md" docs/benchmarks.md
