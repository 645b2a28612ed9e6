#!/usr/bin/env bash
# What recording compressed costs pbrt-v3 (bench/COMPRESSION.md, "Recording
# compressed: pbrt-v3's cost"): two of the reference cases (tests/data/pbrt-v3
# A: path, gaussian, 192x144, 16 spp; F: bdpt with splats, crop window,
# 160x120, 8 spp), each rendered by a pbrt-v3 built by
# contrib/pbrt-v3/build-pbrt-v3.sh with recording off (no "sampledump"),
# raw, and compressed ("integer sampledumpcompress" 1 and 3), on 1 and 2
# threads, REPEATS times: median wall time, the dump's bytes and its ratio to
# the raw one. Then, per case and thread count, the last repeat's dumps are
# checked: the compressed dump back to plain blocks (pbrtfilm compress
# --plain) reconstructs byte for byte what the compressed one does, it holds
# as many camera samples and splats as the raw recording, and on 1 thread
# (pbrt-v3 renders deterministically) its blocks are byte for byte the raw
# dump's (all but the settings record, which names each mode's scene file)
# and the images of the raw and the compressed dump are the same bytes.
#
#   scripts/bench-record-compress.sh [-n REPEATS] PBRT PBRTFILM PBRT_SCENES OUTDIR
#
# PBRT_SCENES: pbrt-v3's scenes/ folder (killeroo-simple.pbrt, geometry/).
# Prints a Markdown table; OUTDIR keeps the scenes, dumps, images and logs.
set -euo pipefail
HERE=$(cd "$(dirname "$0")/.." && pwd)
REPS=3
if [ "${1:-}" = -n ]; then REPS=$2; shift 2; fi
[ $# = 4 ] || { sed -n '17,20p' "$0" >&2; exit 2; }
PBRT=$(realpath "$1") PF=$(realpath "$2") SCENES=$(realpath "$3") OUT=$4
mkdir -p "$OUT"; OUT=$(realpath "$OUT"); cd "$OUT"
ln -sfn "$SCENES/geometry" geometry

# One scene per case and mode: killeroo-simple.pbrt with the case's statements
# (record_cases.py's write_scene), the dump and image named by the mode.
python3 - "$HERE/contrib/pbrt-v3" "$SCENES/killeroo-simple.pbrt" <<'PY'
import sys
sys.path.insert(0, sys.argv[1])
from record_cases import write_scene
cases = [
    dict(name="A", res=(192, 144), spp=16, film={}, filter=("gaussian", {}), integrator=("path", {})),
    dict(name="F", res=(160, 120), spp=8,
         film={"cropwindow": [0.1, 0.8, 0.2, 0.9], "maxsampleluminance": 5.0, "scale": 2.0},
         filter=("mitchell", {"xwidth": 1.5, "ywidth": 1.5, "B": 0.5, "C": 0.25}),
         integrator=("bdpt", {"maxdepth": 3})),
]
for c in cases:
    write_scene(c, "bench", sys.argv[2], c["name"] + ".pbrt")
    s = open(c["name"] + ".pbrt").read()
    n = c["name"]
    old = f'"string filename" "{n}.pfm" "string sampledump" "{n}.bin"'
    assert old in s
    for mode, film in [("off", f'"string filename" "{n}-off.pfm"'),
                       ("raw", f'"string filename" "{n}-raw.pfm" "string sampledump" "{n}-raw.bin"'),
                       ("c1", f'"string filename" "{n}-c1.pfm" "string sampledump" "{n}-c1.bin" "integer sampledumpcompress" [1]'),
                       ("c3", f'"string filename" "{n}-c3.pfm" "string sampledump" "{n}-c3.bin" "integer sampledumpcompress" [3]')]:
        open(f"{n}-{mode}.pbrt", "w").write(s.replace(old, film))
PY

median() { sort -g | sed -n "$(((REPS + 1) / 2))p"; }
fail() { echo "bench-record-compress.sh: FAIL: $*" >&2; exit 1; }
records() {  # records DUMP: its bytes after the settings record (which names the scene file)
  local n; n=$(od -An -tu4 -j52 -N4 "$1" | tr -d ' ')
  tail -c +$((48 + 8 + n + 1)) "$1"
}
count() {  # count DUMP: "camera samples splats" from pbrtfilm info
  "$PF" info "$1" | awk '/^camera samples:/ { s = $3 } /^splats:/ { p = $2 } END { print s, p }'
}

echo "| case | threads | recording | wall s (median of $REPS) | vs off | CPU s (user + sys, median) | vs off | dump bytes | ratio |"
echo "|---|--:|---|--:|--:|--:|--:|--:|--:|"
for c in A F; do
  for t in 1 2; do
    declare -A wall=() cpu=()
    for mode in off raw c1 c3; do
      times=() cpus=()
      for ((i = 0; i < REPS; i++)); do
        rm -f "$c-$mode.bin"
        /usr/bin/time -f '%e %U %S' -o time.txt "$PBRT" --quiet --nthreads "$t" "$c-$mode.pbrt" >"$c-$mode-$t.log" 2>&1 ||
          { cat "$c-$mode-$t.log" >&2; fail "$c-$mode: pbrt failed"; }
        read -r e u sy < time.txt
        times+=("$e"); cpus+=("$(awk -v u="$u" -v s="$sy" 'BEGIN { printf "%.2f", u + s }')")
      done
      wall[$mode]=$(printf '%s\n' "${times[@]}" | median)
      cpu[$mode]=$(printf '%s\n' "${cpus[@]}" | median)
      if [ "$mode" = off ]; then bytes=- ratio=-; else
        bytes=$(stat -c %s "$c-$mode.bin")
        ratio=$(awk -v a="$(stat -c %s "$c-raw.bin")" -v b="$bytes" 'BEGIN { printf "%.2f", a / b }')
      fi
      vs=$(awk -v a="${wall[$mode]}" -v b="${wall[off]}" 'BEGIN { printf "%.2fx", a / b }')
      vc=$(awk -v a="${cpu[$mode]}" -v b="${cpu[off]}" 'BEGIN { printf "%.2fx", a / b }')
      label=$mode; [ "$mode" = c1 ] && label="compressed, level 1"; [ "$mode" = c3 ] && label="compressed, level 3"
      echo "| $c | $t | $label | ${wall[$mode]} | $vs | ${cpu[$mode]} | $vc | $bytes | $ratio |"
    done
    # The checks, on this thread count's last dumps.
    "$PF" reconstruct "$c-raw.bin" -o "$c-$t-raw.pfm" >/dev/null 2>&1
    for mode in c1 c3; do
      "$PF" compress --plain --quiet "$c-$mode.bin" -o "$c-$mode-plain.bin"
      "$PF" reconstruct "$c-$mode.bin" -o "$c-$t-$mode.pfm" >/dev/null 2>&1
      "$PF" reconstruct "$c-$mode-plain.bin" -o "$c-$t-$mode-plain.pfm" >/dev/null 2>&1
      cmp "$c-$t-$mode.pfm" "$c-$t-$mode-plain.pfm" || fail "$c $t threads $mode: the image differs from its --plain copy's"
      [ "$(count "$c-$mode.bin")" = "$(count "$c-raw.bin")" ] || fail "$c $t threads $mode: record counts differ from raw's"
      if [ "$t" = 1 ]; then
        cmp <(records "$c-$mode-plain.bin") <(records "$c-raw.bin") || fail "$c 1 thread $mode: --plain copy's blocks are not the raw dump's"
        cmp "$c-$t-$mode.pfm" "$c-$t-raw.pfm" || fail "$c 1 thread $mode: the image differs from the raw dump's"
      fi
      echo "checked: $c, $t threads, $mode: $(count "$c-$mode.bin") (camera samples, splats) as raw; image = its --plain copy's$([ "$t" = 1 ] && echo "; --plain copy's blocks = raw dump's, image = raw dump's")" >&2
    done
  done
done
