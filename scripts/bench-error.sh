#!/usr/bin/env bash
# Run time against error (a benchmark, not a test), through `pbrtfilm bench`:
#   scripts/bench-error.sh OUTDIR [--quick]
#     synthetic scenes (pbrtfilm synth) against their exactly filtered
#     references: OUTDIR/error.{csv,json,md,png} (bench/error.md is
#     `scripts/bench-error.sh bench`).
#   scripts/bench-error.sh --real DIR OUT.md
#     a real pbrt-v3 render (dumps at 4, 16, 64 spp and a high-spp reference
#     made by contrib/pbrt-v3/render-error-case.sh).
# Builds nothing and writes only where it is told; the binary is $PBRTFILM
# (default build/pbrtfilm).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PBRTFILM=${PBRTFILM:-$ROOT/build/pbrtfilm}
[ -x "$PBRTFILM" ] || { echo "no pbrtfilm at $PBRTFILM: build it (scripts/build.sh) or set PBRTFILM" >&2; exit 2; }
if [ "${1:-}" = "--real" ]; then
  [ -f "${2:-}/ref.exr" ] && [ -n "${3:-}" ] ||
    { echo "usage: $0 --real DIR OUT.md (DIR from contrib/pbrt-v3/render-error-case.sh)" >&2; exit 2; }
  exec /usr/bin/python3 "$ROOT/scripts/bench_error_real.py" "$PBRTFILM" "$2" "$3"
fi
[ -n "${1:-}" ] && [ "${1:0:1}" != - ] || { echo "usage: $0 OUTDIR [--quick] | --real DIR OUT.md" >&2; exit 2; }
mkdir -p "$1"
exec /usr/bin/python3 "$ROOT/scripts/bench_error.py" "$PBRTFILM" "$@"
