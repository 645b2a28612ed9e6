#!/usr/bin/env bash
# scripts/farm.sh over real ssh: an sshd of this script's own (Debian's
# openssh-server, from scripts/setup.sh) on 127.0.0.1 at a free high port,
# with its own host key and config in a temporary folder, and a throwaway
# client key; nothing of the machine's ssh configuration is read or changed.
#   1. -S that host: the shards travel to the "remote" work folder, the
#      partial films come back, the remote copies are cleaned up, and the
#      merged image equals a single run bit for bit (cmp of PFM files);
#   2. -S that host plus -S : (a local slot): the same image, jobs on both.
# sshd is stopped by its PID on exit, also on failure.
#   scripts/test-farm-ssh.sh       (PBRTFILM=binary, default build/pbrtfilm)
set -euo pipefail
cd "$(dirname "$0")/.."
sshd_pid=""; made_run_sshd=""; result=FAIL; step=setup; t0=$SECONDS; T=""
say() { echo "test-farm-ssh: [$((SECONDS - t0)) s] $*" >&2; }

finish() {
  local rc=$?
  trap - EXIT
  [ "$result" = PASS ] || [ "$rc" -ne 0 ] || rc=1
  [ "$result" = PASS ] || { [ -f "$T/sshd.log" ] && { echo "--- sshd.log"; tail -n 15 "$T/sshd.log"; } >&2; }
  if [ -n "$sshd_pid" ]; then
    kill "$sshd_pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$sshd_pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$sshd_pid" 2>/dev/null || true
    wait "$sshd_pid" 2>/dev/null || true
  fi
  [ -z "$made_run_sshd" ] || rmdir /run/sshd 2>/dev/null || true
  [ -z "$T" ] || rm -rf "$T"
  echo "test-farm-ssh: $result ($step; $((SECONDS - t0)) s)"
  exit "$rc"
}
trap finish EXIT
trap 'exit 1' INT TERM
PF=$(realpath -e "${PBRTFILM:-build/pbrtfilm}")
T=$(mktemp -d /tmp/pbrtfilm-ssh.XXXXXX)
# the "remote" is this machine: its pbrtfilm logs where it runs and whether
# the shard it is given is there, then runs the same binary
cat > "$T/remote-pbrtfilm" <<EOF
#!/bin/sh
[ -f "\$2" ] && there=transferred || there=missing
echo "\$PWD \$2 \$there" >> "$T/remote-calls"
exec "$PF" "\$@"
EOF
chmod +x "$T/remote-pbrtfilm"
export PBRTFILM=$PF PBRTFILM_REMOTE=$T/remote-pbrtfilm

for c in /usr/sbin/sshd ssh ssh-keygen rsync parallel ss; do
  command -v "$c" >/dev/null || { say "$c not found (scripts/setup.sh installs openssh-server, rsync, parallel)"; exit 1; }
done

step="sshd"
port=""
for _ in $(seq 50); do
  p=$((20000 + RANDOM % 30000))
  [ -z "$(ss -Hltn "sport = :$p")" ] && { port=$p; break; }
done
[ -n "$port" ] || { say "no free port"; exit 1; }
ssh-keygen -q -t ed25519 -N '' -C pbrtfilm-test-host -f "$T/host_key"
ssh-keygen -q -t ed25519 -N '' -C pbrtfilm-test-client -f "$T/client_key"
cp "$T/client_key.pub" "$T/authorized_keys"
echo "[127.0.0.1]:$port $(cut -d' ' -f1,2 "$T/host_key.pub")" > "$T/known_hosts"
user=$(id -un)
cat > "$T/sshd_config" <<EOF
ListenAddress 127.0.0.1
Port $port
HostKey $T/host_key
PidFile $T/sshd.pid
AuthorizedKeysFile $T/authorized_keys
AllowUsers $user
PermitRootLogin prohibit-password
PubkeyAuthentication yes
PasswordAuthentication no
KbdInteractiveAuthentication no
UsePAM no
StrictModes no
X11Forwarding no
AllowTcpForwarding no
PrintMotd no
LogLevel VERBOSE
# the login shell is then not a top-level one and skips ~/.bashrc (bash
# sources it for ssh commands): a farm host with a plain login
SetEnv SHLVL=1
EOF
cat > "$T/ssh_config" <<EOF
Host farm-test
  HostName 127.0.0.1
  Port $port
  User $user
  IdentityFile $T/client_key
  IdentitiesOnly yes
  UserKnownHostsFile $T/known_hosts
  GlobalKnownHostsFile /dev/null
  StrictHostKeyChecking yes
  BatchMode yes
  LogLevel ERROR
EOF
# sshd's privilege separation folder; made here (and removed) only if missing
[ -d /run/sshd ] || { mkdir -m 755 /run/sshd; made_run_sshd=1; }
/usr/sbin/sshd -D -f "$T/sshd_config" -E "$T/sshd.log" &
sshd_pid=$!
ssh_ok() { ssh -F "$T/ssh_config" farm-test true 2>/dev/null; }
end=$((SECONDS + 20))
until ssh_ok; do
  kill -0 "$sshd_pid" 2>/dev/null && [ $SECONDS -lt $end ] || { say "sshd did not accept the client key"; exit 1; }
  sleep 0.1
done
say "sshd up on 127.0.0.1:$port"

login="ssh -F $T/ssh_config farm-test"
logins() { grep -c "Accepted publickey" "$T/sshd.log" || true; }
"$PF" synth edge -o "$T/d.bin" --resolution 128 128 --spp 16 --pad 1 -q
"$PF" reconstruct "$T/d.bin" -o "$T/single.pfm" --filter gaussian -q
"$PF" split "$T/d.bin" -n 4 --chunk-records 1024 -o "$T/split" -q
n0=$(logins)

step="farm.sh -S (ssh only)"
scripts/farm.sh -o "$T/ssh.pfm" -n 4 -S "2/$login" -w "$T/work" -W "$T/remote" "$T/d.bin" \
  -- --filter gaussian
cmp "$T/ssh.pfm" "$T/single.pfm" || { say "merged image differs from the single run"; exit 1; }
for i in 1 2 3 4; do [ -s "$T/work/$i.part.exr" ] || { say "partial film $i did not come back"; exit 1; }; done
for i in 0 1 2 3; do  # every shard holds a share of the 270400 samples (6.5 MB)
  [ "$(stat -c %s "$T/work/shard-$i.bin")" -gt 1000000 ] || { say "shard $i is (nearly) empty"; exit 1; }
done
# each job ran in its own remote folder on its transferred shard
for i in 1 2 3 4; do
  grep -qx "$T/remote/$i shard-$((i - 1)).bin transferred" "$T/remote-calls" || {
    say "job $i did not run on a transferred shard in $T/remote/$i:"; cat "$T/remote-calls" >&2; exit 1; }
done
[ "$(wc -l < "$T/remote-calls")" -eq 4 ] || { say "$(wc -l < "$T/remote-calls") remote runs for 4 jobs"; exit 1; }
# --cleanup took the shards and partial films off the remote
[ -z "$(find "$T/remote" -type f 2>/dev/null)" ] || { say "left on the remote: $(find "$T/remote" -type f)"; exit 1; }
n1=$(logins)
[ "$n1" -ge $((n0 + 4)) ] || { say "only $((n1 - n0)) ssh logins for 4 jobs"; exit 1; }
say "4 shards over ssh ($((n1 - n0)) logins), merged bit-identical to the single run"

step="farm.sh -S host -S : (several dumps)"
scripts/farm.sh -o "$T/mixed.pfm" -S "1/$login" -S 1/: -w "$T/work-mixed" -W "$T/remote-mixed" \
  "$T"/split-{0,1,2,3}.bin -- --filter gaussian
cmp "$T/mixed.pfm" "$T/single.pfm" || { say "mixed run differs from the single run"; exit 1; }
hosts=$(awk -F'\t' 'NR > 1 { print ($2 == ":" ? "local" : "ssh") }' "$T/work-mixed/joblog" | sort | uniq -c | awk '{ print $2 "=" $1 }' | paste -sd' ')
remote_jobs=$(grep -c "^$T/remote-mixed/" "$T/remote-calls" || true)
case "$hosts" in
  "local="[1-3]" ssh="[1-3]) ;;
  *) say "jobs ran on: $hosts (expected both the local slot and ssh)"; exit 1 ;;
esac
[ "$remote_jobs" -eq "${hosts##*=}" ] || { say "$remote_jobs remote runs for $hosts"; exit 1; }
[ -z "$(find "$T/remote-mixed" -type f 2>/dev/null)" ] || { say "left on the remote after the mixed run"; exit 1; }
say "ssh + local slot: jobs on $hosts, merged bit-identical to the single run"

step="done"
result=PASS
