#!/usr/bin/env bash
# Quick start on a fresh Debian 12 machine: install packages, build, prepare the real Bandai Namco
# mocap into the HumanML3D layout (data/bandai), train the tiny quickstart model (a few minutes on
# 2 cores) and sample one motion at two effort scales, printing the measured effort of each.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
SHARED="${EFFORT_SHARED:-$(cd .. && pwd)/shared}"
[ -f data/bandai/baseline_effort.yaml ] || ./build/effort data prepare --source "$SHARED/data/bandai-namco" --out data/bandai
./build/effort train experiments/quickstart.yaml --run-dir runs/quickstart
for scale in 0.7 1.3; do
  echo "== a person waves both hands, 120 frames, effort x$scale =="
  ./build/effort sample --run runs/quickstart --prompt "a person waves both hands" --frames 120 --seed 3 --scale "$scale" \
    --out "runs/quickstart/wave_x$scale.npy" --gif "runs/quickstart/wave_x$scale.gif"
done
