#!/usr/bin/env bash
# Slurm job array: one partial film per shard, then one merge job.
#   pbrtfilm split big.bin -n 64 -o shards/shard
#   ls shards/shard-*.bin > shards.txt
#   jid=$(sbatch --parsable --array=1-$(wc -l < shards.txt) scripts/slurm-reconstruct.sbatch shards.txt --filter gaussian)
#   sbatch --dependency=afterok:$jid --wrap "pbrtfilm merge shards/*.part.exr -o frame.exr"
# Each task reads line $SLURM_ARRAY_TASK_ID of the list; extra arguments go to
# pbrtfilm reconstruct. Shards and partial films must be on a shared filesystem.
#SBATCH --job-name=pbrtfilm
#SBATCH --cpus-per-task=8
#SBATCH --mem=4G
set -euo pipefail
list=$1; shift
shard=$(sed -n "${SLURM_ARRAY_TASK_ID}p" "$list")
exec pbrtfilm reconstruct "$shard" -o "${shard%.bin}.part.exr" --partial --threads "${SLURM_CPUS_PER_TASK:-1}" -q "$@"
