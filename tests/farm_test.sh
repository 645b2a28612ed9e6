#!/usr/bin/env bash
# scripts/farm.sh through GNU parallel: 4 shards of the example dump, 2 job
# slots, merged; must equal the single run exactly.
set -eu
BIN=$1; SRC=$(cd "$2" && pwd)
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
export PBRTFILM=$BIN
"$BIN" reconstruct "$SRC/data/example.bin" -o "$T/single.exr" --filter gaussian -q
"$SRC/scripts/farm.sh" -o "$T/farm.exr" -n 4 -j 2 "$SRC/data/example.bin" -- --filter gaussian
"$BIN" compare "$T/farm.exr" "$T/single.exr" --fail-max 0
# several dumps, each a shard (two different ones: the same dump twice would
# be refused by merge as records counted twice)
"$BIN" split "$SRC/data/example.bin" -n 2 --chunk-records 30000 -o "$T/half" -q
"$SRC/scripts/farm.sh" -o "$T/farm2.exr" -j 2 "$T/half-0.bin" "$T/half-1.bin" -- --filter gaussian
"$BIN" reconstruct "$T/half-0.bin" "$T/half-1.bin" -o "$T/both.exr" --filter gaussian -q
"$BIN" compare "$T/farm2.exr" "$T/both.exr" --fail-max 1e-6
# the same dump twice is refused
if "$SRC/scripts/farm.sh" -o "$T/farm3.exr" -j 2 "$SRC/data/example.bin" "$SRC/data/example.bin" -- --filter gaussian 2>"$T/err"; then
  echo "FAIL: farm.sh merged the same dump twice"; exit 1
fi
grep -q 'both hold the same' "$T/err" || { echo "FAIL: no duplicate message"; cat "$T/err"; exit 1; }
