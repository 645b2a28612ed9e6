#!/usr/bin/env bash
# Configures and builds pbrtfilm into build/ (Release, warnings as errors).
#   scripts/build.sh [extra cmake args...]   (BUILD_DIR, BUILD_TARGETS from the environment)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD_DIR:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DPBRTFILM_WERROR=ON "$@" >/dev/null
# BUILD_TARGETS="a b": only those targets (and what they need)
cmake --build "$BUILD" -j"$(nproc)" ${BUILD_TARGETS:+--target $BUILD_TARGETS}
