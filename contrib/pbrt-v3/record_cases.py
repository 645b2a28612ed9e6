#!/usr/bin/env python3
"""Renders the contrib/pbrt-v3 cases with a pbrt-v3 built by build-pbrt-v3.sh,
reconstructs each recorded dump with pbrtfilm from the same scene file, and
compares the result with pbrt-v3's own PFM.

  record_cases.py --pbrt PBRT --pbrtfilm PBRTFILM --scenes PBRT_SCENES \\
      --out OUTDIR --set verify|tests [--nthreads N] [--replay BIN] [--data DIR] [CASE...]

PBRT_SCENES is pbrt-v3's scenes/ folder. Each case's scene is
killeroo-simple.pbrt with its Film, Sampler and Integrator statements
replaced by the case's (and a PixelFilter added). The scene keeps
`Include "geometry/killeroo.pbrt"`, which pbrt resolves from the scene's
folder: OUTDIR/geometry is made a link to PBRT_SCENES/geometry. Per case
OUTDIR gets NAME.pbrt, NAME.bin (the dump), NAME.pfm (pbrt's image),
NAME.ours.pfm (pbrtfilm's reconstruction) and NAME.log; the table goes to
stdout and OUTDIR/results.txt.

--replay PBRT_FILM_REPLAY (pbrt_film_replay.cpp, built) also replays each dump
through an independent float32 emulation of pbrt-v3's film in file order and
reports whether it gives pbrt's PFM bit for bit.

--data DIR also copies NAME.pbrt, NAME.bin and NAME.pfm to DIR and writes
DIR/manifest.json (counts, settings, checksums; see tests/data/pbrt-v3-recorded).

Exit status 3 if a case is off by more than 2e-5 relative (values >= 1e-3).
Plain Python 3, no numpy.
"""
import argparse
import hashlib
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pfm_diff import read_pfm  # noqa: E402

PBRT_COMMIT = "13d871faae88233b327d04cda24022b8bb0093ee"
TOLERANCE = 2e-5
REL_FLOOR = 1e-3

# Film parameters the cases set (besides resolution, filename, sampledump).
CASES = {
    "verify": [
        dict(name="a-gaussian", res=(160, 120), spp=16, film={},
             filter=("gaussian", {}), integrator=("path", {})),
        dict(name="b-mitchell-crop", res=(160, 120), spp=16,
             film={"cropwindow": [0.15, 0.8, 0.25, 0.85]},
             filter=("mitchell", {"B": 0.2, "C": 0.4}), integrator=("path", {})),
        dict(name="c-bdpt-clamp-scale", res=(160, 120), spp=16,
             film={"maxsampleluminance": 1.0, "scale": 1.5},
             filter=("box", {}), integrator=("bdpt", {"maxdepth": 3})),
    ],
    "tests": [
        dict(name="b-mitchell-crop", res=(64, 48), spp=16,
             film={"cropwindow": [0.15, 0.8, 0.25, 0.85]},
             filter=("mitchell", {"B": 0.2, "C": 0.4}), integrator=("path", {})),
        dict(name="c-bdpt-clamp-scale", res=(64, 48), spp=8,
             film={"maxsampleluminance": 1.0, "scale": 1.5},
             filter=("box", {}), integrator=("bdpt", {"maxdepth": 3})),
        dict(name="d-path-clamp-scale", res=(64, 48), spp=16,
             film={"maxsampleluminance": 2.0, "scale": 0.5},
             filter=("gaussian", {"xwidth": 1.5, "ywidth": 2.5, "alpha": 3.0}),
             integrator=("path", {})),
    ],
}

FILTER_DEFAULTS = {  # pbrt-v3's Create*Filter defaults (docs/PBRT_V3_FILM.md)
    "box": {"xwidth": 0.5, "ywidth": 0.5},
    "triangle": {"xwidth": 2.0, "ywidth": 2.0},
    "gaussian": {"xwidth": 2.0, "ywidth": 2.0, "alpha": 2.0},
    "mitchell": {"xwidth": 2.0, "ywidth": 2.0, "B": 1 / 3, "C": 1 / 3},
    "sinc": {"xwidth": 4.0, "ywidth": 4.0, "tau": 3.0},
}
INTEGRATOR_DEFAULTS = {"path": {"maxdepth": 5}, "bdpt": {"maxdepth": 5}}


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def num(v):
    return repr(int(v)) if float(v).is_integer() and abs(v) < 1e6 else repr(v)


def params_text(params, types):
    return " ".join(f'"{types.get(k, "float")} {k}" [{" ".join(num(x) for x in (v if isinstance(v, list) else [v]))}]'
                    for k, v in params.items())


def statements(c):
    film = f'Film "image" "integer xresolution" [{c["res"][0]}] "integer yresolution" [{c["res"][1]}]'
    if c["film"]:
        film += " " + params_text(c["film"], {})
    fname, fparams = c["filter"]
    filt = f'PixelFilter "{fname}"' + (" " + params_text(fparams, {}) if fparams else "")
    iname, iparams = c["integrator"]
    integ = f'Integrator "{iname}"' + (" " + params_text(iparams, {"maxdepth": "integer"}) if iparams else "")
    return [film, filt, f'Sampler "halton" "integer pixelsamples" [{c["spp"]}]', integ]


def write_scene(c, set_name, killeroo, path):
    src = open(killeroo).read().splitlines(keepends=True)
    film = next(i for i, l in enumerate(src) if l.startswith('Film "image"'))
    world = next(i for i, l in enumerate(src) if l.startswith("WorldBegin"))
    st = statements(c)
    film_line = st[0] + f'\n    "string filename" "{c["name"]}.pfm" "string sampledump" "{c["name"]}.bin"'
    mine = (f"# pbrtfilm contrib/pbrt-v3 case {c['name']} ({set_name}): pbrt-v3's scenes/killeroo-simple.pbrt\n"
            "# (commit 13d871f) with its Film, Sampler and Integrator replaced and a PixelFilter\n"
            "# added. Include \"geometry/killeroo.pbrt\" below is pbrt-v3's scenes/geometry/killeroo.pbrt\n"
            "# (resolved from this file's folder).\n"
            + "\n".join([film_line] + st[1:]) + "\n\n")
    open(path, "w").write("".join(src[:film]) + mine + "".join(src[world:]))


def read_dump(path):
    """Header and record blocks of a binary dump: (res, crop, [(kind, records)]).
    Version 2's extension blocks (kind >= 3: the settings record) hold no records:
    they are passed over (their count is a byte count)."""
    data = open(path, "rb").read()
    assert data[:8] == b"PBRTSMP\0", path
    hdr = struct.unpack_from("<II ii 4f II", data, 8)
    version, header_bytes, res, crop = hdr[0], hdr[1], hdr[2:4], hdr[4:8]
    pos, blocks = header_bytes, []
    while pos < len(data):
        kind, count = struct.unpack_from("<II", data, pos)
        pos += 8
        if version >= 2 and kind >= 3:
            pos += count
            continue
        recs = [struct.unpack_from("<6f", data, pos + 24 * i) for i in range(count)]
        pos += 24 * count
        blocks.append((kind, recs))
    assert pos == len(data), f"{path}: truncated"
    return res, crop, blocks


def luminance(r, g, b):  # RGBSpectrum::y() in float, left to right
    return f32(f32(f32(f32(0.212671) * r) + f32(f32(0.715160) * g)) + f32(f32(0.072169) * b))


def bounds(c):
    w, h = c["res"]
    crop = c["film"].get("cropwindow", [0, 1, 0, 1])
    crop = [f32(min(crop[0], crop[1])), f32(max(crop[0], crop[1])), f32(min(crop[2], crop[3])), f32(max(crop[2], crop[3]))]
    cpb = {"x": [math.ceil(f32(w * crop[0])), math.ceil(f32(w * crop[1]))],
           "y": [math.ceil(f32(h * crop[2])), math.ceil(f32(h * crop[3]))]}
    fname, fparams = c["filter"]
    p = dict(FILTER_DEFAULTS[fname], **fparams)
    rx, ry = f32(p["xwidth"]), f32(p["ywidth"])
    sb = {"x": [math.floor(f32(f32(cpb["x"][0] + 0.5) - rx)), math.ceil(f32(f32(cpb["x"][1] - 0.5) + rx))],
          "y": [math.floor(f32(f32(cpb["y"][0] + 0.5) - ry)), math.ceil(f32(f32(cpb["y"][1] - 0.5) + ry))]}
    return crop, cpb, sb, p


def dump_stats(c, path, cpb):
    _, _, blocks = read_dump(path)
    maxlum = c["film"].get("maxsampleluminance", math.inf)
    s = {"count": 0, "blocks": 0, "all_zero_L": 0, "luminance_gt_maxsampleluminance": 0, "weights": set()}
    p = {"count": 0, "blocks": 0, "all_zero": 0, "outside_cropped_pixel_bounds": 0, "dropped_by_pbrt": 0,
         "luminance_gt_maxsampleluminance": 0}
    kinds = []
    for kind, recs in blocks:
        kinds.append(kind)
        if kind == 1:
            s["count"] += len(recs)
            s["blocks"] += 1
            for x, y, r, g, b, w in recs:
                s["all_zero_L"] += r == g == b == 0
                s["luminance_gt_maxsampleluminance"] += luminance(r, g, b) > maxlum
                s["weights"].add(w)
        else:
            p["count"] += len(recs)
            p["blocks"] += 1
            for x, y, r, g, b, w in recs:
                lum = luminance(r, g, b)
                bad = not all(math.isfinite(v) for v in (r, g, b)) or lum < 0
                p["dropped_by_pbrt"] += bad
                p["all_zero"] += r == g == b == 0
                inside = cpb["x"][0] <= math.floor(x) < cpb["x"][1] and cpb["y"][0] <= math.floor(y) < cpb["y"][1]
                p["outside_cropped_pixel_bounds"] += not bad and not inside
                p["luminance_gt_maxsampleluminance"] += not bad and inside and lum > maxlum
    s["weight"] = "all 1 (perspective camera)" if s.pop("weights") == {1.0} else "varies"
    return s, p, kinds


def file_entry(path, name):
    data = open(path, "rb").read()
    return {"path": name, "bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}


def compare(ours, ref):
    w, h, ch, a = read_pfm(ours)
    _, _, _, b = read_pfm(ref)
    max_abs = max_rel = 0.0
    for p, q in zip(a, b):
        d = abs(p - q)
        max_abs = max(max_abs, d)
        if abs(q) >= REL_FLOOR:
            max_rel = max(max_rel, d / abs(q))
    return max_rel, max_abs, (w, h)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pbrt", required=True)
    ap.add_argument("--pbrtfilm", required=True)
    ap.add_argument("--scenes", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--set", choices=sorted(CASES), required=True)
    ap.add_argument("--nthreads", type=int)
    ap.add_argument("--data")
    ap.add_argument("--replay")
    ap.add_argument("cases", nargs="*")
    a = ap.parse_args()
    pbrt, pbrtfilm = os.path.abspath(a.pbrt), os.path.abspath(a.pbrtfilm)
    scenes, out = os.path.abspath(a.scenes), os.path.abspath(a.out)
    os.makedirs(out, exist_ok=True)
    link = os.path.join(out, "geometry")
    if os.path.islink(link):
        os.remove(link)
    os.symlink(os.path.join(scenes, "geometry"), link)
    cases = [c for c in CASES[a.set] if not a.cases or c["name"] in a.cases]
    if a.cases and len(cases) != len(a.cases):
        sys.exit(f"record_cases.py: unknown case among {a.cases}")
    rows, manifest_cases, status = [], [], 0
    head = (f"{'case':<20} {'size':>7} {'samples':>8} {'splats':>7} {'max rel':>9} {'max abs':>9} {'pbrt s':>6}"
            + (f" {'float32 replay':>22}" if a.replay else ""))
    print(head)
    rows.append(head)
    for c in cases:
        n = c["name"]
        f = {k: os.path.join(out, n + k) for k in (".pbrt", ".bin", ".pfm", ".ours.pfm", ".log")}
        write_scene(c, a.set, os.path.join(scenes, "killeroo-simple.pbrt"), f[".pbrt"])
        for k in (".bin", ".pfm", ".ours.pfm"):
            if os.path.exists(f[k]):
                os.remove(f[k])
        cmd = [pbrt] + (["--nthreads", str(a.nthreads)] if a.nthreads else []) + [n + ".pbrt"]
        t0 = time.time()
        with open(f[".log"], "w") as log:
            log.write("$ (cd %s && %s)\n" % (out, " ".join(cmd)))
            log.flush()
            r = subprocess.run(cmd, cwd=out, stdout=log, stderr=subprocess.STDOUT)
        seconds = time.time() - t0
        # pbrt exits 0 even after an Error(): check that both files are there.
        if r.returncode != 0 or not os.path.exists(f[".pfm"]) or not os.path.exists(f[".bin"]):
            sys.stdout.write(open(f[".log"]).read())
            sys.exit(f"{n}: pbrt failed (status {r.returncode}) or wrote no image or no dump")
        rc = [pbrtfilm, "reconstruct", f[".bin"], "--pbrt-scene", f[".pbrt"], "-o", f[".ours.pfm"]]
        with open(f[".log"], "a") as log:
            log.write("$ " + " ".join(rc) + "\n")
            log.flush()
            if subprocess.run(rc, stdout=log, stderr=subprocess.STDOUT).returncode != 0:
                sys.stdout.write(open(f[".log"]).read())
                sys.exit(f"{n}: pbrtfilm reconstruct failed")
        max_rel, max_abs, size = compare(f[".ours.pfm"], f[".pfm"])
        crop, cpb, sb, fp = bounds(c)
        s, p, kinds = dump_stats(c, f[".bin"], cpb)
        row = (f"{n:<20} {size[0]:>3}x{size[1]:<3} {s['count']:>8} {p['count']:>7} "
               f"{max_rel:>9.3g} {max_abs:>9.3g} {seconds:>6.1f}")
        replay = None
        if a.replay:
            fname, fparams = c["filter"]
            args = [f"{k}={v!r}" for k, v in fparams.items()]
            args += [f"{k}={v!r}" for k, v in c["film"].items() if k != "cropwindow"]
            if c["integrator"][0] == "bdpt":
                args.append(f"splatscale={1.0 / c['spp']!r}")
            rp = os.path.join(out, n + ".replay.pfm")
            subprocess.run([os.path.abspath(a.replay), f[".bin"], rp, fname] + args, check=True)
            if open(rp, "rb").read() == open(f[".pfm"], "rb").read():
                replay = "bit-exact"
            else:
                rrel, rabs, _ = compare(rp, f[".pfm"])
                replay = f"rel {rrel:.2g} abs {rabs:.2g}"
            row += f" {replay:>22}"
        print(row, flush=True)
        rows.append(row)
        if max_rel > TOLERANCE:
            status = 3
        iname, ip = c["integrator"]
        spp = c["spp"]
        splat_scale = 1.0 / spp if iname == "bdpt" else 1.0
        manifest_cases.append({
            "case": n,
            "files": {"bin": n + ".bin", "pfm": n + ".pfm", "scene": n + ".pbrt"},
            "scene": "killeroo-simple",
            "scene_statements": statements(c),
            "scene_include": "the scene file keeps killeroo-simple's `Include \"geometry/killeroo.pbrt\"` (twice), "
                             "pbrt-v3's scenes/geometry/killeroo.pbrt, resolved from the scene file's folder; "
                             "not copied here (pbrtfilm --pbrt-scene does not read the World block)",
            "renderer": f"pbrt-v3 commit {PBRT_COMMIT}, float build (Float = float), RGBSpectrum, "
                        "patched with contrib/pbrt-v3/pbrt-v3.patch (recorder contrib/pbrt-v3/pbrtfilm_recorder.cpp "
                        "on pbrtfilm's public DumpWriter), built by contrib/pbrt-v3/build-pbrt-v3.sh against "
                        "Debian's zlib, OpenEXR 3.1 and glog 0.6 (GCC 12, Release)"
                        + (f"; --nthreads {a.nthreads}" if a.nthreads else "; pbrt's default thread count"),
            "command": " ".join(["pbrt"] + cmd[1:]),
            "resolution": list(c["res"]),
            "crop_window": c["film"].get("cropwindow", [0, 1, 0, 1]),
            "cropped_pixel_bounds": dict(cpb, note="half-open [min, max)"),
            "sample_bounds": dict(sb, note="Film::GetSampleBounds(); pbrt cuts this into 16x16 tiles "
                                           "starting at its min corner"),
            "image_size": [cpb["x"][1] - cpb["x"][0], cpb["y"][1] - cpb["y"][0]],
            "spp": spp,
            "sampler": "halton",
            "integrator": dict({"name": iname}, **dict(INTEGRATOR_DEFAULTS[iname], **ip),
                               note="maxdepth " + ("set by the scene" if "maxdepth" in ip else "pbrt's default")),
            "filter": dict({"name": c["filter"][0]}, **fp,
                           note="parameters set by the scene: " + (", ".join(c["filter"][1]) or "none") + "; the others are pbrt's defaults"),
            "film": {"scale": c["film"].get("scale", 1.0),
                     "maxsampleluminance": c["film"].get("maxsampleluminance", "Infinity"),
                     "diagonal_mm": 35},
            "write_image_splat_scale": splat_scale,
            "camera_samples": s,
            "splats": p,
            "block_kinds_in_file_order": "".join(str(k) for k in kinds),
            "dump_order": "one kind-1 block per pbrt FilmTile, written by Film::MergeFilmTile under the film's mutex "
                          "(block order = merge order" + (", deterministic: one thread, row-major tile order"
                                                          if a.nthreads == 1 else "") +
                          "); kind-2 blocks are per-thread buffers of 16384 splats, written when full and when "
                          "Film::WriteImage closes the dump",
            "recorded_values": "FilmTile::AddSample's arguments as they arrive (before the maxsampleluminance "
                               "clamp) and Film::AddSplat's arguments as they arrive (before its NaN / negative / "
                               "infinite-luminance checks, the crop test and the clamp)",
            "color": 0,
            "images": {"pfm": "pbrt-v3's own Film::WriteImage output (32-bit float, croppedPixelBounds only, "
                              "rows bottom-to-top)"},
            **({"float32_replay_vs_pfm": replay + " (contrib/pbrt-v3/pbrt_film_replay.cpp: pbrt-v3's film "
                                                  "emulated in float from docs/PBRT_V3_FILM.md, dump in file order)"}
               if replay else {}),
            "pbrtfilm_vs_pfm": {"max_rel": max_rel, "rel_floor": REL_FLOOR, "max_abs": max_abs,
                                "command": f"pbrtfilm reconstruct {n}.bin --pbrt-scene {n}.pbrt -o ours.pfm"},
        })
    open(os.path.join(out, "results.txt"), "w").write("\n".join(rows) + "\n")
    if a.data:
        os.makedirs(a.data, exist_ok=True)
        for m in manifest_cases:
            for k, name in list(m["files"].items()):
                shutil.copyfile(os.path.join(out, name), os.path.join(a.data, name))
                m["files"][k] = file_entry(os.path.join(a.data, name), name)
        manifest = {
            "format": "pbrt-v3 recordings made with pbrtfilm's contrib/pbrt-v3",
            "sample_format": "docs/SAMPLE_FORMAT.md (binary v1)",
            "pbrt_v3_commit": PBRT_COMMIT,
            "recorded_with": "contrib/pbrt-v3 (pbrt-v3.patch + pbrtfilm_recorder.cpp, build-pbrt-v3.sh); "
                             "made by contrib/pbrt-v3/record_cases.py --set " + a.set
                             + (f" --nthreads {a.nthreads}" if a.nthreads else ""),
            "semantics_notes": "docs/PBRT_V3_FILM.md; the cases in data/pbrt-v3 were recorded the same way",
            "tolerance": f"pbrtfilm reconstruct --pbrt-scene vs the .pfm: max relative difference <= {TOLERANCE:g} "
                         f"over values >= {REL_FLOOR:g}",
            "cases": manifest_cases,
        }
        with open(os.path.join(a.data, "manifest.json"), "w") as fh:
            json.dump(manifest, fh, indent=2)
            fh.write("\n")
    sys.exit(status)


if __name__ == "__main__":
    main()
