#!/usr/bin/env bash
# The timing-sensitive tests (cancellation, deadlines, back-pressure, draining, upload bombs)
# run N times (20 by default) while stress-ng keeps every core busy, as a loaded shared CI machine
# would. Prints the pass count per test and exits non-zero unless every run passed.
# Usage: tools/stress_tests.sh [N]   (after a build with tests; stress-ng from tools/setup.sh --test)
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS="${1:-20}"
TESTS=(
  HttpApi.BackPressureIs429AndADrainingServerIs503
  HttpApi.HeaderBombUploadsAreRefusedAtOnceWithoutTheMemoryTheyClaim
  HttpApi.AStoppedRequestStopsAddingSamplerSteps
  HttpApi.AGenerationPastItsDeadlineIs504
  HttpApi.ASlowClientIsCutAtTheReadDeadlineAndHoldsNoWorker
  RequestMemory.ARequestOverTheLimitIsRefusedAndABatchStopsAtIt
  Serve.CancellationDeadlinesAndBackPressure
  Serve.AStoppedRequestLeavesItsBatchAtOnceAndTheOthersAreUnchanged
  Serve.HealthIsNotServingWhileDraining
)
command -v stress-ng >/dev/null || { echo "tools/stress_tests.sh: stress-ng is missing (tools/setup.sh --test installs it)" >&2; exit 2; }
[ -x build/tests/effort_grpc_tests ] || { echo "tools/stress_tests.sh: build the tests first (tools/setup.sh --test)" >&2; exit 2; }
stress-ng --cpu "$(nproc)" --quiet &
STRESS=$!
trap 'kill $STRESS 2>/dev/null || true' EXIT
failed=0
for t in "${TESTS[@]}"; do
  pass=0
  for ((i = 1; i <= RUNS; i++)); do
    if build/tests/effort_grpc_tests --gtest_filter="$t" > "build/Testing/stress-$t.log" 2>&1; then
      pass=$((pass + 1))
    else
      cp "build/Testing/stress-$t.log" "build/Testing/stress-$t-failed-$i.log"
    fi
  done
  echo "$t: $pass of $RUNS passed under stress-ng --cpu $(nproc)"
  [ "$pass" = "$RUNS" ] || failed=1
done
exit $failed
