#!/usr/bin/env bash
# The cost of --spp K and of the half buffers (--estimate-error, --aov half):
# median wall time of N runs of each, against the same run without them
# (docs/ERROR_ESTIMATE.md "Cost"). A tile-ordered pbrt-v3 dump (the killeroo
# read 8 times as one stream: 3.7M camera samples) and a scattered synth dump.
#   scripts/bench-spp-half.sh [PBRTFILM] [RUNS]      (BASE=other/pbrtfilm also times that binary, options off)
set -eu
P=${1:-build/pbrtfilm}; N=${2:-7}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
K=tests/data/pbrt-v3/A-killeroo-path-gaussian.bin
"$P" synth zoneplate -o "$T/scattered.bin" --resolution 512 512 --spp 16 --sampling random --order random -q
med() {  # med ARGS...: median wall seconds of N runs
  for i in $(seq "$N"); do
    s=$(date +%s%N); "$@" > /dev/null 2>&1; e=$(date +%s%N); echo $(( (e - s) / 1000 ))
  done | sort -n | awk '{a[NR]=$1} END {printf "%.3f", a[int((NR+1)/2)] / 1e6}'
}
row() {  # row NAME BIN INPUTS... -- OPTIONS...
  local name=$1 bin=$2; shift 2
  printf "| %s | %s |\n" "$name" "$(med "$bin" reconstruct "$@" -o "$T/x.exr" -q)"
}
for d in killeroo scattered; do
  if [ $d = killeroo ]; then in=(); for i in 1 2 3 4 5 6 7 8; do in+=("$K"); done; f=gaussian; else in=("$T/scattered.bin"); f=gaussian; fi
  echo "$d ($f), median of $N runs, seconds:"
  echo "| run | wall s |"; echo "|---|---|"
  [ -n "${BASE:-}" ] && row "base binary, off" "$BASE" "${in[@]}" --filter $f
  row "off" "$P" "${in[@]}" --filter $f
  row "--spp 2" "$P" "${in[@]}" --filter $f --spp 2
  row "--spp 1000 (keeps all)" "$P" "${in[@]}" --filter $f --spp 1000
  row "--estimate-error" "$P" "${in[@]}" --filter $f --estimate-error
  row "--aov half" "$P" "${in[@]}" --filter $f --aov half
  row "--spp 2 --estimate-error" "$P" "${in[@]}" --filter $f --spp 2 --estimate-error
  [ -n "${BASE:-}" ] && row "base binary, off (again)" "$BASE" "${in[@]}" --filter $f
  row "off (again)" "$P" "${in[@]}" --filter $f
  echo
done
