#!/usr/bin/env bash
# Speed benchmark (not a test): pbrtfilm against the plain pbrt-v3 film peer
# (shared/bench/baseline.cpp) and the read floor (baseline --read), measured in
# the same run on the same dumps. Prints one table and writes it to bench/results.md.
#   scripts/bench.sh            (BENCH_DIR=/tmp/pbrtfilm-bench, REPS=3, SHARED=../shared)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
SHARED=${SHARED:-$ROOT/../shared}
B=${BENCH_DIR:-/tmp/pbrtfilm-bench}
REPS=${REPS:-3}
mkdir -p "$B"
scripts/build.sh >/dev/null
PF=$ROOT/build/pbrtfilm
g++ -O2 -std=c++17 -pthread "$SHARED/bench/baseline.cpp" -o "$B/baseline"
g++ -O2 -std=c++17 "$SHARED/bench/mkdump.cpp" -o "$B/mkdump"
[ -f "$B/hd.bin" ] || "$B/mkdump" "$B/hd.bin" 1920 1080 8 tile
[ -f "$B/hd-random.bin" ] || "$B/mkdump" "$B/hd-random.bin" 1920 1080 8 random
[ -f "$B/hd4x.bin" ] || "$B/mkdump" "$B/hd4x.bin" 1920 1080 32 tile
[ -f "$B/m1.bin" ] || "$B/mkdump" "$B/m1.bin" 350 354 8 tile      # ~1.0M samples
[ -f "$B/m1.json" ] || python3 scripts/dump2json.py "$B/m1.bin" "$B/m1.json"
# the same records with every L scaled into float denormals (x 1e-40)
[ -f "$B/m1-denormal.bin" ] || python3 - "$B/m1.bin" "$B/m1-denormal.bin" <<'PY'
import struct, sys
d = bytearray(open(sys.argv[1], "rb").read()); off = struct.unpack_from("<I", d, 12)[0]
while off + 8 <= len(d):
    k, n = struct.unpack_from("<II", d, off); off += 8
    for i in range(n):
        p = off + 24 * i
        px, py, r, g, b, w = struct.unpack_from("<6f", d, p)
        struct.pack_into("<6f", d, p, px, py, r * 1e-40, g * 1e-40, b * 1e-40, w)
    off += 24 * n
open(sys.argv[2], "wb").write(d)
PY

# median wall seconds and max RSS (MiB) of a file of "%e %M" lines
summarise() { sort -n "$1" | awk '{w[NR]=$1; m[NR]=$2} END {printf "%s %.1f\n", w[int((NR+1)/2)], m[NR]/1024}'; }
# ... over REPS runs of a command
measure() {
  local t; t=$(mktemp)
  for _ in $(seq "$REPS"); do /usr/bin/time -f "%e %M" -a -o "$t" "$@" >/dev/null 2>&1; done
  summarise "$t"
  rm -f "$t"
}
PFR="$PF reconstruct"
# The cases on hd.bin and hd-random.bin (800 MB, in the page cache together)
# are interleaved: each round runs every case once, so the machine's drift
# (10-30 % over minutes on this VM) reaches pbrtfilm and the baseline alike;
# each figure is the median of REPS rounds.
CASES=(
  "floor|$B/baseline --read $B/hd.bin"
  "g|$PFR $B/hd.bin -o $B/g.exr --filter gaussian --threads 2 -q"
  "gb|$B/baseline $B/hd.bin $B/gb.pfm gaussian 2"
  "gp|$PFR $B/hd.bin -o $B/gp.pfm --filter gaussian --threads 2 -q"
  "gz|$PFR $B/hd.bin -o $B/gz.exr --filter gaussian --threads 2 --exr-compression zip -q"
  "gk|env PBRTFILM_KERNEL=portable $PFR $B/hd.bin -o $B/gk.exr --filter gaussian --threads 2 -q"
  "gc|env PBRTFILM_LISTING=copy $PFR $B/hd.bin -o $B/gc.exr --filter gaussian --threads 2 -q"
  "sp|$PFR $B/hd.bin -o $B/sp.pfm --filter sinc --threads 2 -q"
  "x|$PFR $B/hd.bin -o $B/x.exr --filter box --threads 2 -q"
  "xg|env PBRTFILM_FAST_PATHS=0 $PFR $B/hd.bin -o $B/xg.exr --filter box --threads 2 -q"
  "xb|$B/baseline $B/hd.bin $B/xb.pfm box 2"
  "s|$PFR $B/hd.bin -o $B/s.exr --filter sinc --threads 2 -q"
  "sb|$B/baseline $B/hd.bin $B/sb.pfm sinc 2"
  "s1|$PFR $B/hd.bin -o $B/s1.exr --filter sinc --threads 1 -q"
  "r|$PFR $B/hd-random.bin -o $B/r.exr --filter gaussian --threads 2 -q"
  "rf|$PFR $B/hd-random.bin -o $B/rf.exr --filter gaussian --threads 2 --chunk-records 262144 -q"
  "ri|env PBRTFILM_LISTING=index $PFR $B/hd-random.bin -o $B/ri.exr --filter gaussian --threads 2 -q"
  "rb|$B/baseline $B/hd-random.bin $B/rb.pfm gaussian 2"
)
T=$(mktemp -d)
cat "$B/hd.bin" "$B/hd-random.bin" >/dev/null  # into the page cache
NC=${#CASES[@]}
for rep in $(seq "$REPS"); do
  # each round in its own order (shuffled, seeded by the round): a case that
  # runs after a large process (the baseline frees ~540 MB) is slower on this
  # VM, so no case may always follow the same one
  for i in $(seq 0 $((NC - 1)) | shuf --random-source=<(yes "$rep")); do
    c=${CASES[$i]}
    # shellcheck disable=SC2086  # the command is a word list
    /usr/bin/time -f "%e %M" -a -o "$T/${c%%|*}" ${c#*|} >/dev/null 2>&1
  done
done
declare -A W M
for c in "${CASES[@]}"; do
  k=${c%%|*}
  read -r W[$k] M[$k] < <(summarise "$T/$k")
done
rm -rf "$T"
floor=${W[floor]}
# the larger and the smaller dumps afterwards (the 1.6 GB dump would push the others out of the page cache)
read -r W[g4] M[g4] < <(measure "$PF" reconstruct "$B/hd4x.bin" -o "$B/g4.exr" --filter gaussian --threads 2 -q)
read -r W[j] M[j] < <(measure "$PF" reconstruct "$B/m1.json" -o "$B/j.exr" --filter gaussian --threads 2 -q)
read -r W[jb] M[jb] < <(measure "$PF" reconstruct "$B/m1.bin" -o "$B/jb.exr" --filter gaussian --threads 2 -q)
read -r W[dn] M[dn] < <(measure "$PF" reconstruct "$B/m1-denormal.bin" -o "$B/dn.exr" --filter gaussian --threads 2 -q)

# correctness against the peer (same filter, default table): pbrtfilm writes PFM too
"$PF" reconstruct "$B/hd.bin" -o "$B/g.pfm" --filter gaussian -q
cmpg=$("$PF" compare "$B/g.pfm" "$B/gb.pfm" --json)
"$PF" compare "$B/j.exr" "$B/jb.exr" --fail-max 0 >/dev/null || { echo "JSON and binary images differ"; exit 1; }

n=$(python3 -c "import struct;d=open('$B/hd.bin','rb');d.seek(48);n=0
while True:
  h=d.read(8)
  if len(h)<8: break
  k,c=struct.unpack('<II',h); n+=c; d.seek(24*c,1)
print(n)")
jsonmb=$(python3 -c "import os;print(os.path.getsize('$B/m1.json')/1e6)")
python3 - "$floor" "$n" "$jsonmb" "$cmpg" <<PY | tee bench/results.md
import json, sys, os, platform, datetime, subprocess
floor, n, jmb, cmpg = float(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), json.loads(sys.argv[4])
W = {k: float(v) for k, v in dict(g="${W[g]}", gb="${W[gb]}", x="${W[x]}", xb="${W[xb]}", s="${W[s]}", sb="${W[sb]}",
     s1="${W[s1]}", r="${W[r]}", rb="${W[rb]}", g4="${W[g4]}", j="${W[j]}", jb="${W[jb]}", dn="${W[dn]}",
     gp="${W[gp]}", sp="${W[sp]}", gz="${W[gz]}", gk="${W[gk]}", xg="${W[xg]}", rf="${W[rf]}", gc="${W[gc]}",
     ri="${W[ri]}").items()}
M = {k: float(v) for k, v in dict(g="${M[g]}", gb="${M[gb]}", g4="${M[g4]}", x="${M[x]}", s="${M[s]}", r="${M[r]}", rf="${M[rf]}").items()}
rows = []
def row(case, pf, base, target, ok, note=""):
    rows.append((case, pf, base, target, "yes" if ok else "**no**", note))
f = lambda v: "%.3f s" % v
row("gaussian r=2, tile order", f(W['g']), f(W['gb']), "<= 0.25 x baseline, <= 6 x floor",
    W['g'] <= 0.25 * W['gb'] and W['g'] <= 6 * floor,
    "%.2f x baseline, %.1f x floor, %.1f M samples/s, %.0f MiB" % (W['g']/W['gb'], W['g']/floor, n/W['g']/1e6, M['g']))
row("gaussian r=2, tile order, EXR zip", f(W['gz']), f(W['gb']), "(zip instead of the default none)", True,
    "%.2f x baseline; zip costs %.3f s more" % (W['gz']/W['gb'], W['gz'] - W['g']))
row("gaussian r=2, tile order, portable kernel (no AVX2)", f(W['gk']), f(W['gb']), "(runtime dispatch off)", True,
    "%.2f x baseline; AVX2 kernel gain %.2f x" % (W['gk']/W['gb'], W['gk']/W['g']))
row("gaussian r=2, tile order, records copied to tile lists (PBRTFILM_LISTING=copy)", f(W['gc']), f(W['gb']),
    "(index lists off)", True, "index-list gain on an ordered dump %.2f x" % (W['gc']/W['g']))
row("gaussian r=2, tile order, PFM out (as the baseline)", f(W['gp']), f(W['gb']), "<= 0.25 x baseline",
    W['gp'] <= 0.25 * W['gb'], "%.2f x baseline, %.1f x floor" % (W['gp']/W['gb'], W['gp']/floor))
row("box r=0.5, tile order", f(W['x']), f(W['xb']), "<= 3 x floor", W['x'] <= 3 * floor,
    "%.2f x baseline, %.1f x floor, %.1f M samples/s" % (W['x']/W['xb'], W['x']/floor, n/W['x']/1e6))
row("box r=0.5, general path (PBRTFILM_FAST_PATHS=0)", f(W['xg']), f(W['xb']), "(fast path off)", True,
    "unit-weight fast path gain %.2f x" % (W['xg']/W['x']))
row("sinc r=4, tile order", f(W['s']), f(W['sb']), "<= 0.35 x baseline", W['s'] <= 0.35 * W['sb'],
    "%.2f x baseline, %.1f M samples/s" % (W['s']/W['sb'], n/W['s']/1e6))
row("sinc r=4, tile order, PFM out", f(W['sp']), f(W['sb']), "<= 0.35 x baseline", W['sp'] <= 0.35 * W['sb'],
    "%.2f x baseline" % (W['sp']/W['sb']))
row("gaussian, random order", f(W['r']), f(W['rb']), "<= 1.5 x tile order", W['r'] <= 1.5 * W['g'],
    "%.2f x tile order, %.2f x baseline (random)" % (W['r']/W['g'], W['r']/W['rb']))
row("gaussian, random order, fixed 256K-record chunks", f(W['rf']), f(W['rb']), "(scattered-dump chunk growth off)", True,
    "%.2f x tile order; chunk growth gain %.2f x; %.0f MiB vs %.0f MiB" % (W['rf']/W['g'], W['rf']/W['r'], M['rf'], M['r']))
row("gaussian, random order, index lists (PBRTFILM_LISTING=index)", f(W['ri']), f(W['rb']), "(copy off)", True,
    "%.2f x tile order; copy gain on a scattered dump %.2f x" % (W['ri']/W['g'], W['ri']/W['r']))
row("sinc, 1 vs 2 threads", "%s / %s" % (f(W['s1']), f(W['s'])), "", ">= 1.8 x", W['s1'] >= 1.8 * W['s'],
    "%.2f x" % (W['s1']/W['s']))
row("peak memory, gaussian", "%.0f MiB (4x dump: %.0f MiB)" % (M['g'], M['g4']), "%.0f MiB" % M['gb'],
    "<= 192 MiB, 4x dump within 10%", M['g'] <= 192 and abs(M['g4'] - M['g']) <= 0.1 * M['g'],
    "%+.1f%% for the 4x dump" % (100 * (M['g4'] - M['g']) / M['g']))
row("JSON input, 1M samples", f(W['j']), "", ">= 40 MB/s", jmb / W['j'] >= 40,
    "%.1f MB/s (%.0f MB file); binary of the same: %s" % (jmb / W['j'], jmb, f(W['jb'])))
row("denormal L, 1M samples", f(W['dn']), "", "<= 1.2 x normal L", W['dn'] <= 1.2 * W['jb'],
    "%.2f x the same dump with normal L (%s)" % (W['dn'] / W['jb'], f(W['jb'])))
cpu = subprocess.run("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2", shell=True, capture_output=True, text=True).stdout.strip()
print("# pbrtfilm benchmark\n")
print("Run %s on %s (%d cores), median of ${REPS} interleaved rounds (every case once per round, in a shuffled order), whole-process wall time, output EXR (uncompressed, the default; one row with zip), dumps from "
      "shared/bench/mkdump (1920x1080, 8 spp, %d samples). Read floor (baseline --read): %.3f s.\n"
      % (datetime.datetime.now().strftime("%Y-%m-%d %H:%M"), cpu, os.cpu_count(), n, floor))
print("| case | pbrtfilm | baseline | target | met | figures |")
print("|---|---|---|---|---|---|")
for r in rows: print("| " + " | ".join(r) + " |")
print("\nCorrectness against the peer (gaussian, PFM): max abs diff %.3g, RMSE %.3g, relMSE %.3g (double vs float"
      " accumulation and summation order); JSON and binary inputs gave identical images."
      % (cmpg['max_abs'], cmpg['rmse'], cmpg['relmse']))
PY
