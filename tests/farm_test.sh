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
# several dumps, each a shard
"$SRC/scripts/farm.sh" -o "$T/farm2.exr" -j 2 "$SRC/data/example.bin" "$SRC/data/example.bin" -- --filter gaussian
"$BIN" reconstruct "$SRC/data/example.bin" "$SRC/data/example.bin" -o "$T/double.exr" --filter gaussian -q
"$BIN" compare "$T/farm2.exr" "$T/double.exr" --fail-max 1e-6
