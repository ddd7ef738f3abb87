#!/usr/bin/env bash
# The whole test suite: install packages, build (tests included), run every test with CTest; then
# the torch-free tests (parser fuzz included) again under AddressSanitizer and UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh --test
mkdir -p build/Testing
ctest --test-dir build --output-on-failure -j2 --timeout 900 | tee build/Testing/ctest-output.txt
# Under CI nothing may skip: a test whose prerequisite is missing fails on its own, and a skip
# that got through anyway (a gtest GTEST_SKIP, a suite whose set-up failed) fails the run here.
if [ "${CI:-}" = true ] && grep -qE '\*\*\*Skipped|Not Run' build/Testing/ctest-output.txt; then
  echo "tools/test.sh: tests were skipped under CI=true:" >&2
  grep -E '\*\*\*Skipped|Not Run' build/Testing/ctest-output.txt >&2
  exit 1
fi
# -O0: the sanitized build is for finding faults, and compiles in a few minutes on 2 cores.
cmake -S . -B build-sanitize -G Ninja -DEFFORT_SANITIZE=ON -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_FLAGS_SANITIZE=-O0 > /dev/null
cmake --build build-sanitize -j2 --target effort_sanitize_tests
build-sanitize/tests/effort_sanitize_tests --gtest_brief=1
