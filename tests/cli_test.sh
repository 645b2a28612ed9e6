#!/usr/bin/env bash
# CLI tests: exit codes and messages, as a regression script would see them.
#   cli_test.sh PBRTFILM SOURCE_DIR
set -u
BIN=$1; SRC=$(cd "$2" && pwd)
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
. "$(dirname "$0")/test_lib.sh"
EX=$SRC/data/example.bin
expect 0 'Exit codes: 0 success .*, 1 bad input' -- "$BIN" --help
expect 0 '4 cannot judge' -- "$BIN" compare --help
expect 0 'reconstruct IN|inputs' -- "$BIN" reconstruct --help
expect 0 '^pbrtfilm [0-9]+\.[0-9]+\.[0-9]+' -- "$BIN" --version
expect 2 'subcommand' -- "$BIN"
expect 2 'unknown|extras|not expected|following argument' -- "$BIN" reconstruct "$EX" -o "$T/a.exr" --frobnicate
expect 2 'inputs is required|required' -- "$BIN" reconstruct -o "$T/a.exr"
expect 2 'output is required|required' -- "$BIN" reconstruct "$EX"
expect 2 'unknown filter "lanczo"' -- "$BIN" reconstruct "$EX" -o "$T/a.exr" --filter lanczo
expect 2 '--alpha applies to the gaussian filter, not box' -- "$BIN" reconstruct "$EX" -o "$T/a.exr" --alpha 3
expect 2 'excludes' -- "$BIN" reconstruct "$EX" -o "$T/a.exr" --radius 1 --xradius 2
expect 2 'filter radius 0' -- "$BIN" reconstruct "$EX" -o "$T/a.exr" --filter gaussian --radius 0
expect 2 'filter-table' -- "$BIN" reconstruct "$EX" -o "$T/a.exr" --filter-table 0
expect 2 'unknown image extension "jpq"' -- "$BIN" reconstruct "$EX" -o "$T/a.jpq"
expect 2 '--half applies to EXR output only' -- "$BIN" reconstruct "$EX" -o "$T/a.png" --half
expect 2 'crop window' -- "$BIN" reconstruct "$EX" -o "$T/a.exr" --crop 0.5 0.2 0 1
cp "$EX" "$T/in.bin"
expect 2 'is also an input; refusing to overwrite it' -- "$BIN" reconstruct "$T/in.bin" -o "$T/in.bin" --quiet
ln -s "$T/in.bin" "$T/link.exr"
expect 2 'is also an input' -- "$BIN" reconstruct "$T/in.bin" -o "$T/link.exr"
cmp -s "$EX" "$T/in.bin" || { echo "FAIL: input was modified"; fails=$((fails+1)); }
expect 1 "$T/missing.bin: cannot open: No such file" -- "$BIN" reconstruct "$T/missing.bin" -o "$T/a.exr"
expect 1 "$T: is a directory" -- "$BIN" reconstruct "$T" -o "$T/a.exr"
expect 1 'folder .*/nodir does not exist' -- "$BIN" reconstruct "$EX" -o "$T/nodir/a.exr"
mkdir "$T/ro"; chmod 555 "$T/ro"
if [ "$(id -u)" != 0 ]; then expect 1 'not writable' -- "$BIN" reconstruct "$EX" -o "$T/ro/a.exr"; fi
expect 1 'output /proc/a.exr: cannot create a file in /proc' -- "$BIN" reconstruct "$EX" -o /proc/a.exr
# A truncated dump fails naming the offset; nothing is written.
head -c 100000 "$EX" > "$T/cut.bin"
expect 1 "cut.bin:[0-9]+: block [0-9]+: count [0-9]+ needs [0-9]+ bytes but only [0-9]+ remain" -- "$BIN" reconstruct "$T/cut.bin" -o "$T/cut.exr"
[ ! -e "$T/cut.exr" ] || { echo "FAIL: partial output left behind"; fails=$((fails+1)); }
expect 0 'records lost' -- "$BIN" reconstruct "$T/cut.bin" -o "$T/cut.exr" --allow-truncated
printf 'PBRTSMP\0\3\0\0\0' > "$T/v3.bin"; head -c 40 /dev/zero >> "$T/v3.bin"
expect 1 'v3.bin:8: unknown version 3, expected 1 or 2' -- "$BIN" reconstruct "$T/v3.bin" -o "$T/a.exr"
printf '{"format":"pbrt-samples","version":1,"resolution":[4,3],"samples":[{"pFilm":[1,1],"L":[1,2]}]}' > "$T/bad.json"
expect 1 'bad.json: samples\[0\]\.L: expected 3 numbers, found 2' -- "$BIN" reconstruct "$T/bad.json" -o "$T/a.exr"
# validity policies
printf '{"format":"pbrt-samples","version":1,"resolution":[4,3],"samples":[{"pFilm":[1.5,1.5],"L":[1,1,1]},{"pFilm":[1e30,1],"L":[1,2,3]},{"pFilm":[2.5,1.5],"L":[-1,2,3]}]}' > "$T/dirty.json"
expect 0 '1 invalid camera samples: negative 1 \(first at 2\);' -- "$BIN" reconstruct "$T/dirty.json" -o "$T/d.exr"
expect 0 '3 camera samples \(1 out of reach of this filter and crop\)' -- "$BIN" reconstruct "$T/dirty.json" -o "$T/d.exr"
# out of reach is not invalid: no warning, never an --invalid error (a real pbrt-v3 dump with the box filter)
expect 0 '' -- "$BIN" reconstruct "$T/dirty.json" -o "$T/d.exr" --invalid error -q
out=$("$BIN" reconstruct "$EX" -o "$T/box.exr" --filter box 2>&1)
n=$((n+1)); if grep -q warning <<<"$out" || ! grep -q '5437 out of reach' <<<"$out"; then echo "FAIL: box filter on example.bin: $out"; fails=$((fails+1)); fi
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$T/box.exr" --filter box --invalid error -q
expect 0 'out of reach: +5437 camera samples' -- "$BIN" info "$EX"
# (the dump was recorded for a radius-2 filter, but a sample at x in [-2, -1.5) reaches no pixel even then)
expect 0 'out of reach: +1370 camera samples' -- "$BIN" info "$EX" --radius 2
expect 1 'dirty.json: samples\[2\]: camera sample \(record index 2, .*\): negative L or weight, and --negative error is set' -- "$BIN" reconstruct "$T/dirty.json" -o "$T/d.exr" --negative error
expect 2 'invalid' -- "$BIN" reconstruct "$T/dirty.json" -o "$T/d.exr" --invalid keep
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$T/lobes.exr" --filter sinc --negative-lobes positive --aov weight -q
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$T/a.hdr" --filter mitchell -q
expect 0 'PASS' -- "$BIN" compare "$T/a.hdr" "$T/a.hdr"
expect 3 'FAIL' -- "$BIN" compare "$T/lobes.exr" "$T/a.hdr" --fail-rmse 0
expect 0 '' -- "$BIN" reconstruct "$SRC/data/tiny.json" -o "$T/tiny.exr" -q
expect 4 'cannot judge: compare: display windows differ: .*lobes.exr is 192 x 144, .*tiny.exr' -- "$BIN" compare "$T/lobes.exr" "$T/tiny.exr"
expect 4 'cannot judge: compare: .*missing.exr' -- "$BIN" compare "$T/lobes.exr" "$T/missing.exr"
# info
expect 0 'camera samples: +116032' -- "$BIN" info "$EX" --radius 2
expect 0 'coverage: +27648 of 27648 cropped pixels' -- "$BIN" info "$EX" --radius 2
expect 0 '"schema": "pbrtfilm-info/1"' -- "$BIN" info "$SRC/data/tiny.json" --json
expect 0 '"samples_out_of_reach": 1' -- "$BIN" info "$T/dirty.json" --json
expect 1 'cut.bin:[0-9]+: block' -- "$BIN" info "$T/cut.bin"
expect 0 'records lost' -- "$BIN" info "$T/cut.bin" --allow-truncated
# --stats-json: a stable schema with counts, timings, throughput, memory
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$T/st.exr" --filter gaussian -q --stats-json "$T/st.json"
expect 0 'ok' -- python3 -c "import json,sys; d=json.load(open('$T/st.json')); assert d['schema']=='pbrtfilm-stats/1'; assert d['counts']['samples']==116032; assert d['timings_s']['total']>0; assert d['memory']['peak_rss_bytes']>0; assert d['settings']['filter']['name']=='gaussian'; print('ok')"
# progress bar: on a terminal only, never with --quiet or into a pipe
if command -v script >/dev/null; then
  many=$(for i in $(seq 40); do printf "'%s' " "$EX"; done)
  expect 0 '%.*records.*ETA' -- script -qec "'$BIN' reconstruct $many -o '$T/pr.exr' --filter sinc --threads 1 --kernel portable --chunk-records 4096" /dev/null
  # -q drops the progress bar and the summary, never a warning
  out=$(script -qec "'$BIN' reconstruct '$EX' -o '$T/pr.exr' --chunk-records 4096 -q" /dev/null)
  if grep -q 'ETA\|records/s\|camera samples, ' <<<"$out" || grep -v 'warning' <<<"$out" | grep -q .; then
    echo "FAIL: --quiet printed more than warnings on a terminal: $out"; fails=$((fails+1)); fi
fi
out=$("$BIN" reconstruct "$EX" -o "$T/pr.exr" --chunk-records 4096 2>&1 >/dev/null)
grep -q $'\r' <<<"$out" && { echo "FAIL: progress bar drawn into a pipe"; fails=$((fails+1)); }
# stdin, and every thread count giving the same bits
expect 0 'camera samples' -- sh -c "cat '$EX' | '$BIN' reconstruct - -o '$T/stdin.pfm' --filter gaussian"
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$T/t1.pfm" --filter sinc --threads 1 -q
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$T/t2.pfm" --filter sinc --threads 2 -q --chunk-records 5000
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$T/t3.pfm" --filter sinc --threads 3 -q --kernel portable
cmp -s "$T/t1.pfm" "$T/t2.pfm" || { echo "FAIL: --threads 1 and 2 differ"; fails=$((fails+1)); }
cmp -s "$T/t1.pfm" "$T/t3.pfm" || { echo "FAIL: portable kernel / 3 threads differ"; fails=$((fails+1)); }
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$T/g.pfm" --filter gaussian -q
cmp -s "$T/g.pfm" "$T/stdin.pfm" || { echo "FAIL: stdin and file differ"; fails=$((fails+1)); }
# no temporary files left beside outputs
ls -a "$T" | grep -q '\.tmp' && { echo "FAIL: temporary file left"; fails=$((fails+1)); }
# A pipe is judged on its first bytes, while its writer still holds it open
# (fd 3 here): no waiting for a full buffer or the end of input. timeout only
# guards against a regression hanging; a passing run exits at once.
mkfifo "$T/fifo"
exec 3<>"$T/fifo"
printf 'GARBAGE!' >&3
expect 1 'fifo:0: wrong magic' -- timeout 20 "$BIN" info "$T/fifo"
printf 'GA' >&3
expect 1 'fifo:0: wrong magic' -- timeout 20 "$BIN" reconstruct "$T/fifo" -o "$T/fifo.exr"
printf 'GARBAGE!' | gzip -c >&3  # decoded as it arrives
expect 1 'fifo:0: wrong magic' -- timeout 20 "$BIN" info "$T/fifo"
printf '{x' >&3
expect 1 'fifo:1: malformed JSON' -- timeout 20 "$BIN" info "$T/fifo"
exec 3>&-
# gzip and zstd input is read directly (tests/compress_test.sh); xz and bzip2 say how to read them
gzip -c "$EX" > "$T/ex.bin.gz"
expect 0 'camera samples: +116032' -- "$BIN" info "$T/ex.bin.gz"
expect 0 'camera samples: +116032' -- sh -c "'$BIN' info - < '$T/ex.bin.gz'"
expect 0 'camera samples: +116032' -- sh -c "zcat '$T/ex.bin.gz' | '$BIN' info -"
printf 'BZh91AY&SY' > "$T/ex.bin.bz2"
expect 1 "ex.bin.bz2:0: compressed input \(bzip2\): decompress with bzcat and read from -" -- "$BIN" info "$T/ex.bin.bz2"
# JSON: a byte order mark is fine, data after the document is not
printf '\357\273\277\n' > "$T/bom.json"; cat "$SRC/data/tiny.json" >> "$T/bom.json"
expect 0 '' -- "$BIN" reconstruct "$T/bom.json" -o "$T/bom.exr" -q
{ cat "$SRC/data/tiny.json"; printf '\0'; } > "$T/nul.json"
expect 1 "nul.json:$(wc -c < "$SRC/data/tiny.json"): trailing data after the JSON document" -- "$BIN" info "$T/nul.json"
# split deals records, not chunks: N shards within 1 % of total / N
for k in 2 3 4 7; do
  "$BIN" split "$EX" -n $k -o "$T/bal$k" -q
  for i in $(seq 0 $((k - 1))); do
    n=$((n+1))
    c=$("$BIN" info "$T/bal$k-$i.bin" --json | python3 -c "import json,sys; print(json.load(sys.stdin)['samples'])")
    python3 -c "import sys; sys.exit(0 if abs($c - 116032 / $k) <= 0.01 * 116032 / $k + 1 else 1)" || { echo "FAIL: split -n $k: shard $i holds $c records"; fails=$((fails+1)); }
  done
done
expect 0 'camera samples: +(3[0-9]{4}|4[0-2][0-9]{3})' -- sh -c "cat '$EX' | '$BIN' split - -n 3 -o '$T/pipe' -q && '$BIN' info '$T/pipe-2.bin'"
expect 2 'split: 6 records cannot make 7 non-empty shards' -- sh -c "'$BIN' split '$SRC/data/tiny.json' -n 2 -o '$T/tj' -q && '$BIN' split '$T/tj-0.bin' '$T/tj-1.bin' -n 7 -o '$T/tk'"
expect 1 'split: shard [0-9]+ would be empty \(6 records for 7 shards\); nothing written' -- "$BIN" split "$SRC/data/tiny.json" -n 7 -o "$T/tjj"
n=$((n+1)); ! ls "$T" | grep -q '^tjj' || { echo "FAIL: a refused split left shards"; fails=$((fails+1)); }
# -o - writes the image to stdout (--format picks the format), the same bytes as a file
# (TIFF records the current second as its DateTime unless SOURCE_DATE_EPOCH is set)
export SOURCE_DATE_EPOCH=1700000000
for f in exr pfm png tif hdr; do
  "$BIN" reconstruct "$EX" -o "$T/file.$f" -q --filter gaussian 2>/dev/null
  "$BIN" reconstruct "$EX" -o - --format $f -q --filter gaussian 2>/dev/null > "$T/stdout.$f"
  n=$((n+1)); cmp -s "$T/file.$f" "$T/stdout.$f" || { echo "FAIL: -o - --format $f differs from the file output"; fails=$((fails+1)); }
done
"$BIN" reconstruct "$EX" -o "$T/as-pfm.dat" --format pfm -q --filter gaussian 2>/dev/null
n=$((n+1)); cmp -s "$T/as-pfm.dat" "$T/file.pfm" || { echo "FAIL: --format pfm on a .dat name"; fails=$((fails+1)); }
expect 2 'needs --format' -- "$BIN" reconstruct "$EX" -o -
expect 2 'unknown image format "jpg"' -- "$BIN" reconstruct "$EX" -o - --format jpg
"$BIN" reconstruct "$EX" -o - --format exr --partial -q 2>/dev/null > "$T/part-stdout.exr"
expect 0 'merged 1 partial' -- "$BIN" merge "$T/part-stdout.exr" -o "$T/from-stdout-part.exr"
expect 0 '' -- sh -c "'$BIN' merge '$T/part-stdout.exr' -o - --format pfm -q > '$T/merged-stdout.pfm'"
n=$((n+1)); [ -s "$T/merged-stdout.pfm" ] || { echo "FAIL: merge -o - wrote nothing"; fails=$((fails+1)); }
# a FIFO as -o is written to (and stays a FIFO), not replaced by a regular file
mkfifo "$T/out.fifo"
cat "$T/out.fifo" > "$T/from-fifo.exr" & catpid=$!
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$T/out.fifo" --format exr -q --filter gaussian
wait $catpid
n=$((n+1)); [ -p "$T/out.fifo" ] && cmp -s "$T/from-fifo.exr" "$T/file.exr" || { echo "FAIL: FIFO output"; fails=$((fails+1)); }
# CLI habits: a near miss is named, help SUBCOMMAND, --version anywhere, one error prefix
expect 2 '^pbrtfilm: error: unknown subcommand "recon"; did you mean "reconstruct"\?' -- "$BIN" recon "$EX" -o "$T/a.exr"
expect 2 'unknown subcommand "mrege"; did you mean "merge"\?' -- "$BIN" mrege a b
expect 2 'unknown subcommand "xyzzy"$' -- "$BIN" xyzzy
expect 0 'Sum partial films' -- "$BIN" help merge
expect 0 'reconstruct' -- "$BIN" help
expect 2 'help: unknown subcommand "comp"; did you mean "compare"' -- "$BIN" help comp
expect 0 '^pbrtfilm [0-9]+\.[0-9]+\.[0-9]+' -- "$BIN" reconstruct --version
expect 2 '^pbrtfilm: error: --shards: Value 0 not in range' -- "$BIN" split "$EX" -n 0 -o "$T/z"
expect 2 '^pbrtfilm: error: ' -- "$BIN" reconstruct "$EX" -o "$T/a.exr" --frobnicate
# a policy error names the policy that fired, the file, the byte offset and the record index
python3 - "$T" <<'PY'
import struct, sys
t = sys.argv[1]
def header(w, h):
    return b"PBRTSMP\0" + struct.pack("<IIii4fII", 1, 48, w, h, 0, 1, 0, 1, 0, 0)
def block(kind, recs):
    return struct.pack("<II", kind, len(recs)) + b"".join(struct.pack("<6f", *r) for r in recs)
nan = float("nan")
b1 = [(1.5, 1.5, 1, 1, 1, 1)] * 3
b2 = [(2.5, 1.5, 1, 1, 1, 1), (2.5, 1.5, nan, 1, 1, 1), (3.5, 1.5, -1, 1, 1, 1)]
open(t + "/pol.bin", "wb").write(header(8, 4) + block(1, b1) + block(1, b2))
open(t + "/clean.bin", "wb").write(header(8, 4) + block(1, b1))
open(t + "/negsplat.bin", "wb").write(header(8, 4) + block(1, b1) + block(2, [(1.5, 1.5, -2, -2, -2, 1)]))
PY
expect 1 'pol.bin:160: camera sample \(record index 4, .*\): NaN in pFilm, L or weight, and --invalid error is set' -- "$BIN" reconstruct "$T/pol.bin" -o "$T/p.exr" --invalid error
expect 1 'pol.bin:184: camera sample \(record index 5, .*\): negative L or weight, and --negative error is set' -- "$BIN" reconstruct "$T/pol.bin" -o "$T/p.exr" --negative error
expect 1 ': error: [^ ]*/pol.bin:184: camera sample \(record index 8' -- "$BIN" reconstruct "$T/clean.bin" "$T/pol.bin" -o "$T/p.exr" --negative error
expect 1 'negsplat.bin:136: splat \(record index 0, .*\): negative luminance, and --negative error is set' -- "$BIN" reconstruct "$T/negsplat.bin" -o "$T/p.exr" --negative error
# the summary of a partial run gives the film it accumulated; singular and plural
expect 0 '116032 camera samples .*, 0 splats -> .*part-sum.exr \(partial film 192 x 144 of 192 x 144' -- "$BIN" reconstruct "$EX" -o "$T/part-sum.exr" --partial
printf '{"format":"pbrt-samples","version":1,"resolution":[2,2],"samples":[{"pFilm":[1,1],"L":[1,1,1]}],"splats":[{"pFilm":[0.5,0.5],"L":[1,1,1]}]}' > "$T/one.json"
expect 0 '^pbrtfilm: 1 camera sample, 1 splat -> ' -- "$BIN" reconstruct "$T/one.json" -o "$T/one.exr"
# compare as a regression tool: idiff's thresholds, warnings, the failing threshold named, a diff image
"$BIN" reconstruct "$EX" -o "$T/cg.exr" --filter gaussian -q 2>/dev/null
"$BIN" reconstruct "$EX" -o "$T/cm.exr" --filter mitchell -q 2>/dev/null
"$BIN" reconstruct "$EX" -o "$T/cga.exr" --filter gaussian --aov weight -q 2>/dev/null
over=$("$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 0.01 --json | python3 -c "import json,sys; d=json.load(sys.stdin); print(100 * d['pixels_over_fail_threshold'] / d['pixels'])")
lo=$(python3 -c "print($over * 0.9)"); hi=$(python3 -c "print(min(100, $over * 1.1))")
expect 3 "FAIL \(--fail-threshold 0.01: [0-9]+ of [0-9]+ pixels \([0-9.]+%\) over it, more than [0-9]+ allowed\)" -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 0.01 --fail-percent "$lo"
expect 0 'PASS' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 0.01 --fail-percent "$hi"
expect 3 'FAIL \(--fail-max 0.5: [0-9.]+ above it; --fail-psnr 60: [-0-9.]+ below it\)' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-max 0.5 --fail-psnr 60
expect 0 'warning: compare: --warn-rmse 0.001: [0-9.]+ above it' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --warn-rmse 0.001 --fail-max 1000
expect 0 'warning: compare: --warn-threshold' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --warn-threshold 0.01 --fail-threshold 1000
# a warning alone does not loosen the default fail threshold
expect 3 'FAIL: compare: --fail-threshold 1e-06' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --warn-rmse 0.001
# --fail-percent alone applies to the default threshold (every pixel of two filters differs by more than 1e-6)
expect 3 'more than 829 allowed' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-percent 3
expect 0 'PASS' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-percent 100
expect 2 '--fail-percent must be in \[0, 100\]' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 1 --fail-percent 300
expect 2 '--psnr-peak must be' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --psnr-peak 0
a=$("$BIN" compare "$T/cg.exr" "$T/cm.exr" --json | python3 -c "import json,sys; print(json.load(sys.stdin)['psnr'])")
b=$("$BIN" compare "$T/cg.exr" "$T/cm.exr" --json --psnr-peak 10 | python3 -c "import json,sys; print(json.load(sys.stdin)['psnr'])")
n=$((n+1)); python3 -c "import sys; sys.exit(0 if abs(($b) - ($a) - 20) < 1e-9 else 1)" || { echo "FAIL: --psnr-peak 10 should add 20 dB ($a, $b)"; fails=$((fails+1)); }
expect 0 'channels differ: A has 4, B 3' -- "$BIN" compare "$T/cga.exr" "$T/cg.exr"
out=$("$BIN" compare "$T/cga.exr" "$T/cg.exr"); n=$((n+1)); grep -q 'data windows differ' <<<"$out" && { echo "FAIL: same windows reported as differing"; fails=$((fails+1)); }
"$BIN" reconstruct "$EX" -o "$T/cpart.exr" --partial -q 2>/dev/null
expect 2 'cpart.exr is a partial film .*develop it first' -- "$BIN" compare "$T/cpart.exr" "$T/cg.exr"
expect 3 'FAIL' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-max 0 --diff-image "$T/diff.pfm" --diff-scale 2
"$BIN" reconstruct "$EX" -o "$T/cg.pfm" --filter gaussian -q 2>/dev/null
"$BIN" reconstruct "$EX" -o "$T/cm.pfm" --filter mitchell -q 2>/dev/null
n=$((n+1))
python3 - "$T" <<'PY' || { echo "FAIL: the diff image is not 2 |A - B|"; fails=$((fails+1)); }
import struct, sys
t = sys.argv[1]
def pfm(p):
    d = open(p, "rb").read(); parts = d.split(b"\n", 3); w, h = map(int, parts[1].split())
    return struct.unpack("<%df" % (w * h * 3), parts[3][: w * h * 12])
a, b, d = pfm(t + "/cg.pfm"), pfm(t + "/cm.pfm"), pfm(t + "/diff.pfm")
assert len(a) == len(d)
assert all(abs(z - float(struct.unpack("<f", struct.pack("<f", 2 * abs(float(x) - float(y))))[0])) <= 1e-6 * max(1, z) for x, y, z in zip(a, b, d))
PY
expect 2 '--diff-image .*cg.exr is also an input' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --diff-image "$T/cg.exr"
# verdicts: compare fails by default (idiff's 1e-6), reads stdin and pipes, says when it cannot judge (exit 4)
expect 3 'FAIL \(--fail-threshold 1e-06: 27648 of 27648 pixels \(100%\) over it' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr"
expect 0 'PASS$' -- "$BIN" compare "$T/cg.exr" "$T/cg.exr"
expect 3 'FAIL' -- sh -c "'$BIN' compare - '$T/cm.exr' < '$T/cg.exr'"
expect 0 'PASS' -- sh -c "'$BIN' compare - '$T/cg.exr' < '$T/cg.exr'"
expect 0 'PASS' -- sh -c "'$BIN' compare '$T/cg.exr' - < '$T/cg.exr'"
expect 0 'PASS' -- sh -c "'$BIN' compare - '$T/cg.pfm' < '$T/cg.pfm'"
expect 3 'FAIL' -- sh -c "'$BIN' compare '$T/cg.pfm' - < '$T/cm.pfm'"
expect 0 'PASS' -- bash -c "'$BIN' compare <(cat '$T/cg.exr') '$T/cg.pfm'"
expect 3 'FAIL' -- bash -c "'$BIN' compare '$T/cg.exr' <(cat '$T/cm.pfm')"
expect 2 'A and B cannot both be stdin' -- sh -c "'$BIN' compare - - < '$T/cg.exr'"
expect 4 'cannot judge: compare: stdin: empty' -- sh -c "'$BIN' compare - '$T/cg.exr' -q < /dev/null"
expect 4 'cannot judge: compare: stdin: ' -- sh -c "printf 'not an image' | '$BIN' compare - '$T/cg.exr' -q"
python3 -c "
import struct; w, h = 192, 144
open('$T/nan.pfm', 'wb').write(b'PF\n%d %d\n-1.0\n' % (w, h) + struct.pack('<f', float('nan')) * (w * h * 3))
open('$T/nanpix.pfm', 'wb').write(b'PF\n%d %d\n-1.0\n' % (w, h) + struct.pack('<f', float('nan')) * 3 + open('$T/cg.pfm', 'rb').read()[-(w * h * 3 - 3) * 4:])"
expect 4 'cannot judge: compare: nothing comparable: no value is finite in both' -- "$BIN" compare "$T/cg.pfm" "$T/nan.pfm" -q
expect 4 'NaN or Inf in A where the reference has none' -- "$BIN" compare "$T/nanpix.pfm" "$T/cg.pfm" --fail-threshold 1000
expect 0 'PASS' -- "$BIN" compare "$T/cg.pfm" "$T/nanpix.pfm" --fail-threshold 1000
expect 0 '^null null cannot-judge False 1$' -- sh -c "'$BIN' compare '$T/cg.pfm' '$T/nan.pfm' --json 2>/dev/null | python3 -c \"import json,sys; d=json.load(sys.stdin); print(json.dumps(d['rmse']), json.dumps(d['psnr']), d['verdict'], d['pass'], len(d['reasons']))\""
expect 0 '^pbrtfilm-compare/2 fail 27648 1$' -- sh -c "'$BIN' compare '$T/cg.exr' '$T/cm.exr' --json 2>/dev/null | python3 -c \"import json,sys; d=json.load(sys.stdin); print(d['schema'], d['verdict'], d['pixels_failing'], len(d['reasons']))\""
expect 0 '^cannot-judge 0$' -- sh -c "'$BIN' compare '$T/cg.exr' '$T/missing.exr' --json 2>/dev/null | python3 -c \"import json,sys; d=json.load(sys.stdin); print(d['verdict'], d['values'])\""
# each option passes under its limit and fails (or warns) over it; the limits come from the images' own figures
read -r mx nf <<<"$("$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 0.01 --json 2>/dev/null | python3 -c "import json,sys; d=json.load(sys.stdin); print(d['max_abs'], d['pixels_failing'])")"
hi=$(python3 -c "print($mx * 1.01)"); lo=$(python3 -c "print($mx * 0.99)")
expect 0 'PASS' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold "$hi"
expect 3 'FAIL \(--fail-threshold [0-9.e+]+: 1 of 27648 pixels' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold "$lo"
expect 0 'PASS' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-relative 2
expect 3 'FAIL \(--fail-threshold 1e-06 --fail-relative 0.5: ' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-relative 0.5
expect 0 'PASS' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 0.01 --allow-failures "$nf"
expect 3 "more than $((nf - 1)) allowed" -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 0.01 --allow-failures "$((nf - 1))"
pc=$(python3 -c "print(100 * $nf / 27648 * 1.001)"); pl=$(python3 -c "print(100 * $nf / 27648 * 0.99)")
expect 0 'PASS' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 0.01 --allow-failures "$pc%"
expect 3 'FAIL' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 0.01 --allow-failures "$pl%"
expect 2 '--allow-failures 1.5: expected a pixel count' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --allow-failures 1.5
expect 0 'PASS' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --allow-failures 100% --hard-fail "$hi"
expect 3 'FAIL \(--hard-fail [0-9.e+]+: 1 pixels over it\)' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --allow-failures 100% --hard-fail "$lo"
expect 0 'warning: compare: --warn-threshold 0.01: [0-9]+ of 27648' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 1000 --warn-threshold 0.01
expect 0 'WARN \(--warn-threshold' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 1000 --warn-threshold 0.01
out=$("$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 1000 --warn-threshold 0.01 --allow-warnings "$nf" 2>&1); n=$((n+1))
grep -q warning <<<"$out" && fail "--allow-warnings $nf still warned: $out"
expect 0 'warning: compare: --warn-threshold 1e-06 --warn-relative 0.5' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 1000 --warn-relative 0.5
out=$("$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 1000 --warn-relative 2 2>&1); n=$((n+1))
grep -q warning <<<"$out" && fail "--warn-relative 2 warned: $out"
expect 0 'warning: compare: --hard-warn [0-9.e+]+: 1 pixels over it' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --fail-threshold 1000 --hard-warn "$lo" -q
expect 0 '^warn 1$' -- sh -c "'$BIN' compare '$T/cg.exr' '$T/cm.exr' --fail-threshold 1000 --hard-warn '$lo' --json 2>/dev/null | python3 -c \"import json,sys; d=json.load(sys.stdin); print(d['verdict'], d['pixels_over_hard_warn'])\""
# the signed difference (A - B, a pixel checked) and the heat map with its scale in the metadata
expect 3 '' -- "$BIN" compare "$T/cg.pfm" "$T/cm.pfm" --diff-signed "$T/signed.pfm" --diff-heatmap "$T/heat.exr" --heatmap-log -q
expect 0 'ok' -- /usr/bin/python3 -c "
import numpy as np
def pfm(p):
    b = open(p, 'rb').read(); parts = b.split(b'\n', 3); w, h = map(int, parts[1].split())
    return np.frombuffer(parts[3], '<f4').reshape(h, w, 3)
a, b, d = pfm('$T/cg.pfm'), pfm('$T/cm.pfm'), pfm('$T/signed.pfm')
want = (a.astype(np.float64) - b).astype(np.float32)
assert (d == want).all() and (d < 0).any() and (d > 0).any(), 'signed difference'
print('ok', d[8, 43])"
expect 0 "pbrtfilm:heatmap_max: $(python3 -c "print('%g' % $mx)")" -- iinfo -v "$T/heat.exr"
expect 0 'pbrtfilm:heatmap_scale: "log10"' -- iinfo -v "$T/heat.exr"
expect 3 '' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --diff-heatmap "$T/heat.png" --heatmap-max 2 -q
expect 0 'pbrtfilm:heatmap_max: "2"' -- iinfo -v "$T/heat.png"
expect 0 '192 x  144, 3 channel' -- iinfo "$T/heat.png"
expect 2 '--diff-heatmap .*PFM cannot hold the map' -- "$BIN" compare "$T/cg.exr" "$T/cm.exr" --diff-heatmap "$T/heat.pfm"
# reconstruct --reference judges with the same options, after the image is written
expect 0 'error against' -- "$BIN" reconstruct "$EX" -o "$T/j1.exr" --filter gaussian --reference "$T/cg.pfm" --fail-threshold 1e-3
rm -f "$T/j2.exr"
expect 3 'FAIL: reconstruct: .*j2.exr against .*cg.pfm: --fail-threshold 0.001: ' -- "$BIN" reconstruct "$EX" -o "$T/j2.exr" --filter mitchell --reference "$T/cg.pfm" --fail-threshold 1e-3 -q
expect 0 'PASS' -- "$BIN" compare "$T/j2.exr" "$T/cm.exr"
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$T/j3.exr" --filter mitchell --reference "$T/cg.pfm" -q
out=$("$BIN" reconstruct "$EX" -o "$T/j-{filter}.exr" --filter gaussian,box --reference "$T/cg.pfm" --fail-max 1e-3 -q 2>&1); rc=$?; n=$((n+1))
{ [ "$rc" = 3 ] && grep -q 'j-box.exr against' <<<"$out" && ! grep -q 'j-gaussian.exr against' <<<"$out"; } || fail "multi-film verdict (rc $rc): $out"
expect 4 'cannot judge: reconstruct: .*j4.exr against .*nan.pfm: nothing comparable' -- "$BIN" reconstruct "$EX" -o "$T/j4.exr" --reference "$T/nan.pfm" --stats-json "$T/j4.json" -q
expect 0 '^None cannot-judge$' -- python3 -c "import json; e = json.load(open('$T/j4.json'))['error']; print(e['rmse'], e['verdict'])"
expect 0 'PASS' -- "$BIN" compare "$T/j4.exr" "$T/box.exr"
expect 2 '--fail-threshold judges the image against --reference' -- "$BIN" reconstruct "$EX" -o "$T/j5.exr" --fail-threshold 1
# info: one report per file (--total: one for the stream), the filter options, names quoted, empty dumps
out=$("$BIN" info "$EX" "$SRC/data/tiny.json")
n=$((n+1)); [ "$(grep -c '^inputs:' <<<"$out")" = 2 ] || { echo "FAIL: info of two dumps is not two reports"; fails=$((fails+1)); }
expect 0 'camera samples: +232064' -- "$BIN" info "$EX" "$EX" --total
expect 0 '^2 116032 5$' -- sh -c "'$BIN' info '$EX' '$SRC/data/tiny.json' --json | python3 -c \"import json,sys; d=json.load(sys.stdin); print(len(d), d[0]['samples'], d[1]['samples'])\""
expect 0 'out of reach: +1370 camera samples whose footprint \(radius 2 x 2\) reaches no pixel' -- "$BIN" info "$EX" --filter gaussian
expect 0 'out of reach: +3513 camera samples .*radius 1.5 x 1\)' -- "$BIN" info "$EX" --filter triangle --xradius 1.5 --yradius 1
cp "$SRC/data/tiny.json" "$T/my dump.json"
expect 0 "^inputs: +'.*/my dump.json'" -- "$BIN" info "$T/my dump.json"
printf 'PBRTSMP\0\1\0\0\0\x30\0\0\0\4\0\0\0\3\0\0\0\0\0\0\0\0\0\x80\x3f\0\0\0\0\0\0\x80\x3f\0\0\0\0\0\0\0\0' > "$T/empty.bin"
expect 0 '^None None None 0$' -- sh -c "'$BIN' info '$T/empty.bin' --json | python3 -c \"import json,sys; d=json.load(sys.stdin); print(d['pFilm_range'], d['L_range'], d['weight_range'], d['samples'])\""
# --pbrt-scene: settings from the scene, options override it, the resolution must match, notes and errors name file:line
cat > "$T/ex.pbrt" <<'PBRT'
# the example's scene (its film settings)
LookAt 0 0 5  0 0 0  0 1 0
Camera "perspective" "float fov" [ 45 ]
Film "image" "integer xresolution" [ 192 ] "integer yresolution" [144]
    "string filename" "killeroo.exr"
PixelFilter "mitchell" "float xwidth" 1.5 "float ywidth" [1.5]
   "float B" [0.5] "float C" [0.25]
Sampler "halton" "integer pixelsamples" 8
Integrator "path"
WorldBegin
  Shape "sphere"
WorldEnd
PBRT
"$BIN" reconstruct "$EX" -o "$T/scene-explicit.pfm" --filter mitchell --radius 1.5 --B 0.5 --C 0.25 -q
expect 0 'settings from .*ex.pbrt: pbrt-v3 syntax; resolution 192 x 144; filter mitchell radius 1.5 x 1.5 B 0.5 C 0.25; splat scale 1' -- "$BIN" reconstruct "$EX" -o "$T/scene.pfm" --pbrt-scene "$T/ex.pbrt"
n=$((n+1)); cmp -s "$T/scene.pfm" "$T/scene-explicit.pfm" || fail "--pbrt-scene output differs from the same options given by hand"
expect 0 'note: .*ex.pbrt:4: Film: "string filename" ignored' -- "$BIN" reconstruct "$EX" -o "$T/scene.pfm" --pbrt-scene "$T/ex.pbrt"
n=$((n+1)); [ -z "$("$BIN" reconstruct "$EX" -o "$T/scene.pfm" --pbrt-scene "$T/ex.pbrt" -q 2>&1)" ] || fail "-q does not silence the scene's notes"
expect 0 'filter gaussian radius 1.5 x 1.5 alpha 2 \(--filter, --radius from the command line\)' -- "$BIN" reconstruct "$EX" -o "$T/scene.pfm" --pbrt-scene "$T/ex.pbrt" --filter gaussian --radius 1.5
expect 0 'filter mitchell radius 2 x 2 B 0.5 C 0.25 \(--radius from the command line\)' -- "$BIN" reconstruct "$EX" -o "$T/scene.pfm" --pbrt-scene "$T/ex.pbrt" --radius 2
expect 0 'dry run: settings from .*ex.pbrt' -- "$BIN" reconstruct "$EX" -o "$T/scene.pfm" --pbrt-scene "$T/ex.pbrt" --dry-run
"$BIN" reconstruct "$EX" -o "$T/scene.exr" --pbrt-scene "$T/ex.pbrt" -q
expect 0 'pbrtfilm:scene_settings.*mitchell radius 1.5' -- iinfo -v "$T/scene.exr"
expect 0 '"scene": \{"file": ".*ex.pbrt", "settings"' -- sh -c "'$BIN' reconstruct '$EX' -o '$T/scene.pfm' --pbrt-scene '$T/ex.pbrt' -q --stats-json - | python3 -c 'import json,sys; print(json.dumps({\"scene\": json.load(sys.stdin)[\"settings\"][\"scene\"]}))'"
sed 's/xresolution" \[ 192 \]/xresolution" [ 200 ]/' "$T/ex.pbrt" > "$T/ex200.pbrt"
expect 1 "ex200.pbrt: the scene's Film resolution 200 x 144 differs from the dump's 192 x 144 \(.*example.bin\)" -- "$BIN" reconstruct "$EX" -o "$T/s200.pfm" --pbrt-scene "$T/ex200.pbrt"
[ ! -e "$T/s200.pfm" ] || fail "an output was written after a scene mismatch"
printf 'Film "image"\n  "integer xresolution" [ 192 \n' > "$T/bad.pbrt"
expect 1 "bad.pbrt:2: Film: \"integer xresolution\": premature end of file, expected '\]'" -- "$BIN" reconstruct "$EX" -o "$T/sb.pfm" --pbrt-scene "$T/bad.pbrt"
expect 1 'nothere.pbrt: cannot open' -- "$BIN" reconstruct "$EX" -o "$T/sb.pfm" --pbrt-scene "$T/nothere.pbrt"
printf 'Film "image" "integer xresolution" 192 "integer yresolution" 144\nIntegrator "mlt"\n' > "$T/mlt.pbrt"
expect 2 'mlt.pbrt: the splat scale is not in the scene: mlt: .*give --splat-scale' -- "$BIN" reconstruct "$EX" -o "$T/sb.pfm" --pbrt-scene "$T/mlt.pbrt"
expect 0 'splat scale 0.01 from --splat-scale' -- "$BIN" reconstruct "$EX" -o "$T/sb.pfm" --pbrt-scene "$T/mlt.pbrt" --splat-scale 0.01
# pbrt-v4 names: --sigma is the gaussian with alpha = 1 / (2 sigma^2); lanczos is sinc; xradius in a pbrt-v4 scene
"$BIN" reconstruct "$EX" -o "$T/alpha.pfm" --filter gaussian --alpha 8 -q
"$BIN" reconstruct "$EX" -o "$T/sigma.pfm" --filter gaussian --sigma 0.25 -q
n=$((n+1)); cmp -s "$T/alpha.pfm" "$T/sigma.pfm" || fail "--sigma 0.25 differs from --alpha 8"
expect 2 'excludes' -- "$BIN" reconstruct "$EX" -o "$T/a.pfm" --filter gaussian --sigma 1 --alpha 2
expect 2 '--sigma applies to the gaussian filter, not mitchell' -- "$BIN" reconstruct "$EX" -o "$T/a.pfm" --filter mitchell --sigma 1
"$BIN" reconstruct "$EX" -o "$T/sinc.pfm" --filter sinc --tau 2 -q
"$BIN" reconstruct "$EX" -o "$T/lanczos.pfm" --filter lanczos --tau 2 -q
n=$((n+1)); cmp -s "$T/sinc.pfm" "$T/lanczos.pfm" || fail "--filter lanczos differs from sinc"
printf 'Film "rgb" "integer xresolution" 192 "integer yresolution" 144\nPixelFilter "gaussian" "float sigma" 0.25 "float xradius" 2 "float yradius" 2\n' > "$T/v4.pbrt"
"$BIN" reconstruct "$EX" -o "$T/v4a.pfm" --filter gaussian --alpha 8 --radius 2 -q
expect 0 'pbrt-v4 syntax; .*filter gaussian radius 2 x 2 alpha 8' -- "$BIN" reconstruct "$EX" -o "$T/v4.pfm" --pbrt-scene "$T/v4.pbrt"
n=$((n+1)); cmp -s "$T/v4.pfm" "$T/v4a.pfm" || fail "a pbrt-v4 scene's gaussian differs from --alpha 8 --radius 2"
# explain: the top records of a pixel, with where they are; JSON schema; bad pixels and stdin with --top-pixels
expect 0 'pixel \(100, 70\): value .* from 65 camera samples' -- "$BIN" explain "$EX" --pixel 100 70 --filter gaussian --top 3
expect 0 '^ok 3$' -- sh -c "'$BIN' explain '$EX' --pixel 100 70 --filter gaussian --top 3 --json | python3 -c \"import json,sys; d=json.load(sys.stdin); t=d['top']; assert d['pixel']==[100,70] and len(d['value'])==3 and len(d['value_without_top'])==3; assert set(t[0])>={'index','file','offset','pFilm','L','weight','filter_weight','share'}, t[0]; assert t[0]['share']>=t[1]['share']; print('ok', len(t))\""
expect 0 '^2$' -- sh -c "'$BIN' explain '$EX' --top-pixels 2 --top 1 --json | python3 -c \"import json,sys; print(len(json.load(sys.stdin)))\""
expect 2 '--pixel 192 5 is outside the crop' -- "$BIN" explain "$EX" --pixel 192 5
expect 2 'explain: no pixel given' -- "$BIN" explain "$EX"
expect 2 'top-pixels reads the dump twice .*not from stdin' -- sh -c "cat '$EX' | '$BIN' explain - --top-pixels 1"
expect 0 'camera sample' -- sh -c "cat '$EX' | '$BIN' explain - --pixel 3 3 --top 1"
# several films in one pass: each equals its own run byte for byte (file, stdin, --partial); templates; stats per film
"$BIN" reconstruct "$EX" -o "$T/mf-{filter}-{radius}-{table}.pfm" --filter gaussian,mitchell,sinc --radius 1.5,2 --filter-table 16,exact --B 0.5 -q
for f in gaussian mitchell sinc; do for r in 1.5 2; do for t in 16 exact; do
  extra=""; [ $f = mitchell ] && extra="--B 0.5"
  "$BIN" reconstruct "$EX" -o "$T/mf-single.pfm" --filter $f --radius $r --filter-table $t $extra -q
  n=$((n+1)); cmp -s "$T/mf-single.pfm" "$T/mf-$f-$r-$t.pfm" || fail "film $f $r $t of one pass differs from its own run"
done; done; done
cat "$EX" | "$BIN" reconstruct - -o "$T/mfs-{filter}.pfm" --filter box,triangle --xradius 1.5 --yradius 1 -q
"$BIN" reconstruct "$EX" -o "$T/mfs-single.pfm" --filter triangle --xradius 1.5 --yradius 1 -q
n=$((n+1)); cmp -s "$T/mfs-single.pfm" "$T/mfs-triangle.pfm" || fail "a film of one pass from stdin differs from its own run"
"$BIN" reconstruct "$EX" -o "$T/mfp-{filter}.exr" --filter gaussian,box --partial -q
"$BIN" reconstruct "$EX" -o "$T/mfp-single.exr" --filter gaussian --partial -q
n=$((n+1)); cmp -s "$T/mfp-single.exr" "$T/mfp-gaussian.exr" || fail "a partial film of one pass differs from its own run"
expect 2 '2 films, but -o ".*mfx-\{filter\}.exr" gives two of them the name' -- "$BIN" reconstruct "$EX" -o "$T/mfx-{filter}.exr" --filter gaussian --radius 1,2
expect 2 '--alpha applies to the gaussian filter, not box \(nor the others listed\)' -- "$BIN" reconstruct "$EX" -o "$T/mfz-{filter}.pfm" --filter box,triangle --alpha 3
expect 0 "^2 mfy-gaussian-1.exr mfy-box-1.exr$" -- sh -c "'$BIN' reconstruct '$EX' -o '$T/mfy-{filter}-{radius}.exr' --filter gaussian,box --radius 1 --stats-json - -q | python3 -c \"import json,sys,os; d=json.load(sys.stdin); print(len(d['films']), *[os.path.basename(f['output']) for f in d['films']])\""
# the counts of each film are those of its own run (one classification by the widest footprint)
"$BIN" reconstruct "$EX" -o "$T/mfc-{filter}.pfm" --filter box,sinc --crop 0.1 0.9 0.2 0.7 --stats-json "$T/mfc.json" -q 2>/dev/null
for f in box sinc; do
  "$BIN" reconstruct "$EX" -o "$T/mfc-single.pfm" --filter $f --crop 0.1 0.9 0.2 0.7 --stats-json "$T/mfc-$f.json" -q 2>/dev/null
  n=$((n+1))
  python3 -c "
import json, sys
films = {f['settings']['filter']['name']: f for f in json.load(open(sys.argv[1]))['films']}
one = json.load(open(sys.argv[2]))
a, b = films[sys.argv[3]]['counts'], one['counts']
sys.exit(0 if a == b and a['samples_out_of_reach'] > 0 else 1)" "$T/mfc.json" "$T/mfc-$f.json" $f || fail "film $f of one pass counts differently from its own run"
done
expect 2 'explain takes one filter' -- "$BIN" explain "$EX" --pixel 1 1 --filter box,gaussian
expect 2 'synth takes one filter' -- "$BIN" synth constant -o "$T/sy.bin" --filter box,gaussian
# several films: a dry run reads the headers once (stdin), and checks the films' sum
expect 0 'dry run: .*box.*dry run: .*gaussian' -- sh -c "cat '$EX' | '$BIN' reconstruct - -o '$T/dr-{filter}.exr' --filter box,gaussian --dry-run 2>&1 | tr '\n' ' '"
# --precision pbrt-v3 names the file and offset of a refused record
printf 'PBRTSMP\0\1\0\0\0\x30\0\0\0\4\0\0\0\3\0\0\0\0\0\0\0\0\0\x80\x3f\0\0\0\0\0\0\x80\x3f\0\0\0\0\0\0\0\0\1\0\0\0\1\0\0\0\0\0\xc0\x3f\0\0\xc0\x3f\0\0\xc0\x7f\0\0\x80\x3f\0\0\x80\x3f\0\0\x80\x3f' > "$T/nanrep.bin"
expect 1 'nanrep.bin:56: camera sample \(record index 0' -- "$BIN" reconstruct "$T/nanrep.bin" -o "$T/nanrep.pfm" --precision pbrt-v3 --invalid error
# --reference: each film's error against a reference image
"$BIN" reconstruct "$EX" -o "$T/ref.exr" -q && "$BIN" reconstruct "$EX" -o "$T/ref.pfm" -q
expect 0 'error against .*ref.exr: RMSE 0, relMSE 0, max 0 ' -- "$BIN" reconstruct "$EX" -o "$T/same.exr" --reference "$T/ref.exr"
expect 0 '.*' -- "$BIN" reconstruct "$EX" -o "$T/refm-{filter}.pfm" --filter box,gaussian --reference "$T/ref.pfm" --stats-json "$T/refm.json" -q
# the figures against an independent computation from the written images (numpy)
expect 0 'ok' -- /usr/bin/python3 -c "
import json, numpy as np
def pfm(p):
    b = open(p, 'rb').read(); parts = b.split(b'\n', 3); w, h = map(int, parts[1].split())
    return np.frombuffer(parts[3], '<f4').reshape(h, w, 3)[::-1].astype(np.float64)
d = json.load(open('$T/refm.json')); r = pfm('$T/ref.pfm')
assert d['films'][0]['error']['rmse'] == 0 and d['films'][0]['error']['max_abs'] == 0
a = pfm('$T/refm-gaussian.pfm'); e = d['films'][1]['error']
rmse = np.sqrt(np.mean((a - r) ** 2)); rel = np.mean((a - r) ** 2 / (r ** 2 + 1e-2)); mx = np.abs(a - r).max()
assert e['values'] == a.size and e['rmse'] > 0, e
assert abs(e['rmse'] - rmse) <= 1e-9 * rmse and abs(e['rel_mse'] - rel) <= 1e-9 * rel and e['max_abs'] == mx, (e, rmse, rel, mx)
print('ok')"
printf 'PF\n4 4\n-1.0\n' > "$T/ref4.pfm"; head -c 192 /dev/zero >> "$T/ref4.pfm"
expect 4 'cannot judge: .*ref4.pfm: the reference is 4 x 4, the film' -- "$BIN" reconstruct "$EX" -o "$T/r4.exr" --reference "$T/ref4.pfm"
[ ! -e "$T/r4.exr" ] || fail "--reference of another size left an output"
printf 'PF\n192 144\n-1.0\n' > "$T/short.pfm"; head -c 1000 /dev/zero >> "$T/short.pfm"
expect 4 'short.pfm: PFM data ends early' -- "$BIN" reconstruct "$EX" -o "$T/r5.exr" --reference "$T/short.pfm"
expect 2 'a partial film \(--partial\) is not one' -- "$BIN" reconstruct "$EX" -o "$T/p.exr" --partial --reference "$T/ref.exr"
expect 2 'is also an input' -- "$BIN" reconstruct "$EX" -o "$T/ref.exr" --reference "$T/ref.exr"
expect 2 'expected an EXR or PFM' -- "$BIN" reconstruct "$EX" -o "$T/r6.exr" --reference "$T/ref.png"
mkfifo "$T/ref.fifo.pfm"
expect 4 'ref.fifo.pfm: the reference must be a regular file' -- "$BIN" reconstruct "$EX" -o "$T/r7.exr" --reference "$T/ref.fifo.pfm"
expect 4 'nothere.exr: cannot read the reference' -- "$BIN" reconstruct "$EX" -o "$T/r8.exr" --reference "$T/nothere.exr"
# Version-2 recordings of the patched pbrt-v3 (contrib/pbrt-v3: the settings
# record, filled from pbrt's own film, filter, sampler and integrator): with no
# filter, scale or clamp option the dump's settings are the defaults, so the
# image is the same bytes as with --pbrt-scene, and --precision pbrt-v3 alone
# gives pbrt-v3's .pfm byte for byte (as test_parity does for the options of the
# manifest).
REC=$SRC/tests/data/pbrt-v3-recorded
for c in b-mitchell-crop c-bdpt-clamp-scale; do
  expect 0 'format: +pbrt sample dump v2' -- "$BIN" info "$REC/$c-v2.bin"
  expect 0 'camera samples' -- "$BIN" reconstruct "$REC/$c-v2.bin" -o "$T/$c-v2-dump.pfm"
  expect 0 'camera samples' -- "$BIN" reconstruct "$REC/$c-v2.bin" --pbrt-scene "$REC/$c.pbrt" -o "$T/$c-v2-scene.pfm"
  n=$((n+1)); cmp -s "$T/$c-v2-dump.pfm" "$T/$c-v2-scene.pfm" || fail "$c-v2.bin: its own settings and --pbrt-scene $c.pbrt give different images"
  expect 0 'camera samples' -- "$BIN" reconstruct "$REC/$c-v2.bin" --precision pbrt-v3 -o "$T/$c-v2-replay.pfm"
  n=$((n+1)); cmp -s "$T/$c-v2-replay.pfm" "$REC/$c-v2.pfm" || fail "$c-v2.bin --precision pbrt-v3 (its own settings) is not pbrt-v3's $c-v2.pfm"
done
# oiiotool's and idiff's manners: "did you mean" for an option, the program named in usage lines, help --help
expect 2 'not expected: --threds; did you mean "--threads"\?' -- "$BIN" reconstruct "$EX" -o "$T/a.exr" --threds 2
expect 2 'did you mean "--json"\?' -- "$BIN" info "$EX" --jsno
expect 2 'did you mean "--allow-duplicates"\?' -- "$BIN" merge "$T/a.exr" -o "$T/b.exr" --allow-dup
out=$("$BIN" reconstruct "$EX" -o "$T/a.exr" --frobnicate 2>&1)
n=$((n+1)); grep -q 'did you mean' <<<"$out" && fail "--frobnicate got a suggestion: $out"
expect 0 '^Usage: pbrtfilm \[OPTIONS\] SUBCOMMAND' -- "$BIN" help
expect 0 '^Usage: pbrtfilm help \[SUBCOMMAND' -- "$BIN" help --help
expect 0 '^Usage: pbrtfilm reconstruct ' -- "$BIN" reconstruct --help
expect 0 'Examples:' -- "$BIN" help develop
# --exposure (any format) and --tonemap (8-bit only), recorded in the metadata
"$BIN" reconstruct "$EX" -o "$T/e0.pfm" --filter gaussian -q
"$BIN" reconstruct "$EX" -o "$T/e1.pfm" --filter gaussian -q --exposure 1
"$BIN" reconstruct "$EX" -o "$T/rh.png" --filter gaussian -q --tonemap reinhard
"$BIN" reconstruct "$EX" -o "$T/cl.png" --filter gaussian -q
oiiotool "$T/rh.png" -o "$T/rh.ppm" && oiiotool "$T/cl.png" -o "$T/cl.ppm"
n=$((n+1))
python3 - "$T" <<'PY' || fail "--exposure 1 is not twice the value, or --tonemap reinhard is not sRGB(x / (1 + x))"
import struct, sys
t = sys.argv[1]
def pfm(p):
    d = open(p, "rb").read(); parts = d.split(b"\n", 3); w, h = map(int, parts[1].split())
    e = "<" if float(parts[2]) < 0 else ">"
    v = struct.unpack(e + "%df" % (w * h * 3), parts[3][: w * h * 12])
    return [x for y in range(h - 1, -1, -1) for x in v[y * w * 3:(y + 1) * w * 3]]  # top row first
def ppm(p):  # binary 8-bit P6, top row first
    d = open(p, "rb").read(); parts = d.split(maxsplit=4)
    assert parts[0] == b"P6" and parts[3] == b"255"
    return list(parts[4][: int(parts[1]) * int(parts[2]) * 3])
def srgb8(v):
    v = min(max(v, 0.0), 1.0)
    g = 12.92 * v if v <= 0.0031308 else 1.055 * v ** (1 / 2.4) - 0.055
    return int(min(255.0, max(0.0, 255.0 * g + 0.5)))
e0, e1, rh, cl = pfm(t + "/e0.pfm"), pfm(t + "/e1.pfm"), ppm(t + "/rh.ppm"), ppm(t + "/cl.ppm")
assert len(e0) == len(e1) == len(rh) and any(x > 0 for x in e0)
assert all(b == 2 * a for a, b in zip(e0, e1)), "exposure 1"
bright = [i for i, x in enumerate(e0) if 1.5 < x < 50]  # reinhard keeps them below 255
assert bright, "no value above 1 to tone map"
got = rh
off = [i for i, x in enumerate(e0) if abs(got[i] - srgb8(x / (1 + x))) > 1]
assert not off, ("reinhard", off[:5])
assert all(got[i] < 255 for i in bright) and all(cl[i] == 255 for i in bright), "clamp vs reinhard"
PY
expect 0 'pbrtfilm:tonemap: "reinhard"' -- iinfo -v "$T/rh.png"
expect 0 'pbrtfilm:exposure: "0"' -- iinfo -v "$T/rh.png"
"$BIN" reconstruct "$EX" -o "$T/e1.exr" -q --exposure 1.5
expect 0 'pbrtfilm:exposure: "1.5"' -- iinfo -v "$T/e1.exr"
out=$(iinfo -v "$T/e1.exr"); n=$((n+1)); grep -q 'pbrtfilm:tonemap' <<<"$out" && fail "an EXR records a tone curve"
out=$(iinfo -v "$T/cl.png"); n=$((n+1)); grep -q 'pbrtfilm:exposure\|pbrtfilm:tonemap' <<<"$out" && fail "metadata of options not given"
expect 2 '--tonemap applies to display-referred \(8-bit\) output such as PNG, not EXR' -- "$BIN" reconstruct "$EX" -o "$T/x.exr" --tonemap aces
expect 2 '--tonemap applies to .* not PFM' -- "$BIN" reconstruct "$EX" -o "$T/x.pfm" --tonemap clamp
expect 2 'tonemap' -- "$BIN" reconstruct "$EX" -o "$T/x.png" --tonemap filmic
expect 2 '--exposure must be a finite number' -- "$BIN" reconstruct "$EX" -o "$T/x.png" --exposure nan
expect 2 '--exposure and --tonemap apply to a developed image' -- "$BIN" reconstruct "$EX" -o "$T/x.exr" --partial --exposure 1
# develop PARTIAL: the image of the run that wrote the partial film, byte for byte (merge's code and options)
"$BIN" reconstruct "$EX" -o "$T/dv-part.exr" --filter gaussian --partial -q
expect 0 "developed partial film .*dv-part.exr \(116032 camera samples, 0 splats\) -> .*dv.pfm" -- "$BIN" develop "$T/dv-part.exr" -o "$T/dv.pfm"
n=$((n+1)); cmp -s "$T/dv.pfm" "$T/e0.pfm" || fail "develop differs from reconstruct's own image"
expect 0 '' -- "$BIN" develop "$T/dv-part.exr" -o "$T/dv1.pfm" --exposure 1 -q
n=$((n+1)); cmp -s "$T/dv1.pfm" "$T/e1.pfm" || fail "develop --exposure 1 differs from reconstruct --exposure 1"
expect 0 '' -- "$BIN" develop "$T/dv-part.exr" -o "$T/dv.png" --tonemap reinhard -q
expect 0 'PASS' -- "$BIN" compare "$T/dv.png" "$T/rh.png" --fail-max 0
expect 0 '' -- "$BIN" merge "$T/dv-part.exr" -o "$T/mg.png" --tonemap reinhard -q
expect 0 'PASS' -- "$BIN" compare "$T/mg.png" "$T/rh.png" --fail-max 0
expect 3 'FAIL' -- "$BIN" compare "$T/mg.png" "$T/cl.png" --fail-max 0
expect 2 'partial: At Most 1' -- "$BIN" develop "$T/dv-part.exr" "$T/dv-part.exr" -o "$T/dv2.exr"
expect 2 'not expected: --partial' -- "$BIN" develop "$T/dv-part.exr" -o "$T/dv2.exr" --partial
expect 2 '--tonemap applies' -- "$BIN" develop "$T/dv-part.exr" -o "$T/dv2.exr" --tonemap aces
expect 1 'e1.exr' -- "$BIN" develop "$T/e1.exr" -o "$T/dv3.exr"
# info IMAGE: statistics as oiiotool --stats, told from a dump by its content
"$BIN" reconstruct "$EX" -o "$T/crop.exr" --crop 0.25 0.75 0.25 0.75 -q
expect 0 '^image: .*crop.exr' -- "$BIN" info "$T/crop.exr"
expect 0 'data window: +x \[48, 144\) y \[36, 108\) \(96 x 72\)' -- "$BIN" info "$T/crop.exr"
expect 0 'display window: +x \[0, 192\) y \[0, 144\) \(192 x 144\)' -- "$BIN" info "$T/crop.exr"
expect 0 'pbrtfilm:samples: 116032' -- "$BIN" info "$T/crop.exr"
expect 0 'partial film: +yes' -- "$BIN" info "$T/dv-part.exr"
out=$("$BIN" info "$T/crop.exr"); n=$((n+1)); grep -q 'partial film' <<<"$out" && fail "an image said to be a partial film"
cp "$T/e0.pfm" "$T/e0-copy.dat"  # an image by its content, whatever its name
n=$((n+1))
python3 - "$T" "$BIN" <<'PY' || fail "info --json of an image: wrong statistics"
import json, struct, subprocess, sys, math
t, binary = sys.argv[1], sys.argv[2]
d = open(t + "/e0.pfm", "rb").read(); parts = d.split(b"\n", 3); w, h = map(int, parts[1].split())
v = struct.unpack("<%df" % (w * h * 3), parts[3][: w * h * 12])
v = list(v); v[5] = float("nan"); v[9] = float("inf"); v[13] = float("-inf")
open(t + "/nan.pfm", "wb").write(b"PF\n%d %d\n-1.000000\n" % (w, h) + struct.pack("<%df" % len(v), *v))
j = json.loads(subprocess.run([binary, "info", t + "/nan.pfm", t + "/e0-copy.dat", t + "/dv-part.exr", "--json"],
                              check=True, capture_output=True).stdout)
a, b, p = j
assert a["schema"] == b["schema"] == p["schema"] == "pbrtfilm-image-info/1"
assert a["size"] == [w, h] and a["nan"] == 1 and a["inf"] == 2 and [c["name"] for c in a["channels"]] == ["R", "G", "B"]
for c in range(3):
    ch = [x for x in v[c::3] if math.isfinite(x)]
    s = a["channels"][c]
    assert s["min"] == min(ch) and s["max"] == max(ch) and abs(s["mean"] - sum(ch) / len(ch)) <= 1e-9 * abs(s["mean"]), (c, s)
    assert s["finite"] == len(ch)
assert b["nan"] == 0 and b["channels"][0]["finite"] == w * h and not b["partial_film"]
assert p["partial_film"] and p["metadata"]["pbrtfilm:partial"]
PY
printf 'not an image, not a dump' > "$T/junk.dat"
expect 1 'junk.dat:0: wrong magic' -- "$BIN" info "$T/junk.dat"
expect 2 'info --total reads dumps as one stream; .*crop.exr is not a dump' -- "$BIN" info "$EX" "$T/crop.exr" --total
expect 0 'camera samples: +116032' -- "$BIN" info "$EX"
echo "$((n - fails))/$n CLI checks passed"
[ "$fails" = 0 ]
