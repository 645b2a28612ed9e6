#!/usr/bin/env bash
# Reconstruct across cores or machines with GNU parallel, then merge exactly.
#
#   scripts/farm.sh -o OUT.exr [-n SHARDS] [-j JOBS] [-S SSHLOGIN]... [-w WORKDIR] DUMP... [-- RECONSTRUCT OPTIONS]
#
# One dump is split into SHARDS binary shards (pbrtfilm split); several dumps
# are each one shard. Every shard becomes a partial film (reconstruct
# --partial) on a GNU parallel job slot, locally or on the --sshlogin hosts
# (which need pbrtfilm on their PATH; shards go there and partial films come
# back with --transferfile/--return), and pbrtfilm merge sums them into OUT.
# Example, two machines and this one:
#   scripts/farm.sh -o frame.exr -n 32 -S 8/render1 -S 8/render2 -S : big.bin -- --filter gaussian
set -euo pipefail
PF=${PBRTFILM:-$(command -v pbrtfilm || echo "$(dirname "$0")/../build/pbrtfilm")}
out=""; shards=0; jobs=""; work=""; ssh=(); dumps=(); opts=()
while [ $# -gt 0 ]; do
  case "$1" in
    -o) out=$2; shift 2 ;;
    -n) shards=$2; shift 2 ;;
    -j) jobs=$2; shift 2 ;;
    -S) ssh+=(--sshlogin "$2"); shift 2 ;;
    -w) work=$2; shift 2 ;;
    --) shift; opts=("$@"); break ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) dumps+=("$1"); shift ;;
  esac
done
[ -n "$out" ] && [ ${#dumps[@]} -gt 0 ] || { echo "usage: farm.sh -o OUT [-n SHARDS] [-j JOBS] [-S LOGIN] DUMP... [-- OPTIONS]" >&2; exit 2; }
command -v parallel >/dev/null || { echo "farm.sh: GNU parallel is not installed (scripts/setup.sh)" >&2; exit 1; }
cleanup=""
if [ -z "$work" ]; then work=$(mktemp -d); cleanup=$work; fi
trap '[ -z "$cleanup" ] || rm -rf "$cleanup"' EXIT
if [ "$shards" -gt 1 ] && [ ${#dumps[@]} -eq 1 ]; then
  "$PF" split "${dumps[0]}" -n "$shards" -o "$work/shard"
  list=("$work"/shard-*.bin)
else
  list=("${dumps[@]}")
fi
popts=(--will-cite --halt now,fail=1 --joblog "$work/joblog")
[ -n "$jobs" ] && popts+=(-j "$jobs")
if [ ${#ssh[@]} -gt 0 ]; then
  popts+=("${ssh[@]}" --transferfile {} --return {.}.part.exr --cleanup)
  cmd="pbrtfilm reconstruct {} -o {.}.part.exr --partial -q ${opts[*]:-}"
else
  cmd="'$PF' reconstruct {} -o '$work'/{#}.part.exr --partial -q ${opts[*]:-}"
fi
parallel "${popts[@]}" "$cmd" ::: "${list[@]}"
if [ ${#ssh[@]} -gt 0 ]; then parts=("${list[@]/%.bin/.part.exr}"); else parts=("$work"/*.part.exr); fi
"$PF" merge "${parts[@]}" -o "$out"
