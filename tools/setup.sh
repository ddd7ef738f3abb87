#!/usr/bin/env bash
# Installs every Debian 12 package the project needs, then configures and builds it.
# Usage: tools/setup.sh [--test] [--no-build] [--only-effort]
#   --only-effort builds the `effort` program and the studio it serves, not the tests and benches.
#   --test also installs what only the test suite uses (Blender, to import the BVH we export;
#   python3-scipy, the reference statistics; Chromium, for the web studio's browser test; Slurm
#   and munge, for the sweep's Slurm launcher; iproute2, for network namespaces; stress-ng, for
#   tools/stress_tests.sh).
# The web studio's packages (three.js, esbuild, playwright-core) come from the npm registry at the
# versions pinned in services/web/package-lock.json; without node and npm the rest still builds.
set -euo pipefail
cd "$(dirname "$0")/.."

WITH_TESTS=0; BUILD=1; TARGETS=()
for a in "$@"; do
  case "$a" in
    --test) WITH_TESTS=1 ;;
    --no-build) BUILD=0 ;;
    --only-effort) TARGETS=(--target effort) ;;
    *) echo "tools/setup.sh: unknown option '$a' (allowed: --test, --no-build, --only-effort)" >&2; exit 2 ;;
  esac
done

PACKAGES=(
  build-essential cmake ninja-build pkg-config ccache git xz-utils procps clang-format
  libtorch-dev libopenblas0-openmp libblas-dev
  libgloo-dev
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libyaml-cpp-dev nlohmann-json3-dev libboost-math-dev
  libgif-dev libpng-dev
  libgtest-dev libgmock-dev
  libstemmer-dev
  libarchive-dev zlib1g-dev libssl-dev
  libcpp-httplib-dev
  python3-torch python3-numpy python3-pil
  python3-grpcio python3-protobuf openssl
  python3-venv python3-pip python3-setuptools python3-wheel
)
# Slurm's daemons and munge: the test suite starts a two-node cluster on this machine; iproute2:
# two network namespaces for training across two network stacks; curl: the SDK test asks its server.
[ "$WITH_TESTS" = 1 ] && PACKAGES+=(blender python3-scipy chromium slurm-wlm munge iproute2 stress-ng curl)
# A machine's own Node.js (with its npm) is used where it has one; Debian's otherwise.
command -v node >/dev/null 2>&1 || PACKAGES+=(nodejs)
command -v npm >/dev/null 2>&1 || PACKAGES+=(npm)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[setup] installing: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The studio's npm packages, exactly as locked. Skipped when node_modules already matches the lock,
# so a second run needs no network; a failure leaves the studio unbuilt, not the project.
WEB=services/web
if command -v npm >/dev/null 2>&1; then
  if [ ! -f "$WEB/node_modules/.package-lock.json" ] || [ "$WEB/package-lock.json" -nt "$WEB/node_modules/.package-lock.json" ]; then
    echo "[setup] npm ci in $WEB"
    if ! (cd "$WEB" && npm ci --prefer-offline --no-audit --no-fund --loglevel=error); then
      # A half-installed node_modules would make CMake try (and fail) to bundle the page.
      rm -rf "$WEB/node_modules"
      echo "[setup] warning: npm ci failed in $WEB; the web studio will not be built" >&2
    fi
  fi
fi

[ "$BUILD" = 1 ] || exit 0

# CI (CI=true) builds with warnings as errors.
WERROR=OFF
[ "${CI:-}" = true ] && WERROR=ON
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=ON -DEFFORT_WERROR="$WERROR"
cmake --build build -j "${EFFORT_JOBS:-2}" "${TARGETS[@]}"
