#!/usr/bin/env bash
# pbrtfilm bench (docs/STATS.md "bench --json"): the cross product's rows,
# their errors against a reference, against the dump's full image and from
# the half-buffer estimate, the render's own row, the Pareto marks, JSON /
# CSV / PNG outputs, and its refusals. Small dumps; no timing is asserted.
#   bench_test.sh PBRTFILM SOURCE_DIR
set -u
BIN=$(readlink -f "$1"); SRC=$(cd "$2" && pwd)
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
. "$(dirname "$0")/test_lib.sh"
cd "$T"
PY=/usr/bin/python3
R=$SRC/tests/data/pbrt-v3-recorded

# ------------------------------------------- a synthetic scene, its exact image
"$BIN" synth zoneplate -o zp.bin --resolution 48 32 --spp 64 --seed 3 -q || fail "synth"
"$BIN" synth zoneplate --resolution 48 32 --reference zp-ref.exr --filter gaussian >/dev/null || fail "synth --reference"
expect 0 'pbrtfilm bench: 8 configurations' -- "$BIN" bench zp.bin --reference zp-ref.exr --filter box,gaussian \
  --spp 1,4,16,all --repeat 1 --threads 2 --json zp.json --csv zp.csv --plot zp.png
$PY - zp.json zp.csv <<'PY' || fail "zoneplate: rows"
import csv, json, sys
d = json.load(open(sys.argv[1]))
assert d["schema"] == "pbrtfilm-bench/1" and d["reference"].endswith("zp-ref.exr"), d["reference"]
rows = d["rows"]
assert len(rows) == 8, len(rows)
need = ["filter", "radius", "spp", "wall_s", "rmse", "rel_mse", "psnr", "rmse_estimate", "pareto", "render"]
for r in rows:
    for k in need:
        assert k in r, k
    assert r["rmse"] is not None and r["rmse"] > 0 and r["error_against"] == "reference", r
    # the estimate needs two samples a pixel (one in each half)
    assert (r["rmse_estimate"] is None) == (r["spp_limit"] == 1), r
    assert r["rmse_estimate"] is None or r["rmse_estimate"] > 0, r
    assert r["wall_s"] > 0 and r["wall_min_s"] <= r["wall_s"], r
# sorted by time; at least one row on the front, the fastest one among them
assert [r["wall_s"] for r in rows] == sorted(r["wall_s"] for r in rows)
assert rows[0]["pareto"]
# the errors fall as spp grows, for each filter
for f in ("box", "gaussian"):
    e = [r["rmse"] for r in sorted((r for r in rows if r["filter"] == f), key=lambda r: r["spp_limit"] or 1e9)]
    assert e == sorted(e, reverse=True) and e[0] > 2 * e[-1], (f, e)
# CSV: the same rows
c = list(csv.DictReader(open(sys.argv[2])))
assert len(c) == 8 and set(need) - {"radius"} <= set(c[0].keys())
assert sorted(float(r["rmse"]) for r in c) == sorted(r["rmse"] for r in rows)
PY
n=$((n+1)); [ "$(head -c 8 zp.png | od -An -tx1 | tr -d ' ')" = 89504e470d0a1a0a ] || fail "--plot: not a PNG"
n=$((n+1)); [ "$(stat -c %s zp.png)" -gt 10000 ] || fail "--plot: a PNG of $(stat -c %s zp.png) bytes"

# Without a reference: the rows with fewer spp against the dump's full image,
# every row with the estimate; the table says so.
expect 0 'against the dump.s full image' -- "$BIN" bench zp.bin --filter gaussian --spp 4,16,all --repeat 1 --json noref.json
$PY - noref.json <<'PY' || fail "no reference: rows"
import json, sys
rows = json.load(open(sys.argv[1]))["rows"]
# the three asked for, and the render's own: synth records a box filter
assert len(rows) == 4 and [r["filter"] for r in rows if r["render"]] == ["box"], rows
for r in rows:
    assert r["rmse_estimate"] is not None and r["rmse_estimate"] > 0, r
    if r["spp_limit"] is None:
        assert r["rmse"] is None and r["error_against"] is None, r
    else:
        assert r["rmse"] > 0 and r["error_against"] == "full dump image", r
PY

# ----------------------------------- a real pbrt-v3 render, pbrt's image as the reference
# The render's own configuration is a row (R); its pbrt-v3 replay of every
# sample is pbrt's image: error 0. Fewer samples, more error.
# (pbrt-v3 writes the crop: a PFM of the crop's size is taken as the crop.)
expect 0 '^\*?R +mitchell B=0.2 C=0.4 +2 +16 +pbrt-v3 +16 \(all\)' -- "$BIN" bench "$R/b-mitchell-crop.bin" \
  --pbrt-scene "$R/b-mitchell-crop.pbrt" --reference "$R/b-mitchell-crop.pfm" --precision double,pbrt-v3 \
  --spp 2,8,all --repeat 1 --json real.json
$PY - real.json <<'PY' || fail "pbrt-v3 case: rows"
import json, sys
rows = json.load(open(sys.argv[1]))["rows"]
assert len(rows) == 6, len(rows)
own = [r for r in rows if r["render"]]
assert len(own) == 1 and own[0]["precision"] == "pbrt-v3" and own[0]["spp"] == 16, own
assert own[0]["filter_description"] == "mitchell radius 2 x 2 B 0.2 C 0.4", own
v3 = {r["spp_limit"]: r for r in rows if r["precision"] == "pbrt-v3"}
assert v3[None]["rmse"] == 0 and v3[None]["psnr"] is None, v3[None]
assert v3[2]["rmse"] > v3[8]["rmse"] > 0, (v3[2]["rmse"], v3[8]["rmse"])
assert all(r["rmse_estimate"] is None for r in v3.values())  # pbrt-v3's film has no half buffers
e = {r["spp_limit"]: r["rmse"] for r in rows if r["precision"] == "double"}
assert e[2] > e[8] > e[None] > 0, e
PY
# reconstruct --reference takes pbrt-v3's cropped PFM as the crop too: the
# replay is pbrt's image, to the bit
expect 0 'RMSE 0, relMSE 0, max 0 ' -- "$BIN" reconstruct "$R/b-mitchell-crop.bin" --pbrt-scene "$R/b-mitchell-crop.pbrt" \
  --precision pbrt-v3 -o v3.pfm --reference "$R/b-mitchell-crop.pfm" --fail-max 0
# bdpt: splats keep their share under --spp
expect 0 'pbrtfilm bench: 2 configurations' -- "$BIN" bench "$R/c-bdpt-clamp-scale.bin" \
  --pbrt-scene "$R/c-bdpt-clamp-scale.pbrt" --spp 4,all --repeat 1 --json bdpt.json
$PY - bdpt.json <<'PY' || fail "bdpt: rows"
import json, sys
rows = json.load(open(sys.argv[1]))["rows"]
assert all(r["render"] == (r["spp_limit"] is None) for r in rows), rows
four = [r for r in rows if r["spp_limit"] == 4][0]
assert four["rmse"] > 0 and four["error_against"] == "full dump image", four
PY

# What cannot be made is left out and said; nothing that can be made is lost.
expect 0 'left out: box r0.5 texact pbrt-v3: --precision pbrt-v3 uses' -- "$BIN" bench zp.bin --filter box \
  --filter-table 16,exact --precision double,pbrt-v3 --repeat 1
# ----------------------------------------------------------------- refusals
expect 2 'give files, not stdin' -- sh -c "'$BIN' bench - --filter box < zp.bin"
expect 2 '--precision' -- "$BIN" bench zp.bin --filter box --precision quad
expect 2 '--spp: expected' -- "$BIN" bench zp.bin --filter box --spp 0
expect 1 'nothere.bin' -- "$BIN" bench nothere.bin --filter box
"$BIN" synth zoneplate --resolution 40 32 --reference small-ref.exr --filter box >/dev/null
expect 4 'small-ref.exr' -- "$BIN" bench zp.bin --filter box --reference small-ref.exr --repeat 1
# no gnuplot: exit 1, no PNG, and no other output either (it is checked first)
mkdir nognuplot
expect 1 'gnuplot' -- env PATH="$T/nognuplot" "$BIN" bench zp.bin --filter box --repeat 1 --plot np.png --json np.json
n=$((n+1)); [ ! -e np.png ] && [ ! -e np.json ] || fail "no gnuplot: an output was left"
n=$((n+1)); ls | grep -q 'pbrtfilm-tmp' && fail "a temporary file was left"
# --plot, --json and --csv go through checked output files: a symbolic link
# writes its target and stays a link, a missing folder fails before the work
touch target.png; ln -s target.png link.png
expect 0 'pbrtfilm bench' -- "$BIN" bench zp.bin --filter box --spp 4 --repeat 1 --plot link.png
n=$((n+1)); [ -L link.png ] && [ "$(head -c 4 target.png | od -An -c | tr -d ' ')" = '211PNG' ] || fail "--plot onto a link"
expect 1 'nofolder' -- "$BIN" bench zp.bin --filter box --spp 4 --repeat 1 --plot nofolder/b.png
# A signal while gnuplot draws (a gnuplot that signals its parent): exit
# 128 + 15, and nothing is left, here or in /tmp
mkdir -p sig; printf '#!/bin/sh\nkill -TERM $PPID\nexec sleep 0.2\n' > sig/gnuplot; chmod +x sig/gnuplot
before=$(ls -d /tmp/pbrtfilm-plot-* 2>/dev/null | wc -l)
expect 143 '' -- env PATH="$T/sig:$PATH" "$BIN" bench zp.bin --filter box --spp 4 --repeat 1 -q --plot s.png --json s.json
n=$((n+1)); [ ! -e s.png ] && [ ! -e s.json ] && ! ls | grep -q 'pbrtfilm-tmp\|\.tmp' || fail "a signal left files: $(ls)"
n=$((n+1)); [ "$(ls -d /tmp/pbrtfilm-plot-* 2>/dev/null | wc -l)" = "$before" ] || fail "a signal left a folder in /tmp"
# --json - is the only thing on stdout; the scene file is an input
"$BIN" bench zp.bin --filter box --spp 4 --repeat 1 --json - 2>/dev/null | $PY -m json.tool >/dev/null || fail "--json - is not JSON alone"
n=$((n+1))
cp "$R/b-mitchell-crop.pbrt" scene.pbrt
expect 2 'scene.pbrt' -- "$BIN" bench "$R/b-mitchell-crop.bin" --pbrt-scene scene.pbrt --spp 4 --repeat 1 --json scene.pbrt
expect 2 'scene.pbrt' -- "$BIN" reconstruct "$R/b-mitchell-crop.bin" --pbrt-scene scene.pbrt -o x.pfm --stats-json scene.pbrt
n=$((n+1)); cmp -s scene.pbrt "$R/b-mitchell-crop.pbrt" || fail "the scene file was overwritten"
# a FIFO input is refused at once (each configuration reads the inputs again)
mkfifo in.fifo
expect 2 'in.fifo: bench reads its inputs once per configuration' -- "$BIN" bench in.fifo --filter box
# a reference with nothing finite: cannot judge (exit 4), as reconstruct --reference
$PY -c "
import struct, sys
w, h = 48, 32
sys.stdout.buffer.write(b'PF\n%d %d\n-1.0\n' % (w, h) + struct.pack('<f', float('nan')) * (w * h * 3))" > nan.pfm
expect 4 'nan.pfm: nothing comparable' -- "$BIN" bench zp.bin --filter box --spp 4 --repeat 1 --reference nan.pfm
# the runs' warnings are said, also under -q
expect 0 "warning: .*out of reach" -- "$BIN" bench "$SRC/data/example.bin" --repeat 1 -q

# --spp N of two dumps of the same pixels keeps N per pixel, not every sample
"$BIN" reconstruct zp.bin zp.bin -o two.exr --filter box --spp 64 --stats-json two.json -q || fail "--spp 64 of two dumps"
n=$((n+1)); $PY - two.json <<'PY' || fail "--spp 64 of two 64-spp dumps"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["spp"]["samples_left_out"] > 0, d["spp"]
PY
# variance.R/G/B where one half is empty (1 spp): 0, as the luminance variance
"$BIN" reconstruct zp.bin -o v1.exr --filter box --spp 1 --aov half,variance -q
n=$((n+1)); oiiotool v1.exr --ch variance.R,variance.G,variance.B --printstats 2>/dev/null | grep -q 'Stats Max: 0.000000 0.000000 0.000000' ||
  fail "variance.RGB with an empty half: $(oiiotool v1.exr --ch variance.R,variance.G,variance.B --printstats | grep Max)"

echo "$n checks, $fails failures"
[ $fails = 0 ]
