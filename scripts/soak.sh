#!/usr/bin/env bash
# The long soak run: N (default 50) short cleaning missions with random faults, killed with
# SIGKILL at random times and resumed, checking the journal invariants after every kill
# (tests/e2e/soak.rs). SOAK_SEED picks the faults (default 12).
#   scripts/soak.sh 200
set -euo pipefail
cd "$(dirname "$0")/.."
SOAK_RUNS="${1:-50}" SOAK_SEED="${SOAK_SEED:-12}" \
  cargo test -p roomtour-missions --test e2e soak -- --nocapture
