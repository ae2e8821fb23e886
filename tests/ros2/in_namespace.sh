#!/usr/bin/env bash
# Runs inside the private network namespace made by run.sh: brings up loopback only, starts the
# rclpy peers, runs the ignored Rust peer tests, the ros2_navigate example and the
# `roomtour run --nav ros2` and `roomtour serve --nav ros2` tests (which start their own
# peers), prints a summary.
# Expects DOMAIN, LOGS, TEST_BIN, EXAMPLE_BIN, RUN_BIN, SERVE_BIN and FLEET_BIN in the
# environment. ROOMTOUR_ROS_STAGES (default "peer run serve fleet") picks the stages to run while
# developing; a stage left out counts as failed, so a full run is the only green one.
STAGES=" ${ROOMTOUR_ROS_STAGES:-peer run serve fleet} "
stage() { [[ "$STAGES" == *" $1 "* ]]; }
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
PY="$HERE/.venv/bin/python"

ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo
if ip -o link show | grep -qv ': lo:'; then
  echo "ros2: refusing to run: the namespace has interfaces besides lo" >&2
  ip -o link show >&2
  exit 1
fi

export ROS_DOMAIN_ID="$DOMAIN" ROS_LOG_DIR="$LOGS/ros" ROS_DISTRO=jazzy
# UDP only: Fast DDS's shared-memory transport would go through /dev/shm, outside the namespace.
export FASTDDS_BUILTIN_TRANSPORTS=UDPv4
export PYTHONUNBUFFERED=1

PIDS=()
NAMES=()
# Stops the peers: SIGTERM, then SIGKILL for any still there after 10 s. An rclpy peer can hang
# in its DDS teardown, and an unbounded `wait` on it would hold a CI run until its time limit.
cleanup() {
  local pid i
  for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done
  for _ in $(seq 100); do
    local alive=0
    for pid in "${PIDS[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ "$alive" = 0 ] && break
    sleep 0.1
  done
  for i in "${!PIDS[@]}"; do
    if kill -0 "${PIDS[$i]}" 2>/dev/null; then
      echo "ros2: peer ${NAMES[$i]:-?} still running 10 s after SIGTERM: killed" >&2
      kill -9 "${PIDS[$i]}" 2>/dev/null || true
    fi
  done
  for pid in "${PIDS[@]}"; do wait "$pid" 2>/dev/null || true; done
}
trap cleanup EXIT

# Each test binary gets a hard limit, so a hang is a named failure, not a stuck CI run.
LIMIT_S=${ROOMTOUR_ROS_TEST_LIMIT_S:-600}
limited() { # limited LOG CMD...: runs CMD, output to the terminal and LOG, killed after LIMIT_S
  local log=$1 code; shift
  set +e
  timeout -k 10 "$LIMIT_S" "$@" 2>&1 | tee "$log"
  code=${PIPESTATUS[0]}
  set -e
  if [ "$code" = 124 ] || [ "$code" = 137 ]; then
    echo "ros2: $(basename "$1") did not finish within $LIMIT_S s: killed" | tee -a "$log" >&2
  fi
  return 0
}

peer() { # peer LOGNAME SCRIPT [ARGS...]; sets PEER_PID
  local name=$1; shift
  "$PY" "$HERE/peers/$1" "${@:2}" > "$LOGS/$name.log" 2>&1 &
  PEER_PID=$!
  PIDS+=("$PEER_PID")
  NAMES+=("$name")
}
peer nav2 fake_nav2.py navigate_to_pose
peer nav2_crash fake_nav2.py crash/navigate_to_pose; CRASH_PID=$PEER_PID
peer nav2_stop fake_nav2.py stop/navigate_to_pose; STOP_PID=$PEER_PID
peer tools fake_tools.py tools
peer tools_dying fake_tools.py dying --die-on-goal
peer map map_publisher.py
peer pose pose_publisher.py
peer detections detection_publisher.py
peer tf tf_publisher.py
peer status status_listener.py "$LOGS/status.txt"

for _ in $(seq 300); do
  ready=0
  for n in "${NAMES[@]}"; do grep -q '^READY' "$LOGS/$n.log" 2>/dev/null && ready=$((ready + 1)); done
  [ "$ready" = "${#NAMES[@]}" ] && break
  for i in "${!PIDS[@]}"; do
    if ! kill -0 "${PIDS[$i]}" 2>/dev/null; then
      echo "ros2: peer ${NAMES[$i]} died on start:" >&2; cat "$LOGS/${NAMES[$i]}.log" >&2; exit 1
    fi
  done
  sleep 0.1
done
[ "$ready" = "${#NAMES[@]}" ] || { echo "ros2: peers not ready after 30 s (logs in $LOGS)" >&2; exit 1; }
echo "ros2: ${#NAMES[@]} rclpy peers up on domain $DOMAIN (loopback-only namespace)"

# One test at a time: when many RustDDS participants join at once, a Fast DDS peer now and
# then never matches one of them (seen with ros2-client 0.12.1 / RustDDS 0.15.1 against
# Fast DDS 2.14); joined one by one they always matched.
tests_ok=0
example_ok=0
feedbacks=0
if stage peer; then
ROOMTOUR_ROS_DOMAIN="$DOMAIN" ROOMTOUR_CRASH_PID="$CRASH_PID" ROOMTOUR_STOP_PID="$STOP_PID" \
ROOMTOUR_NAV2_LOG="$LOGS/nav2.log" ROOMTOUR_TOOLS_LOG="$LOGS/tools.log" ROOMTOUR_STATUS_FILE="$LOGS/status.txt" \
  limited "$LOGS/tests.log" "$TEST_BIN" --ignored --test-threads="${ROOMTOUR_TEST_THREADS:-1}"
grep -q '^test result: ok' "$LOGS/tests.log" && tests_ok=1

timeout -k 10 60 "$EXAMPLE_BIN" 1.0 0.5 0.0 --domain "$DOMAIN" > "$LOGS/example.log" 2>&1 || true
cat "$LOGS/example.log"
feedbacks=$(grep -c '^feedback:' "$LOGS/example.log" || true)
grep -q '^succeeded at (' "$LOGS/example.log" && [ "$feedbacks" -ge 1 ] && example_ok=1
fi

# The binary tests start their own robot and status peers, each test in its own ROS namespace;
# the adapter tests' peers are stopped first, so fewer participants share discovery.
cleanup
PIDS=()
NAMES=()
run_ok=0
if stage run; then
ROOMTOUR_ROS_DOMAIN="$DOMAIN" ROOMTOUR_ROS_PY="$PY" ROOMTOUR_ROS_PEERS="$HERE/peers" \
  limited "$LOGS/run-tests.log" "$RUN_BIN" --ignored --test-threads=1
grep -q '^test result: ok' "$LOGS/run-tests.log" && run_ok=1
fi

serve_ok=0
if stage serve; then
ROOMTOUR_ROS_DOMAIN="$DOMAIN" ROOMTOUR_ROS_PY="$PY" ROOMTOUR_ROS_PEERS="$HERE/peers" \
  limited "$LOGS/serve-tests.log" "$SERVE_BIN" --ignored --test-threads=1
grep -q '^test result: ok' "$LOGS/serve-tests.log" && serve_ok=1
fi

fleet_ok=0
if stage fleet; then
ROOMTOUR_ROS_DOMAIN="$DOMAIN" ROOMTOUR_ROS_PY="$PY" ROOMTOUR_ROS_PEERS="$HERE/peers" \
  limited "$LOGS/fleet-tests.log" "$FLEET_BIN" --ignored --test-threads=1
grep -q '^test result: ok' "$LOGS/fleet-tests.log" && fleet_ok=1
fi

count() { # count N LOG DEFAULT: field N (1 passed, 2 failed) of LOG's test result line
  local v
  v=$(sed -n 's/^test result: .* \([0-9]*\) passed; \([0-9]*\) failed.*/\'"$1"'/p' "$2" | tail -1)
  echo "${v:-$3}"
}
passed=$(( $(count 1 "$LOGS/tests.log" 0) + $(count 1 "$LOGS/run-tests.log" 0) + $(count 1 "$LOGS/serve-tests.log" 0) + $(count 1 "$LOGS/fleet-tests.log" 0) + example_ok ))
failed=$(( $(count 2 "$LOGS/tests.log" 1) + $(count 2 "$LOGS/run-tests.log" 1) + $(count 2 "$LOGS/serve-tests.log" 1) + $(count 2 "$LOGS/fleet-tests.log" 1) + 1 - example_ok ))
ok() { [ "$1" = 1 ] && echo ok || echo FAILED; }
echo "ros2: Rust peer tests $(ok $tests_ok), ros2_navigate example $([ $example_ok = 1 ] && echo "ok ($feedbacks feedback)" || echo FAILED), roomtour run --nav ros2 tests $(ok $run_ok), roomtour serve tests $(ok $serve_ok), roomtour fleet tests $(ok $fleet_ok)"
echo "ros2: $passed passed, $failed failed"
[ $tests_ok = 1 ] && [ $example_ok = 1 ] && [ $run_ok = 1 ] && [ $serve_ok = 1 ] && [ $fleet_ok = 1 ]
