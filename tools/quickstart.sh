#!/usr/bin/env bash
# Quick start on a fresh Debian 12 machine: install packages, build, prepare the real Bandai Namco
# mocap into the HumanML3D layout (data/bandai) and print its effort table.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
SHARED="${EFFORT_SHARED:-$(cd .. && pwd)/shared}"
./build/effort data prepare --source "$SHARED/data/bandai-namco" --out data/bandai
./build/effort data info experiments/quickstart.yaml
