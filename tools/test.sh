#!/usr/bin/env bash
# The whole test suite: install packages, build (tests included), run every test with CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh --test
ctest --test-dir build --output-on-failure -j2 --timeout 900
