#!/usr/bin/env bash
# Configures and builds pbrtfilm into build/ (Release, warnings as errors).
#   scripts/build.sh [extra cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD_DIR:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DPBRTFILM_WERROR=ON "$@" >/dev/null
cmake --build "$BUILD" -j"$(nproc)"
