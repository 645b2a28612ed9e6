#!/usr/bin/env python3
"""Time against error on a real pbrt-v3 render (not a test).

For each recorded dump (4, 16, 64 spp) one pbrtfilm pass reconstructs every
film of the grid (filters x radii) and measures each against the high-spp
reference with --reference; the table goes to bench/error-real.md.
The data come from contrib/pbrt-v3/render-error-case.sh.
   bench_error_real.py PBRTFILM DATA_DIR OUT_MD
"""
import json, os, subprocess, sys, tempfile, time

pf, data, out_md = sys.argv[1:4]
grid = [("box", "0.5"), ("triangle", "1,2"), ("gaussian", "1,1.5,2"), ("mitchell", "1.5,2"), ("sinc", "2,3,4")]
rows = []
with tempfile.TemporaryDirectory() as tmp:
    for spp in (4, 16, 64):
        dump = os.path.join(data, f"dump-{spp}.bin")
        if not os.path.exists(dump):
            continue
        for name, radii in grid:
            stats = os.path.join(tmp, "s.json")
            cmd = [pf, "reconstruct", dump, "-o", os.path.join(tmp, "{filter}-{radius}.exr"), "--filter", name,
                   "--radius", radii, "--reference", os.path.join(data, "ref.exr"), "--threads", "2", "-q",
                   "--stats-json", stats]
            t0 = time.time()
            subprocess.run(cmd, check=True)
            wall = time.time() - t0
            d = json.load(open(stats))
            films = d["films"] if "films" in d else [d]
            for f in films:
                e = f["error"]
                rows.append((spp, name, f["settings"]["filter"]["xradius"], wall, len(films), e["rmse"], e["rel_mse"],
                             e["max_abs"]))
ref_info = ""
times = os.path.join(data, "times.txt")
if os.path.exists(times):
    for line in open(times):
        if line.startswith("ref "):
            ref_info = line.split()[1].split("=")[1] + " spp"
with open(out_md, "w") as o:
    o.write("# Time against error on a real pbrt-v3 render (scripts/bench-error.sh --real DIR)\n\n")
    o.write("killeroo-simple, 256 x 256, path tracing (maxdepth 5), halton sampler, recorded by pbrt-v3 "
            "(contrib/pbrt-v3/render-error-case.sh). Reference: the same scene rendered by pbrt-v3 itself at "
            f"{ref_info or 'high spp'} with a box filter of radius 0.5 (the pixel average): every other filter's "
            "error includes its blur against that reference, not only its noise. One pbrtfilm pass per row group "
            "(all radii of a filter in one run, `--radius` list), 2 threads; `pass (s)` is that run's wall time, "
            f"shared by its films. {os.cpu_count()} cores, {time.strftime('%Y-%m-%d')}.\n\n")
    o.write("| spp | filter | radius | pass (s) | films in pass | RMSE | relMSE | max abs |\n|--:|---|--:|--:|--:|--:|--:|--:|\n")
    for spp, name, r, wall, n, rmse, rel, mx in rows:
        o.write(f"| {spp} | {name} | {r:g} | {wall:.2f} | {n} | {rmse:.4g} | {rel:.4g} | {mx:.4g} |\n")
print(open(out_md).read())
