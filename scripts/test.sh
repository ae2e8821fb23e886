#!/usr/bin/env bash
# Every test of roomtour, as CI runs it. Installs what the tests need itself.
set -euo pipefail
cd "$(dirname "$0")/.."

# stage NAME LIMIT_S CMD...: runs one stage with a hard time limit and prints how long it took,
# so a hang fails with the stage's name long before CI's own limit.
stage() {
  local name=$1 limit=$2 start code=0 pid; shift 2
  start=$(date +%s)
  # timeout puts the stage in a process group of its own, which a terminal's Ctrl-C does not
  # reach: pass SIGINT and SIGTERM on to it.
  timeout -k 30 "$limit" "$@" &
  pid=$!
  trap 'kill -INT "$pid" 2>/dev/null || true' INT TERM
  while :; do
    code=0
    wait "$pid" || code=$?
    kill -0 "$pid" 2>/dev/null || break
  done
  trap - INT TERM
  if [ "$code" = 124 ] || [ "$code" = 137 ]; then
    echo "test.sh: $name did not finish within $limit s: killed" >&2
  fi
  echo "test.sh: $name $([ "$code" = 0 ] && echo ok || echo "FAILED ($code)") in $(( $(date +%s) - start )) s" >&2
  return "$code"
}

stage fmt 300 cargo fmt --all --check
stage clippy 1800 cargo clippy --workspace --all-targets -- -D warnings
stage "cargo test" 1800 cargo test --workspace
stage viewer 900 tests/viewer/run.sh
# ROS 2 adapter against real rclpy peers, inside a loopback-only network namespace.
stage ros2 1200 tests/ros2/run.sh
