#!/usr/bin/env bash
# The include rules of src/ (scripts/check_layers.py): the tree keeps them,
# and the checker reports each kind of broken rule in a planted copy.
#   layers_test.sh SOURCE_DIR
set -u
SRC=$1
. "$SRC/tests/test_lib.sh"
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
PY=${PBRTFILM_PYTHON3:-python3}
expect 0 "check_layers: [0-9]+ files, 0 broken rules" -- $PY "$SRC/scripts/check_layers.py" "$SRC"
plant() {  # plant NAME: a fresh copy of src/ to break one rule in
  rm -rf "$T/$1"; mkdir -p "$T/$1"; cp -r "$SRC/src" "$T/$1/src"
}
plant up; echo '#include "pipeline/report.h"' >> "$T/up/src/film/film.h"
expect 1 'src/film/film.h:[0-9]+: film/ includes "pipeline/report.h", a later layer' -- $PY "$SRC/scripts/check_layers.py" "$T/up"
plant bare; echo '#include "film.h"' >> "$T/bare/src/film/tile_scheduler.h"
expect 1 '"film.h" does not name its folder' -- $PY "$SRC/scripts/check_layers.py" "$T/bare"
plant stray; touch "$T/stray/src/loose.cpp"; mkdir "$T/stray/src/misc"
expect 1 'src/loose.cpp: a file outside the layer folders' -- $PY "$SRC/scripts/check_layers.py" "$T/stray"
expect 1 'src/misc/: a folder that is not a layer' -- $PY "$SRC/scripts/check_layers.py" "$T/stray"
plant apps; echo '#include "cli/options.h"' >> "$T/apps/src/tools/bench.cpp"
expect 1 "\"cli/options.h\" is outside src/'s layers" -- $PY "$SRC/scripts/check_layers.py" "$T/apps"
echo "$((n - fails))/$n layer checks passed"
[ "$fails" -eq 0 ]
