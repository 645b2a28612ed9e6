#!/usr/bin/env bash
# Installs the Debian packages pbrtfilm needs to build, test and benchmark,
# and those of the farm tests (scripts/test-slurm.sh: slurm-wlm, munge;
# scripts/test-farm-ssh.sh: openssh-server, rsync) and of the Python module
# (python/: python3-numpy, python3-openimageio; python3-zstandard for
# compressed dumps). libzstd-dev and zlib1g-dev read and write compressed
# dumps (zstd, the CLI, makes test inputs). Installs only what is
# missing; prints nothing when everything is there. dpkg-dev gives cpack the
# dependency list of the .deb (dpkg-shlibdeps); man-db checks the man page.
set -euo pipefail
pkgs=(build-essential cmake pkg-config
      libopenimageio-dev openimageio-tools libopenexr-dev libimath-dev
      libcli11-dev nlohmann-json3-dev catch2
      clang libclang-rt-14-dev parallel gnuplot-nox python3 python3-numpy python3-openimageio
      slurm-wlm munge openssh-server openssh-client rsync iproute2
      libzstd-dev zlib1g-dev zstd python3-zstandard
      dpkg-dev man-db)
installed=$(dpkg-query -W -f='${Package} ${db:Status-Status}\n' "${pkgs[@]}" 2>/dev/null || true)
missing=()
for p in "${pkgs[@]}"; do grep -qx "$p installed" <<<"$installed" || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
