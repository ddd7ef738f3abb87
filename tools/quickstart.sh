#!/usr/bin/env bash
# Quick start on a fresh Debian 12 machine: install packages, build, prepare the real Bandai Namco
# mocap into the HumanML3D layout (data/bandai), train the tiny quickstart model (a few minutes on
# 2 cores), then ask "a person waves both hands" for the left arm at 0.7x and at 1.3x its typical
# effort with the differentiable effort term: the left arm's measured effort follows the request
# and every other region is held where the same request without the arm's target puts it.
set -euo pipefail
cd "$(dirname "$0")/.."
phase_start=$SECONDS
phase() {  # how long the phase before took, as each one ends
  echo "[quickstart] $1: $((SECONDS - phase_start)) s"
  phase_start=$SECONDS
}
# Only what the quick start runs: the effort program and its studio (tools/test.sh builds the rest).
bash tools/setup.sh --only-effort
phase "install and build"
SHARED="${EFFORT_SHARED:-$(cd .. && pwd)/shared}"
if [ ! -f data/bandai/baseline_effort.yaml ] || [ -f data/bandai/PREPARING ]; then
  ./build/effort data prepare --source "$SHARED/data/bandai-namco" --out data/bandai
fi
phase "data prepare"
./build/effort train experiments/quickstart.yaml --run-dir runs/quickstart
phase "train"
for scale in 0.7 1.3; do
  echo "== a person waves both hands, 120 frames, left arm at x$scale of its typical effort, the effort term on =="
  ./build/effort sample --run runs/quickstart --prompt "a person waves both hands" --frames 120 --seed 3 --region left_upper="$scale" \
    --effort-term 1 --out "runs/quickstart/wave_left_x$scale.npy" --gif "runs/quickstart/wave_left_x$scale.gif" | tee "runs/quickstart/wave_left_x$scale.txt"
done
# The measured effort at x1.3 over x0.7 per region: the left arm moves (asked x1.86), the rest does not.
echo "== measured at x1.3 over x0.7 (peak, collective) =="
awk 'FNR == 1 { f++ } f == 1 && NF == 7 && $1 != "region" { p[$1] = $4; c[$1] = $7 }
     f == 2 && NF == 7 && $1 != "region" && p[$1] > 0 && c[$1] > 0 { printf "%-12s x%.2f x%.2f\n", $1, $4 / p[$1], $7 / c[$1] }' \
  runs/quickstart/wave_left_x0.7.txt runs/quickstart/wave_left_x1.3.txt
phase "sample"
echo "[quickstart] total: $SECONDS s"
