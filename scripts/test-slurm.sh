#!/usr/bin/env bash
# A one-node Slurm cluster on this machine (Debian's slurm-wlm and munge, from
# scripts/setup.sh), started by this script as its own processes from a config
# in a temporary folder, runs scripts/slurm-reconstruct.sbatch:
#   1. a dump split into 4 shards (a job array) plus the dependent merge job:
#      the merged image must equal a single run bit for bit (cmp of PFM files);
#   2. two dumps, one truncated (it passes the dry run but its reconstruct
#      fails): that array task must end FAILED and the merge be cancelled
#      without running.
# Every daemon is stopped by its PID on exit, also on failure.
#   scripts/test-slurm.sh          (PBRTFILM=binary, default build/pbrtfilm)
set -euo pipefail
cd "$(dirname "$0")/.."
pids=(); cluster=""; result=FAIL; step=setup; t0=$SECONDS; T=""
say() { echo "test-slurm: [$((SECONDS - t0)) s] $*" >&2; }

finish() {
  local rc=$?
  trap - EXIT
  [ "$result" = PASS ] || [ "$rc" -ne 0 ] || rc=1
  if [ -n "$cluster" ] && [ "$result" != PASS ]; then
    scancel --user="$(id -un)" 2>/dev/null || true   # this cluster's jobs (SLURM_CONF)
    for _ in $(seq 50); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.2; done
  fi
  if [ "$result" != PASS ]; then
    for f in "$T"/*.log "$T"/work*/slurm-*.out; do
      [ -f "$f" ] && { echo "--- $f"; tail -n 15 "$f"; } >&2
    done
  fi
  # stop the daemons in reverse order, each by its PID, bounded
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    p=${pids[i]}
    kill "$p" 2>/dev/null || continue
    for _ in $(seq 100); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
    wait "$p" 2>/dev/null || true
  done
  [ -z "$T" ] || rm -rf "$T"
  echo "test-slurm: $result ($step; $((SECONDS - t0)) s)"
  exit "$rc"
}
trap finish EXIT
trap 'exit 1' INT TERM
PF=$(realpath -e "${PBRTFILM:-build/pbrtfilm}")
export PBRTFILM=$PF
T=$(mktemp -d /tmp/pbrtfilm-slurm.XXXXXX)

# wait_for SECONDS COMMAND...: polls every 0.1 s, returns as soon as it holds
wait_for() {
  local limit=$1; shift
  local end=$((SECONDS + limit))
  until "$@"; do
    [ $SECONDS -lt $end ] || return 1
    sleep 0.1
  done
}
free_port() {
  local p
  for _ in $(seq 50); do
    p=$((20000 + RANDOM % 30000))
    [ -z "$(ss -Hltn "sport = :$p" 2>/dev/null)" ] && [ -z "$(ss -Hltn "sport = :$((p + 1))" 2>/dev/null)" ] && { echo "$p"; return; }
  done
  return 1
}

for c in munged slurmctld slurmd sbatch scontrol sinfo squeue scancel ss; do
  command -v "$c" >/dev/null || { say "$c not found (scripts/setup.sh installs slurm-wlm and munge)"; exit 1; }
done

step="munge"
# munged refuses a socket whose folder, or any folder above, others cannot
# enter: the socket folder 755, the temporary folder 711 (the key stays 600)
chmod 711 "$T"
mkdir -m 755 "$T/munge"
dd if=/dev/urandom of="$T/munge.key" bs=1024 count=1 status=none
chmod 600 "$T/munge.key"
munged -F --key-file="$T/munge.key" --socket="$T/munge/munge.socket.2" --pid-file="$T/munge/munged.pid" \
  --seed-file="$T/munge/seed" >"$T/munged.log" 2>&1 &
pids+=($!)
wait_for 10 test -S "$T/munge/munge.socket.2" || { say "munged did not start"; exit 1; }

step="slurm config"
node=pbrtfilm1
port=$(free_port)
read -r cpus mem < <(slurmd -C | sed -n 's/.*CPUs=\([0-9]*\).*RealMemory=\([0-9]*\).*/\1 \2/p')
mkdir "$T/state" "$T/spool"
export SLURM_CONF=$T/slurm.conf
cat > "$SLURM_CONF" <<EOF
ClusterName=pbrtfilm-test
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=$(id -un)
SlurmdUser=$(id -un)
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/munge.socket.2
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
MinJobAge=600
NodeName=$node NodeAddr=127.0.0.1 NodeHostname=localhost CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF

step="slurm daemons"
slurmctld -D -f "$SLURM_CONF" >"$T/slurmctld.out.log" 2>&1 &
pids+=($!)
slurmd -D -N "$node" -f "$SLURM_CONF" >"$T/slurmd.out.log" 2>&1 &
pids+=($!)
cluster=up
node_idle() { [ "$(sinfo -h -n "$node" -o %t 2>/dev/null)" = idle ]; }
wait_for 30 node_idle || { say "node $node not idle"; exit 1; }
say "cluster up in $((SECONDS - t0)) s ($cpus CPUs, $mem MB)"

job_state() { scontrol show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | sort -u | paste -sd' '; }
# ended JOB: every task of the job has ended
ended() { local s; s=$(job_state "$1"); [ -n "$s" ] && ! grep -qE 'PENDING|RUNNING|CONFIGURING|COMPLETING|SUSPENDED' <<<"$s"; }

step="sharded run"
"$PF" synth edge -o "$T/d.bin" --resolution 128 128 --spp 16 --pad 1 -q
"$PF" reconstruct "$T/d.bin" -o "$T/single.pfm" --filter gaussian -q
ids=$(scripts/slurm-reconstruct.sbatch -o "$T/merged.pfm" -n 4 -c 1 -w "$T/work" "$T/d.bin" \
  -- --filter gaussian 2>"$T/submit.log")
read -r array merge <<<"$ids"
wait_for 60 ended "$merge" || { say "merge job $merge did not end: $(job_state "$merge")"; exit 1; }
[ "$(job_state "$array")" = COMPLETED ] || { say "array job $array: $(job_state "$array")"; exit 1; }
[ "$(job_state "$merge")" = COMPLETED ] || { say "merge job $merge: $(job_state "$merge")"; exit 1; }
for i in 1 2 3 4; do [ -s "$T/work/part-$i.exr" ] || { say "no partial film $i"; exit 1; }; done
for i in 0 1 2 3; do  # every shard holds a share of the 270400 samples (6.5 MB)
  [ "$(stat -c %s "$T/work/shard-$i.bin")" -gt 1000000 ] || { say "shard $i is (nearly) empty"; exit 1; }
done
cmp "$T/merged.pfm" "$T/single.pfm" || { say "merged image differs from the single run"; exit 1; }
# Slurm was asked for pbrtfilm's estimate: a shard's MiB, twice that for the merge
cat "$T/submit.log" >&2
mib=$(sed -n 's/.* \([0-9][0-9]*\) MiB each.*/\1/p' "$T/submit.log")
[ -n "$mib" ] && [ "$mib" -gt 0 ] || { say "no memory figure from the submission"; exit 1; }
scontrol show job "${array}_1" | grep -q "MinMemoryNode=${mib}M" || { say "array task did not ask for ${mib}M"; exit 1; }
scontrol show job "$merge" | grep -q "MinMemoryNode=$((2 * mib))M" || { say "merge did not ask for $((2 * mib))M"; exit 1; }
say "4 shards (--mem=${mib}M each) + merge: $(job_state "$merge"), bit-identical to the single run"

step="failing shard"
head -c 300000 "$T/d.bin" > "$T/truncated.bin"
ids=$(scripts/slurm-reconstruct.sbatch -o "$T/bad.pfm" -c 1 -w "$T/work-bad" "$T/d.bin" "$T/truncated.bin")
read -r array merge <<<"$ids"
wait_for 60 ended "$merge" || { say "merge job $merge still $(job_state "$merge")"; exit 1; }
t1=$(scontrol show job "${array}_1" | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
t2=$(scontrol show job "${array}_2" | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
m=$(job_state "$merge")
[ "$t1" = COMPLETED ] && [ "$t2" = FAILED ] || { say "shard tasks: $t1 $t2 (expected COMPLETED FAILED)"; exit 1; }
[ "$m" = CANCELLED ] || { say "merge job: $m (expected CANCELLED)"; exit 1; }
scontrol show job "$merge" | grep -q 'Reason=DependencyNeverSatisfied' || { say "merge cancelled for another reason"; exit 1; }
[ ! -e "$T/bad.pfm" ] || { say "the merge ran on an incomplete set"; exit 1; }
grep -q "truncated dump" "$T"/work-bad/slurm-*_2.out || { say "the failed task's log lacks pbrtfilm's error"; exit 1; }
say "truncated shard: task FAILED, merge $m (DependencyNeverSatisfied), no output"

step="done"
result=PASS
