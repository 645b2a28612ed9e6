#!/usr/bin/env bash
# Reconstruct across cores or machines with GNU parallel, then merge exactly.
#
#   scripts/farm.sh -o OUT.exr [-n SHARDS] [-j JOBS] [-S SSHLOGIN]... [-w WORKDIR] [-W REMOTE_WORKDIR] DUMP... [-- RECONSTRUCT OPTIONS]
#
# One dump is split into SHARDS binary shards (pbrtfilm split); several dumps
# are each one shard. Every shard becomes a partial film (reconstruct
# --partial) on a GNU parallel job slot, locally or on the --sshlogin hosts,
# and pbrtfilm merge sums them into OUT. A host gets each shard in a work
# folder of its own (REMOTE_WORKDIR/JOB, default a fresh one under
# ~/.parallel/tmp), runs PBRTFILM_REMOTE there (default pbrtfilm, on its
# PATH), the partial film comes back (GNU parallel --transferfile/--return,
# rsync on both ends) and --cleanup removes both from the host.
# Example, two machines and this one:
#   scripts/farm.sh -o frame.exr -n 32 -S 8/render1 -S 8/render2 -S : big.bin -- --filter gaussian
set -euo pipefail
PF=${PBRTFILM:-$(command -v pbrtfilm || echo "$(dirname "$0")/../build/pbrtfilm")}
RPF=${PBRTFILM_REMOTE:-pbrtfilm}
out=""; shards=0; jobs=""; work=""; rwork=""; ssh=(); dumps=(); opts=()
while [ $# -gt 0 ]; do
  case "$1" in
    -o) out=$2; shift 2 ;;
    -n) shards=$2; shift 2 ;;
    -j) jobs=$2; shift 2 ;;
    -S) ssh+=(--sshlogin "$2"); shift 2 ;;
    -w) work=$2; shift 2 ;;
    -W) rwork=$2; shift 2 ;;
    --) shift; opts=("$@"); break ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) dumps+=("$1"); shift ;;
  esac
done
[ -n "$out" ] && [ ${#dumps[@]} -gt 0 ] || { echo "usage: farm.sh -o OUT [-n SHARDS] [-j JOBS] [-S LOGIN]... [-w DIR] [-W REMOTE_DIR] DUMP... [-- OPTIONS]" >&2; exit 2; }
command -v parallel >/dev/null || { echo "farm.sh: GNU parallel is not installed (scripts/setup.sh)" >&2; exit 1; }
cleanup=""
if [ -z "$work" ]; then work=$(mktemp -d); cleanup=$work; fi
trap '[ -z "$cleanup" ] || rm -rf "$cleanup"' EXIT
mkdir -p "$work"; work=$(cd "$work" && pwd)
if [ "$shards" -gt 1 ] && [ ${#dumps[@]} -eq 1 ]; then
  "$PF" split "${dumps[0]}" -n "$shards" -o "$work/shard"
  list=("$work"/shard-*.bin)
else
  list=()
  for d in "${dumps[@]}"; do case "$d" in /*) list+=("$d") ;; *) list+=("$PWD/$d") ;; esac; done
fi
popts=(--will-cite --halt now,fail=1 --joblog "$work/joblog")
[ -n "$jobs" ] && popts+=(-j "$jobs")
local_cmd="'$PF' reconstruct {} -o '$work'/{#}.part.exr --partial -q ${opts[*]:-}"
if [ ${#ssh[@]} -gt 0 ]; then
  # rsync recreates the part of a path after /./ in the job's work folder on
  # the host: the shard arrives there as {/}; the partial film {#}.part.exr
  # comes back as $work/{#}.part.exr. A local slot (-S :) transfers nothing
  # and finds no {/} in its fresh work folder: it reads and writes in place.
  rwd=...; [ -z "$rwork" ] || rwd="$rwork/{#}"
  popts+=("${ssh[@]}" --wd "$rwd" --transferfile '{//}/./{/}' --return "$work/./{#}.part.exr" --cleanup)
  cmd="if [ -f {/} ]; then $(printf %q "$RPF") reconstruct {/} -o {#}.part.exr --partial -q ${opts[*]:-}; else $local_cmd; fi"
else
  cmd=$local_cmd
fi
parallel "${popts[@]}" "$cmd" ::: "${list[@]}"
parts=()
for ((i = 1; i <= ${#list[@]}; i++)); do parts+=("$work/$i.part.exr"); done
"$PF" merge "${parts[@]}" -o "$out"
