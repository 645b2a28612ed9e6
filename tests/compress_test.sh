#!/usr/bin/env bash
# Compressed dumps through the CLI (docs/SAMPLE_FORMAT.md "Compressed dumps"):
# gzip and zstd streams and compressed record blocks (kind 3) give the raw
# dump's image bit for bit in every precision mode, from files and stdin,
# mixed with raw inputs in one run, through split/merge; a truncated or
# corrupt input is a one-line error (exit 1) and no output, never an image.
#   compress_test.sh PBRTFILM SOURCE_DIR
set -u
BIN=$(readlink -f "$1"); SRC=$(cd "$2" && pwd)
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
. "$(dirname "$0")/test_lib.sh"
cd "$T"
EX=$SRC/data/example.bin
SCENE=$SRC/data/example.pbrt
PY=/usr/bin/python3
HAVE_ZSTD=1
command -v zstd >/dev/null || { HAVE_ZSTD=0; echo "note: no zstd tool (scripts/setup.sh installs it): zstd streams not made"; }
same() {  # same A B WHAT: the two files are byte for byte equal
  n=$((n+1))
  cmp -s "$1" "$2" || fail "$3: $1 and $2 differ"
}

# ------------------------------------------------------------ the variants
cp "$EX" raw.bin
"$BIN" compress raw.bin -o k3.bin -q || fail "compress"
gzip -c raw.bin > raw.bin.gz
gzip -c k3.bin > k3.bin.gz
variants="k3.bin raw.bin.gz k3.bin.gz"
if [ $HAVE_ZSTD = 1 ]; then
  zstd -q -c raw.bin > raw.bin.zst
  zstd -q -19 -c k3.bin > k3.bin.zst
  variants="$variants raw.bin.zst k3.bin.zst"
fi
# Kind 3 is at least 2x smaller than the raw dump, and version 2.
raw_size=$(stat -c %s raw.bin); k3_size=$(stat -c %s k3.bin)
n=$((n+1)); [ $((k3_size * 2)) -lt "$raw_size" ] || fail "kind 3: $k3_size bytes is not 2x smaller than $raw_size"
expect 0 'pbrt sample dump v2' -- "$BIN" info k3.bin
expect 0 'camera samples: +116032' -- "$BIN" info k3.bin
# --plain gives the original back byte for byte (blocks kept, version 1 again).
"$BIN" compress k3.bin --plain -o plain.bin -q
same raw.bin plain.bin "compress --plain of compress"
"$BIN" compress raw.bin.gz -o k3-from-gz.bin -q
same k3.bin k3-from-gz.bin "compress of a gzip stream"

# ------------------------------------------- the same image, every precision
for prec in double float pbrt-v3; do
  opts="--precision $prec --pbrt-scene $SCENE -q"
  "$BIN" reconstruct raw.bin -o "raw-$prec.pfm" $opts
  for v in $variants; do
    "$BIN" reconstruct "$v" -o "$v-$prec.pfm" $opts || fail "reconstruct $v ($prec)"
    same "raw-$prec.pfm" "$v-$prec.pfm" "$v --precision $prec"
  done
done
# Whatever the chunking (blocks larger than a chunk are decoded by the reader,
# the others by the workers, several to a chunk) and the thread count.
for t in 1 3; do
  for c in 500 5000 50000; do
    "$BIN" reconstruct k3.bin -o "k3-$t-$c.pfm" --pbrt-scene "$SCENE" -q --threads $t --chunk-records $c ||
      fail "k3 --threads $t --chunk-records $c"
    same raw-double.pfm "k3-$t-$c.pfm" "k3.bin --threads $t --chunk-records $c"
  done
done
# --spp K and the half buffers read the records' pFilm as the reader hands
# them out: the same selection from compressed blocks
"$BIN" reconstruct raw.bin -o spp-raw.exr --filter gaussian --spp 2 --aov half -q
for v in $variants; do
  for prec in double pbrt-v3; do
    "$BIN" reconstruct "$v" -o "spp-$v-$prec.pfm" --filter gaussian --spp 2 --precision $prec -q || fail "--spp 2 of $v"
    "$BIN" reconstruct raw.bin -o "spp-raw-$prec.pfm" --filter gaussian --spp 2 --precision $prec -q
    same "spp-raw-$prec.pfm" "spp-$v-$prec.pfm" "$v --spp 2 --precision $prec"
  done
  "$BIN" reconstruct "$v" -o "spp-$v.exr" --filter gaussian --spp 2 --aov half -q || fail "--aov half of $v"
  # every channel, the halves included
  n=$((n+1)); oiiotool "spp-$v.exr" spp-raw.exr --diff --fail 0 >/dev/null 2>&1 || fail "$v --spp 2 --aov half differs"
done
# EXR with its metadata: the same bytes when the input is named the same (stdin)
"$BIN" reconstruct - -o stdin-raw.exr --filter gaussian -q < raw.bin
for v in $variants; do
  "$BIN" reconstruct - -o "stdin-$v.exr" --filter gaussian -q < "$v" || fail "reconstruct - < $v"
  same stdin-raw.exr "stdin-$v.exr" "stdin $v"
  cat "$v" | "$BIN" reconstruct - -o "pipe-$v.pfm" --filter gaussian -q || fail "pipe $v"
done
"$BIN" reconstruct raw.bin -o pipe-raw.pfm --filter gaussian -q
for v in $variants; do same pipe-raw.pfm "pipe-$v.pfm" "pipe $v"; done
# A compressed JSON dump
gzip -c "$SRC/data/tiny.json" > tiny.json.gz
"$BIN" reconstruct "$SRC/data/tiny.json" -o tiny.pfm -q --filter triangle
"$BIN" reconstruct tiny.json.gz -o tiny-gz.pfm -q --filter triangle
same tiny.pfm tiny-gz.pfm "gzip JSON"

# ------------------------------------ info, explain, split name the same places
"$BIN" info raw.bin --json | sed 's/"[^"]*raw\.bin[^"]*"/X/g' > info-raw.json
"$BIN" info - --json < k3.bin.gz | sed 's/"-"/X/g' > info-k3gz.json
grep -v '"bytes"\|"blocks"\|"version"\|"format"' info-raw.json > a.json
grep -v '"bytes"\|"blocks"\|"version"\|"format"' info-k3gz.json > b.json
same a.json b.json "info of raw and of gzip'd kind 3 (but bytes and version)"
"$BIN" explain - --pbrt-scene "$SCENE" --pixel 100 70 --top 5 --json < raw.bin > explain-raw.json
if [ $HAVE_ZSTD = 1 ]; then
  "$BIN" explain - --pbrt-scene "$SCENE" --pixel 100 70 --top 5 --json < raw.bin.zst > explain-zst.json
  same explain-raw.json explain-zst.json "explain: a zstd stream's offsets are the raw dump's"
fi
expect 0 '"offset"' -- "$BIN" explain k3.bin --pbrt-scene "$SCENE" --pixel 100 70 --top 2 --json

# -------------------------------- mixed inputs, split --compress, merge partials
"$BIN" split raw.bin -n 3 -o plain -q
# (a stream's record count is not known in advance: split deals it round-robin)
"$BIN" split raw.bin.gz -n 3 -o packed --compress -q || fail "split --compress of a gzip stream"
for i in 0 1 2; do
  n=$((n+1)); [ "$(stat -c %s packed-$i.bin)" -lt "$(stat -c %s plain-$i.bin)" ] || fail "shard $i not smaller"
done
gzip -c plain-1.bin > plain-1.bin.gz
"$BIN" compress plain-2.bin -o plain-2-k3.bin -q
"$BIN" reconstruct plain-0.bin plain-1.bin plain-2.bin -o mixed-raw.pfm --pbrt-scene "$SCENE" -q
"$BIN" reconstruct plain-0.bin plain-1.bin.gz plain-2-k3.bin -o mixed.pfm --pbrt-scene "$SCENE" -q || fail "mixed inputs"
same mixed-raw.pfm mixed.pfm "raw, gzip and kind-3 shards in one run"
for s in plain packed; do
  for i in 0 1 2; do
    "$BIN" reconstruct "$s-$i.bin" -o "$s-part$i.exr" --pbrt-scene "$SCENE" --partial -q || fail "partial $s-$i"
  done
  "$BIN" merge "$s-part0.exr" "$s-part1.exr" "$s-part2.exr" -o "merged-$s.pfm" -q || fail "merge $s"
done
same merged-plain.pfm merged-packed.pfm "merge of partials from compressed shards"
# a partial film made from a gzip'd shard merges with the others
"$BIN" reconstruct plain-1.bin.gz -o gz-part1.exr --pbrt-scene "$SCENE" --partial -q || fail "partial of a gzip shard"
"$BIN" merge plain-part0.exr gz-part1.exr plain-part2.exr -o merged-gz.pfm -q || fail "merge with a gzip shard's partial"
same merged-plain.pfm merged-gz.pfm "merge of a partial from a gzip shard"
"$BIN" reconstruct raw.bin -o whole.exr --pbrt-scene "$SCENE" -q
"$BIN" merge packed-part0.exr packed-part1.exr packed-part2.exr -o merged-packed.exr -q
expect 0 '' -- "$BIN" compare merged-packed.exr whole.exr --fail-max 0
# merge knows an incomplete set of compressed shards as it does plain ones
expect 0 'incomplete shard set: 2 of 3 shards' -- "$BIN" merge packed-part0.exr packed-part1.exr -o two.exr

# annotate --compress: the annotated dump's image, from compressed blocks
"$BIN" annotate raw.bin --pbrt-scene "$SCENE" -o ann.bin -q
"$BIN" annotate raw.bin.gz --pbrt-scene "$SCENE" -o ann-k3.bin --compress -q || fail "annotate --compress"
for prec in double pbrt-v3; do
  "$BIN" reconstruct ann.bin -o "ann-$prec.pfm" --precision $prec -q
  "$BIN" reconstruct ann-k3.bin -o "ann-k3-$prec.pfm" --precision $prec -q
  same "ann-$prec.pfm" "ann-k3-$prec.pfm" "annotate --compress ($prec)"
done
"$BIN" compress ann-k3.bin --plain -o ann-plain.bin -q
same ann.bin ann-plain.bin "annotate --compress, then compress --plain"

# ---------------------------------------------- truncation and corruption
# one_error RC FILE...: the run fails with RC and one line on stderr, no image
one_error() {
  local f=$1 what=$2
  n=$((n+1))
  rm -f cut.pfm
  "$BIN" reconstruct "$f" -o cut.pfm -q --filter gaussian 2>err.txt
  local rc=$?
  if [ $rc != 1 ]; then fail "$what: exit $rc, want 1"; return; fi
  [ -e cut.pfm ] && fail "$what: an image was written"
  [ "$(wc -l < err.txt)" = 1 ] || { fail "$what: not one line:"; head -3 err.txt; }
  grep -Eq "^pbrtfilm: error: [^ ]+:[0-9]+" err.txt || { fail "$what: no offset:"; cat err.txt; }
}
# Kind 3: cut at every block boundary (but the last, a complete dump), inside
# every block header, sub-header and frame.
$PY - k3.bin > cuts.txt <<'EOF'
import struct, sys
d = open(sys.argv[1], 'rb').read()
off = struct.unpack_from('<I', d, 12)[0]
while off + 8 <= len(d):
    kind, count = struct.unpack_from('<II', d, off)
    size = 8 + (count if kind >= 3 else 24 * count)
    print(off, off + 5, off + 8 + 9, off + size // 2, off + size - 1)
    off += size
EOF
n=$((n+1)); [ "$(wc -l < cuts.txt)" -ge 3 ] || fail "kind 3: too few blocks: $(wc -l < cuts.txt)"
# Every block boundary is a complete dump of the blocks before it; the cuts
# inside a block are tried in every 8th block and the last (the same code
# for every block: this keeps the test short).
blocks=$(wc -l < cuts.txt); b=0
while read -r start head sub mid last; do
  b=$((b+1))
  if [ $b -gt 1 ]; then
    n=$((n+1))
    head -c "$start" k3.bin > cut.bin
    "$BIN" info cut.bin > cut.txt 2>&1 || fail "kind 3 cut at block boundary $start: $(cat cut.txt)"
  fi
  [ $((b % 8)) = 1 ] || [ $b = "$blocks" ] || continue
  for c in $head $sub $mid $last; do
    head -c "$c" k3.bin > cut.bin
    one_error cut.bin "kind 3 cut at $c (block $b)"
  done
done < cuts.txt
expect 1 'compressed block: input ends inside the block' -- sh -c "head -c $(awk 'NR==2{print $4}' cuts.txt) k3.bin | '$BIN' info -"
expect 0 'is truncated' -- "$BIN" reconstruct cut.bin -o allow.pfm -q --filter gaussian --allow-truncated
# Streams: cut at points all the way through, and one byte short.
for v in $variants; do
  size=$(stat -c %s "$v")
  for pct in 1 17 33 50 67 83 99; do
    head -c $((size * pct / 100)) "$v" > "cut-$v"
    one_error "cut-$v" "$v cut at $pct%"
  done
  head -c $((size - 1)) "$v" > "cut-$v"
  one_error "cut-$v" "$v one byte short"
  expect 1 'truncated compressed stream|compressed block: input ends inside' -- sh -c "head -c $((size - 1)) '$v' | '$BIN' reconstruct - -o cut.pfm -q"
done
# Corruption: a kind-3 frame has a checksum, so any flipped byte is caught.
$PY - k3.bin <<'EOF'
import struct, sys
p = sys.argv[1]
d = bytearray(open(p, 'rb').read())
off = struct.unpack_from('<I', d, 12)[0]
spots = []
while off + 8 <= len(d):
    kind, count = struct.unpack_from('<II', d, off)
    size = 8 + (count if kind >= 3 else 24 * count)
    spots.append(off + 8 + 16 + (size - 24) // 3)
    off += size
for i, s in enumerate(spots):
    b = bytearray(d)
    b[s] ^= 0x40
    open('flip-%d.bin' % i, 'wb').write(b)
EOF
for f in flip-*.bin; do one_error "$f" "kind 3, $f"; done
expect 1 'block 2: compressed block: zstd: ' -- "$BIN" info flip-1.bin
for v in raw.bin.gz raw.bin.zst; do
  [ -e "$v" ] || continue
  size=$(stat -c %s "$v")
  $PY -c "import sys; d = bytearray(open('$v', 'rb').read()); d[$size // 2] ^= 0x40; open('flip-$v', 'wb').write(d)"
  one_error "flip-$v" "$v with a flipped byte"
done
expect 1 'zstd:|gzip:' -- "$BIN" reconstruct flip-raw.bin.gz -o x.pfm -q
# Errors inside the records name their offset in the decompressed stream.
$PY - <<'EOF'
import struct
h = b'PBRTSMP\0' + struct.pack('<IIii4fII', 1, 48, 4, 3, 0, 1, 0, 1, 0, 0)
rec = struct.pack('<6f', 1, 1, 1, 1, 1, 1)
open('bad.bin', 'wb').write(h + struct.pack('<II', 1, 1) + rec + struct.pack('<II', 9, 0))
EOF
gzip -c bad.bin > bad.bin.gz
expect 1 'bad.bin.gz:80: block 2: unknown kind 9' -- "$BIN" info bad.bin.gz
# Formats pbrtfilm does not decode are named, with their tool.
printf '\375\067\172\130\132\000\000\004' > x.xz
expect 1 'x.xz:0: compressed input \(xz\): decompress with xzcat' -- "$BIN" info x.xz

echo "$n checks, $fails failures"
[ $fails = 0 ]
