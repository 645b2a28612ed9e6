#!/usr/bin/env bash
# render-error-case.sh: the data for a time/error table on a real pbrt-v3 render.
#
#   render-error-case.sh PBRT_BINARY OUTDIR [REF_SPP]
#
# PBRT_BINARY  pbrt-v3 built with pbrtfilm's recorder (contrib/pbrt-v3/build-pbrt-v3.sh),
#              i.e. one that knows Film "string sampledump".
# OUTDIR       created if missing; existing outputs of this script are overwritten.
# REF_SPP      samples per pixel of the reference (default 2048).
#
# Environment:
#   PBRT_SCENES  pbrt-v3's scenes/ folder (killeroo-simple.pbrt and geometry/killeroo.pbrt).
#                Default: PBRT_BINARY's folder/../pbrt-v3/scenes, which is where
#                build-pbrt-v3.sh leaves the sources (WORKDIR/build/pbrt beside
#                WORKDIR/pbrt-v3), e.g. /tmp/pbrt-work/w/pbrt-v3/scenes for
#                /tmp/pbrt-work/w/build/pbrt. If that folder is missing, it falls back to
#                `git archive` of scenes/ from the pbrt-v3 mirror
#                /work/.mirror/mmp+pbrt-v3/repo (commit 13d871f, or HEAD) into OUTDIR/.pbrt-v3-scenes.
#   NTHREADS     pbrt --nthreads (default 2).
#   REF_ONLY=1 / DUMPS_ONLY=1  do only the reference / only the dumps.
#
# What it makes in OUTDIR:
#   scene.pbrt         pbrt-v3's scenes/killeroo-simple.pbrt with its Film, Sampler and
#                      Integrator replaced: 256x256, PixelFilter "box" xwidth = ywidth = 0.5,
#                      Sampler "halton" (deterministic: a pixel's samples depend only on
#                      the pixel and the sample index), Integrator "path" maxdepth 5. The spp,
#                      image name and dump name are written per render into scene-NAME.pbrt
#                      (scene.pbrt itself has 16 spp, dump-16.pfm, dump-16.bin).
#   geometry           a link to PBRT_SCENES/geometry (the scene's Include "geometry/killeroo.pbrt"
#                      is resolved from the scene file's folder).
#   dump-{4,16,64}.bin pbrt-v3's recorded sample dumps (pbrtfilm binary v1) at 4, 16, 64 spp.
#   dump-{4,16,64}.pfm pbrt-v3's own image of the same render (float32 PFM, lossless).
#   dump-{4,16,64}.exr the same pixels as float32 EXR (converted from the PFM with
#                      OpenImageIO; pbrt-v3's own EXR writer stores half floats, which would
#                      lose ~5e-4 relative, so pbrt is made to write PFM).
#   ref.pfm, ref.exr   a REF_SPP reference rendered by the same pbrt-v3 WITHOUT a sample dump
#                      (same scene, same box filter, halton sampler).
#   scene-*.pbrt       the exact scene file of each render; *.log pbrt's output;
#   times.txt          one line per render: name, spp, wall seconds, the command.
#
# Note: halton is a progressive sequence, so the reference's first 64 samples in each
# pixel are the samples of dump-64 (and of dump-4, dump-16): the reference is not
# independent of the dumps (64/REF_SPP of its samples are shared).
#
# Needs: bash, git+tar only for the mirror fallback, python3 with numpy + OpenImageIO for the
# EXR conversion (PYTHON, default /usr/bin/python3).
# Measured on this 2-core machine with --nthreads 2 (wall time of pbrt, scene load included):
#   4/16/64 spp with dump: 1.3/3.2/11.2 s idle; 1.5/4.8/22.3 s with other builds running.
#   reference without dump: 128 spp 25.8 s (mostly idle) -> ~0.2 s/spp, so 2048 spp is
#   ~7 min on an idle machine; the 2048-spp run measured 829 s with load average ~5.
# times.txt is appended to (one line per render of every run).
set -euo pipefail

die() { echo "render-error-case.sh: $*" >&2; exit 1; }
if [ $# -lt 2 ] || [ $# -gt 3 ]; then die "usage: render-error-case.sh PBRT_BINARY OUTDIR [REF_SPP]"; fi
PBRT=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
[ -x "$PBRT" ] || die "$1: not an executable"
mkdir -p "$2"
OUT=$(cd "$2" && pwd)
REF_SPP=${3:-2048}
NTHREADS=${NTHREADS:-2}
PYTHON=${PYTHON:-/usr/bin/python3}
case $REF_SPP in ''|*[!0-9]*) die "REF_SPP must be a positive integer" ;; esac

# --- locate pbrt-v3's scenes ------------------------------------------------------------
SCENES=${PBRT_SCENES:-$(dirname "$PBRT")/../pbrt-v3/scenes}
if [ ! -f "$SCENES/killeroo-simple.pbrt" ] || [ ! -f "$SCENES/geometry/killeroo.pbrt" ]; then
  [ -n "${PBRT_SCENES:-}" ] && die "PBRT_SCENES=$PBRT_SCENES has no killeroo-simple.pbrt and geometry/killeroo.pbrt"
  MIRROR=/work/.mirror/mmp+pbrt-v3/repo
  [ -d "$MIRROR" ] || die "no scenes at $SCENES and no pbrt-v3 mirror at $MIRROR: set PBRT_SCENES"
  REV=13d871faae88233b327d04cda24022b8bb0093ee
  git --git-dir="$MIRROR" cat-file -e "$REV^{commit}" 2>/dev/null || REV=HEAD
  SCENES=$OUT/.pbrt-v3-scenes/scenes
  rm -rf "$OUT/.pbrt-v3-scenes"; mkdir -p "$OUT/.pbrt-v3-scenes"
  git --git-dir="$MIRROR" archive "$REV" scenes | tar -x -C "$OUT/.pbrt-v3-scenes"
fi
SCENES=$(cd "$SCENES" && pwd)
echo "render-error-case.sh: scenes from $SCENES" >&2
ln -sfn "$SCENES/geometry" "$OUT/geometry"

# --- scene files ---------------------------------------------------------------------------
# write_scene SPP IMAGE DUMP FILE: killeroo-simple.pbrt with the lines from `Film "image"` up
# to (not including) `WorldBegin` replaced. DUMP empty = no "string sampledump".
write_scene() {
  local spp=$1 image=$2 dump=$3 file=$4 dumpparam=""
  [ -n "$dump" ] && dumpparam=" \"string sampledump\" \"$dump\""
  local src=$SCENES/killeroo-simple.pbrt
  if ! grep -q '^Film "image"' "$src" || ! grep -q '^WorldBegin' "$src"; then
    die "$src: no Film \"image\" / WorldBegin line"
  fi
  {
    sed -n '/^Film "image"/q;p' "$src"
    cat <<EOF
# render-error-case.sh: pbrt-v3's scenes/killeroo-simple.pbrt with its Film, Sampler and
# Integrator replaced and a PixelFilter added. Include "geometry/killeroo.pbrt" below is
# pbrt-v3's scenes/geometry/killeroo.pbrt, resolved from this file's folder.
Film "image" "integer xresolution" [256] "integer yresolution" [256]
    "string filename" "$image"$dumpparam
PixelFilter "box" "float xwidth" [0.5] "float ywidth" [0.5]
Sampler "halton" "integer pixelsamples" [$spp]
Integrator "path" "integer maxdepth" [5]

EOF
    sed -n '/^WorldBegin/,$p' "$src"
  } > "$file"
}

write_scene 16 dump-16.pfm dump-16.bin "$OUT/scene.pbrt"

to_exr() {  # float32 PFM -> float32 EXR, pixel for pixel
  "$PYTHON" - "$1" "$2" <<'EOF'
import sys, OpenImageIO as oiio
src, dst = sys.argv[1:]
img = oiio.ImageBuf(src)
if img.has_error:
    sys.exit(f"{src}: {img.geterror()}")
if not img.write(dst, "float"):
    sys.exit(f"{dst}: {img.geterror()}")
EOF
}

# render NAME SPP WITH_DUMP
render() {
  local name=$1 spp=$2 dump=""
  [ "$3" = 1 ] && dump=$name.bin
  write_scene "$spp" "$name.pfm" "$dump" "$OUT/scene-$name.pbrt"
  rm -f "$OUT/$name.pfm" "$OUT/$name.exr" ${dump:+"$OUT/$dump"}
  local cmd=("$PBRT" --nthreads "$NTHREADS" "scene-$name.pbrt")
  echo "render-error-case.sh: (cd $OUT && ${cmd[*]})" >&2
  local t0 t1
  t0=$(date +%s.%N)
  (cd "$OUT" && "${cmd[@]}") > "$OUT/$name.log" 2>&1 || { tail -20 "$OUT/$name.log" >&2; die "$name: pbrt failed"; }
  t1=$(date +%s.%N)
  # pbrt exits 0 even after an Error(): check that the files are there.
  [ -s "$OUT/$name.pfm" ] || { tail -20 "$OUT/$name.log" >&2; die "$name: pbrt wrote no $name.pfm"; }
  if [ -n "$dump" ]; then
    [ -s "$OUT/$dump" ] || { tail -20 "$OUT/$name.log" >&2; die "$name: pbrt wrote no $dump"; }
  fi
  to_exr "$OUT/$name.pfm" "$OUT/$name.exr"
  local secs
  secs=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }')
  printf '%s spp=%s wall_s=%s cmd=(cd %s && %s)\n' "$name" "$spp" "$secs" "$OUT" "${cmd[*]}" | tee -a "$OUT/times.txt" >&2
}

if [ "${REF_ONLY:-0}" != 1 ]; then
  for spp in 4 16 64; do render "dump-$spp" "$spp" 1; done
fi
if [ "${DUMPS_ONLY:-0}" != 1 ]; then
  render ref "$REF_SPP" 0
fi
echo "render-error-case.sh: done: $OUT" >&2
