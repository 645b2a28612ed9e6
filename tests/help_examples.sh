#!/usr/bin/env bash
# Every example in a subcommand's --help footer works: for each subcommand that
# `pbrtfilm help` lists, the "Examples:" lines of `pbrtfilm help SUB` (two or
# three, placed before the exit codes) are run in order, with pbrtfilm the
# built binary, in a fresh folder that sees the repository's data/. Each must
# exit 0 and write nothing on stderr that says "error".
#   help_examples.sh PBRTFILM SOURCE_DIR
set -u
BIN=$1; SRC=$(cd "$2" && pwd)
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
. "$(dirname "$0")/test_lib.sh"
mkdir -p "$T/bin"; ln -s "$(readlink -f "$BIN")" "$T/bin/pbrtfilm"
export PATH="$T/bin:$PATH"
subs=$("$BIN" help | awk '/^Subcommands:/{f=1;next} f && /^  [a-z]/{print $1} f && /^$/{exit}')
n=$((n+1)); [ "$(wc -w <<<"$subs")" -ge 8 ] || fail "pbrtfilm help lists too few subcommands: $subs"
for sub in $subs; do
  help=$("$BIN" help "$sub")
  examples=$(awk '/^Examples:/{f=1;next} f && /^  /{sub(/^  /,""); print; next} f{exit}' <<<"$help")
  count=$(grep -c . <<<"$examples")
  n=$((n+1)); [ "$count" -ge 2 ] && [ "$count" -le 3 ] || fail "$sub --help: $count examples, want 2 or 3"
  n=$((n+1)); awk '/^Examples:/{e=NR} /^Exit codes:/{x=NR} END{exit !(e && x && e < x)}' <<<"$help" ||
    fail "$sub --help: the examples are not before the exit codes"
  n=$((n+1)); grep -q "^pbrtfilm $sub \|| pbrtfilm $sub " <<<"$examples" || fail "$sub --help: no example runs $sub"
  D=$T/$sub; mkdir "$D"; ln -s "$SRC/data" "$D/data"
  while IFS= read -r line; do
    n=$((n+1))
    # (stderr only: a table on stdout may well speak of errors)
    if ! (cd "$D" && bash -o pipefail -c "$line") >"$D/log" 2>"$D/err" || grep -qi 'error' "$D/err"; then
      fail "$sub --help example: $line"; cat "$D/err" "$D/log" | sed 's/^/   /' | head -5
    fi
  done <<<"$examples"
done
echo "$((n - fails))/$n --help example checks passed"
[ "$fails" = 0 ]
