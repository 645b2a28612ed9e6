#!/usr/bin/env bash
# Builds pbrt-v3 (commit 13d871f) with pbrtfilm's sample-dump recorder:
# the film parameter "string sampledump" "out.bin" records every
# FilmTile::AddSample and Film::AddSplat call as a pbrtfilm dump.
#
#   build-pbrt-v3.sh [-j N] SOURCE PBRTFILM_PREFIX [WORKDIR]
#
# SOURCE   a pbrt-v3 source tree (patched in place), a git repository of
#          pbrt-v3 without work tree (e.g. a mirror; commit 13d871f is
#          extracted to WORKDIR/pbrt-v3), or a tarball of the sources
#          (extracted to WORKDIR/pbrt-v3).
# PBRTFILM_PREFIX  where pbrtfilm is installed (cmake --install ... --prefix):
#          lib/cmake/pbrtfilm is used by find_package(pbrtfilm CONFIG).
# WORKDIR  default ./pbrt-v3-pbrtfilm; the build goes to WORKDIR/build.
#
# It applies pbrt-v3.patch, copies pbrtfilm_recorder.{h,cpp} to src/ext/
# (pbrt's CMakeLists compiles everything there), replaces the submodule block
# of pbrt's CMakeLists (zlib, OpenEXR, glog, ptex: the snapshots lack them) by
# Debian's packages through find_package, replaces src/textures/ptex.cpp by a
# stub (Debian has no Ptex), installs libgoogle-glog-dev if it is missing,
# builds the pbrt executable only, and prints its path as the last line.
# Running it again changes nothing and rebuilds only what changed.
set -euo pipefail
PBRT_COMMIT=13d871faae88233b327d04cda24022b8bb0093ee
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
JOBS=2
die() { echo "build-pbrt-v3.sh: $*" >&2; exit 1; }
log() { echo "build-pbrt-v3.sh: $*" >&2; }
if [ "${1:-}" = -j ]; then JOBS=${2:?-j needs a number}; shift 2; fi
[ $# -ge 2 ] && [ $# -le 3 ] || { sed -n '5,14p' "$0" >&2; exit 2; }
SOURCE=$1 PREFIX=$(cd "$2" && pwd) WORK=${3:-$PWD/pbrt-v3-pbrtfilm}
[ -f "$PREFIX/lib/cmake/pbrtfilm/pbrtfilmConfig.cmake" ] || die "$PREFIX: no lib/cmake/pbrtfilm (install pbrtfilm there first)"
mkdir -p "$WORK"; WORK=$(cd "$WORK" && pwd)

# 1. The sources.
if [ -f "$SOURCE/src/core/film.h" ]; then
  SRC=$(cd "$SOURCE" && pwd)
else
  SRC=$WORK/pbrt-v3
  if [ ! -f "$SRC/.pbrtfilm-extracted" ]; then
    rm -rf "$SRC"; mkdir -p "$SRC"
    if [ -d "$SOURCE" ] && git -C "$SOURCE" rev-parse --git-dir >/dev/null 2>&1; then
      log "extracting $PBRT_COMMIT from $SOURCE"
      git -C "$SOURCE" archive "$PBRT_COMMIT" | tar -x -C "$SRC"
    elif [ -f "$SOURCE" ]; then
      log "extracting $SOURCE"
      tar -xf "$SOURCE" -C "$SRC"
      # A tarball with one top folder (pbrt-v3-13d871f/...): lift it.
      if [ ! -f "$SRC/CMakeLists.txt" ] && [ "$(ls -A "$SRC" | wc -l)" = 1 ]; then
        top=$SRC/$(ls -A "$SRC")
        (shopt -s dotglob; mv "$top"/* "$SRC"/) && rmdir "$top"
      fi
    else
      die "$SOURCE: neither a pbrt-v3 source tree, a git repository nor a tarball"
    fi
    [ -f "$SRC/src/core/film.h" ] || die "$SOURCE: no src/core/film.h after extraction: not pbrt-v3"
    echo "$SOURCE" > "$SRC/.pbrtfilm-extracted"
  fi
fi
log "sources: $SRC"

# 2. Debian's glog (zlib and OpenEXR come with pbrtfilm's own build deps).
if ! dpkg -s libgoogle-glog-dev >/dev/null 2>&1; then
  log "installing libgoogle-glog-dev"
  if [ "$(id -u)" = 0 ]; then apt-get install -y libgoogle-glog-dev >&2
  else sudo apt-get install -y libgoogle-glog-dev >&2; fi
fi
for pkg in zlib1g-dev libopenexr-dev; do
  dpkg -s "$pkg" >/dev/null 2>&1 || die "$pkg is not installed (apt-get install $pkg)"
done

# 3. The recorder patch (once), and our files (copied only when they differ,
#    so that a second run rebuilds nothing).
cd "$SRC"
if patch -p1 -R --dry-run -s -f < "$HERE/pbrt-v3.patch" >/dev/null 2>&1; then
  log "pbrt-v3.patch is already applied"
else
  patch -p1 --forward -s < "$HERE/pbrt-v3.patch" || die "pbrt-v3.patch does not apply to $SRC (pbrt-v3 $PBRT_COMMIT expected)"
  log "applied pbrt-v3.patch"
fi
put() {  # put FROM TO
  cmp -s "$1" "$2" || cp "$1" "$2"
}
put "$HERE/pbrtfilm_recorder.h" src/ext/pbrtfilm_recorder.h
put "$HERE/pbrtfilm_recorder.cpp" src/ext/pbrtfilm_recorder.cpp
if ! grep -q 'pbrtfilm contrib/pbrt-v3/ptex_stub.cpp' src/textures/ptex.cpp; then
  [ -f src/textures/ptex.cpp.orig ] || cp src/textures/ptex.cpp src/textures/ptex.cpp.orig
fi
{ echo "// pbrtfilm contrib/pbrt-v3/ptex_stub.cpp (the original: ptex.cpp.orig)"; cat "$HERE/ptex_stub.cpp"; } > "$WORK/ptex.cpp.new"
put "$WORK/ptex.cpp.new" src/textures/ptex.cpp; rm -f "$WORK/ptex.cpp.new"

# 4. CMakeLists: Debian's zlib, OpenEXR and glog instead of the submodules.
python3 - CMakeLists.txt <<'PY'
import re, sys
path = sys.argv[1]
s = open(path).read()
MARK = "# pbrtfilm build-pbrt-v3.sh: Debian's libraries"
if MARK in s:
    sys.exit(0)
def cut(s, start, end, new, keep_end=True):
    i = s.index(start)
    j = s.index(end, i)
    return s[:i] + new + s[j if keep_end else j + len(end):]
# The checks that the four submodule folders exist.
s = cut(s, 'if(NOT IS_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/src/ext/openexr/OpenEXR")',
        'FIND_PACKAGE ( Sanitizers )', '')
# The zlib, OpenEXR, glog and ptex sections.
s = cut(s, '###########################################################################\n# zlib\n',
        'INCLUDE_DIRECTORIES ( src/ext/ptex/src/ptex )\n',
        '###########################################################################\n'
        + MARK + '\n# (zlib, OpenEXR 3, glog; no Ptex: src/textures/ptex.cpp is a stub)\n\n'
        'FIND_PACKAGE ( ZLIB REQUIRED )\n'
        'FIND_PACKAGE ( OpenEXR CONFIG REQUIRED )\n'
        'FIND_PACKAGE ( glog CONFIG REQUIRED )\n', keep_end=False)
# Link them to the static pbrt library instead of the submodules' targets.
old = '  ${OPENEXR_LIBS}\n  glog\n  Ptex_static\n  ${ZLIB_LIBRARY}\n'
assert s.count(old) == 1, "SET(ALL_PBRT_LIBS ...) is not the expected one"
s = s.replace(old, '')
s = s.replace('SET(ALL_PBRT_LIBS\n',
              'TARGET_LINK_LIBRARIES ( pbrt OpenEXR::OpenEXR glog::glog ZLIB::ZLIB )\n\nSET(ALL_PBRT_LIBS\n', 1)
open(path, 'w').write(s)
print("build-pbrt-v3.sh: CMakeLists.txt: Debian's zlib, OpenEXR and glog", file=sys.stderr)
PY

# 5. Configure and build the pbrt executable.
BUILD=$WORK/build
# pbrtfilm_DIR every time: a second run with another prefix must not keep the cached one.
cmake -S "$SRC" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -Dpbrtfilm_DIR="$PREFIX/lib/cmake/pbrtfilm" >&2
cmake --build "$BUILD" --target pbrt_exe -j "$JOBS" >&2
[ -x "$BUILD/pbrt" ] || die "no $BUILD/pbrt after the build"
echo "$BUILD/pbrt"
