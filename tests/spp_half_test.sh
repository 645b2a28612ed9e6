#!/usr/bin/env bash
# --spp K and the half buffers (docs/ERROR_ESTIMATE.md), against an
# independent selection: the same records picked in Python (first K samples
# of each pixel in dump order; even and odd indices) written as dumps of their
# own and reconstructed plainly, which must give the same bits.
#   spp_half_test.sh PBRTFILM SOURCE_DIR
set -u
P=$1; SRC=$2
. "$SRC/tests/test_lib.sh"
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
export PYTHONPATH="$SRC/python${PYTHONPATH:+:$PYTHONPATH}"
PY=${PBRTFILM_PYTHON3:-/usr/bin/python3}
cd "$T"

# pick.py IN OUT MODE K: MODE first (index < K), even, odd (index parity)
cat > pick.py <<'PYEOF'
import sys, numpy as np, pbrtfilm as pf
src, out, mode, k = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
h = pf.read_header(src)
count = {}
w = pf.DumpWriter(out, h.resolution, h.crop_window)
for kind, recs in pf.read_dump(src):
    if kind != "samples":
        continue
    keep = np.zeros(len(recs), bool)
    px = np.floor(recs["pFilm"][:, 0]); py = np.floor(recs["pFilm"][:, 1])
    for i in range(len(recs)):
        key = (float(px[i]), float(py[i]))
        idx = count.get(key, 0); count[key] = idx + 1
        keep[i] = idx < k if mode == "first" else (idx % 2 == (0 if mode == "even" else 1))
    sel = recs[keep]
    w.add_samples(sel["pFilm"], sel["L"], sel["weight"])
w.close()
PYEOF

same() {  # same A B: bit for bit
  n=$((n+1))
  local out; out=$("$P" compare "$1" "$2" --fail-max 0 2>&1) || { fail "$1 differs from $2: $out"; }
}

for order in tile random; do
  "$P" synth zoneplate -o zp-$order.bin --resolution 32 24 --spp 12 --sampling random --order $order --seed 3 -q
done
"$P" synth edge -o edge.bin --resolution 32 24 --spp 12 --seed 5 -q   # stratified: the selection does not care

for d in zp-tile zp-random edge; do
  "$P" reconstruct $d.bin -o $d-full.exr --filter gaussian -q
  # --spp N (and beyond) is the plain image, in every precision
  for prec in double float pbrt-v3; do
    "$P" reconstruct $d.bin -o a.pfm --filter gaussian --precision $prec -q
    "$P" reconstruct $d.bin -o b.pfm --filter gaussian --precision $prec --spp 12 -q
    "$P" reconstruct $d.bin -o c.pfm --filter gaussian --precision $prec --spp 100 -q
    same b.pfm a.pfm; same c.pfm a.pfm
  done
  for k in 1 3 8; do
    $PY pick.py $d.bin first-$k.bin first $k || fail "pick.py $d $k"
    for f in box mitchell; do
      "$P" reconstruct first-$k.bin -o want.exr --filter $f -q
      # any thread count and chunk size gives the same selection
      for run in "--threads 1" "--threads 2 --chunk-records 777" "--threads 3 --chunk-records 4096"; do
        "$P" reconstruct $d.bin -o got.exr --filter $f --spp $k $run -q
        same got.exr want.exr
      done
    done
    # the K-spp image is not the full one
    "$P" reconstruct $d.bin -o got.exr --filter gaussian --spp $k -q
    expect 3 "FAIL" -- "$P" compare got.exr $d-full.exr --fail-max 0
    # the pbrt-v3 replay takes it too (its blocks differ from the picked dump's: only check it runs and counts)
    expect 0 "--spp $k: the first $k camera samples" -- "$P" reconstruct $d.bin -o r.pfm --filter gaussian --precision pbrt-v3 --spp $k
  done
  # a multi-film run: each film as in its own run
  "$P" reconstruct $d.bin -o "multi-{filter}.exr" --filter box,sinc --spp 3 -q
  $PY pick.py $d.bin first-3.bin first 3
  for f in box sinc; do
    "$P" reconstruct first-3.bin -o want.exr --filter $f -q
    same multi-$f.exr want.exr
  done
  # half buffers: half0 = the even samples' image, half1 = the odd ones'; R, G, B unchanged
  $PY pick.py $d.bin even.bin even 0; $PY pick.py $d.bin odd.bin odd 0
  for f in triangle sinc; do
    for th in 1 2; do
      "$P" reconstruct $d.bin -o h.exr --filter $f --aov half,variance --threads $th -q
      oiiotool --info -v h.exr | grep -q "channel list: R, G, B, variance, half0.R, half0.G, half0.B, half1.R, half1.G, half1.B, variance.R, variance.G, variance.B" ||
        fail "channels of --aov half,variance: $(oiiotool --info -v h.exr | grep 'channel list')"
      n=$((n+1))
      oiiotool h.exr --ch half0.R,half0.G,half0.B --chnames R,G,B -o h0.exr
      oiiotool h.exr --ch half1.R,half1.G,half1.B --chnames R,G,B -o h1.exr
      oiiotool h.exr --ch R,G,B -o hf.exr
      "$P" reconstruct even.bin -o e.exr --filter $f -q; "$P" reconstruct odd.bin -o o.exr --filter $f -q
      "$P" reconstruct $d.bin -o plain.exr --filter $f -q
      same h0.exr e.exr; same h1.exr o.exr; same hf.exr plain.exr
    done
  done
  # half buffers of the K-spp image: the first K samples' even and odd ones
  "$P" reconstruct $d.bin -o h.exr --filter box --aov half --spp 8 -q
  $PY pick.py first-8.bin even8.bin even 0
  "$P" reconstruct even8.bin -o e.exr --filter box -q
  oiiotool h.exr --ch half0.R,half0.G,half0.B --chnames R,G,B -o h0.exr
  same h0.exr e.exr
done

# --estimate-error: in the stats, no channel written; identical for any --threads
"$P" reconstruct zp-random.bin -o est.exr --filter gaussian --estimate-error --stats-json s1.json --threads 1 -q
"$P" reconstruct zp-random.bin -o est2.exr --filter gaussian --estimate-error --stats-json s2.json --threads 2 -q
n=$((n+1))
$PY - s1.json s2.json <<'PYEOF' || fail "--estimate-error stats"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
e = a["error_estimate"]
assert e["estimator"] == "half-buffers" and e["rmse"] > 0 and e["values"] == 32 * 24 * 3, e
assert abs(e["rmse"] ** 2 - e["mse"]) <= 1e-12 * e["mse"], e
assert e == b["error_estimate"], (e, b["error_estimate"])
assert a["spp"] is None and a["settings"]["aov"] == []
PYEOF
oiiotool --info -v est.exr | grep -q "channel list: R, G, B$" || fail "--estimate-error wrote channels"
"$P" reconstruct zp-random.bin -o x.exr --filter gaussian --stats-json s3.json -q
n=$((n+1)); $PY -c "import json,sys; d=json.load(open('s3.json')); sys.exit(d['error_estimate'] is not None or d['spp'] is not None)" ||
  fail "error_estimate/spp not null without the options"
# one sample per pixel: no estimate, said so
"$P" reconstruct zp-random.bin -o x.exr --filter gaussian --spp 1 --estimate-error --stats-json s4.json -q
n=$((n+1)); $PY -c "import json,sys; e=json.load(open('s4.json'))['error_estimate']; sys.exit(not (e['rmse'] is None and 'half 1 is empty' in e['unavailable']))" ||
  fail "--spp 1 --estimate-error: $(cat s4.json | grep -A8 error_estimate)"

# splats: a K/N share, at N/K times the splat scale
cat > splats.py <<'PYEOF'
import sys, numpy as np, pbrtfilm as pf
rng = np.random.default_rng(1)
settings = {"renderer": {"name": "test", "version": "1"}, "samples_per_pixel": 4, "splat_scale": 0.25} if sys.argv[2] == "n" else None
w = pf.DumpWriter(sys.argv[1], (8, 8), settings=settings) if settings else pf.DumpWriter(sys.argv[1], (8, 8))
p = np.stack(np.meshgrid(np.arange(8), np.arange(8)), -1).reshape(-1, 2).astype(np.float32)
for s in range(4):
    w.add_samples(p + rng.random(p.shape, dtype=np.float32), np.zeros((64, 3), np.float32))
    w.add_splats(p + 0.5, np.full((64, 3), 1.0, np.float32))
w.close()
PYEOF
$PY splats.py sp.bin n && $PY splats.py spnone.bin x || fail "splats.py"
"$P" reconstruct sp.bin -o sp.pfm --spp 1 --stats-json sp.json -q
n=$((n+1))
$PY - sp.json <<'PYEOF' || fail "--spp 1 splat share: $(grep -A9 '"spp"' sp.json)"
import json, sys
d = json.load(open(sys.argv[1]))
s = d["spp"]
assert s["dump_spp"] == 4 and s["splat_scale_factor"] == 4 and s["splat_scale"] == 1.0, s
assert d["counts"]["splats"] == 64 and s["splats_left_out"] == 192, (d["counts"], s)
PYEOF
# with the share and the scale, the splats' sum over the image is the full image's (every splat the same here)
"$P" reconstruct sp.bin -o full.pfm -q
n=$((n+1))
$PY - sp.pfm full.pfm <<'PYEOF' || fail "--spp 1: the splats' total"
import sys, numpy as np
def pfm(p):
    b = open(p, "rb").read().split(b"\n", 3)
    return np.frombuffer(b[3], "<f4")
a, f = pfm(sys.argv[1]), pfm(sys.argv[2])
assert abs(f.mean() - 1) < 1e-6 and abs(a.mean() - 1) < 1e-6 and (a != f).any(), (a.mean(), f.mean())
PYEOF
expect 2 "--spp: .*splats.*samples per pixel" -- "$P" reconstruct spnone.bin -o x.exr --spp 2
printf 'Film "image" "integer xresolution" [ 8 ] "integer yresolution" [ 8 ]\nSampler "random" "integer pixelsamples" [ 4 ]\nIntegrator "bdpt"\nWorldBegin\nWorldEnd\n' > s.pbrt
expect 0 "splats at splat scale 0.5" -- "$P" reconstruct spnone.bin -o x.exr --spp 2 --pbrt-scene s.pbrt

# a record refused by a policy is named by its own place and stream index, the records left out counted
cat > j.json <<'JEOF'
{"format": "pbrt-samples", "version": 1, "resolution": [4, 3], "crop_window": [0, 1, 0, 1], "color": "rgb",
 "samples": [
  {"pFilm": [0.5, 0.5], "L": [1, 0, 0], "weight": 1},
  {"pFilm": [0.6, 0.5], "L": [1, 0, 0], "weight": 1},
  {"pFilm": [0.7, 0.5], "L": [1, 0, 0], "weight": 1},
  {"pFilm": [1.5, 0.5], "L": [1, 0, 0], "weight": -1},
  {"pFilm": [1.6, 0.5], "L": [1, 0, 0], "weight": -1}]}
JEOF
expect 1 "j.json: samples\[3\]: camera sample \(record index 3," -- "$P" reconstruct j.json -o x.exr --spp 1 --negative error
expect 1 "j.json: samples\[3\]: camera sample \(record index 3," -- "$P" reconstruct j.json -o x.pfm --spp 1 --negative error --precision pbrt-v3
# a refused record beyond the first K is left out before any policy sees it
sed 's/"pFilm": \[1.5, 0.5\], "L": \[1, 0, 0\], "weight": -1/"pFilm": [1.5, 0.5], "L": [1, 0, 0], "weight": 1/' j.json > j2.json
expect 0 "" -- "$P" reconstruct j2.json -o x.exr --spp 1 --negative error -q
expect 1 "samples\[4\]: camera sample \(record index 4," -- "$P" reconstruct j2.json -o x.exr --spp 2 --negative error
"$P" reconstruct j.json -o x.exr --spp 1 --stats-json jj.json -q
n=$((n+1)); $PY -c "import json,sys; d=json.load(open('jj.json')); c=d['counts']; sys.exit(not (c['samples']==2 and c['samples_invalid']['negative']['first']==[3] and d['spp']['samples_left_out']==3))" ||
  fail "--spp 1 counts: $(grep -A12 '"counts"' jj.json | head -14)"

# usage errors name the option
expect 2 "--spp" -- "$P" reconstruct zp-tile.bin -o x.exr --spp 0
expect 2 "--spp" -- "$P" reconstruct zp-tile.bin -o x.exr --spp 2 --partial
expect 2 "--aov" -- "$P" reconstruct zp-tile.bin -o x.png --aov half
expect 2 "--aov" -- "$P" reconstruct zp-tile.bin -o x.exr --aov half --partial
expect 2 "--precision pbrt-v3" -- "$P" reconstruct zp-tile.bin -o x.exr --aov half --precision pbrt-v3
expect 2 "--estimate-error" -- "$P" reconstruct zp-tile.bin -o x.exr --estimate-error --precision pbrt-v3
expect 2 "--estimate-error" -- "$P" reconstruct zp-tile.bin -o x.exr --estimate-error --partial

echo "spp_half: $n checks, $fails failures"
[ "$fails" = 0 ]
