#!/usr/bin/env bash
# Self-describing dumps (format version 2's settings record): annotate, the
# record as the default settings, their sources, conflicts, findings when
# the settings are only defaults, and the readers' handling of extension
# blocks.   settings_test.sh PBRTFILM SOURCE_DIR
set -u
BIN=$1; SRC=$(cd "$2" && pwd)
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
. "$(dirname "$0")/test_lib.sh"
EX=$SRC/data/example.bin
R=$SRC/tests/data/pbrt-v3-recorded
# 1. An old dump annotated with its scene reconstructs with no filter option
# to the bytes of --pbrt-scene, and --precision pbrt-v3 to pbrt's own image;
# the records are the input's, byte for byte.
for c in b-mitchell-crop c-bdpt-clamp-scale d-path-clamp-scale; do
  expect 0 "-> $T/$c.bin \(settings: renderer pbrt-v3" -- "$BIN" annotate "$R/$c.bin" --pbrt-scene "$R/$c.pbrt" -o "$T/$c.bin"
  "$BIN" reconstruct "$T/$c.bin" -o "$T/$c-own.pfm" -q || fail "$c: reconstruct of the annotated dump"
  "$BIN" reconstruct "$R/$c.bin" --pbrt-scene "$R/$c.pbrt" -o "$T/$c-scene.pfm" -q || fail "$c: reconstruct with the scene"
  cmp -s "$T/$c-own.pfm" "$T/$c-scene.pfm" || fail "$c: the annotated dump's image differs from --pbrt-scene's"
  "$BIN" reconstruct "$T/$c.bin" -o "$T/$c-v3.pfm" -q --precision pbrt-v3 || fail "$c: replay"
  cmp -s "$T/$c-v3.pfm" "$R/$c.pfm" || fail "$c: --precision pbrt-v3 of the annotated dump is not pbrt's image"
  python3 - "$R/$c.bin" "$T/$c.bin" <<'PY' || fail "$c: records not byte for byte"
import struct, sys
a = open(sys.argv[1], 'rb').read(); b = open(sys.argv[2], 'rb').read()
ha = struct.unpack('<I', a[12:16])[0]; hb = struct.unpack('<I', b[12:16])[0]
kind, n = struct.unpack('<II', b[hb:hb + 8])
assert struct.unpack('<I', b[8:12])[0] == 2 and kind == 128, (kind,)
assert a[ha:] == b[hb + 8 + n:], 'records differ'
assert a[16:48] == b[16:48], 'header fields differ'
PY
  n=$((n+3))
done
# The record in info --json, with the filter's source; and in --stats-json.
expect 0 '"source": "dump"' -- "$BIN" info "$T/b-mitchell-crop.bin" --json
expect 0 '"integrator": "bdpt"' -- "$BIN" info "$T/c-bdpt-clamp-scale.bin" --json
expect 0 'filter: +mitchell radius 2 x 2 B 0.2 C 0.4 \(dump\)' -- "$BIN" info "$T/b-mitchell-crop.bin"
"$BIN" reconstruct "$T/c-bdpt-clamp-scale.bin" -o "$T/c.exr" -q --stats-json "$T/c.json" || fail "stats run"
python3 - "$T/c.json" <<'PY' || fail "stats-json settings_sources"
import json, sys
j = json.load(open(sys.argv[1]))
s = j['settings_sources']
assert s['splat_scale']['source'] == 'dump' and s['filter']['source'] == 'dump', s
assert s['scale']['source'] == 'dump' and s['max_sample_luminance']['source'] == 'dump', s
assert j['settings']['splat_scale'] == 0.125 and j['settings']['scale'] == 1.5, j['settings']
assert j['dump_settings']['samples_per_pixel'] == 8 and j['findings'] == [], j
PY
# An option overrides one setting and says so.
expect 0 'filter gaussian radius 2 x 2 alpha 2 \(option --filter\)' -- "$BIN" reconstruct "$T/b-mitchell-crop.bin" -o "$T/g.exr" --filter gaussian
expect 0 'splat scale 0.5 \(option --splat-scale\)' -- "$BIN" reconstruct "$T/c-bdpt-clamp-scale.bin" -o "$T/g.exr" --splat-scale 0.5
expect 0 'filter mitchell radius 1.5 x 1.5 B 0.2 C 0.4 \(option --radius on the .*b-mitchell-crop.bin filter\)' -- "$BIN" reconstruct "$T/b-mitchell-crop.bin" -o "$T/g.exr" --radius 1.5
# A scene that disagrees with the record: an error naming both values, unless told which wins.
sed 's/"float B" \[0.2\]/"float B" [0.3]/' "$R/b-mitchell-crop.pbrt" > "$T/other.pbrt"
expect 1 'other.pbrt: filter mitchell radius 2 x 2 B 0.3 C 0.4 differs from the dump.s mitchell radius 2 x 2 B 0.2 C 0.4' -- "$BIN" reconstruct "$T/b-mitchell-crop.bin" --pbrt-scene "$T/other.pbrt" -o "$T/x.exr"
[ ! -e "$T/x.exr" ] || fail "a conflict left an output"
expect 0 'B 0.2 C 0.4 \(dump' -- "$BIN" reconstruct "$T/b-mitchell-crop.bin" --pbrt-scene "$T/other.pbrt" -o "$T/x.exr" --prefer-settings dump
expect 0 'B 0.3 C 0.4 \(scene file' -- "$BIN" reconstruct "$T/b-mitchell-crop.bin" --pbrt-scene "$T/other.pbrt" -o "$T/x.exr" --prefer-settings scene
expect 2 'needs --pbrt-scene' -- "$BIN" reconstruct "$T/b-mitchell-crop.bin" -o "$T/x.exr" --prefer-settings scene
expect 1 'already records settings that differ' -- "$BIN" annotate "$T/b-mitchell-crop.bin" --pbrt-scene "$T/other.pbrt" -o "$T/y.bin"
expect 1 'resolution 64 x 48 differs from the dump.s 192 x 144' -- "$BIN" annotate "$EX" --pbrt-scene "$R/b-mitchell-crop.pbrt" -o "$T/y.bin"
[ ! -e "$T/y.bin" ] || fail "a refused annotate left an output"
# 2. No silent guesses: a bdpt dump without settings warns about its splats,
# and a radius-2 render filtered as the default box about its reach (-q too).
expect 0 'warning: 19629 splats added with the built-in splat scale 1.*--splat-scale' -- "$BIN" reconstruct "$R/c-bdpt-clamp-scale.bin" -o "$T/w.exr" -q
expect 0 'warning: 5437 camera samples \(4.69%\) are out of reach of the assumed filter \(box radius 0.5 x 0.5, the built-in default.* reach 2 pixels beyond the image.*radius between 1.5 and 2.5.*--filter and --radius' -- "$BIN" reconstruct "$EX" -o "$T/w.exr" -q
expect 0 'warning: +19629 splats added with the built-in splat scale 1' -- "$BIN" info "$R/c-bdpt-clamp-scale.bin"
# pbrt-v3's bdpt render with a Mitchell filter of radius 1.5 over a crop: both, from reconstruct and info
F=$SRC/tests/data/pbrt-v3/F-killeroo-bdpt-mitchell-crop.bin
for cmd in reconstruct info; do
  out=$("$BIN" $cmd "$F" $([ $cmd = reconstruct ] && echo -o "$T/f.exr") -q 2>&1)
  n=$((n+1)); grep -q 'warning: 62574 splats added with the built-in splat scale 1' <<<"$out" || fail "$cmd F: no splat warning: $out"
  n=$((n+1)); grep -q 'warning: 3167 camera samples (4.04%) are out of reach of the assumed filter (box .*sample bounds x \[16, 128) y \[24, 108)): they reach 1 pixel beyond the crop, as far as pbrt samples for a filter of radius between 0.5 and 1.5' <<<"$out" || fail "$cmd F: no reach warning: $out"
done
out=$("$BIN" reconstruct "$F" -o "$T/f.exr" -q --filter mitchell --radius 1.5 --splat-scale 0.125 2>&1)
n=$((n+1)); [ -z "$out" ] || fail "F with its filter and splat scale stated still warns: $out"
out=$("$BIN" reconstruct "$EX" -o "$T/w.exr" -q --filter gaussian 2>&1)
n=$((n+1)); [ -z "$out" ] || fail "a stated filter still warns: $out"
out=$("$BIN" reconstruct "$T/c-bdpt-clamp-scale.bin" -o "$T/w.exr" -q 2>&1)
n=$((n+1)); [ -z "$out" ] || fail "a dump with settings warns: $out"
head -c 48 "$EX" > "$T/cropped.bin"
python3 - "$T/cropped.bin" <<'PY'
import struct, sys
recs = b''.join(struct.pack('<6f', 80 + (i % 20) + 0.5, 60 + (i // 20) + 0.5, 1, 1, 1, 1) for i in range(400))
open(sys.argv[1], 'ab').write(struct.pack('<II', 1, 400) + recs)
PY
expect 0 'warning: the camera samples cover only x \[80.5, 99.5\] y \[60.5, 79.5\] of the 192 x 144 film.*--crop' -- "$BIN" reconstruct "$T/cropped.bin" -o "$T/w.exr" -q
# 3. The record in JSON dumps; unknown fields kept and reported; bad fields named.
J='{"format":"pbrt-samples","version":2,"resolution":[4,3],"settings":{"renderer":{"name":"x","version":"1"},"filter":{"name":"gaussian","xwidth":1,"ywidth":1,"alpha":3},"splat_scale":0.25,"denoiser":{"on":true}},"samples":[{"pFilm":[1.5,1.5],"L":[1,1,1]}],"splats":[{"pFilm":[0.5,0.5],"L":[4,4,4]}]}'
printf '%s' "$J" > "$T/s.json"
expect 0 'filter gaussian radius 1 x 1 alpha 3 \(dump' -- "$BIN" reconstruct "$T/s.json" -o "$T/s.exr"
expect 0 'unknown fields \(kept\): denoiser' -- "$BIN" info "$T/s.json"
expect 0 'splat scale 0.25 \(dump' -- "$BIN" reconstruct "$T/s.json" -o "$T/s.exr"
printf '%s' "${J/\"version\":2/\"version\":1}" > "$T/s1.json"
expect 1 's1.json: settings: a settings record needs "version": 2' -- "$BIN" reconstruct "$T/s1.json" -o "$T/s.exr"
printf '%s' "${J/\"alpha\":3/\"alpha\":\"3\"}" > "$T/s2.json"
expect 1 's2.json: settings: filter.alpha: expected a number, found a string' -- "$BIN" reconstruct "$T/s2.json" -o "$T/s.exr"
printf '%s' "${J/\"resolution\":\[4,3\],/\"resolution\":[4,3],\"crop_window\":[0,1,0,1],}" | sed 's/"splat_scale":0.25/"splat_scale":0.25,"full_resolution":[5,3]/' > "$T/s3.json"
expect 1 's3.json: settings: full_resolution 5 x 3 differs from the header.s 4 x 3' -- "$BIN" reconstruct "$T/s3.json" -o "$T/s.exr"
# The same record in binary, through the C++ writer (split) and stdin; the shards keep it.
"$BIN" reconstruct "$T/s.json" -o "$T/s-json.pfm" -q
expect 0 '' -- "$BIN" split "$T/s.json" -n 2 -o "$T/ss" -q
cat "$T/ss-0.bin" "$T/ss-1.bin" > /dev/null
expect 0 'filter gaussian radius 1 x 1 alpha 3 \(dump' -- "$BIN" reconstruct "$T/ss-0.bin" "$T/ss-1.bin" -o "$T/s-bin.pfm"
cmp -s "$T/s-json.pfm" "$T/s-bin.pfm" || fail "the shards' image differs from the JSON dump's"
cat "$T/c-bdpt-clamp-scale.bin" | "$BIN" reconstruct - -o "$T/c-stdin.pfm" -q || fail "stdin with a record"
cmp -s "$T/c-stdin.pfm" "$T/c-bdpt-clamp-scale-own.pfm" || fail "stdin: not the file's image"
n=$((n+2))
# Inputs of one stream record the same film: one without a record, or a
# record that differs in one field, is an error naming it.
"$BIN" annotate "$EX" --pbrt-scene "$SRC/data/example.pbrt" -o "$T/ex2.bin" -q
sed 's/"integer pixelsamples" \[ *[0-9]* *\]/"integer pixelsamples" [8]/' "$SRC/data/example.pbrt" > "$T/ex8.pbrt"
"$BIN" annotate "$EX" --pbrt-scene "$T/ex8.pbrt" -o "$T/ex8.bin" -q
expect 1 'ex2.bin: carries film settings, but .*example.bin does not' -- "$BIN" reconstruct "$EX" "$T/ex2.bin" -o "$T/m.exr"
expect 1 'ex8.bin: its film settings differ from .*ex2.bin.s: samples_per_pixel: 8 vs 4' -- "$BIN" info --total "$T/ex2.bin" "$T/ex8.bin"
# Partial films of annotated shards merge to the whole dump's image; their settings travel.
"$BIN" split "$T/b-mitchell-crop.bin" -n 2 -o "$T/ms" -q
"$BIN" reconstruct "$T/ms-0.bin" -o "$T/p0.exr" --partial -q && "$BIN" reconstruct "$T/ms-1.bin" -o "$T/p1.exr" --partial -q
"$BIN" merge "$T/p0.exr" "$T/p1.exr" -o "$T/merged.pfm" -q || fail "merge of annotated shards"
cmp -s "$T/merged.pfm" "$T/b-mitchell-crop-own.pfm" || fail "merged shards differ from the whole dump"
"$BIN" reconstruct "$T/ex2.bin" -o "$T/p2.exr" --partial -q
"$BIN" reconstruct "$T/ex8.bin" -o "$T/p8.exr" --partial -q
expect 1 "p8.exr: cannot be merged with .*p2.exr: their dumps' film settings differ: samples_per_pixel: 8 vs 4" -- "$BIN" merge "$T/p2.exr" "$T/p8.exr" -o "$T/m2.exr"
# 4. Extension blocks in binary: an unknown ancillary kind is skipped with a
# warning, an unknown critical kind refused, a record after records refused.
python3 - "$T" <<'PY'
import struct, sys, json
t = sys.argv[1]
def dump(name, blocks, version=2):
    h = b'PBRTSMP\0' + struct.pack('<IIii4fII', version, 48, 4, 3, 0, 1, 0, 1, 0, 0)
    open(f'{t}/{name}', 'wb').write(h + b''.join(blocks))
rec = struct.pack('<II', 1, 1) + struct.pack('<6f', 1.5, 1.5, 1, 1, 1, 1)
st = json.dumps({"renderer": {"name": "t"}, "filter": {"name": "box"}}).encode()
settings = struct.pack('<II', 128, len(st)) + st
dump('anc.bin', [settings, struct.pack('<II', 200, 3) + b'abc', rec])
dump('crit.bin', [settings, rec, struct.pack('<II', 7, 2) + b'zz'])
dump('late.bin', [rec, settings])
dump('v1ext.bin', [struct.pack('<II', 200, 3) + b'abc', rec], version=1)
dump('v3.bin', [rec], version=3)
PY
expect 0 'block 2: ancillary extension kind 200 \(3 bytes\) unknown to this version: skipped' -- "$BIN" reconstruct "$T/anc.bin" -o "$T/e.exr"
expect 1 'crit.bin:[0-9]+: block 3: critical extension kind 7 \(2 bytes\)' -- "$BIN" reconstruct "$T/crit.bin" -o "$T/e.exr"
expect 1 'late.bin:[0-9]+: block 2: a settings record after the first block' -- "$BIN" reconstruct "$T/late.bin" -o "$T/e.exr"
expect 1 'v1ext.bin:48: block 1: unknown kind 200, expected 1 \(samples\) or 2 \(splats\)' -- "$BIN" reconstruct "$T/v1ext.bin" -o "$T/e.exr"
expect 1 'v3.bin:8: unknown version 3, expected 1 or 2' -- "$BIN" info "$T/v3.bin"
# Hostile records: one-line UTF-8 messages naming the block, bounded size, no crash on deep nesting.
python3 - "$T" <<'PY'
import struct, sys, json
t = sys.argv[1]
def dump(name, payload):
    h = b'PBRTSMP\0' + struct.pack('<IIii4fII', 2, 48, 4, 3, 0, 1, 0, 1, 0, 0)
    rec = struct.pack('<II', 1, 1) + struct.pack('<6f', 1.5, 1.5, 1, 1, 1, 1)
    open(f'{t}/{name}', 'wb').write(h + struct.pack('<II', 128, len(payload)) + payload + rec)
dump('h-utf.bin', b'{"renderer":{"name":"\xff\xfe"}}')
dump('h-big.bin', b' ' * (2 << 20))
dump('h-deep.bin', b'{"a":' * 100000 + b'1' + b'}' * 100000)
dump('h-int.bin', json.dumps({"samples_per_pixel": 18446744073709551615}).encode())
dump('h-nl.bin', json.dumps({"renderer": {"name": "two\nlines"}}).encode())
PY
out=$("$BIN" info "$T/h-utf.bin" 2>&1); n=$((n+1))
{ grep -q 'h-utf.bin:48: block 1: settings: malformed JSON: .*ill-formed UTF-8 byte.*\\xFF' <<<"$out" && iconv -f UTF-8 -t UTF-8 <<<"$out" >/dev/null && [ "$(wc -l <<<"$out")" = 1 ]; } || fail "invalid UTF-8 in a record: $out"
expect 1 'h-big.bin:48: block 1: settings: 2097152 bytes, more than the 1048576' -- "$BIN" info "$T/h-big.bin"
expect 0 'unknown fields \(kept\): a' -- "$BIN" info "$T/h-deep.bin"
expect 1 'h-int.bin:48: block 1: settings: samples_per_pixel: integer out of range' -- "$BIN" info "$T/h-int.bin"
expect 0 'renderer: two\\x0Alines' -- "$BIN" info "$T/h-nl.bin"
# synth records what it made
expect 0 '' -- "$BIN" synth edge -o "$T/edge.bin" --spp 4 --resolution 32 32 --filter gaussian -q
"$BIN" info "$T/edge.bin" --json | python3 -c "
import json, sys
s = json.load(sys.stdin)['settings']
assert s['renderer']['name'] == 'pbrtfilm synth' and s['filter']['name'] == 'gaussian' and s['samples_per_pixel'] == 4, s
" || fail "synth's record"; n=$((n+1))
out=$("$BIN" reconstruct "$T/edge.bin" -o "$T/edge.exr" -q 2>&1)
n=$((n+1)); [ -z "$out" ] || fail "a synth dump warns: $out"
echo "$((n - fails))/$n settings checks passed"
[ "$fails" = 0 ]
