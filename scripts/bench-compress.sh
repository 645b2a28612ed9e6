#!/usr/bin/env bash
# Compressed dumps, measured (bench/COMPRESSION.md is this script's output):
# for each input, the raw dump against a zstd stream (zstd -3), a gzip stream
# (gzip -6) and compressed record blocks (pbrtfilm compress, kind 3, zstd
# level 3 on byte planes): size ratio, write and read throughput (MB of raw
# dump per second), and the whole reconstruct run (wall time, peak RSS) on 1
# and 2 threads. Inputs: the five pbrt-v3 reference dumps (tests/data/pbrt-v3),
# data/example.bin, and synthetic 1080p dumps of
# shared/bench/mkdump.cpp at 1 and 4 samples per pixel (memory flat in the
# dump's size).
#   scripts/bench-compress.sh [-n REPEATS] [OUT.md]   (default 3, bench/COMPRESSION.md)
# Needs: build/pbrtfilm, zstd, gzip, g++ (for mkdump), GNU time.
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=3
if [ "${1:-}" = -n ]; then REPS=$2; shift 2; fi
OUT=${1:-bench/COMPRESSION.md}
BIN=$(pwd)/build/pbrtfilm
SHARED=${SHARED:-$(pwd)/../shared}
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
[ -x "$BIN" ] || { echo "build first (scripts/build.sh)"; exit 1; }
command -v zstd >/dev/null || { echo "needs the zstd tool (scripts/setup.sh)"; exit 1; }
g++ -O2 -o "$W/mkdump" "$SHARED/bench/mkdump.cpp"

# median of REPS runs of a command: "seconds peak_kib"
measure() {
  local i t=() m=()
  for ((i = 0; i < REPS; i++)); do
    /usr/bin/time -f '%e %M' -o "$W/time" "$@" >/dev/null 2>"$W/err" || { cat "$W/err" >&2; return 1; }
    read -r s k < "$W/time"; t+=("$s"); m+=("$k")
  done
  printf '%s %s\n' "$(printf '%s\n' "${t[@]}" | sort -g | sed -n "$(((REPS + 1) / 2))p")" \
                   "$(printf '%s\n' "${m[@]}" | sort -g | sed -n "$(((REPS + 1) / 2))p")"
}
mbps() { awk -v b="$1" -v s="$2" 'BEGIN { printf "%.0f", (s > 0 ? b / 1e6 / s : 0) }'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", (b > 0 ? a / b : 0) }'; }

declare -A NAME
inputs=()
for f in tests/data/pbrt-v3/*.bin; do
  c=$(basename "$f" .bin); cp "$f" "$W/$c.bin"; NAME[$c]="pbrt-v3 $c"; inputs+=("$c")
done
cp data/example.bin "$W/example.bin"; NAME[example]="data/example.bin"; inputs+=(example)
# pbrt-v3's case A given 16 times as inputs of one run (178 MB of real records:
# long enough for the run times to mean something)
declare -A REP
cp "$W/A-killeroo-path-gaussian.bin" "$W/Ax16.bin"; NAME[Ax16]="pbrt-v3 A x 16 inputs"; REP[Ax16]=16; inputs+=(Ax16)
"$W/mkdump" "$W/syn1.bin" 1920 1080 1 tile 1; NAME[syn1]="mkdump 1920x1080, 1 spp, tile order"; inputs+=(syn1)
"$W/mkdump" "$W/syn4.bin" 1920 1080 4 tile 1; NAME[syn4]="mkdump 1920x1080, 4 spp, tile order"; inputs+=(syn4)

rows=()
for in in "${inputs[@]}"; do
  raw="$W/$in.bin"; rep=${REP[$in]:-1}; bytes=$(($(stat -c %s "$raw") * rep))
  # write: raw dump -> each form
  read -r tz _ < <(measure zstd -q -f -3 -T1 "$raw" -o "$W/$in.zst")
  read -r tg _ < <(measure sh -c "gzip -6 -c '$raw' > '$W/$in.gz'")
  read -r tk _ < <(measure "$BIN" compress "$raw" -o "$W/$in.k3.bin" -q)
  for form in raw zst gz k3; do
    case $form in
      raw) f=$raw; tw="" ;; zst) f=$W/$in.zst; tw=$tz ;; gz) f=$W/$in.gz; tw=$tg ;; k3) f=$W/$in.k3.bin; tw=$tk ;;
    esac
    size=$(($(stat -c %s "$f") * rep))
    # read: one pass over every record (info's statistics), and the whole reconstruct run
    args=(); for ((i = 0; i < rep; i++)); do args+=("$f"); done
    [ "$rep" = 1 ] || tw=""
    read -r tr _ < <(measure "$BIN" info --total "${args[@]}")
    read -r t1 m1 < <(measure "$BIN" reconstruct "${args[@]}" -o "$W/o1.exr" --filter gaussian --threads 1 -q)
    read -r t2 m2 < <(measure "$BIN" reconstruct "${args[@]}" -o "$W/o2.exr" --filter gaussian --threads 2 -q)
    if [ $form = raw ]; then r1=$t1; r2=$t2; cp "$W/o2.exr" "$W/ref.exr"; fi
    "$BIN" compare "$W/o2.exr" "$W/ref.exr" --fail-max 0 -q >/dev/null 2>&1 && same=yes || same=NO
    rows+=("| ${NAME[$in]} | $form | $size | $(ratio "$bytes" "$size") | $([ -n "$tw" ] && mbps "$bytes" "$tw" || echo -) | \
$(mbps "$bytes" "$tr") | $t1 ($(ratio "$t1" "$r1")x) | $t2 ($(ratio "$t2" "$r2")x) | $((m1 / 1024)) | $((m2 / 1024)) | $same |")
  done
  rm -f "$W/$in.zst" "$W/$in.gz" "$W/$in.k3.bin"
done

{
  echo "# Compressed dumps: size and speed"
  echo
  echo "Made by \`scripts/bench-compress.sh -n $REPS\` on $(date -u +%Y-%m-%d), $(nproc) CPUs ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'))," 
  echo "pbrtfilm $("$BIN" --version | awk '{print $2}'), zstd $(zstd -V | grep -o 'v[0-9.]*'), medians of $REPS runs."
  echo
  echo "- **form**: raw (the dump), zst (\`zstd -3 -T1\`), gz (\`gzip -6\`), k3 (\`pbrtfilm compress\`: every"
  echo "  block a compressed record block, kind 3: byte planes, zstd level 3; docs/SAMPLE_FORMAT.md)."
  echo "- **ratio**: raw bytes / bytes. **write MB/s**: raw MB per second of making the form from the raw dump"
  echo "  (k3: pbrtfilm compress, which also reads and checks the raw dump). **read MB/s**: raw MB per second of"
  echo "  \`pbrtfilm info\` (one pass over every record, with its statistics)."
  echo "- **reconstruct 1 / 2 threads**: wall seconds of \`pbrtfilm reconstruct IN -o OUT.exr --filter gaussian"
  echo "  --threads N\`, and its ratio to the raw dump's; **RSS 1 / 2**: peak MiB of the 1- and 2-thread runs;"
  echo "  **same**: the 2-thread image equals the raw dump's (\`compare --fail-max 0\`)."
  echo
  echo "| input | form | bytes | ratio | write MB/s | read MB/s | reconstruct 1 thread s | reconstruct 2 threads s | RSS 1 MiB | RSS 2 MiB | same |"
  echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"
  printf '%s\n' "${rows[@]}"
  echo
  # the notes written by hand below the table are kept
  if [ -f "$OUT" ]; then sed -n '/^<!-- notes -->$/,$p' "$OUT"; fi
} > "$OUT.tmp"
mv "$OUT.tmp" "$OUT"
echo "wrote $OUT"
