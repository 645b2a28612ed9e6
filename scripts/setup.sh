#!/usr/bin/env bash
# Installs the Debian packages pbrtfilm needs to build, test and benchmark.
set -euo pipefail
pkgs=(build-essential cmake pkg-config
      libopenimageio-dev openimageio-tools libopenexr-dev libimath-dev
      libcli11-dev nlohmann-json3-dev catch2
      clang libclang-rt-14-dev parallel gnuplot-nox python3)
missing=()
for p in "${pkgs[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
