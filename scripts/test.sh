#!/usr/bin/env bash
# Every test of roomtour, as CI runs it. Installs what the tests need itself.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --all --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test --workspace
tests/viewer/run.sh
# ROS 2 adapter against real rclpy peers, inside a loopback-only network namespace.
tests/ros2/run.sh
