#!/usr/bin/env bash
# Run time against error (not a test): builds, then runs scripts/bench_error.py,
# which writes bench/error.{csv,json,md,png}.   scripts/bench-error.sh [--quick]
# With --real DIR: the same table on a real pbrt-v3 render (dumps at 4, 16, 64
# spp and a high-spp reference made by contrib/pbrt-v3/render-error-case.sh),
# each film measured with reconstruct --reference: bench/error-real.md.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh >/dev/null
if [ "${1:-}" = "--real" ]; then
  [ -f "${2:-}/ref.exr" ] || { echo "usage: $0 --real DIR (DIR from contrib/pbrt-v3/render-error-case.sh)" >&2; exit 2; }
  exec /usr/bin/python3 scripts/bench_error_real.py build/pbrtfilm "$2" bench/error-real.md
fi
python3 scripts/bench_error.py "$@"
