#!/usr/bin/env python3
"""Derives data/example.bin from pbrt-v3 reference case A (shared/data/pbrt-v3):
the same 192x144 killeroo render, keeping the first 4 of every 16 camera
samples of each block (4 spp instead of 16), so the bundled example is a real
pbrt-v3 dump of 2.8 MB. Run once; the output is committed."""
import struct, sys
src = sys.argv[1] if len(sys.argv) > 1 else "../shared/data/pbrt-v3/A-killeroo-path-gaussian.bin"
dst = sys.argv[2] if len(sys.argv) > 2 else "data/example.bin"
d = open(src, "rb").read()
hb = struct.unpack_from("<I", d, 12)[0]
out = [d[:hb]]
off = hb
while off < len(d):
    kind, count = struct.unpack_from("<II", d, off)
    off += 8
    recs = [d[off + 24 * i: off + 24 * (i + 1)] for i in range(count) if i % 16 < 4]
    off += 24 * count
    out.append(struct.pack("<II", kind, len(recs)) + b"".join(recs))
open(dst, "wb").write(b"".join(out))
