#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for
# SECONDS (default 60) from the seed corpus in tests/fuzz/corpus; new inputs
# go to build-fuzz/corpus-*, crashes to build-fuzz/findings-* (exit 1 if any).
#   scripts/fuzz.sh [SECONDS] [binary|json|merge|all]   (SECONDS 0: build only)
# FUZZ_BUILD_DIR=build-asan: the targets of scripts/sanitize.sh's ASan build
# (configured there with -DPBRTFILM_FUZZ=ON), with their corpora and findings
# in that folder; .ci/run does so. The default build-fuzz is a build of its own.
# The targets run two at a time (each is one process on one core).
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-60}; WHICH=${2:-all}
BF=${FUZZ_BUILD_DIR:-build-fuzz}
if [ "$BF" = build-fuzz ]; then
  CXX=clang++ CC=clang cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG" -DPBRTFILM_FUZZ=ON -DBUILD_TESTING=OFF >/dev/null
fi
cmake --build "$BF" -j"$(nproc)" --target fuzz_binary fuzz_json fuzz_merge >/dev/null
[ "$SECONDS_EACH" != 0 ] || exit 0
run_one() {  # run_one KIND: one target for SECONDS_EACH, its log in $BF/fuzz-KIND.log
  local kind=$1
  mkdir -p "$BF/corpus-$kind" "$BF/findings-$kind" "tests/fuzz/corpus/$kind"
  # allocations OpenEXR keeps or loses itself (e.g. an attribute copy when it
  # refuses a header) are not findings; the same suppressions as the test suite
  LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp "$BF/fuzz_$kind" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=4096 -max_len=65536 \
    -artifact_prefix="$BF/findings-$kind/" -print_final_stats=1 \
    "$BF/corpus-$kind" "tests/fuzz/corpus/$kind" 2>&1 | tail -n 25 > "$BF/fuzz-$kind.log" || true
}
KINDS=()
for kind in binary json merge; do
  [ "$WHICH" = all ] || [ "$WHICH" = both ] || [ "$WHICH" = "$kind" ] || continue
  KINDS+=("$kind")
done
running=0
for kind in "${KINDS[@]}"; do
  if [ "$running" -ge "$(nproc)" ]; then wait -n || true; running=$((running - 1)); fi
  run_one "$kind" &
  running=$((running + 1))
done
wait
for kind in "${KINDS[@]}"; do
  grep -E 'stat::number_of_executed_units|Done|ERROR|crash|SUMMARY' "$BF/fuzz-$kind.log" || true
  n=$(ls "$BF/findings-$kind" | wc -l)
  echo "$kind: $n findings"
  found=$((${found:-0} + n))
done
[ "${found:-0}" -eq 0 ] || { echo "fuzz: findings in $BF/findings-*"; exit 1; }
