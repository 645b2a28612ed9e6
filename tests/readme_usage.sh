#!/usr/bin/env bash
# Runs every usage line of README.md: the lines inside ```sh fences that start
# with "pbrtfilm " or pipe into it, with pbrtfilm replaced by the built binary,
# in a scratch folder that sees the repository's data/. Each must exit 0.
set -u
BIN=$1; SRC=$(cd "$2" && pwd)
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
ln -s "$SRC/data" "$T/data"
mkdir -p "$T/bin"; ln -s "$(readlink -f "$BIN")" "$T/bin/pbrtfilm"
export PATH="$T/bin:$PATH"
n=0; fails=0
while IFS= read -r line; do
  n=$((n+1))
  if ! (cd "$T" && bash -o pipefail -c "$line") >"$T/log" 2>&1; then
    echo "FAIL: $line"; sed 's/^/   /' "$T/log" | head -5; fails=$((fails+1))
  fi
done < <(awk '/^```sh/{f=1;next} /^```/{f=0} f && ($1=="pbrtfilm" || /\| *pbrtfilm /)' "$SRC/README.md")
echo "$((n - fails))/$n README usage lines ran"
[ "$n" -gt 0 ] && [ "$fails" = 0 ]
