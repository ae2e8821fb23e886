#!/usr/bin/env bash
# Inflated-map benchmark (issue #18): `check_points` for 10 000 points on a 2000 × 2000 map,
# as a library call and as the `roomtour/check_points` service round trip from an rclpy client
# (inside a private loopback-only network namespace, like tests/ros2/run.sh), plus what a
# costmap layer and a `get_inflated_map` copy cost. Writes the `inflated-map` section of
# docs/benchmarks.md and prints it.
# Usage: scripts/bench-inflated-map.sh [RUNS]   (default 50; needs tests/ros2/.venv, made by
#        tests/ros2/setup_venv.sh, for the round trip)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-50}
export PATH="$PATH:/usr/sbin:/sbin"
nice -n 10 cargo build --release -q -j 2 -p roomtour-missions --example bench_inflated_map
bin=target/release/examples/bench_inflated_map
work=$(mktemp -d /tmp/roomtour-inflated.XXXXXX)
trap 'rm -rf "$work"' EXIT
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
"$bin" "$runs" > "$work/lib.md"
# The round trip: the same map served over ROS 2 on a fresh domain, measured from rclpy.
if [ "$(id -u)" = 0 ]; then UNSHARE=(unshare -n); else UNSHARE=(unshare -r -n); fi
"${UNSHARE[@]}" env BIN="$bin" RUNS="$runs" WORK="$work" DOMAIN=$(( 10 + RANDOM % 200 )) bash -c '
  set -euo pipefail
  ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo
  if ip -o link show | grep -qv ": lo:"; then echo "not loopback-only" >&2; exit 1; fi
  export ROS_DOMAIN_ID=$DOMAIN FASTDDS_BUILTIN_TRANSPORTS=UDPv4 ROS_LOG_DIR=$WORK/ros
  # The server serves until its stdin (a fifo this shell holds open on fd 3) closes.
  mkfifo "$WORK/stdin"
  "$BIN" 1 --serve "$DOMAIN" < "$WORK/stdin" > "$WORK/serve.log" 2>&1 &
  server=$!
  exec 3> "$WORK/stdin"
  for _ in $(seq 300); do grep -q "^SERVING" "$WORK/serve.log" && break; sleep 0.1; done
  timeout 120 tests/ros2/.venv/bin/python scripts/bench_check_points_client.py "$RUNS" 10000 \
    > "$WORK/rt.md" || echo "| service round trip | failed: see the log | - | - | - | - |" > "$WORK/rt.md"
  exec 3>&-
  wait "$server" || true
'
load_after=$(cut -d' ' -f1-3 /proc/loadavg)
{
  echo "## Inflated map: check_points and the services (issue #18)"
  echo
  echo "Made by \`scripts/bench-inflated-map.sh $runs\` (do not edit by hand): release build of"
  echo "\`bench_inflated_map\`, a 2000 × 2000 map at 0.05 m (10 × 10 rooms), 10 000 random points"
  echo "per call. The budget is 20 ms per 10 000-point call; the last column divides the slowest"
  echo "call by it (below 1 = within budget). The round trip goes from an rclpy client (Jazzy,"
  echo "Fast DDS) to roomtour's service over loopback in a private network namespace and includes"
  echo "rclpy building and reading the 10 000-point messages in Python."
  echo "Machine: 2 cores shared with other builds, load average $load_before at the start and"
  echo "$load_after at the end."
  echo
  sed -n '/^|/p' "$work/lib.md"
  cat "$work/rt.md"
  echo
  grep '^Map ' "$work/lib.md" || true
} > "$work/section.md"
python3 -c 'import sys; sys.path.insert(0, "scripts")
from pathlib import Path
from docsection import replace_section
replace_section(Path("docs/benchmarks.md"), "inflated-map", open(sys.argv[1]).read())' "$work/section.md"
cat "$work/section.md"
