#!/usr/bin/env bash
# End-to-end tests of the viewer in a real headless Chromium (Debian's package), driven through
# the DevTools protocol (playwright-core, no browser download).
#
# 1. Live (drive.mjs): starts the cleaning mission in the simulator with the viewer, checks that
#    the active state changes, that the map shows as many rooms as the mission's segmentation
#    found (the report's rooms), that the unseen floor of the room being inspected shows and
#    shrinks, that preempt without the token is refused, that "Cancel state" with it routes the
#    mission through the cancelled state's `preempted` transition (the mission,
#    tests/data/missions/viewer-cancel.yaml, then inspects the rooms again) and that
#    "Stop (preempt)" stops it, and saves a screenshot to docs/viewer.png.
# 2. Replay (replay.mjs): records a whole mission with --trace, serves it with `roomtour view
#    TRACE` alone (no --mission, no --map), moves the time slider (set, clicked, keys, Play) and
#    checks that the active state, the progress and the rooms and dirt on the map are what the
#    trace says at that time (expect.py reads the trace on its own), and saves
#    docs/viewer-replay.png.
#
# Installs what it needs itself (CI runs as root on a fresh machine): chromium from apt unless
# /usr/bin/chromium exists, playwright-core from npm unless it is installed already.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
HERE=$ROOT/tests/viewer
SPEED=${VIEWER_TEST_SPEED:-25}
PORT=${VIEWER_TEST_PORT:-18765}
TOKEN=viewer-test-$RANDOM$RANDOM

if [ ! -x /usr/bin/chromium ]; then
  echo "viewer test: installing chromium (apt)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq chromium >/dev/null
fi
if [ ! -f "$HERE/node_modules/playwright-core/package.json" ]; then
  echo "viewer test: installing playwright-core (npm)"
  (cd "$HERE" && npm ci --no-audit --no-fund --loglevel=error)
fi

cargo build -q -p roomtour-missions --bin roomtour
BIN=$ROOT/target/debug/roomtour

WORK=$(mktemp -d)
RUN_PID=
VIEW_PID=
cleanup() {
  for pid in $RUN_PID $VIEW_PID; do
    if kill -0 "$pid" 2>/dev/null; then kill "$pid" 2>/dev/null || true; fi
  done
  rm -rf "$WORK"
}
trap cleanup EXIT

# A whole mission as fast as the simulator goes, recorded for the replay test.
"$BIN" run missions/clean-building.yaml --quiet --trace "$WORK/full.jsonl" >"$WORK/full.out"
grep -q "mission outcome: succeeded" "$WORK/full.out" || { cat "$WORK/full.out"; echo "viewer test: FAIL: the recorded mission did not succeed"; exit 1; }

"$BIN" run tests/data/missions/viewer-cancel.yaml --speed "$SPEED" \
  --viewer "127.0.0.1:$PORT" --viewer-token "$TOKEN" \
  --report "$WORK/report.json" --trace "$WORK/trace.jsonl" >"$WORK/run.out" 2>"$WORK/run.err" &
RUN_PID=$!

# The server is up when /api/info answers.
for _ in $(seq 100); do
  if curl -fs "http://127.0.0.1:$PORT/api/info" >/dev/null 2>&1; then break; fi
  if ! kill -0 "$RUN_PID" 2>/dev/null; then cat "$WORK/run.err"; echo "viewer test: FAIL: run exited early"; exit 1; fi
  sleep 0.1
done

mkdir -p docs
status=0
VIEWER_URL="http://127.0.0.1:$PORT/" VIEWER_TOKEN="$TOKEN" SHOT="$ROOT/docs/viewer.png" \
  RESULT="$WORK/result.json" BUDGET_S=120 node "$HERE/drive.mjs" || status=$?
if [ $status -ne 0 ]; then
  echo "--- run stderr"; tail -20 "$WORK/run.err"
  echo "viewer test: 0 passed, 2 failed"
  exit 1
fi

# The preempted mission ends by itself, with exit status 1 (not succeeded).
for _ in $(seq 150); do kill -0 "$RUN_PID" 2>/dev/null || break; sleep 0.1; done
if kill -0 "$RUN_PID" 2>/dev/null; then echo "viewer test: FAIL: mission still running after preempt"; exit 1; fi
set +e; wait "$RUN_PID"; code=$?; set -e
RUN_PID=
grep -q "mission outcome: preempted" "$WORK/run.out" || { cat "$WORK/run.out"; echo "viewer test: FAIL: outcome is not preempted"; exit 1; }
[ "$code" = 1 ] || { echo "viewer test: FAIL: exit status $code, expected 1"; exit 1; }
grep -q "control token" "$WORK/run.err" "$WORK/run.out" || { echo "viewer test: FAIL: token not printed at start"; exit 1; }

# As many rooms on the page as the mission's segmentation found (the report lists them all).
python3 - "$WORK/report.json" "$WORK/result.json" <<'EOF'
import json, sys
report = json.load(open(sys.argv[1]))
result = json.load(open(sys.argv[2]))
ids = sorted(r["id"] for r in report["rooms"])
assert ids == result["room_ids"], f"page rooms {result['room_ids']} != report rooms {ids}"
print(f"viewer test: ok   page rooms = report rooms ({len(ids)})")
EOF

# The recorded trace replays with the same rooms; without its header (as traces of older
# builds are) it needs --mission and --map, and draws the same graph and walls with them.
tail -n +2 "$WORK/trace.jsonl" >"$WORK/old.jsonl"
for trace in trace old; do
  if [ $trace = old ]; then extra="--mission tests/data/missions/viewer-cancel.yaml --map missions/maps/default-building.yaml"; else extra=; fi
  # shellcheck disable=SC2086
  "$BIN" view "$WORK/$trace.jsonl" --viewer "127.0.0.1:$((PORT + 1))" $extra >"$WORK/view.out" 2>&1 &
  VIEW_PID=$!
  for _ in $(seq 100); do curl -fs "http://127.0.0.1:$((PORT + 1))/api/info" >/dev/null 2>&1 && break; sleep 0.1; done
  curl -fs "http://127.0.0.1:$((PORT + 1))/api/status" >"$WORK/replay.json"
  curl -fs "http://127.0.0.1:$((PORT + 1))/api/info" >"$WORK/info.json"
  curl -fs "http://127.0.0.1:$((PORT + 1))/api/map" >"$WORK/map.json"
  kill "$VIEW_PID"; wait "$VIEW_PID" 2>/dev/null || true
  VIEW_PID=
  python3 - "$trace" "$WORK" <<'EOF'
import json, sys
trace, work = sys.argv[1], sys.argv[2]
replay = json.load(open(f"{work}/replay.json"))
result = json.load(open(f"{work}/result.json"))
info = json.load(open(f"{work}/info.json"))
grid = json.load(open(f"{work}/map.json"))["grid"]
ids = sorted(r["id"] for r in replay["status"]["rooms"])
assert ids == result["room_ids"], f"replayed rooms {ids} != live rooms {result['room_ids']}"
assert replay["status"]["outcome"] == "preempted", replay["status"]["outcome"]
assert info["structure"]["name"] == "INSPECT_OR_GO_ON", info["structure"]
assert grid and grid["width"] > 100, "no map grid"
what = "the trace alone" if trace == "trace" else "a trace without header, with --mission and --map"
print(f"viewer test: ok   replay of {what}: {replay['count']} events, {len(ids)} rooms, outcome preempted, graph and walls")
EOF
done

# Broken traces are refused with the line that is wrong (and nothing is served).
head -c 30000 "$WORK/full.jsonl" >"$WORK/cut.jsonl"
sed '100s/.*/{"seq": 99, "event": "enter", oops/' "$WORK/full.jsonl" >"$WORK/bad.jsonl"
for case in "cut.jsonl:1: the file ends inside this line" "bad.jsonl:100: not JSON"; do
  file=${case%%:*}
  set +e; "$BIN" view "$WORK/$file" --viewer "127.0.0.1:$((PORT + 3))" >"$WORK/broken.out" 2>&1; code=$?; set -e
  grep -qF "$case" "$WORK/broken.out" && [ "$code" = 2 ] \
    || { cat "$WORK/broken.out"; echo "viewer test: FAIL: $file: expected exit 2 and \"$case\""; exit 1; }
  echo "viewer test: ok   broken trace refused: $(head -1 "$WORK/broken.out" | cut -c1-110)"
done

# The whole recorded mission, replayed from the trace alone, the slider moved in Chromium.
python3 "$HERE/expect.py" "$WORK/full.jsonl" "$WORK/expect.json"
"$BIN" view "$WORK/full.jsonl" --viewer "127.0.0.1:$((PORT + 2))" >"$WORK/view2.out" 2>&1 &
VIEW_PID=$!
for _ in $(seq 100); do curl -fs "http://127.0.0.1:$((PORT + 2))/api/info" >/dev/null 2>&1 && break; sleep 0.1; done
status=0
VIEWER_URL="http://127.0.0.1:$((PORT + 2))/" EXPECT="$WORK/expect.json" SHOT="$ROOT/docs/viewer-replay.png" \
  node "$HERE/replay.mjs" || status=$?
kill "$VIEW_PID"; wait "$VIEW_PID" 2>/dev/null || true
if grep -q "note:" "$WORK/view2.out"; then cat "$WORK/view2.out"; echo "viewer test: FAIL: the trace is not self-contained"; status=1; fi
if [ $status -ne 0 ]; then echo "viewer test: 1 passed, 1 failed"; exit 1; fi
echo "viewer test: 2 passed, 0 failed"
