#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer, and the
# threaded tests under ThreadSanitizer (each in its own build folder), built
# with clang at -O1 with line tables only: a third of the build time of GCC's
# -O2 -g, and clang's -fsanitize=undefined also checks float-to-int casts.
# The ASan build also builds the libFuzzer targets (its core carries
# libFuzzer's coverage as well), so that CI compiles that core once.
# The measurements (label statistics: the error estimate's factor) run in the
# release stage only: their code paths are covered by the other suites.
# (-Werror is off here: the release build in scripts/test.sh keeps it.)
#   scripts/sanitize.sh [asan|tsan|both] [build|test|all]
# `build` only builds (.ci/run builds beside the tests of an earlier stage),
# `test` only runs the tests of a finished build; `all` (the default) both.
set -euo pipefail
cd "$(dirname "$0")/.."
WHICH=${1:-both}; STEP=${2:-all}
scripts/setup.sh
SAN_CMAKE=(-DBUILD_TESTING=ON -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG" -DPBRTFILM_WERROR=OFF)
export CC=clang CXX=clang++
if [ "$WHICH" != tsan ]; then
  # the fuzz targets are built here too (their core needs ASan+UBSan and
  # libFuzzer's coverage): `FUZZ_BUILD_DIR=build-asan scripts/fuzz.sh` runs them
  [ "$STEP" = test ] || BUILD_DIR=build-asan scripts/build.sh "${SAN_CMAKE[@]}" -DPBRTFILM_SANITIZE=address,undefined -DPBRTFILM_FUZZ=ON
  [ "$STEP" = build ] || ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp:use_tls=0:print_suppressions=0 \
    ctest --test-dir build-asan --output-on-failure -j"$(nproc)" -LE statistics
fi
if [ "$WHICH" != asan ]; then
  # only the unit tests run here: only their program is built
  [ "$STEP" = test ] || BUILD_DIR=build-tsan BUILD_TARGETS=pbrtfilm_tests scripts/build.sh "${SAN_CMAKE[@]}" -DPBRTFILM_SANITIZE=thread
  # the tests that run several threads: the tile workers (which also read the next chunk), the JSON parser thread
  [ "$STEP" = build ] || TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1 \
    ctest --test-dir build-tsan --output-on-failure -j"$(nproc)" -R '^unit\.(film|pipeline|invalid|reader|stress)\.'
fi
