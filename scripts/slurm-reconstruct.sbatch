#!/usr/bin/env bash
# Slurm: one partial film per shard as a job array, then a merge job that runs
# only when every shard succeeded. Run this script directly (not through
# sbatch) on a machine that can submit; it submits itself:
#
#   scripts/slurm-reconstruct.sbatch -o OUT [-n SHARDS] [-c CPUS] [-w DIR] DUMP... [-- RECONSTRUCT OPTIONS]
#
# One dump is split into SHARDS shards in DIR (pbrtfilm split); several dumps
# are each one shard. The memory a shard needs is what pbrtfilm says, the
# largest over the shards of
#   pbrtfilm reconstruct SHARD -o x.exr --partial --threads CPUS --dry-run --stats-json - -q OPTIONS
# (memory.estimated_peak_bytes), plus 1/8, in MiB. Then
#   sbatch --array=1-N --cpus-per-task=CPUS --mem=MEM   THIS task ...   (SHARD -> DIR/part-ID.exr)
#   sbatch --dependency=afterok:ARRAY --kill-on-invalid-dep=yes --mem=2*MEM THIS merge ...
# and prints "ARRAY_JOB_ID MERGE_JOB_ID" on stdout. A shard that fails is a
# FAILED array task, and the merge is then cancelled, never run on an
# incomplete set. The merge gets twice a shard's memory (the merged film and
# one part's buffer).
#
# DIR (default OUT without its extension, plus .shards) and OUT must be on a
# filesystem the nodes share, and pbrtfilm at the same absolute path on the
# nodes: PBRTFILM, else pbrtfilm on PATH. Slurm logs go to DIR/slurm-*.out.
# Other sbatch options come from Slurm's SBATCH_* variables (SBATCH_PARTITION,
# SBATCH_ACCOUNT, SBATCH_TIMELIMIT, ...). Without cgroups (task/cgroup),
# Slurm schedules by --mem but does not enforce it; pbrtfilm's own check
# against the cgroup, ulimit -v and available RAM then refuses a run that
# cannot fit.
#SBATCH --job-name=pbrtfilm
set -euo pipefail

if [ -n "${SLURM_JOB_ID:-}" ] && { [ "${1:-}" = task ] || [ "${1:-}" = merge ]; }; then
  # inside a job: task PBRTFILM LIST [OPTIONS] or merge PBRTFILM LIST OUT
  mode=$1 pf=$2 list=$3; shift 3
  dir=$(dirname "$list")
  threads=${SLURM_CPUS_PER_TASK:-1}
  case "$mode" in
    task)
      id=${SLURM_ARRAY_TASK_ID:?not an array task}
      shard=$(sed -n "${id}p" "$list")
      [ -n "$shard" ] || { echo "slurm-reconstruct: no line $id in $list" >&2; exit 1; }
      exec "$pf" reconstruct "$shard" -o "$dir/part-$id.exr" --partial --threads "$threads" -q "$@" ;;
    merge)
      out=$1; n=$(wc -l < "$list"); parts=()
      for ((i = 1; i <= n; i++)); do parts+=("$dir/part-$i.exr"); done
      exec "$pf" merge "${parts[@]}" -o "$out" --threads "$threads" -q ;;
  esac
fi

usage() { echo "usage: slurm-reconstruct.sbatch -o OUT [-n SHARDS] [-c CPUS] [-w DIR] DUMP... [-- OPTIONS]" >&2; exit 2; }
abspath() { case "$1" in /*) echo "$1" ;; *) echo "$PWD/$1" ;; esac; }
out=""; shards=1; cpus=8; dir=""; dumps=(); opts=()
while [ $# -gt 0 ]; do
  case "$1" in
    -o) out=$2; shift 2 ;;
    -n) shards=$2; shift 2 ;;
    -c) cpus=$2; shift 2 ;;
    -w) dir=$2; shift 2 ;;
    --) shift; opts=("$@"); break ;;
    -h|--help) sed -n '2,27p' "$0"; exit 0 ;;
    -*) usage ;;
    *) dumps+=("$1"); shift ;;
  esac
done
[ -n "$out" ] && [ ${#dumps[@]} -gt 0 ] || usage
command -v sbatch >/dev/null || { echo "slurm-reconstruct: sbatch not found" >&2; exit 1; }
pf=${PBRTFILM:-$(command -v pbrtfilm || true)}
[ -n "$pf" ] && [ -x "$pf" ] || { echo "slurm-reconstruct: pbrtfilm not found (set PBRTFILM)" >&2; exit 1; }
pf=$(abspath "$pf"); out=$(abspath "$out")
dir=$(abspath "${dir:-${out%.*}.shards}")
mkdir -p "$dir"
rm -f "$dir"/part-*.exr "$dir"/shards.txt

if [ "$shards" -gt 1 ] && [ ${#dumps[@]} -eq 1 ]; then
  "$pf" split "${dumps[0]}" -n "$shards" -o "$dir/shard" -q
  for ((i = 0; i < shards; i++)); do echo "$dir/shard-$i.bin"; done > "$dir/shards.txt"
else
  for d in "${dumps[@]}"; do abspath "$d"; done > "$dir/shards.txt"
fi

# what pbrtfilm says a shard needs, the largest over the shards
peak=0
while read -r shard; do
  est=$("$pf" reconstruct "$shard" -o "$dir/dry-run.exr" --partial --threads "$cpus" --dry-run --stats-json - -q "${opts[@]}" |
        sed -n 's/.*"estimated_peak_bytes": *\([0-9][0-9]*\).*/\1/p')
  [ -n "$est" ] || { echo "slurm-reconstruct: no memory estimate for $shard" >&2; exit 1; }
  [ "$est" -gt "$peak" ] && peak=$est
done < "$dir/shards.txt"
mem=$(( (peak + peak / 8 + 1048575) / 1048576 ))
n=$(wc -l < "$dir/shards.txt")

array=$(sbatch --parsable --array="1-$n" --cpus-per-task="$cpus" --mem="${mem}M" \
  --output="$dir/slurm-%A_%a.out" "$0" task "$pf" "$dir/shards.txt" "${opts[@]}")
array=${array%%;*}
merge=$(sbatch --parsable --job-name=pbrtfilm-merge --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --cpus-per-task="$cpus" --mem="$((2 * mem))M" --output="$dir/slurm-%j.out" \
  "$0" merge "$pf" "$dir/shards.txt" "$out")
merge=${merge%%;*}
echo "slurm-reconstruct: $n shards, ${mem} MiB each (estimate $peak bytes): array job $array, merge job $merge -> $out" >&2
echo "$array $merge"
