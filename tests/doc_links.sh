#!/usr/bin/env bash
# The docs stand alone: every relative link in README.md and docs/*.md
# ([text](target), anchors and absolute URLs aside) names a file or folder of
# the repository, none goes through shared/, and no doc points a reader at
# ../shared (a folder users do not have).
#   doc_links.sh SOURCE_DIR
set -u
SRC=$(cd "$1" && pwd)
. "$(dirname "$0")/test_lib.sh"
for doc in "$SRC/README.md" "$SRC"/docs/*.md; do
  dir=$(dirname "$doc"); rel=${doc#"$SRC/"}
  while IFS= read -r target; do
    n=$((n+1))
    case $target in
      http://*|https://*|mailto:*|'#'*) continue ;;
    esac
    path=${target%%#*}
    case $path in *shared/*) fail "$rel links to $target (outside the repository)"; continue ;; esac
    [ -e "$dir/$path" ] || { fail "$rel: link $target does not resolve"; continue; }
    case $(realpath -m "$dir/$path") in "$SRC"|"$SRC"/*) ;; *) fail "$rel: link $target leaves the repository" ;; esac
  done < <(grep -oE '\]\([^)[:space:]]+\)' "$doc" | sed -E 's/^\]\((.*)\)$/\1/')
  n=$((n+1)); ! grep -n '\.\./shared' "$doc" || fail "$rel names ../shared"
done
# the links are really parsed: README.md links docs/SAMPLE_FORMAT.md
n=$((n+1)); grep -q '](docs/SAMPLE_FORMAT.md)' "$SRC/README.md" || fail "README.md does not link docs/SAMPLE_FORMAT.md"
echo "$((n - fails))/$n documentation link checks passed"
[ "$fails" = 0 ]
