#!/usr/bin/env bash
# The whole test suite: install packages, build (tests included), run every test with CTest; then
# the torch-free tests (parser fuzz included) again under AddressSanitizer and UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh --test
ctest --test-dir build --output-on-failure -j2 --timeout 900
# -O0: the sanitized build is for finding faults, and compiles in a few minutes on 2 cores.
cmake -S . -B build-sanitize -G Ninja -DEFFORT_SANITIZE=ON -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_FLAGS_SANITIZE=-O0 > /dev/null
cmake --build build-sanitize -j2 --target effort_sanitize_tests
build-sanitize/tests/effort_sanitize_tests --gtest_brief=1
