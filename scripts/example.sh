#!/usr/bin/env bash
# From a fresh Debian machine: installs the packages, builds, and reconstructs
# the bundled pbrt-v3 dump (data/example.bin) to out/example.exr and .png.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
mkdir -p out
build/pbrtfilm reconstruct data/example.bin -o out/example.exr --filter gaussian
build/pbrtfilm reconstruct data/example.bin -o out/example.png --filter gaussian
echo "wrote out/example.exr and out/example.png"
