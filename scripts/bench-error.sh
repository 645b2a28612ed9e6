#!/usr/bin/env bash
# Run time against error (not a test): builds, then runs scripts/bench_error.py,
# which writes bench/error.{csv,json,md,png}.   scripts/bench-error.sh [--quick]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh >/dev/null
python3 scripts/bench_error.py "$@"
