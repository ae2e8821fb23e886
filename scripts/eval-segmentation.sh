#!/usr/bin/env bash
# Segmentation quality and speed on the ipa-dev maps: every roomtour method and the OpenCV
# baseline, with and without furniture -> docs/benchmarks.md.
# Needs the shared folder beside the clone (../shared) or SHARED=/path/to/shared.
set -euo pipefail
cd "$(dirname "$0")/.."
SHARED="${SHARED:-../shared}"
[ -d "$SHARED/maps/ipa-dev" ] || { echo "no $SHARED/maps/ipa-dev (set SHARED=...)" >&2; exit 2; }
VENV=.venv
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
"$VENV/bin/python" -c "import numpy, PIL, scipy, cv2" 2>/dev/null ||
  "$VENV/bin/pip" install -q numpy pillow scipy opencv-python-headless
cargo build --release -p roomtour-missions
exec "$VENV/bin/python" scripts/eval_segmentation.py --roomtour target/release/roomtour \
  --shared "$SHARED" --out docs/benchmarks.md "$@"
