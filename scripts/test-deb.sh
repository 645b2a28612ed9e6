#!/usr/bin/env bash
# The Debian package, for real (root: it installs into this machine and
# removes itself again): `cpack -G DEB` in the build folder, its Depends from
# dpkg-shlibdeps, `apt-get install ./pbrtfilm_*.deb`, then the installed tool
# (PNG and compare), its man page, the Python module with Debian's python3, and
# the example renderer against the system's CMake package; then `apt-get
# remove`.
#   scripts/test-deb.sh [BUILD_DIR]
set -uo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
BUILD=$(cd "${1:-${BUILD_DIR:-build}}" && pwd)
[ "$(id -u)" = 0 ] || { echo "test-deb.sh: needs root (it installs the package); skipped"; exit 0; }
if dpkg-query -W -f='${Status}' pbrtfilm 2>/dev/null | grep -q installed; then
  echo "test-deb.sh: a pbrtfilm package is installed already; not touching it"; exit 1
fi
T=$(mktemp -d)
. tests/test_lib.sh
cleanup() { apt-get remove -y -qq pbrtfilm >/dev/null 2>&1; rm -rf "$T"; }
trap cleanup EXIT
(cd "$BUILD" && rm -f pbrtfilm_*.deb && cpack -G DEB >"$T/cpack.log" 2>&1) || { cat "$T/cpack.log"; exit 1; }
DEB=$(ls "$BUILD"/pbrtfilm_*.deb)
expect 0 'Depends: .*libopenexr.*libopenimageio' -- dpkg-deb -I "$DEB"
# compressed dumps: libzstd and zlib, found by dpkg-shlibdeps as the others
expect 0 'Depends: .*libzstd1' -- dpkg-deb -I "$DEB"
expect 0 'Depends: .*zlib1g' -- dpkg-deb -I "$DEB"
expect 0 'usr/bin/pbrtfilm' -- dpkg-deb -c "$DEB"
expect 0 'usr/lib/pbrtfilm/libpbrtfilm_oiio.so' -- dpkg-deb -c "$DEB"
# Debian's layout: the man page gzip -9n compressed (no plain one), the
# machine-readable copyright file, the README with the docs it links to
expect 0 'usr/share/man/man1/pbrtfilm\.1\.gz$' -- dpkg-deb -c "$DEB"
n=$((n+1)); ! dpkg-deb -c "$DEB" | grep -q 'man1/pbrtfilm\.1$' || fail "the .deb holds an uncompressed man page"
expect 0 'usr/share/doc/pbrtfilm/copyright$' -- dpkg-deb -c "$DEB"
expect 0 'usr/share/doc/pbrtfilm/docs/SAMPLE_FORMAT\.md$' -- dpkg-deb -c "$DEB"
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$DEB" >"$T/apt.log" 2>&1 || { cat "$T/apt.log"; fail "apt-get install $DEB"; }
expect 0 "^/usr/bin/pbrtfilm$" -- sh -c 'command -v pbrtfilm'
expect 0 'camera samples' -- /usr/bin/pbrtfilm reconstruct data/example.bin -o "$T/a.png" --filter gaussian
expect 0 'camera samples' -- /usr/bin/pbrtfilm reconstruct data/example.bin -o "$T/a.exr" --filter gaussian
expect 0 'PASS' -- /usr/bin/pbrtfilm compare "$T/a.exr" "$T/a.exr" --fail-max 0
expect 0 'PBRTFILM' -- man -P cat pbrtfilm
expect 0 'PBRTFILM' -- man -l /usr/share/man/man1/pbrtfilm.1.gz
# gzip -n: no file name and a zero time stamp in the header (reproducible)
n=$((n+1)); [ "$(od -An -tx1 -j3 -N5 /usr/share/man/man1/pbrtfilm.1.gz | tr -d ' ')" = 0000000000 ] ||
  fail "the man page was not compressed with gzip -n (name or time stamp in its header)"
C=/usr/share/doc/pbrtfilm/copyright
n=$((n+1)); [ "$(head -1 "$C")" = 'Format: https://www.debian.org/doc/packaging-manuals/copyright-format/1.0/' ] || fail "$C: not the machine-readable format"
expect 0 '^Files: \*$' -- cat "$C"
expect 0 '^License: BSD-2-Clause$' -- cat "$C"
expect 0 '^Copyright: 2026 the pbrtfilm developers$' -- cat "$C"
expect 0 '^ THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS' -- cat "$C"
expect 0 '/usr/lib/python3/dist-packages/pbrtfilm' -- /usr/bin/python3 -c 'import pbrtfilm; print(pbrtfilm.__file__)'
expect 0 '^-lpbrtfilm' -- pkg-config --libs pbrtfilm
if cmake -S examples/minimal-renderer -B "$T/ex" >"$T/ex.log" 2>&1 && cmake --build "$T/ex" >>"$T/ex.log" 2>&1; then
  expect 0 'minimal-renderer: 76800 camera samples' -- "$T/ex/minimal-renderer" "$T/mr.bin"
  expect 0 'camera samples, 80 splats' -- /usr/bin/pbrtfilm reconstruct "$T/mr.bin" -o "$T/mr.png"
else
  n=$((n+1)); tail -20 "$T/ex.log"; fail "the example renderer does not build against the installed package"
fi
apt-get remove -y -qq pbrtfilm >/dev/null 2>&1
n=$((n+1)); [ ! -e /usr/bin/pbrtfilm ] || fail "apt-get remove left /usr/bin/pbrtfilm"
echo "$((n - fails))/$n Debian package checks passed"
[ "$fails" = 0 ]
