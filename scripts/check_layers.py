#!/usr/bin/env python3
"""The include rules of src/ (README, "Layout"): each folder is a layer and
includes only its own layer and the layers before it in LAYERS; every include
of a project header names its folder ("film/film.h"); src/ holds no file
outside the folders and never includes apps/. Prints each broken rule as
FILE:LINE: ... and exits 1 if there is one.
  scripts/check_layers.py [SOURCE_DIR]"""
import os, re, sys

LAYERS = ["base", "filter", "scene", "dump", "film", "image", "pipeline", "tools", "api"]
RANK = {name: i for i, name in enumerate(LAYERS)}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..")
    src = os.path.join(root, "src")
    problems = []
    for entry in sorted(os.listdir(src)):
        if os.path.isfile(os.path.join(src, entry)):
            problems.append(f"src/{entry}: a file outside the layer folders")
        elif entry not in RANK:
            problems.append(f"src/{entry}/: a folder that is not a layer (LAYERS in scripts/check_layers.py)")
    checked = 0
    for layer in LAYERS:
        folder = os.path.join(src, layer)
        if not os.path.isdir(folder):
            continue
        for name in sorted(os.listdir(folder)):
            path = os.path.join(folder, name)
            if not os.path.isfile(path):
                problems.append(f"src/{layer}/{name}: a folder inside a layer")
                continue
            checked += 1
            with open(path, encoding="utf-8") as f:
                for lineno, line in enumerate(f, 1):
                    m = INCLUDE.match(line)
                    if not m:
                        continue
                    target = m.group(1)
                    where = f"src/{layer}/{name}:{lineno}"
                    if target.startswith("pbrtfilm/"):  # the public headers (include/) and version.h
                        continue
                    head, _, rest = target.partition("/")
                    if not rest:
                        problems.append(f'{where}: "{target}" does not name its folder')
                    elif head not in RANK:
                        problems.append(f'{where}: "{target}" is outside src/\'s layers')
                    elif not os.path.isfile(os.path.join(src, target)):
                        problems.append(f'{where}: "{target}" does not exist')
                    elif RANK[head] > RANK[layer]:
                        problems.append(f'{where}: {layer}/ includes "{target}", a later layer '
                                        f'({" < ".join(LAYERS)})')
    for p in problems:
        print(p)
    print(f"check_layers: {checked} files, {len(problems)} broken rules")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
