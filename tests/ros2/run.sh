#!/usr/bin/env bash
# The ROS 2 peer tests, in one command: the Rust ROS 2 adapter against real rclpy (ROS 2 Jazzy,
# Fast DDS) peers — a fake Nav2 navigate_to_pose server, fake change_tool / clean servers
# (roomtour_interfaces), map, pose, tf and detection publishers and a status listener.
#   1. builds tests/ros2/.venv from PyPI (rclpy wheels + generated nav2_msgs, tf2_msgs and
#      roomtour_interfaces), or reuses it;
#   2. builds the Rust test binaries (adapter tests; `roomtour run --nav ros2` and `roomtour
#      serve --nav ros2` through the binary) and the ros2_navigate example (needs crates.io);
#   3. runs peers, tests and the example inside a private network namespace with only loopback
#      (in_namespace.sh), so no DDS packet can leave this machine.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
export PATH="$PATH:/usr/sbin:/sbin"
now() { date +%s.%N; }
T0=$(now)

"$HERE/setup_venv.sh"
T1=$(now)

cd "$ROOT"
artifact() { # prints the executable of the cargo JSON artifact named $1
  python3 -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == sys.argv[1]:
        print(m["executable"])' "$1"
}
# --workspace: the same feature set as scripts/test.sh's `cargo test --workspace`, so CI reuses that build.
TEST_BIN=$(cargo test -q --workspace --test ros2_peer --no-run --message-format=json | artifact ros2_peer)
EXAMPLE_BIN=$(cargo build -q --workspace --example ros2_navigate --message-format=json | artifact ros2_navigate)
# `roomtour run --nav ros2` through the binary (the test target builds the binary too).
RUN_BIN=$(cargo test -q --workspace --test ros2_run --no-run --message-format=json | artifact ros2_run)
# `roomtour serve --nav ros2` (RunMission goals from an rclpy client) through the binary.
SERVE_BIN=$(cargo test -q --workspace --test ros2_serve --no-run --message-format=json | artifact ros2_serve)
# `roomtour fleet` with three `roomtour serve` robots (three fake Nav2 robots in /r1 /r2 /r3).
FLEET_BIN=$(cargo test -q --workspace --test ros2_fleet --no-run --message-format=json | artifact ros2_fleet)
[ -x "$TEST_BIN" ] && [ -x "$EXAMPLE_BIN" ] && [ -x "$RUN_BIN" ] && [ -x "$SERVE_BIN" ] && [ -x "$FLEET_BIN" ] || { echo "ros2: build produced no binaries" >&2; exit 1; }
T2=$(now)

# A fresh domain per run on top of the private namespace, so nothing can cross between runs.
DOMAIN=$(( 10 + RANDOM % 200 ))
LOGS=$(mktemp -d /tmp/roomtour-ros2.XXXXXX)
if [ "$(id -u)" = 0 ]; then UNSHARE=(unshare -n); else UNSHARE=(unshare -r -n); fi
status=0
"${UNSHARE[@]}" env DOMAIN="$DOMAIN" LOGS="$LOGS" TEST_BIN="$TEST_BIN" EXAMPLE_BIN="$EXAMPLE_BIN" RUN_BIN="$RUN_BIN" SERVE_BIN="$SERVE_BIN" FLEET_BIN="$FLEET_BIN" \
  bash "$HERE/in_namespace.sh" || status=$?
T3=$(now)

secs() { python3 -c "print(f'{$2 - $1:.0f}')"; }
echo "ros2: times: venv $(secs "$T0" "$T1") s, build $(secs "$T1" "$T2") s, peers+tests $(secs "$T2" "$T3") s, total $(secs "$T0" "$T3") s (logs: $LOGS)"
exit $status
