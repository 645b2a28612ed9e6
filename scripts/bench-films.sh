#!/usr/bin/env bash
# Benchmark (not a test): five filters in one pass against the sum of five
# single runs, on the 1080p binary dump (8 spp, tile order) and on a
# 400K-sample JSON dump; interleaved rounds, medians. Writes bench/films.md.
#   scripts/bench-films.sh   (BENCH_DIR=/tmp/pbrtfilm-bench, REPS=3, SHARED=../shared)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
SHARED=${SHARED:-$ROOT/../shared}
B=${BENCH_DIR:-/tmp/pbrtfilm-bench}
REPS=${REPS:-3}
mkdir -p "$B"
scripts/build.sh >/dev/null
PF=$ROOT/build/pbrtfilm
[ -x "$B/mkdump" ] || g++ -O2 -std=c++17 "$SHARED/bench/mkdump.cpp" -o "$B/mkdump"
[ -f "$B/hd.bin" ] || "$B/mkdump" "$B/hd.bin" 1920 1080 8 tile
[ -f "$B/k400.bin" ] || "$B/mkdump" "$B/k400.bin" 224 224 8 tile   # 401K samples
[ -f "$B/k400.json" ] || python3 scripts/dump2json.py "$B/k400.bin" "$B/k400.json"
FILTERS=(box gaussian mitchell sinc triangle)
wall() { local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null 2>&1; t1=$(date +%s.%N); echo "$t1 - $t0" | bc -l; }
median() { sort -n | awk '{v[NR]=$1} END {printf "%.3f", v[int((NR+1)/2)]}'; }
row() {  # row NAME DUMP
  local name=$1 dump=$2 one sum s
  : >"$B/one.t"; : >"$B/sum.t"
  for _ in $(seq "$REPS"); do
    wall "$PF" reconstruct "$dump" -o "$B/films-{filter}.exr" --filter "$(IFS=,; echo "${FILTERS[*]}")" --threads 2 -q >>"$B/one.t"
    s=0
    for f in "${FILTERS[@]}"; do s=$(echo "$s + $(wall "$PF" reconstruct "$dump" -o "$B/single-$f.exr" --filter "$f" --threads 2 -q)" | bc -l); done
    echo "$s" >>"$B/sum.t"
  done
  one=$(median <"$B/one.t"); sum=$(median <"$B/sum.t")
  for f in "${FILTERS[@]}"; do cmp -s "$B/films-$f.exr" "$B/single-$f.exr" || { echo "film $f differs from its single run" >&2; exit 1; }; done
  printf "| %s | %s | %s | %.2fx |\n" "$name" "$one" "$sum" "$(echo "$one / $sum" | bc -l)"
}
{
  echo "# Five filters in one pass (scripts/bench-films.sh)"
  echo
  echo "box, gaussian, mitchell, sinc, triangle at their default radii, 2 threads, EXR out; median of $REPS interleaved rounds,"
  echo "$(nproc) cores, $(date -u +%Y-%m-%d). Each film of the one-pass run is byte-identical to its single run (checked)."
  echo
  echo "| dump | one pass (s) | five single runs (s) | ratio |"
  echo "|---|--:|--:|--:|"
  row "1080p binary, 8 spp (16.6M samples, tile order)" "$B/hd.bin"
  row "400K samples, JSON" "$B/k400.json"
} | tee bench/films.md
# The sparse case: 100000 samples in a 256 x 256 corner of an 8192 x 8192 film
[ -f "$B/sparse.bin" ] || /usr/bin/python3 - "$B/sparse.bin" <<'PY'
import struct, sys, random
random.seed(1)
h = b"PBRTSMP\0" + struct.pack("<IIii4fII", 1, 48, 8192, 8192, 0, 1, 0, 1, 0, 0)
recs = b"".join(struct.pack("<6f", random.random() * 256, random.random() * 256, random.random(), random.random(), random.random(), 1) for _ in range(100000))
open(sys.argv[1], "wb").write(h + struct.pack("<II", 1, 100000) + recs)
PY
{
  echo
  echo "## Sparse: 100000 samples in a 256 x 256 corner of an 8192 x 8192 film (gaussian, EXR out, 805 MB file)"
  echo
  echo "| | wall (s) | peak RSS (MiB) |"
  echo "|---|--:|--:|"
  : >"$B/sp.t"
  # the previous output removed (and written back) first: replacing an 805 MB
  # file makes the rename free its blocks (~0.5 s on ext4), which is not
  # the reconstruction's time
  for _ in $(seq "$REPS"); do
    rm -f "$B/sparse.exr"; sync
    /usr/bin/time -f "%e %M" -a -o "$B/sp.t" "$PF" reconstruct "$B/sparse.bin" -o "$B/sparse.exr" --filter gaussian -q
  done
  sort -n "$B/sp.t" | awk -v n="$REPS" '{w[NR]=$1; m[NR]=$2} END {printf "| pbrtfilm | %s | %.0f |\n", w[int((n+1)/2)], m[NR]/1024}'
} | tee -a bench/films.md
