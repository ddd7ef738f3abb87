#!/usr/bin/env bash
# The SDK end to end, as a plugin author meets it: install effort into a fresh prefix, copy the
# plugin template out of the checkout, build it there against the installed package and run its
# tests, list its plugins through the installed binary and run the conformance kit on them from
# the command line, train a few steps with its conditioning
# named in YAML, sample and serve that run; then the loader's refusals, each with its message:
# a missing file, a file that is no library, a library that is no plugin library, one built
# against another LibTorch, one with no plugins, and one registering a name already taken.
# Usage: plugin_template_test.sh BUILD_DIR SOURCE_DIR SAMPLES_DIR
set -euo pipefail
BUILD=$1 SRC=$2 SAMPLES=$3
WORK=$(mktemp -d /tmp/effort_sdk_XXXXXX)
trap 'kill ${SERVER:-} 2>/dev/null || true; rm -rf "$WORK"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
expect_refusal() {  # CODE... -- what must be in the message; then the command
  local want=$1; shift
  local out rc=0
  out=$("$@" 2>&1) || rc=$?
  [ "$rc" -ne 0 ] || fail "accepted: $* (wanted an error with '$want')"
  [ "$rc" -lt 128 ] || fail "crashed ($rc): $*"
  grep -qF -- "$want" <<<"$out" || fail "the error of '$*' does not say '$want': $out"
  echo "refused as expected (exit $rc): $want"
}

echo "== install into $WORK/prefix"
cmake --install "$BUILD" --prefix "$WORK/prefix" >/dev/null
EFFORT=$WORK/prefix/bin/effort
[ -f "$WORK/prefix/lib/cmake/effort/effortConfig.cmake" ] || fail "no CMake package installed"
[ -f "$WORK/prefix/include/effort/framework/core/registry.h" ] || fail "no headers installed"

echo "== build the template outside the checkout"
cp -r "$SRC/examples/plugin-template" "$WORK/template"
cmake -S "$WORK/template" -B "$WORK/template/build" -G Ninja -DCMAKE_PREFIX_PATH="$WORK/prefix" \
  -DCMAKE_BUILD_TYPE=Release >"$WORK/configure.log" 2>&1 || { cat "$WORK/configure.log"; fail "the template does not configure"; }
cmake --build "$WORK/template/build" >"$WORK/build.log" 2>&1 || { cat "$WORK/build.log"; fail "the template does not build"; }
ctest --test-dir "$WORK/template/build" --output-on-failure || fail "the template's own tests fail"
LIB=$WORK/template/build/libeffort_template.so

echo "== its plugins, listed by the installed binary"
out=$("$EFFORT" plugins conditioning --plugin "$LIB")
grep -q "gated_global .*\[from $LIB\]" <<<"$out" || fail "effort plugins does not list gated_global from the library: $out"
out=$("$EFFORT" plugins check --plugin "$LIB") || fail "the conformance kit fails the template's plugins: $out"
grep -q "ok *conditioning/gated_global" <<<"$out" && grep -q "ok *denoiser/gated_feed_forward" <<<"$out" ||
  fail "effort plugins check did not check the template's plugins: $out"
EFFORT_PLUGIN_PATH=$WORK/template/build "$EFFORT" plugins denoiser | grep -q "gated_feed_forward" ||
  fail "EFFORT_PLUGIN_PATH (a folder) did not load the library"

echo "== train, sample and serve with the template's plugins named in YAML"
"$EFFORT" data prepare --source "$SAMPLES" --out "$WORK/data" >/dev/null
(cd "$WORK/template" && "$EFFORT" train experiment.yaml data.root="$WORK/data" train.vae.steps=20 \
  train.vae.checkpoint_every=20 train.vae.val_every=20 train.denoiser.steps=20 train.denoiser.checkpoint_every=20 \
  train.denoiser.val_every=20 --run-dir "$WORK/run" --threads 2 >"$WORK/train.log" 2>&1) ||
  { tail -20 "$WORK/train.log"; fail "training with the template's plugins failed"; }
grep -q "libeffort_template.so" "$WORK/run/plugins.yaml" || fail "the run does not record its plugin library"
"$EFFORT" sample --run "$WORK/run" --prompt "a person walks" --frames 40 --steps 4 --out "$WORK/walk.npy" >/dev/null 2>&1 ||
  fail "sampling the template's run failed"
[ -s "$WORK/walk.npy" ] || fail "no motion written"
"$EFFORT" serve --run "$WORK/run" --address none --http 127.0.0.1:0 >"$WORK/serve.out" 2>&1 &
SERVER=$!
for _ in $(seq 600); do grep -q "http on port" "$WORK/serve.out" && grep -q "^\[effort info\] serving" "$WORK/serve.out" && break; sleep 0.1; done
PORT=$(sed -n 's/.*http on port \([0-9]*\).*/\1/p' "$WORK/serve.out" | head -1)
[ -n "$PORT" ] || { cat "$WORK/serve.out"; fail "the server did not start"; }
answer=$(curl -s -X POST -H 'Content-Type: application/json' \
  -d '{"prompt": "a person walks", "frames": 40, "steps": 4}' "http://127.0.0.1:$PORT/api/generate")
grep -q '"frames": *40' <<<"$answer" || fail "the served run did not generate: $answer"
kill -TERM $SERVER; wait $SERVER || true; SERVER=
# A run whose library went missing says which one.
mv "$LIB" "$LIB.away"
expect_refusal "which is missing" "$EFFORT" sample --run "$WORK/run" --prompt "a person walks" --frames 40 --steps 4 --out "$WORK/x.npy"
mv "$LIB.away" "$LIB"

echo "== libraries the loader refuses"
expect_refusal "does not exist" "$EFFORT" plugins --plugin "$WORK/nothing.so"
echo "not a library" >"$WORK/text.so"
expect_refusal "cannot load plugin library" "$EFFORT" plugins --plugin "$WORK/text.so"
expect_refusal "is not an effort plugin library" "$EFFORT" plugins --plugin "$WORK/prefix/lib/libeffort.so"
CXX_FLAGS="-std=c++17 -shared -fPIC -I$WORK/prefix/include/effort"
TORCH_INCLUDES="-I/usr/include -I/usr/include/torch/csrc/api/include"
c++ $CXX_FLAGS $TORCH_INCLUDES '-DEFFORT_PLUGIN_TORCH_VERSION="0.0.1"' "$WORK/template/library.cpp" -o "$WORK/old_torch.so"
expect_refusal "built against LibTorch 0.0.1" "$EFFORT" plugins --plugin "$WORK/old_torch.so"
c++ $CXX_FLAGS $TORCH_INCLUDES "$WORK/template/library.cpp" -o "$WORK/empty.so"
expect_refusal "registers no plugins" "$EFFORT" plugins --plugin "$WORK/empty.so"
cp "$LIB" "$WORK/copy.so"
expect_refusal "duplicate conditioning plugin 'gated_global'" "$EFFORT" plugins --plugin "$LIB" --plugin "$WORK/copy.so"
echo "the SDK, the template and the loader's refusals: all as expected"
