#!/usr/bin/env bash
# The web studio in one command on a fresh Debian 12 machine: install, build (the page included),
# prepare the Bandai Namco mocap and train the quickstart model if they are not there yet, then
# serve it at http://127.0.0.1:8080/ (EFFORT_STUDIO_ADDRESS to change; EFFORT_STUDIO_RUN to serve
# another trained run). Ctrl-C stops the server.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
SHARED="${EFFORT_SHARED:-$(cd .. && pwd)/shared}"
RUN="${EFFORT_STUDIO_RUN:-runs/quickstart}"
ADDRESS="${EFFORT_STUDIO_ADDRESS:-127.0.0.1:8080}"
# A run given by the user is served as it is; the default one is trained (or finished) first.
if [ -z "${EFFORT_STUDIO_RUN:-}" ] && [ ! -f "$RUN/finished.json" ]; then
  [ -f data/bandai/baseline_effort.yaml ] || ./build/effort data prepare --source "$SHARED/data/bandai-namco" --out data/bandai
  ./build/effort train experiments/quickstart.yaml --run-dir "$RUN" --resume auto
fi
[ -f build/web/index.html ] || echo "[studio] warning: the page was not built (node/npm missing?); only the JSON API will answer" >&2
exec ./build/effort serve --run "$RUN" --address none --http "$ADDRESS"
