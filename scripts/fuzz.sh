#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for
# SECONDS (default 60) from the seed corpus in tests/fuzz/corpus; new inputs
# go to build-fuzz/corpus-*, crashes to build-fuzz/findings-* (exit 1 if any).
#   scripts/fuzz.sh [SECONDS] [binary|json|merge|all]   (SECONDS 0: build only)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-60}; WHICH=${2:-all}
CXX=clang++ CC=clang cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG" -DPBRTFILM_FUZZ=ON -DBUILD_TESTING=OFF >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target fuzz_binary fuzz_json fuzz_merge >/dev/null
[ "$SECONDS_EACH" != 0 ] || exit 0
for kind in binary json merge; do
  [ "$WHICH" = all ] || [ "$WHICH" = both ] || [ "$WHICH" = "$kind" ] || continue
  mkdir -p "build-fuzz/corpus-$kind" "build-fuzz/findings-$kind" "tests/fuzz/corpus/$kind"
  # allocations OpenEXR keeps or loses itself (e.g. an attribute copy when it
  # refuses a header) are not findings; the same suppressions as the test suite
  LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp build-fuzz/fuzz_$kind -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=4096 -max_len=65536 \
    -artifact_prefix="build-fuzz/findings-$kind/" -print_final_stats=1 \
    "build-fuzz/corpus-$kind" "tests/fuzz/corpus/$kind" 2>&1 | tail -n 25 > "build-fuzz/fuzz-$kind.log" || true
  grep -E 'stat::number_of_executed_units|Done|ERROR|crash|SUMMARY' "build-fuzz/fuzz-$kind.log" || true
  n=$(ls "build-fuzz/findings-$kind" | wc -l)
  echo "$kind: $n findings"
  found=$((${found:-0} + n))
done
[ "${found:-0}" -eq 0 ] || { echo "fuzz: findings in build-fuzz/findings-*"; exit 1; }
