#!/usr/bin/env bash
# Never lose data, never pass a bad image: full disks (a small tmpfs when we
# may mount one, and always `ulimit -f`), a full or closed standard output,
# signals during the work, output paths and options checked before the work,
# memory refused before allocating, non-finite output pixels, compare on NaN.
#   robustness_test.sh PBRTFILM SOURCE_DIR
set -u
BIN=$(readlink -f "$1"); SRC=$(cd "$2" && pwd)
T=$(mktemp -d)
MNT=""
cleanup() { [ -n "$MNT" ] && umount "$MNT" 2>/dev/null; rm -rf "$T"; }
trap cleanup EXIT
. "$(dirname "$0")/test_lib.sh"
# make_cgroup BYTES: a memory cgroup of that limit in $CG, where we may make one
make_cgroup() {
  CG=""
  local cand dir file
  for cand in /sys/fs/cgroup/memory/pbrtfilm-test-$$:memory.limit_in_bytes /sys/fs/cgroup/pbrtfilm-test-$$:memory.max; do
    dir=${cand%%:*}; file=${cand##*:}
    if mkdir "$dir" 2>/dev/null; then
      if echo "$1" > "$dir/$file" 2>/dev/null; then CG=$dir; return 0; fi
      rmdir "$dir"
    fi
  done
  echo "note: cannot make a memory cgroup here; the cgroup limit is not checked"
  return 1
}
no_temps() {  # no temporary file left in folder $1
  n=$((n+1))
  if ls -a "$1" | grep -q '^\.pbrtfilm-.*\.tmp$'; then fail "temporary file left in $1: $(ls -a "$1" | grep tmp)"; fi
}
EX=$SRC/data/example.bin
cd "$T"
# Under AddressSanitizer the process maps terabytes of shadow memory and its
# RSS is not the tool's: the ulimit -v and RSS-estimate checks do not apply.
SANITIZED=0
# (a sanitizer's runtime: GCC's is a shared library, clang's is linked in; both name its entry)
if grep -qa '__asan_init\|__tsan_init' "$BIN" 2>/dev/null; then SANITIZED=1; echo "note: sanitizer build; memory-limit checks skipped"; fi

# ---------------------------------------------------------------- full disks
# Every kind of output, each over an old file that must survive byte for byte.
run_kind() {  # run_kind DIR KIND: writes DIR/<target> of that kind
  local d=$1
  case $2 in
    exr) "$BIN" reconstruct "$EX" -o "$d/out.exr" -q ;;
    png) "$BIN" reconstruct "$EX" -o "$d/out.png" -q ;;
    pfm) "$BIN" reconstruct "$EX" -o "$d/out.pfm" -q ;;
    tif) "$BIN" reconstruct "$EX" -o "$d/out.tif" -q --aov weight ;;
    hdr) "$BIN" reconstruct "$EX" -o "$d/out.hdr" -q ;;
    zip) "$BIN" reconstruct "$EX" -o "$d/out-zip.exr" -q --exr-compression zip ;;
    partial) "$BIN" reconstruct "$EX" -o "$d/part.exr" -q --partial ;;
    merge) "$BIN" merge "$T/p0.exr" "$T/p1.exr" -o "$d/merged.exr" -q ;;
    stats) "$BIN" reconstruct "$EX" -o "$T/stats-img.pfm" -q --crop 0 0.05 0 0.05 --stats-json "$d/stats.json" ;;
    synth) "$BIN" synth edge -o "$d/synth.bin" --resolution 64 64 -q ;;
    ref) "$BIN" synth edge --reference "$d/ref.exr" --resolution 64 64 -q ;;
    split) "$BIN" split "$EX" -n 2 -o "$d/shard" -q ;;
  esac
}
target_of() {
  case $1 in
    exr) echo out.exr ;; png) echo out.png ;; pfm) echo out.pfm ;; tif) echo out.tif ;; hdr) echo out.hdr ;;
    zip) echo out-zip.exr ;; partial) echo part.exr ;; merge) echo merged.exr ;; stats) echo stats.json ;;
    synth) echo synth.bin ;; ref) echo ref.exr ;; split) echo shard-1.bin ;;
  esac
}
KINDS="exr png pfm tif hdr zip partial merge stats synth ref split"
"$BIN" split "$EX" -n 2 -o "$T/sh" -q
"$BIN" reconstruct "$T/sh-0.bin" -o "$T/p0.exr" --partial -q
"$BIN" reconstruct "$T/sh-1.bin" -o "$T/p1.exr" --partial -q
check_full() {  # check_full DIR REASON-REGEX
  local d=$1 re=$2 k t out rc
  for k in $KINDS; do
    t=$(target_of "$k")
    n=$((n+1))
    cmp -s "$d/$t" "$T/old-content" || { fail "$k: the old $t was not in place before the run"; continue; }
    out=$(run_kind "$d" "$k" 2>&1); rc=$?
    if [ "$rc" != 1 ] || ! grep -Eq "$d/$t.*$re|$d/shard-[01].bin.*$re" <<<"$out"; then
      fail "$k on a full disk: rc $rc (want 1), output: $out"
    fi
    n=$((n+1))
    cmp -s "$d/$t" "$T/old-content" || fail "$k on a full disk: the old $t was changed"
  done
  no_temps "$d"
}
printf 'the old file\n' > "$T/old-content"
mkdir "$T/full"
if [ "$(id -u)" = 0 ] && mount -t tmpfs -o size=512k tmpfs "$T/full" 2>/dev/null; then
  MNT=$T/full
  for k in $KINDS; do cp "$T/old-content" "$T/full/$(target_of "$k")"; done
  dd if=/dev/zero of="$T/full/filler" bs=4k 2>/dev/null  # until the disk is full
  check_full "$T/full" "No space left on device"
  umount "$T/full"; MNT=""
  echo "tmpfs: full-disk cases checked"
else
  echo "note: cannot mount a tmpfs here (not root, or no permission); ulimit -f only"
fi
mkdir -p "$T/fsize"
for k in $KINDS; do cp "$T/old-content" "$T/fsize/$(target_of "$k")"; done
# EFBIG: each file may hold 2 KiB, which no output here fits in (but the
# 10 x 8 image of the stats case)
( trap '' XFSZ; ulimit -f 2; check_full "$T/fsize" "File too large"; exit $fails ) || fails=$((fails + $?))

# and with room, each kind is written and complete
mkdir "$T/ok"
for k in $KINDS; do
  n=$((n+1)); out=$(run_kind "$T/ok" "$k" 2>&1) || fail "$k with room: $out"
done
no_temps "$T/ok"
expect 0 'PASS' -- "$BIN" compare "$T/ok/out.exr" "$T/ok/out.pfm"
# the temporary name does not grow with the target's: a 255-byte name (the
# longest legal one) is written, where "NAME.tmpPID" would be too long
long=$(printf 'a%.0s' $(seq 251)).exr
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$T/ok/$long" -q
n=$((n+1)); [ -s "$T/ok/$long" ] || fail "a 255-byte output name was not written"
no_temps "$T/ok"
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$T/ok/durable.exr" -q --fsync --stats-json "$T/ok/durable.json"

# ------------------------------------------------------------ standard output
if [ -w /dev/full ]; then
  expect 1 'standard output: write failed: No space left on device' -- sh -c "'$BIN' info '$EX' > /dev/full"
  expect 1 'standard output: write failed' -- sh -c "'$BIN' info '$EX' --json > /dev/full"
  expect 1 'standard output: write failed' -- sh -c "'$BIN' compare '$T/ok/out.exr' '$T/ok/out.exr' > /dev/full"
  expect 1 'standard output: write failed' -- sh -c "'$BIN' compare '$T/ok/out.exr' '$T/ok/out.exr' --json > /dev/full"
  expect 1 'output -: write failed: No space left' -- sh -c "'$BIN' reconstruct '$EX' -o '$T/sj.exr' -q --stats-json - > /dev/full"
  n=$((n+1)); [ ! -e "$T/sj.exr" ] || fail "--stats-json - to /dev/full still wrote the image"
fi
expect 1 'standard output: write failed' -- sh -c "'$BIN' info '$EX' >&-"
expect 1 'write failed' -- sh -c "'$BIN' reconstruct '$EX' -o '$T/sj.exr' -q --stats-json - >&-"
expect 0 '"schema": "pbrtfilm-stats/1"' -- "$BIN" reconstruct "$EX" -o "$T/sj.exr" -q --stats-json -

# -------------------------------------------------------------------- signals
# A run blocked reading a FIFO (inside the work, its outputs already opened)
# gets the signal: the temporary files go, the old output stays, and the
# exit status says it was killed.
set -m  # background jobs keep SIGINT (a non-interactive shell ignores it for them)
for sig in INT TERM HUP; do
  d=$T/sig-$sig; mkdir "$d"; mkfifo "$d/in.fifo"
  cp "$T/old-content" "$d/out.exr"
  "$BIN" reconstruct "$d/in.fifo" -o "$d/out.exr" --stats-json "$d/st.json" -q 2>"$d/err" &
  pid=$!
  exec 3>"$d/in.fifo"
  head -c 100000 "$EX" >&3   # the header and part of a block: the reader waits for more
  for _ in $(seq 200); do ls -a "$d" | grep -q '^\.pbrtfilm-' && break; sleep 0.05; done
  n=$((n+1)); [ "$(ls -a "$d" | grep -c '^\.pbrtfilm-.*\.tmp$')" = 2 ] || fail "SIG$sig: the two outputs were not opened before the work"
  kill -s "$sig" "$pid"; wait "$pid"; rc=$?
  exec 3>&-
  want=$((128 + $(kill -l "$sig")))
  n=$((n+1)); [ "$rc" = "$want" ] || fail "SIG$sig: exit status $rc, want $want (killed by the signal)"
  no_temps "$d"
  n=$((n+1)); cmp -s "$d/out.exr" "$T/old-content" || fail "SIG$sig: the old output was changed"
  n=$((n+1)); [ ! -e "$d/st.json" ] || fail "SIG$sig: a stats file was left"
done
# Two signals back to back, as `timeout` sends them (to the child, then to its
# process group), at every phase of a run (start, read, accumulate, develop,
# write) and for every output kind: no temporary file is ever left, and an
# output that exists is complete (the previous code's SA_RESETHAND let the
# second delivery kill the process halfway through the cleanup).
"$BIN" synth zoneplate -o "$T/sig-zp.bin" --spp 16 --resolution 128 128 -q
d=$T/sig-loop; mkdir "$d"; left=0; runs=0
for i in $(seq 0 19); do
  t=$(awk -v i="$i" 'BEGIN { printf "%.3f", 0.005 + i * 0.012 }')
  case $((i % 5)) in
    0) out=(-o "$d/o.exr" --stats-json "$d/s.json") ;; 1) out=(-o "$d/o.png") ;; 2) out=(-o "$d/o.pfm" --aov weight) ;;
    3) out=(-o "$d/o.exr" --partial) ;; 4) out=(-o "$d/o-{filter}.exr" --filter box,sinc) ;;
  esac
  for sig in TERM INT HUP; do
    runs=$((runs+1))
    timeout -s "$sig" "$t" "$BIN" reconstruct "$T/sig-zp.bin" "${out[@]}" --filter-table exact -q 2>/dev/null
    if ls -a "$d" | grep -q '^\.pbrtfilm-.*\.tmp$'; then left=$((left+1)); rm -f "$d"/.pbrtfilm-*.tmp; fi
  done
  rm -f "$d"/o* "$d"/s.json
done
n=$((n+1)); [ "$left" = 0 ] || fail "two signals back to back (timeout): $left of $runs runs left a temporary file"
# A closed pipe (| head) ends like a closed stdout: exit 1, one line, nothing left behind.
d=$T/sig-pipe; mkdir "$d"
( cd "$d" && "$BIN" reconstruct "$EX" -o - --format pfm --filter gaussian --stats-json s.json 2>err | head -c 10 >/dev/null
  echo "${PIPESTATUS[0]}" > rc )
n=$((n+1)); [ "$(cat "$d/rc")" = 1 ] || fail "a closed pipe: exit $(cat "$d/rc"), want 1"
n=$((n+1)); grep -q '^pbrtfilm: error: output -: write failed: Broken pipe$' "$d/err" && [ "$(wc -l < "$d/err")" = 1 ] || fail "a closed pipe: $(cat "$d/err")"
n=$((n+1)); [ ! -e "$d/s.json" ] || fail "a closed pipe left the stats file"
no_temps "$d"
# a signal ignored at the start (nohup) stays ignored: the run completes
d=$T/sig-nohup; mkdir "$d"; mkfifo "$d/in.fifo"
(trap '' HUP; exec "$BIN" reconstruct "$d/in.fifo" -o "$d/out.exr" -q 2>"$d/err") &
pid=$!
exec 3>"$d/in.fifo"
head -c 100000 "$EX" >&3
for _ in $(seq 200); do ls -a "$d" | grep -q '^\.pbrtfilm-' && break; sleep 0.05; done
kill -s HUP "$pid"
tail -c +100001 "$EX" >&3
exec 3>&-
wait "$pid"; rc=$?
n=$((n+1)); [ "$rc" = 0 ] && [ -s "$d/out.exr" ] || fail "an ignored SIGHUP stopped the run (rc $rc): $(cat "$d/err")"
set +m

# ------------------------------------------------------ paths, before the work
cp "$EX" "$T/in.bin"; ln -f "$T/in.bin" "$T/hard.bin"; ln -s "$T/in.bin" "$T/soft.json"
expect 2 '--stats-json .*in.bin is also an input' -- "$BIN" reconstruct "$T/in.bin" -o "$T/o.exr" --stats-json "$T/in.bin"
expect 2 '--stats-json .*hard.bin is also an input' -- "$BIN" reconstruct "$T/in.bin" -o "$T/o.exr" --stats-json "$T/hard.bin"
expect 2 '--stats-json .*soft.json is also an input' -- "$BIN" reconstruct "$T/in.bin" -o "$T/o.exr" --stats-json "$T/soft.json"
expect 2 'is also an input \(standard input\)' -- sh -c "'$BIN' reconstruct - -o '$T/o.exr' --stats-json '$T/in.bin' < '$T/in.bin'"
expect 2 '--stats-json .*o.exr is the same file as output' -- "$BIN" reconstruct "$T/in.bin" -o "$T/o.exr" --stats-json "$T/./o.exr"
n=$((n+1)); cmp -s "$EX" "$T/in.bin" || fail "an input was modified"
n=$((n+1)); [ ! -e "$T/o.exr" ] || fail "a refused run wrote its image"
cp "$T/old-content" "$T/keep.exr"
expect 1 "output $T/nodir/s.json: folder $T/nodir does not exist" -- "$BIN" reconstruct "$T/in.bin" -o "$T/keep.exr" --stats-json "$T/nodir/s.json"
n=$((n+1)); cmp -s "$T/keep.exr" "$T/old-content" || fail "a bad --stats-json location still replaced the image"
expect 2 'shard .*shard-0.bin is also an input' -- sh -c "cp '$EX' '$T/shard-0.bin' && '$BIN' split '$T/shard-0.bin' -n 2 -o '$T/shard'"
expect 2 'output .*p0.exr is also an input' -- "$BIN" merge "$T/p0.exr" "$T/p1.exr" -o "$T/p0.exr"
expect 2 '--reference .*same file as dump' -- "$BIN" synth edge -o "$T/s.exr" --reference "$T/s.exr"

# ---------------------------------------------------- options, before the work
# The input is a FIFO nobody writes to: reading it would hang, so each error
# must come from the options alone (timeout only guards against a regression).
mkfifo "$T/never.fifo"
opt() { expect 2 "$1" -- timeout 20 "$BIN" reconstruct "$T/never.fifo" "${@:2}"; }
opt 'unknown EXR compression "lzw"' -o "$T/o.exr" --exr-compression lzw
opt '--exr-compression applies to EXR output only, not PNG' -o "$T/o.png" --exr-compression zip
opt '--half applies to EXR output only, not PFM' -o "$T/o.pfm" --half
opt '--aov channels need EXR or TIFF output; PNG' -o "$T/o.png" --aov weight
opt '--aov channels need EXR or TIFF output; PFM' -o "$T/o.pfm" --aov count
opt '--partial writes an EXR' -o "$T/o.png" --partial
opt '--scale must be finite' -o "$T/o.exr" --scale nan
opt '--splat-scale must be finite' -o "$T/o.exr" --splat-scale inf
opt '--max-sample-luminance must be > 0' -o "$T/o.exr" --max-sample-luminance nan
opt '--lobe-threshold must be in' -o "$T/o.exr" --lobe-threshold nan
opt '--memory must be in' -o "$T/o.exr" --memory nan
opt 'filter radius nan' -o "$T/o.exr" --filter gaussian --radius nan
opt 'gaussian alpha must be' -o "$T/o.exr" --filter gaussian --alpha nan
opt 'mitchell B and C must be finite' -o "$T/o.exr" --filter mitchell --C nan
opt 'gaussian filter .* is zero everywhere' -o "$T/o.exr" --filter gaussian --alpha 1e30
opt 'sinc filter .* is degenerate' -o "$T/o.exr" --filter sinc --tau 1e-38
opt 'mitchell filter .* (degenerate|overflow)' -o "$T/o.exr" --filter mitchell --B 1e30
opt 'crop window' -o "$T/o.exr" --crop nan 1 0 1
expect 2 '--aov|--partial' -- "$BIN" merge "$T/p0.exr" -o "$T/m.exr" --partial --aov weight
expect 2 '--exr-compression applies to EXR output only' -- "$BIN" merge "$T/p0.exr" -o "$T/m.png" --exr-compression zip
expect 2 '--fail-rmse must be a finite number' -- "$BIN" compare "$T/ok/out.exr" "$T/ok/out.exr" --fail-rmse nan
expect 2 '--fail-max must be a finite number >= 0' -- "$BIN" compare "$T/ok/out.exr" "$T/ok/out.exr" --fail-max -1
expect 2 'filter radius .* is unusable, expected 0 < radius <= 1024' -- "$BIN" info "$EX" --radius 3e9
expect 2 'filter radius nan is unusable' -- "$BIN" info "$EX" --radius nan

# ----------------------------------------------------------------- memory
python3 - "$T" <<'EOF'
import struct, sys
t = sys.argv[1]
def header(w, h, crop=(0, 1, 0, 1)):
    return b"PBRTSMP\0" + struct.pack("<IIii4fII", 1, 48, w, h, *crop, 0, 0)
def block(kind, recs):
    return struct.pack("<II", kind, len(recs)) + b"".join(struct.pack("<6f", *r) for r in recs)
# a 72-byte dump of a 16384 x 16384 film
open(t + "/huge.bin", "wb").write(header(16384, 16384) + block(1, [(1.5, 1.5, 1, 1, 1, 1)]))
# the same film with a sample at the centre of every 64 x 64 tile (1.5 MB): it reaches them all
open(t + "/tiles.bin", "wb").write(header(16384, 16384) + block(1, [(x * 64 + 32, y * 64 + 32, 1, 1, 1, 1) for y in range(256) for x in range(256)]))
# films large enough that the estimate is about the film, not the process:
# samples in every pixel, and (splat case) a splat in every pixel too
W = H = 512
samples = [(x + 0.5, y + 0.5, 1, 0.5, 0.25, 1) for y in range(H) for x in range(W)]
open(t + "/big.bin", "wb").write(header(W, H) + block(1, samples))
open(t + "/bigsplat.bin", "wb").write(header(W, H) + block(1, samples) + block(2, samples))
# finite samples whose pixels overflow: L = FLT_MAX with weight 2 (inf); with
# float sums (--precision float) one pixel is inf and the other NaN (inf - inf,
# which pbrt-v3's max(0, v) would have turned into 0 unseen)
M = 3.4028234663852886e38
recs = [(0.5, 0.5, M, M, M, 2), (2.5, 0.5, M, M, M, 2), (2.5, 0.5, -M, -M, -M, 2), (1.5, 1.5, 1, 1, 1, 1)]
open(t + "/overflow.bin", "wb").write(header(4, 2) + block(1, recs))
EOF
if [ "$SANITIZED" = 0 ]; then
expect 1 'huge.bin: the run needs .*(film|GiB).*RLIMIT_AS.*crop' -- sh -c "ulimit -v 4000000; '$BIN' reconstruct '$T/huge.bin' -o '$T/huge.exr'"
# in a 4 GiB memory cgroup (what a Slurm job gets), where we may make one: a
# film whose every tile is reached is refused before the work
if make_cgroup $((4 << 30)); then
  expect 1 'tiles.bin: the run needs .*GiB \(.*film [0-9.]+ GiB.*\), but this process may use 4 GiB, the cgroup memory limit \(4 GiB\)' -- \
    sh -c "echo \$\$ > '$CG/cgroup.procs' && exec '$BIN' reconstruct '$T/tiles.bin' -o '$T/tiles.exr'"
  n=$((n+1)); [ ! -e "$T/tiles.exr" ] || fail "a refused run wrote its output"
  rmdir "$CG" 2>/dev/null
fi
fi
expect 0 'estimated peak memory [0-9.]+ GiB' -- "$BIN" reconstruct "$T/tiles.bin" -o "$T/huge.exr" --dry-run
# one sample: the dry run counts the one tile it reaches (and its image buffers)
expect 0 'estimated peak memory [0-9.]+ MiB .*film \(1 of 65536 tiles reached\) 136 KiB' -- "$BIN" reconstruct "$T/huge.bin" -o "$T/huge.exr" --dry-run
n=$((n+1)); [ ! -e "$T/huge.exr" ] || fail "--dry-run wrote an image"
expect 0 '"estimated_peak_bytes"' -- "$BIN" reconstruct "$T/huge.bin" -o "$T/huge.exr" --dry-run --stats-json -
if [ "$SANITIZED" = 0 ]; then
expect 1 'huge.bin: info needs .*coverage grid.*RLIMIT_AS' -- sh -c "ulimit -v 200000; '$BIN' info '$T/huge.bin' --radius 1000"
# the estimate against the measured peak, within 25 %
for args in "big.bin" "bigsplat.bin" "big.bin --aov weight,count,variance" "big.bin --partial" "big.bin --filter mitchell --negative-lobes positive" "big.bin --half"; do
  set -- $args
  in=$1; shift
  est=$("$BIN" reconstruct "$T/$in" -o "$T/e.exr" --dry-run --stats-json - -q "$@" | python3 -c "import json,sys; print(json.load(sys.stdin)['memory']['estimated_peak_bytes'])")
  rss=$("$BIN" reconstruct "$T/$in" -o "$T/e.exr" --stats-json - -q "$@" | python3 -c "import json,sys; print(json.load(sys.stdin)['memory']['peak_rss_bytes'])")
  n=$((n+1))
  python3 -c "import sys; e,r=$est,$rss; print('memory estimate %-50s %6.1f MiB, peak RSS %6.1f MiB, ratio %.2f' % ('$args', e/2**20, r/2**20, e/r)); sys.exit(0 if 0.75 <= e/r <= 1.25 else 1)" || fail "estimate off by more than 25 % for $args"
done
fi

# A film shorter than a tile holds only its own rows: 2^20 x 1 costs tens of
# MB, not the 2.3 GB of 64-row tiles; and a 3-row crop has the same pixels as
# those rows of the whole image (bit for bit).
python3 - "$T" <<'EOF'
import struct, sys
h = b"PBRTSMP\0" + struct.pack("<IIii4fII", 1, 48, 1 << 20, 1, 0, 1, 0, 1, 0, 0)
recs = [(1.5, 0.5, 1, 1, 1, 1), (1048570.25, 0.75, 2, 2, 2, 1)]
open(sys.argv[1] + "/wide.bin", "wb").write(h + struct.pack("<II", 1, len(recs)) + b"".join(struct.pack("<6f", *r) for r in recs))
EOF
n=$((n+1))
"$BIN" reconstruct "$T/wide.bin" -o "$T/wide.exr" -q --filter gaussian --stats-json - | python3 -c "
import json, sys
m = json.load(sys.stdin)['memory']
print('2^20 x 1 film: film %.1f MiB, estimate %.1f MiB, peak RSS %.1f MiB' % (m['film_bytes'] / 2**20, m['estimated_peak_bytes'] / 2**20, m['peak_rss_bytes'] / 2**20))
sys.exit(0 if m['film_bytes'] < 200 * 2**20 and m['peak_rss_bytes'] < 400 * 2**20 else 1)" || fail "a 2^20 x 1 film costs too much"
# Sparse: 50000 samples in a 256 x 256 corner of a 4096 x 4096 film. Tiles no
# record reaches are never faulted in, and the image goes to the writer band by
# band: the peak stays far below the film (537 MB of accumulators) and below the
# image alone (201 MB); the file is the full 4096 x 4096 EXR.
if [ "$SANITIZED" = 0 ]; then
python3 - "$T" <<'EOF'
import struct, sys, random
random.seed(3)
h = b"PBRTSMP\0" + struct.pack("<IIii4fII", 1, 48, 4096, 4096, 0, 1, 0, 1, 0, 0)
recs = b"".join(struct.pack("<6f", random.random() * 256, random.random() * 256, 1, 0.5, 0.25, 1) for _ in range(50000))
open(sys.argv[1] + "/sparse.bin", "wb").write(h + struct.pack("<II", 1, 50000) + recs)
EOF
n=$((n+1))
"$BIN" reconstruct "$T/sparse.bin" -o "$T/sparse.exr" -q --filter gaussian --stats-json - | python3 -c "
import json, sys
m = json.load(sys.stdin)['memory']
print('sparse 4096^2 film: film %.0f MiB, estimate %.0f MiB, peak RSS %.1f MiB' % (m['film_bytes'] / 2**20, m['estimated_peak_bytes'] / 2**20, m['peak_rss_bytes'] / 2**20))
sys.exit(0 if m['peak_rss_bytes'] < 100 * 2**20 else 1)" || fail "a sparse film costs memory where no record reached"
expect 0 ': 4096 x 4096, 3 channel, float openexr' -- iinfo "$T/sparse.exr"
rm -f "$T/sparse.exr"
# The dry run's estimate follows: it reads the dump to count the tiles its
# footprints reach (pFilm in [0, 256) with radius 2 reaches pixels up to 257:
# tiles 0..4 on each axis, 25 of the 64 x 64), and counts only those.
n=$((n+1))
"$BIN" reconstruct "$T/sparse.bin" -o "$T/sparse.exr" --filter gaussian --dry-run --stats-json "$T/sparse-dry.json" 2>"$T/sparse-dry.err" &&
  grep -q 'film (25 of 4096 tiles reached) 3.33 MiB' "$T/sparse-dry.err" && python3 -c "
import json, sys
m = json.load(open(sys.argv[1]))['memory']
sys.exit(0 if m['estimated_peak_bytes'] < 64 * 2**20 else 1)" "$T/sparse-dry.json" && [ ! -e "$T/sparse.exr" ] ||
  fail "the dry run of a sparse dump estimates the whole film: $(cat "$T/sparse-dry.err")"
# A run whose whole film (537 MB) would not fit a 300 MiB cgroup counts the
# tiles the dump reaches, and goes ahead: it fits
if make_cgroup $((300 << 20)); then
  expect 0 '' -- sh -c "echo \$\$ > '$CG/cgroup.procs' && exec '$BIN' reconstruct '$T/sparse.bin' -o '$T/sparse.exr' -q --filter gaussian"
  expect 0 ': 4096 x 4096, 3 channel, float openexr' -- iinfo "$T/sparse.exr"
  rm -f "$T/sparse.exr"
  rmdir "$CG" 2>/dev/null
fi
# several films: one count, with the widest footprint, for each of them
n=$((n+1))
"$BIN" reconstruct "$T/sparse.bin" -o "$T/sparse-{filter}.exr" --filter gaussian,box --dry-run 2>"$T/sparse-dry.err" &&
  [ "$(grep -o '[a-z]* film (25 of 4096 tiles reached)' "$T/sparse-dry.err" | sort -u | wc -l)" = 2 ] ||
  fail "the dry run of two films of a sparse dump: $(cat "$T/sparse-dry.err")"
fi
"$BIN" reconstruct "$EX" -o "$T/rows-all.pfm" -q --filter mitchell 2>/dev/null
"$BIN" reconstruct "$EX" -o "$T/rows-3.pfm" -q --filter mitchell --crop 0 1 0.5 0.52 2>/dev/null
n=$((n+1))
python3 - "$T" <<'EOF' || fail "a 3-row film differs from the same rows of the whole film"
import struct, sys, math
def pfm(p):
    d = open(p, "rb").read()
    parts = d.split(b"\n", 3)
    w, h = map(int, parts[1].split())
    vals = struct.unpack("<%df" % (w * h * 3), parts[3][: w * h * 12])
    return w, h, [vals[(h - 1 - y) * w * 3:(h - y) * w * 3] for y in range(h)]  # top row first
t = sys.argv[1]
w, h, full = pfm(t + "/rows-all.pfm")
w3, h3, crop = pfm(t + "/rows-3.pfm")
y0 = math.ceil(144 * 0.5)
assert (w3, h3) == (192, 3), (w3, h3)
assert all(crop[j] == full[y0 + j] for j in range(3)), "pixels differ"
EOF

# ----------------------------------------------------- non-finite output pixels
expect 0 'warning: 1 output pixel is non-finite.*NaN 0, Inf 1, first at \(0, 0\)' -- "$BIN" reconstruct "$T/overflow.bin" -o "$T/of.pfm"
F="--precision float"
expect 0 'warning: 2 output pixels are non-finite.*NaN 1, Inf 1' -- "$BIN" reconstruct "$T/overflow.bin" -o "$T/of.pfm" $F
expect 0 'warning: 2 output pixels are non-finite' -- "$BIN" reconstruct "$T/overflow.bin" -o "$T/of-keep.pfm" -q $F
expect 1 'of2.pfm: 2 pixels would be non-finite .*--nonfinite error' -- "$BIN" reconstruct "$T/overflow.bin" -o "$T/of2.pfm" --nonfinite error $F
n=$((n+1)); [ ! -e "$T/of2.pfm" ] || fail "--nonfinite error wrote the image"
expect 0 'written as 0' -- "$BIN" reconstruct "$T/overflow.bin" -o "$T/ofz.pfm" --nonfinite zero --stats-json "$T/of.json" $F
n=$((n+1))
python3 - "$T" <<'EOF' || fail "non-finite counts or zeroed pixels"
import json, struct, sys, math
t = sys.argv[1]
d = json.load(open(t + "/of.json"))
assert d["counts"]["nonfinite_nan_pixels"] == 1 and d["counts"]["nonfinite_inf_pixels"] == 1, d["counts"]
raw = open(t + "/ofz.pfm", "rb").read()
vals = struct.unpack("<24f", raw[-96:])
assert all(math.isfinite(v) for v in vals), vals
raw = open(t + "/of-keep.pfm", "rb").read()
vals = struct.unpack("<24f", raw[-96:])
assert sum(math.isnan(v) for v in vals) == 3 and sum(math.isinf(v) for v in vals) == 3, vals
EOF
expect 0 'warning: .*non-finite.*Inf' -- "$BIN" reconstruct "$EX" -o "$T/sc.exr" --scale 1e38 --filter gaussian

# ------------------------------------------------------- compare on NaN / Inf
"$BIN" reconstruct "$T/overflow.bin" -o "$T/of.exr" -q --nonfinite keep $F 2>/dev/null
"$BIN" reconstruct "$T/overflow.bin" -o "$T/ofz.exr" -q --nonfinite zero $F 2>/dev/null
expect 4 'non-finite: A 3 NaN 3 Inf, B 0 NaN 0 Inf, 6 not in B .*CANNOT JUDGE \(6 values are NaN or Inf in A where the reference has none' -- "$BIN" compare "$T/of.exr" "$T/ofz.exr"
expect 4 'cannot judge: compare: 6 values are NaN or Inf in A' -- "$BIN" compare "$T/of.exr" "$T/ofz.exr" --fail-rmse 1e30 -q
expect 4 'CANNOT JUDGE' -- "$BIN" compare "$T/of.exr" "$T/ofz.exr" --fail-max 1e30 --fail-psnr -100
expect 0 'PASS' -- "$BIN" compare "$T/of.exr" "$T/of.exr"
for pair in "of.exr ofz.exr" "of.exr of.exr" "ok/out.exr ok/out.exr"; do
  set -- $pair
  n=$((n+1))
  "$BIN" compare "$T/$1" "$T/$2" --json --fail-rmse 1 > "$T/c.json"
  python3 - "$T/c.json" "$1" "$2" <<'EOF' || fail "compare --json is not strict JSON or is wrong for $pair"
import json, sys
def bad(c): raise ValueError("non-standard constant " + c)
d = json.loads(open(sys.argv[1]).read(), parse_constant=bad)
assert d["schema"] == "pbrtfilm-compare/2"
same = sys.argv[2] == sys.argv[3]
assert d["pass"] == same, d
if same: assert d["psnr"] is None and d["rmse"] == 0, d
else: assert d["nonfinite"]["mismatch"] >= 1 and d["verdict"] == "cannot-judge" and "NaN or Inf in A" in d["reasons"][0], d
EOF
done

# ------------------------------------------------- partial films that lie
# Each field of a partial film's metadata tampered with (oiiotool rewrites the
# file): merge fails with exit 1, naming the file and the field.
tamper() {  # tamper NAME REGEX oiiotool-args...
  local name=$1 re=$2; shift 2
  oiiotool "$T/p0.exr" "$@" -o "$T/bad-$name.exr" >/dev/null 2>&1 || { fail "oiiotool could not make bad-$name.exr"; return; }
  expect 1 "bad-$name.exr: $re" -- "$BIN" merge "$T/bad-$name.exr" "$T/p1.exr" -o "$T/m-$name.exr"
  n=$((n+1)); [ ! -e "$T/m-$name.exr" ] || fail "merge of bad-$name.exr wrote an output"
}
if command -v oiiotool >/dev/null; then
  tamper window 'data window x \[-8000, .* is not inside the display window 192 x 144' --origin -8000-8000
  tamper scale 'pbrtfilm:scale: inf is not finite' --attrib:type=float pbrtfilm:scale inf
  tamper splatscale 'pbrtfilm:splat_scale: nan is not finite' --attrib:type=float pbrtfilm:splat_scale nan
  tamper color 'pbrtfilm:color: "cmyk" is not one of rgb, xyz' --attrib pbrtfilm:color cmyk
  tamper table 'pbrtfilm:filter_table: "abc" is not a table size' --attrib pbrtfilm:filter_table abc
  tamper samples 'pbrtfilm:samples: " -5" is not a count' --attrib:type=string pbrtfilm:samples " -5"
  tamper samples2 'pbrtfilm:samples: "abc" is not a count' --attrib pbrtfilm:samples abc
  tamper splats 'pbrtfilm:splats: "1e99" is not a count' --attrib:type=string pbrtfilm:splats 1e99
  tamper filter 'pbrtfilm:filter: "lanczos3" is not one of' --attrib pbrtfilm:filter lanczos3
  tamper radius 'pbrtfilm:filter_xradius: .* is not a radius' --attrib:type=float pbrtfilm:filter_xradius -2
  tamper lobes 'pbrtfilm:negative_lobes_policy: "maybe"' --attrib pbrtfilm:negative_lobes_policy maybe
  tamper cpb 'pbrtfilm:cropped_pixel_bounds: .* does not match the data window' --attrib pbrtfilm:cropped_pixel_bounds "0 10 0 10"
  tamper nan 'accumulator .* at \(0, 0\) is NaN' --mulc nan
  tamper inf 'accumulator .* is infinite' --addc inf
  # provenance that no run writes (none, no component, a window outside the
  # film, a negative count, counts that do not add up, bytes that are not
  # UTF-8) and pixel sums that no run writes: the partial rewritten with
  # Debian's python3 and OpenImageIO (oiiotool would evaluate the {braces})
  forge() {  # forge NAME REGEX PYTHON: d = the provenance (JSON), c = its first component, px[ch] = pixel (5, 3)
    local name=$1 re=$2
    /usr/bin/python3 - "$T/p0.exr" "$T/bad-$name.exr" "$3" <<'PY' || { fail "could not forge bad-$name.exr"; return; }
import json, sys, OpenImageIO as oiio
b = oiio.ImageBuf(sys.argv[1]); spec = b.spec(); pix = b.get_pixels(oiio.FLOAT); names = list(spec.channelnames)
d = json.loads(spec.getattribute("pbrtfilm:provenance")); c = d["components"][0]
class Px:
    def __setitem__(self, ch, v): pix[3, 5, names.index(ch)] = v
px = Px(); raw = None
exec(sys.argv[3])
if raw is not None: spec.attribute("pbrtfilm:provenance", raw)
elif d is None: spec.erase_attribute("pbrtfilm:provenance")
else: spec.attribute("pbrtfilm:provenance", json.dumps(d))
o = oiio.ImageBuf(spec); o.set_pixels(oiio.ROI(), pix); assert o.write(sys.argv[2])
PY
    expect 1 "bad-$name.exr: $re" -- "$BIN" merge "$T/bad-$name.exr" "$T/p1.exr" -o "$T/m-$name.exr"
    n=$((n+1)); [ ! -e "$T/m-$name.exr" ] || fail "merge of bad-$name.exr wrote an output"
  }
  forge noprov 'pbrtfilm:provenance: missing: every partial film pbrtfilm writes says where its records came from' "d = None"
  forge emptyprov 'pbrtfilm:provenance: no component' "d['components'] = []"
  forge provwin 'pbrtfilm:provenance: the window x \[0, 9999\) .* is not inside the film.s data window' "c['window'][1] = 9999"
  forge provneg 'pbrtfilm:provenance: records -5 is not a count' "c['records'] = -5"
  forge provsum 'pbrtfilm:provenance: its components hold 7 records, but pbrtfilm:samples \+ pbrtfilm:splats is' "c['records'] = 7"
  forge provname 'pbrtfilm:provenance: the window .* of a\\x01b is not inside' "c['window'][0] = 500; c['name'] = 'a\\x01b'"
  tamper provutf 'pbrtfilm:provenance: malformed: .*\\xFF' --attrib pbrtfilm:provenance "$(printf '[\xff')"
  n=$((n+1)); "$BIN" merge "$T/bad-provutf.exr" "$T/p1.exr" -o "$T/m.exr" 2>&1 | iconv -f UTF-8 -t UTF-8 >/dev/null || fail "merge's message is not valid UTF-8"
  expect 0 'no provenance: duplicates cannot be detected' -- "$BIN" merge "$T/bad-noprov.exr" "$T/p1.exr" -o "$T/m-noprov.exr" --allow-duplicates
  forge negcount 'pixel \(5, 3\): sample count -3, which no pbrtfilm run writes' "px['stat.N.hi'] = -3; px['stat.N.lo'] = 0"
  forge fraccount 'pixel \(5, 3\): sample count 2.5' "px['stat.N.hi'] = 2.5; px['stat.N.lo'] = 0"
  forge nosample 'pixel \(5, 3\): no sample, but sums that are not 0' "px['stat.N.hi'] = 0; px['stat.N.lo'] = 0; px['sum.R.hi'] = 1"
  forge zeroweight 'pixel \(5, 3\): weight sum 0 with colour sums \(1, ' "px['sum.W.hi'] = 0; px['sum.W.lo'] = 0; px['sum.R.hi'] = 1; px['sum.R.lo'] = 0"
  forge negweight 'pixel \(5, 3\): weight sum -1 with the box filter \(no negative lobes\)' "px['sum.W.hi'] = -1; px['sum.W.lo'] = 0"
  forge negw2 'pixel \(5, 3\): sum of squared weights -1' "px['stat.W2.hi'] = -1; px['stat.W2.lo'] = 0"
else
  echo "note: no oiiotool; tampered partials not checked"
fi
expect 0 'merged 2 partial films' -- "$BIN" merge "$T/p0.exr" "$T/p1.exr" -o "$T/m-good.exr"

# ------------------------------------------- partials that cannot count twice
D=$T/dup; mkdir "$D"
"$BIN" split "$EX" -n 3 --chunk-records 20000 -o "$D/s" -q
for i in 0 1 2; do "$BIN" reconstruct "$D/s-$i.bin" -o "$D/p$i.exr" --partial -q 2>/dev/null; done
"$BIN" reconstruct "$EX" -o "$D/whole.exr" --partial -q 2>/dev/null
"$BIN" reconstruct "$EX" -o "$D/single.pfm" -q 2>/dev/null
cp "$D/p0.exr" "$D/copy.exr"
"$BIN" split "$EX" -n 2 --chunk-records 20000 -o "$D/t" -q
"$BIN" reconstruct "$D/t-1.bin" -o "$D/q1.exr" --partial -q 2>/dev/null
expect 0 'merged 3 partial films' -- "$BIN" merge "$D/p0.exr" "$D/p1.exr" "$D/p2.exr" -o "$D/all.pfm"
n=$((n+1)); cmp -s "$D/all.pfm" "$D/single.pfm" || fail "three shards merged differ from the single run"
expect 1 'p0.exr: cannot be merged with .*p0.exr: both hold the same [0-9]+ records of .*s-0.bin \(shard 0 of 3\)' -- \
  "$BIN" merge "$D/p0.exr" "$D/p0.exr" -o "$D/x.pfm"
expect 1 'copy.exr: cannot be merged with .*p0.exr: both hold the same' -- "$BIN" merge "$D/p0.exr" "$D/copy.exr" -o "$D/x.pfm"
expect 1 'whole.exr: cannot be merged with .*p1.exr: the other holds a shard of the records it holds whole' -- \
  "$BIN" merge "$D/p1.exr" "$D/whole.exr" -o "$D/x.pfm"
expect 1 'shards of two different splits of one dump' -- "$BIN" merge "$D/p0.exr" "$D/q1.exr" -o "$D/x.pfm"
expect 0 'warning: incomplete shard set: 2 of 3 shards of a 116032-record dump .*missing shard 2' -- \
  "$BIN" merge "$D/p0.exr" "$D/p1.exr" -o "$D/x.pfm" -q
expect 1 'incomplete shard set: 2 of 3 .*--require-complete' -- "$BIN" merge "$D/p0.exr" "$D/p1.exr" -o "$D/x.pfm" --require-complete
expect 0 'merged 2 partial films' -- "$BIN" merge "$D/p0.exr" "$D/copy.exr" -o "$D/x.pfm" --allow-duplicates
# a merged partial remembers its parts
"$BIN" merge "$D/p0.exr" "$D/p1.exr" -o "$D/m01.exr" --partial -q 2>/dev/null
expect 1 'p1.exr: cannot be merged with .*m01.exr: both hold the same' -- "$BIN" merge "$D/m01.exr" "$D/p1.exr" -o "$D/x.pfm"
expect 0 'merged 2 partial films' -- "$BIN" merge "$D/m01.exr" "$D/p2.exr" -o "$D/all2.pfm" --require-complete
n=$((n+1)); cmp -s "$D/all2.pfm" "$D/single.pfm" || fail "a merged partial plus the last shard differs from the single run"
# crop partials of one dump are not duplicates of each other (their pixels do not overlap)
"$BIN" reconstruct "$EX" -o "$D/c0.exr" --partial --crop 0 0.5 0 1 -q 2>/dev/null
"$BIN" reconstruct "$EX" -o "$D/c1.exr" --partial --crop 0.5 1 0 1 -q 2>/dev/null
"$BIN" reconstruct "$EX" -o "$D/c2.exr" --partial --crop 0.25 0.75 0 1 -q 2>/dev/null
expect 0 'merged 2 partial films' -- "$BIN" merge "$D/c0.exr" "$D/c1.exr" -o "$D/crops.pfm"
n=$((n+1)); cmp -s "$D/crops.pfm" "$D/single.pfm" || fail "two crop partials merged differ from the single run"
expect 1 'c2.exr: cannot be merged with .*c0.exr: both hold the same' -- "$BIN" merge "$D/c0.exr" "$D/c2.exr" -o "$D/x.pfm"
# settings that change the developed image must agree
"$BIN" reconstruct "$D/s-2.bin" -o "$D/lt.exr" --partial --lobe-threshold 0.2 -q 2>/dev/null
expect 1 'lt.exr: cannot be merged with .*p0.exr: lobe_threshold' -- "$BIN" merge "$D/p0.exr" "$D/p1.exr" "$D/lt.exr" -o "$D/x.pfm"

# split's prefix names files: stdout, a device or a folder is a usage error and writes nothing
d=$T/split-prefix; mkdir "$d"
expect 2 'split: -o "-": the shards are files PREFIX-0.bin' -- sh -c "cd '$d' && '$BIN' split '$EX' -n 2 -o -"
n=$((n+1)); [ -z "$(ls -A "$d")" ] || fail "split -o - wrote $(ls -A "$d")"
expect 2 'split: -o /dev/full: is a device or a FIFO' -- "$BIN" split "$EX" -n 2 -o /dev/full
n=$((n+1)); [ ! -e /dev/full-0.bin ] || fail "split -o /dev/full wrote /dev/full-0.bin"
expect 2 "split: -o $d: is a folder.*give a prefix such as $d/shard" -- "$BIN" split "$EX" -n 2 -o "$d"
expect 2 "split: -o \"$d/\": the shards are files" -- "$BIN" split "$EX" -n 2 -o "$d/"
n=$((n+1)); [ ! -e "$d-0.bin" ] || fail "split -o DIR wrote $d-0.bin"
# numbers in messages read back: a radius that is 0 as a float is named as given
expect 2 '--radius: 1e-300 is out of the range of a float \(it would be 0\)' -- "$BIN" reconstruct "$EX" -o "$T/r.exr" --radius 1e-300
expect 2 'filter radius 2000 is unusable' -- "$BIN" reconstruct "$EX" -o "$T/r.exr" --filter gaussian --radius 2000

# explain is bounded: what its pass would hold is checked before reading
# (exit 1 with both figures, nothing on stdout); a small ask runs in the same
# limit, and the report streams pixel by pixel (several pixels: one JSON array)
if [ "$SANITIZED" = 0 ]; then
expect 1 'explain needs .*top records \(5000 pixels x --top 1000000\).* but this process may use .*ulimit -v 250000\); ask for fewer pixels' -- \
  sh -c "ulimit -v 250000; '$BIN' explain '$EX' --top-pixels 5000 --top 1000000 > '$T/ex.out'"
n=$((n+1)); [ ! -s "$T/ex.out" ] || fail "a refused explain wrote a report"
expect 0 '^pixel \(3, 3\)' -- sh -c "ulimit -v 250000; '$BIN' explain '$EX' --pixel 3 3 --top 5"
fi
expect 0 '^3 \[3, 3\] \[4, 3\]$' -- sh -c "'$BIN' explain '$EX' --pixel 3 3 --pixel 4 3 --top-pixels 1 --top 2 --json | /usr/bin/python3 -c \"import json,sys; d=json.load(sys.stdin); print(len(d), d[0]['pixel'], d[1]['pixel'])\""

if [ "$SANITIZED" = 0 ]; then
expect 1 'synth --reference needs .*reference image.* but this process may use .*a smaller --resolution' -- \
  sh -c "ulimit -v 250000; '$BIN' synth constant --resolution 20000 20000 --spp 1 --reference '$T/synth-ref.exr'"
n=$((n+1)); [ ! -e "$T/synth-ref.exr" ] || fail "a refused synth wrote its reference"
fi

# an output that is a symbolic link: the file it points to is written (by a
# temporary file in that file's folder, renamed onto it), the link stays a link
d=$T/links; mkdir -p "$d/real" "$d/other"
echo old > "$d/real/img.pfm"
ln -s real/img.pfm "$d/rel.pfm"; ln -s "$d/rel.pfm" "$d/other/chain.pfm"; ln -s real/new.pfm "$d/dangling.pfm"
ln -s loop1.pfm "$d/loop2.pfm"; ln -s loop2.pfm "$d/loop1.pfm"
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$d/other/chain.pfm" -q
n=$((n+1)); { [ -L "$d/rel.pfm" ] && [ -L "$d/other/chain.pfm" ] && [ "$(readlink "$d/rel.pfm")" = real/img.pfm ]; } || fail "an output link was replaced"
n=$((n+1)); [ "$(head -c 2 "$d/real/img.pfm")" = PF ] || fail "the link's target was not written"
expect 0 '' -- "$BIN" reconstruct "$EX" -o "$d/dangling.pfm" -q
n=$((n+1)); { [ -L "$d/dangling.pfm" ] && [ -f "$d/real/new.pfm" ]; } || fail "a dangling output link was not written through"
n=$((n+1)); [ -z "$(find "$d" -name '.pbrtfilm-*')" ] || fail "temporary files left in $d"
expect 1 'loop1.pfm: too many levels of symbolic links' -- "$BIN" reconstruct "$EX" -o "$d/loop1.pfm" -q
# a link to an input is that input: refused, the input untouched
cp "$EX" "$d/in.bin"; ln -s in.bin "$d/in-link.bin"; sum0=$(cksum < "$d/in.bin")
expect 2 "is also an input" -- "$BIN" annotate "$d/in.bin" -o "$d/in-link.bin" --pbrt-scene "$SRC/data/example.pbrt"
n=$((n+1)); [ "$(cksum < "$d/in.bin")" = "$sum0" ] || fail "an input was overwritten through a link"

echo "$((n - fails))/$n robustness checks passed"
[ "$fails" = 0 ]
