#!/usr/bin/env python3
"""Converts a binary sample dump (v1) to the JSON encoding, streaming.
   dump2json.py IN.bin OUT.json"""
import struct, sys
src, dst = sys.argv[1], sys.argv[2]
with open(src, "rb") as f, open(dst, "w") as o:
    head = f.read(48)
    ver, hb, w, h = struct.unpack_from("<IIii", head, 8)
    crop = struct.unpack_from("<4f", head, 24)
    color = struct.unpack_from("<I", head, 40)[0]
    f.read(hb - 48)
    o.write('{"format": "pbrt-samples", "version": 1, "resolution": [%d, %d], "crop_window": [%r, %r, %r, %r], '
            '"color": "%s",\n' % (w, h, *crop, "xyz" if color == 1 else "rgb"))
    kinds = {1: [], 2: []}
    while True:
        bh = f.read(8)
        if len(bh) < 8:
            break
        k, n = struct.unpack("<II", bh)
        data = f.read(24 * n)
        kinds[k].append(data)
    for key, k, sep in (("samples", 1, ",\n"), ("splats", 2, "\n")):
        o.write(' "%s": [' % key)
        first = True
        for data in kinds[k]:
            for r in struct.iter_unpack("<6f", data):
                o.write(("" if first else ",\n") + '{"pFilm": [%r, %r], "L": [%r, %r, %r], "weight": %r}' % r)
                first = False
        o.write("]" + sep)
    o.write("}\n")
