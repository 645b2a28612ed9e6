#!/usr/bin/env bash
# The installed tool, as a user gets it: `cmake --install` into a temporary
# prefix, then from that prefix (and from a copy of it elsewhere) PNG output
# and compare, the man page, the bash completion, pkg-config, the CMake
# package with the example renderer, and the Python module.
#   install_test.sh BUILD_DIR SOURCE_DIR
set -u
BUILD=$(cd "$1" && pwd); SRC=$(cd "$2" && pwd)
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
. "$(dirname "$0")/test_lib.sh"
P=$T/prefix
cmake --install "$BUILD" --prefix "$P" >"$T/install.log" 2>&1 || { cat "$T/install.log"; fail "cmake --install"; }
for f in bin/pbrtfilm include/pbrtfilm/pbrtfilm.h include/pbrtfilm/dump.h include/pbrtfilm/reconstruct.h include/pbrtfilm/tools.h \
         include/pbrtfilm/version.h lib/pbrtfilm/libpbrtfilm_oiio.so lib/cmake/pbrtfilm/pbrtfilmConfig.cmake \
         lib/cmake/pbrtfilm/pbrtfilmConfigVersion.cmake lib/pkgconfig/pbrtfilm.pc share/man/man1/pbrtfilm.1 \
         share/bash-completion/completions/pbrtfilm lib/python3/dist-packages/pbrtfilm/__init__.py \
         share/doc/pbrtfilm/README.md share/doc/pbrtfilm/LICENSE; do
  n=$((n+1)); [ -e "$P/$f" ] || fail "not installed: $f"
done
n=$((n+1)); ls "$P"/lib/libpbrtfilm.so* >/dev/null 2>&1 || fail "not installed: lib/libpbrtfilm.so"
EX=$SRC/data/example.bin
# The installed README and docs stand alone: every relative link resolves in the install.
n=$((n+1)); cmp -s "$SRC/LICENSE" "$P/share/doc/pbrtfilm/LICENSE" || fail "installed LICENSE differs from the source's"
for doc in "$P/share/doc/pbrtfilm/README.md" "$P"/share/doc/pbrtfilm/docs/*.md; do
  for target in $(grep -oE '\]\([^)[:space:]#]+' "$doc" | sed 's/^](//' | grep -v '^https\?:'); do
    n=$((n+1)); [ -e "$(dirname "$doc")/$target" ] || fail "installed ${doc#"$P/"}: link $target does not resolve"
  done
done
n=$((n+1)); [ "$(ls "$P"/share/doc/pbrtfilm/docs/*.md | wc -l)" = "$(ls "$SRC"/docs/*.md | wc -l)" ] || fail "not every docs/*.md is installed"
# The installed binary, and a copy of the whole prefix elsewhere: PNG (OpenImageIO module) and compare.
cp -a "$P" "$T/moved"
for B in "$P/bin/pbrtfilm" "$T/moved/bin/pbrtfilm"; do
  expect 0 '^pbrtfilm [0-9]' -- "$B" --version
  expect 0 'camera samples' -- "$B" reconstruct "$EX" -o "$T/a.png" --filter gaussian
  expect 0 'camera samples' -- "$B" reconstruct "$EX" -o "$T/a.tif" --filter gaussian
  expect 0 'PASS' -- "$B" compare "$T/a.tif" "$T/a.tif" --fail-max 0
done
# The man page: renders, and names every subcommand and every option of each.
if command -v man >/dev/null; then expect 0 'PBRTFILM' -- man -l "$P/share/man/man1/pbrtfilm.1"; fi
for sub in reconstruct compare info merge split synth develop; do
  n=$((n+1)); grep -q "^\.SH \"PBRTFILM $sub\"" "$P/share/man/man1/pbrtfilm.1" || fail "man page lacks $sub"
  for opt in $("$P/bin/pbrtfilm" help "$sub" | grep -oE -- '--[a-z][a-z0-9-]+' | sort -u); do
    n=$((n+1)); grep -qF -- "$(sed 's/-/\\-/g' <<<"$opt")" "$P/share/man/man1/pbrtfilm.1" || fail "man page lacks $sub $opt"
  done
done
# The bash completion: subcommands, options, filter names, file names.
comp() {  # comp WORDS... -> the completions of the last word
  bash -c '. "$1"; shift; COMP_WORDS=("$@"); COMP_CWORD=$(($# - 1)); _pbrtfilm; echo "${COMPREPLY[*]}"' _ \
    "$P/share/bash-completion/completions/pbrtfilm" "$@"
}
n=$((n+1)); [ "$(comp pbrtfilm rec)" = reconstruct ] || fail "completion of 'rec': $(comp pbrtfilm rec)"
n=$((n+1)); [ "$(comp pbrtfilm reconstruct --pbrt)" = --pbrt-scene ] || fail "completion of --pbrt: $(comp pbrtfilm reconstruct --pbrt)"
n=$((n+1)); [ "$(comp pbrtfilm reconstruct x.bin --filter mi)" = mitchell ] || fail "completion of a filter name"
n=$((n+1)); [ "$(comp pbrtfilm info "$SRC/data/exa" | tr ' ' '\n' | sort)" = "$(ls -d "$SRC"/data/exa* | sort)" ] || fail "completion of a file name: $(comp pbrtfilm info "$SRC/data/exa")"
n=$((n+1)); [ "$(comp pbrtfilm merge --requ)" = --require-complete ] || fail "completion of a merge option"
# Every value an option's own set accepts (TEXT:{a,b,...} in each subcommand's help) is offered.
for sub in $("$P/bin/pbrtfilm" help | awk '/^Subcommands:/{f=1;next} f && /^  [a-z]/{print $1} f && /^$/{exit}'); do
  while read -r opt set; do
    for v in $(tr -d '{}' <<<"${set#TEXT:}" | tr ',' ' '); do
      n=$((n+1))
      comp pbrtfilm "$sub" "$opt" "" | tr ' ' '\n' | grep -qx -- "$v" || fail "completion of $sub $opt lacks $v"
    done
  done < <("$P/bin/pbrtfilm" help "$sub" | grep -oE -- '--[a-z][a-z0-9-]+ TEXT:\{[^}]*\}')
done
# pkg-config: a program built with the flags it gives writes a dump the tool reads.
cat > "$T/pc.cpp" <<'CPP'
#include <pbrtfilm/pbrtfilm.h>
#include <cstdio>
int main(int, char** argv) {
  pbrtfilm::DumpOptions o;
  o.width = 8; o.height = 4;
  pbrtfilm::DumpWriter w(argv[1], o);
  auto b = w.NewBuffer();
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 8; ++x) b.AddSample(x + 0.5f, y + 0.5f, float(x), float(y), 1.f, 1.f);
  b.Flush();
  w.Close();
  std::printf("%d\n", PBRTFILM_API_VERSION);
}
CPP
if PKG_CONFIG_PATH=$P/lib/pkgconfig g++ -std=c++17 "$T/pc.cpp" -o "$T/pc" $(PKG_CONFIG_PATH=$P/lib/pkgconfig pkg-config --cflags --libs pbrtfilm) 2>"$T/pc.log"; then
  # runs from the non-system prefix without LD_LIBRARY_PATH (the .pc's rpath)
  expect 0 '^[0-9]+$' -- env -u LD_LIBRARY_PATH "$T/pc" "$T/pc.bin"
  expect 0 "libpbrtfilm.so.* => $P/lib/libpbrtfilm.so" -- env -u LD_LIBRARY_PATH ldd "$T/pc"
  expect 0 'camera samples: +32 ' -- "$P/bin/pbrtfilm" info "$T/pc.bin"
else
  n=$((n+1)); cat "$T/pc.log"; fail "g++ with pkg-config's flags"
fi
# contrib/pbrt-v3's recorder (what pbrt-v3.patch builds into pbrt) needs only the
# public header: compiled against the prefix with pkg-config's flags, with its
# self-test driver (threads, tiles merged in a shuffled order, splats, close).
# The recorder itself is C++11, as pbrt-v3 compiles.
REC=$SRC/contrib/pbrt-v3
if [ -f "$REC/pbrtfilm_recorder.cpp" ]; then
  PCF=$(PKG_CONFIG_PATH=$P/lib/pkgconfig pkg-config --cflags --libs pbrtfilm)
  n=$((n+1))
  if g++ -std=gnu++11 -Wall -Wextra -Werror -c "$REC/pbrtfilm_recorder.cpp" -o "$T/rec11.o" $PCF 2>"$T/rec.log" &&
     g++ -std=c++17 -Wall -Wextra -pthread "$REC/pbrtfilm_recorder.cpp" "$REC/recorder_selftest.cpp" \
       -o "$T/rec" $PCF 2>>"$T/rec.log"; then
    RUN=(env LD_LIBRARY_PATH="$P/lib" "$T/rec")
    # 32 blocks: the settings record first (SetFilm + SetRender, as pbrt-v3.patch records them)
    expect 0 'settings record, 12327 camera samples in 23 blocks, 80000 splats in 8 blocks, 32 blocks: ok' -- "${RUN[@]}" "$T/rec.bin"
    expect 0 'format: +pbrt sample dump v2' -- "$P/bin/pbrtfilm" info "$T/rec.bin"
    expect 0 'camera samples: +12327 ' -- "$P/bin/pbrtfilm" info "$T/rec.bin"
    expect 0 '^splats: +80000' -- "$P/bin/pbrtfilm" info "$T/rec.bin"
    # 23 tiles' blocks (the empty tile writes none), 2 splat blocks per thread
    expect 0 ' 31 blocks' -- "$P/bin/pbrtfilm" info "$T/rec.bin"
    expect 0 'crop window: +0 1 0.25 1 ' -- "$P/bin/pbrtfilm" info "$T/rec.bin"
    # "integer sampledumpcompress" 3: every record block compressed (kind 3), the
    # same blocks and records (read back through DumpReader), the same image
    # as its plain copy's.
    expect 0 '80000 splats in 8 blocks, 32 blocks, 31 compressed at zstd level 3: ok' -- "${RUN[@]}" --compress 3 "$T/rec-z.bin"
    expect 0 'camera samples: +12327 ' -- "$P/bin/pbrtfilm" info "$T/rec-z.bin"
    expect 0 '' -- "$P/bin/pbrtfilm" compress --plain -q "$T/rec-z.bin" -o "$T/rec-zp.bin"
    expect 0 '' -- "$P/bin/pbrtfilm" reconstruct "$T/rec-z.bin" -o "$T/rec-z.pfm"
    expect 0 '' -- "$P/bin/pbrtfilm" reconstruct "$T/rec-zp.bin" -o "$T/rec-zp.pfm"
    n=$((n+1)); cmp -s "$T/rec-z.pfm" "$T/rec-zp.pfm" || fail "recorder: a compressed dump's image is not its plain copy's"
    expect 1 'cannot create the sample dump.*compress 20 is not 0' -- "${RUN[@]}" --compress 20 "$T/rec-z20.bin"
    expect 1 'File too large.*|incomplete and was not written' -- "${RUN[@]}" --compress 3 --fsize 10000 "$T/rec-zf.bin"
    n=$((n+1)); [ ! -e "$T/rec-zf.bin" ] || fail "recorder: a compressed dump that could not be written is there"
    # No silent partial dump: a write failure, a tile never merged, a record after
    # the close, and an unwritable place all end with status 1 and leave no file.
    expect 1 'File too large.*|incomplete and was not written' -- "${RUN[@]}" --fsize 100000 "$T/rec-fsize.bin"
    n=$((n+1)); [ ! -e "$T/rec-fsize.bin" ] || fail "recorder: a dump that could not be written is there"
    expect 1 'destroyed without being merged' -- "${RUN[@]}" --unmerged "$T/rec-unmerged.bin"
    n=$((n+1)); [ ! -e "$T/rec-unmerged.bin" ] || fail "recorder: a dump lacking a tile is there"
    expect 1 'arrived after the dump was closed' -- "${RUN[@]}" --late "$T/rec-late.bin"
    n=$((n+1)); [ ! -e "$T/rec-late.bin" ] || fail "recorder: a dump lacking late records is there"
    expect 1 'cannot create the sample dump' -- "${RUN[@]}" "$T/nodir/rec.bin"
    # Settings that can no longer be the first block: no dump without them.
    expect 1 "the film's settings: .*SetSettings after records were written" -- "${RUN[@]}" --late-settings "$T/rec-ls.bin"
    n=$((n+1)); [ ! -e "$T/rec-ls.bin" ] || fail "recorder: a dump lacking its settings is there"
  else
    cat "$T/rec.log"; fail "contrib/pbrt-v3 recorder does not build against the installed header"
  fi
fi
# The exported target carries C++17 (its headers need it): a consumer that asks
# for no standard, with a compiler whose default is older, still gets -std=c++17.
mkdir -p "$T/std"
printf '#include <pbrtfilm/pbrtfilm.h>\n#include <optional>\nint main() { pbrtfilm::DumpOptions o; return o.width < 0; }\n' > "$T/std/main.cpp"
printf 'cmake_minimum_required(VERSION 3.18)\nproject(stdcheck CXX)\nfind_package(pbrtfilm CONFIG REQUIRED)\nadd_executable(stdcheck main.cpp)\ntarget_link_libraries(stdcheck PRIVATE pbrtfilm::pbrtfilm)\n' > "$T/std/CMakeLists.txt"
n=$((n+1))
if cmake -S "$T/std" -B "$T/std/b" -DCMAKE_PREFIX_PATH="$P" -DCMAKE_CXX_FLAGS=-std=c++11 >"$T/std.log" 2>&1 &&
   cmake --build "$T/std/b" -v >>"$T/std.log" 2>&1; then
  grep -q -- '-std=[a-z+]*17' "$T/std.log" || fail "pbrtfilm::pbrtfilm does not bring C++17 (no -std=...17 in the build)"
else
  tail -5 "$T/std.log"; fail "a consumer of pbrtfilm::pbrtfilm does not build (C++17 not required by the target?)"
fi
# The CMake package: the example renderer, built against the prefix, renders a
# dump on several threads; the tool reconstructs it, and the renderer's
# in-process film is the same image bit for bit.
if cmake -S "$SRC/examples/minimal-renderer" -B "$T/ex" -DCMAKE_PREFIX_PATH="$P" >"$T/ex.log" 2>&1 &&
   cmake --build "$T/ex" >>"$T/ex.log" 2>&1; then
  expect 0 'minimal-renderer: 76800 camera samples, 80 splats' -- "$T/ex/minimal-renderer" "$T/mr.bin" --threads 3 --film "$T/mr-inproc.pfm"
  expect 0 'camera samples: +76800 .*' -- "$P/bin/pbrtfilm" info "$T/mr.bin"
  # 80 tiles' blocks (one flush each) and one splat block per thread's buffer
  expect 0 ' 83 blocks' -- "$P/bin/pbrtfilm" info "$T/mr.bin"
  expect 0 'camera samples, 80 splats' -- "$P/bin/pbrtfilm" reconstruct "$T/mr.bin" -o "$T/mr.pfm"
  expect 0 'PASS' -- "$P/bin/pbrtfilm" compare "$T/mr-inproc.pfm" "$T/mr.pfm" --fail-max 0
  expect 2 'usage: minimal-renderer' -- "$T/ex/minimal-renderer"
  expect 1 'minimal-renderer: .*nodir' -- "$T/ex/minimal-renderer" "$T/nodir/x.bin"
else
  n=$((n+1)); tail -20 "$T/ex.log"; fail "the example renderer does not build against the installed package"
fi
# The Python module from the prefix (not the source tree): the whole suite.
PY=/usr/bin/python3
if [ -x "$PY" ] && "$PY" -c 'import numpy' 2>/dev/null; then
  expect 0 "$P/lib/python3/dist-packages/pbrtfilm" -- env PYTHONPATH="$P/lib/python3/dist-packages" "$PY" -c 'import pbrtfilm; print(pbrtfilm.__file__)'
  expect 0 'OK' -- env PYTHONPATH="$P/lib/python3/dist-packages" PBRTFILM_TEST_INSTALLED=1 PBRTFILM="$P/bin/pbrtfilm" \
    "$PY" -m unittest discover -s "$SRC/python/tests"
fi
echo "$((n - fails))/$n install checks passed"
[ "$fails" = 0 ]
