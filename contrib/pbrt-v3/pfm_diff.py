#!/usr/bin/env python3
"""pfm_diff.py OURS.pfm REF.pfm [--rel-floor 1e-3] [--max-rel X]

Compares two float PFM images of the same size channel by channel: the
largest relative difference |a - b| / |b| over the values with |b| >=
--rel-floor, the largest absolute difference, and where they are (x, y with
y = 0 the top row of the image). Plain Python, no numpy. With --max-rel the
exit status is 3 when the relative difference exceeds it.
"""
import argparse
import array
import math
import sys


def read_pfm(path):
    with open(path, "rb") as f:
        data = f.read()
    lines, pos = [], 0
    while len(lines) < 3:
        end = data.index(b"\n", pos)
        lines.append(data[pos:end].decode("ascii").strip())
        pos = end + 1
    if lines[0] not in ("PF", "Pf"):
        sys.exit(f"{path}: not a PFM (magic {lines[0]!r})")
    channels = 3 if lines[0] == "PF" else 1
    w, h = (int(v) for v in lines[1].split())
    scale = float(lines[2])
    pixels = array.array("f")
    pixels.frombytes(data[pos:pos + 4 * w * h * channels])
    if len(pixels) != w * h * channels:
        sys.exit(f"{path}: truncated")
    if (scale > 0) != (sys.byteorder == "big"):
        pixels.byteswap()
    return w, h, channels, pixels


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("ours")
    ap.add_argument("ref")
    ap.add_argument("--rel-floor", type=float, default=1e-3)
    ap.add_argument("--max-rel", type=float)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    w, h, c, x = read_pfm(a.ours)
    w2, h2, c2, y = read_pfm(a.ref)
    if (w, h, c) != (w2, h2, c2):
        sys.exit(f"size differs: {w}x{h}x{c} vs {w2}x{h2}x{c2}")
    max_abs = max_rel = 0.0
    at_abs = at_rel = None
    nonfinite = 0
    for i, (p, q) in enumerate(zip(x, y)):
        if not (math.isfinite(p) and math.isfinite(q)):
            nonfinite += 1
            continue
        d = abs(p - q)
        pix = i // c
        where = (pix % w, h - 1 - pix // w, i % c)  # PFM rows are bottom-up
        if d > max_abs:
            max_abs, at_abs = d, where
        if abs(q) >= a.rel_floor and d / abs(q) > max_rel:
            max_rel, at_rel = d / abs(q), where
    if a.json:
        import json
        print(json.dumps({"max_rel": max_rel, "max_rel_at": at_rel, "max_abs": max_abs,
                          "max_abs_at": at_abs, "nonfinite": nonfinite, "size": [w, h]}))
    else:
        print(f"{w}x{h}: max rel {max_rel:.3g} (values >= {a.rel_floor:g}) at {at_rel}, "
              f"max abs {max_abs:.3g} at {at_abs}, non-finite {nonfinite}")
    if nonfinite or (a.max_rel is not None and max_rel > a.max_rel):
        sys.exit(3)


if __name__ == "__main__":
    main()
