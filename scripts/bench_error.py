#!/usr/bin/env python3
"""Run time against error: for a grid of scene x filter x table x precision x spp, `pbrtfilm bench`
times each configuration of a synthetic dump (pbrtfilm synth) and measures its error against the
scene's exactly filtered reference (RMSE, relMSE, max abs). Writes error.{csv,json,md,png} into
OUTDIR.   scripts/bench_error.py PBRTFILM OUTDIR [--quick]   (run through scripts/bench-error.sh)"""
import csv, json, os, subprocess, sys, tempfile, time

if len(sys.argv) < 3:
    sys.exit(__doc__)
pf, out_dir = sys.argv[1], sys.argv[2]
quick = "--quick" in sys.argv
scenes = ["zoneplate", "edge", "hdrdisc", "constant"]
filters = ["box", "triangle", "gaussian", "mitchell", "sinc"]
tables = ["16", "64", "256", "exact"]
spps = [4, 16, 64] if quick else [4, 16, 64, 256]
res = ["64", "64"] if quick else ["128", "128"]
repeat = 1 if quick else 3
work = tempfile.mkdtemp(prefix="pbrtfilm-err-")

def run(args):
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("failed: %s\n%s" % (" ".join(args), p.stderr))
    return p.stdout

rows = []
qerr = {}
for scene in scenes:
    for f in filters:
        ref = os.path.join(work, "ref-%s-%s.exr" % (scene, f))
        o = run([pf, "synth", scene, "--resolution", *res, "--reference", ref, "--filter", f, "--check-quadrature"])
        qerr[(scene, f)] = float(o.strip().split()[-1])
    for spp in spps:
        dump = os.path.join(work, "%s-%d.bin" % (scene, spp))
        run([pf, "synth", scene, "-o", dump, "--resolution", *res, "--spp", str(spp), "--seed", "7"])
        for f in filters:
            ref = os.path.join(work, "ref-%s-%s.exr" % (scene, f))
            js = os.path.join(work, "bench.json")
            run([pf, "bench", dump, "--reference", ref, "--filter", f, "--filter-table", ",".join(tables),
                 "--precision", "double,float", "--threads", "2", "--repeat", str(repeat), "--json", js, "-q"])
            for r in json.load(open(js))["rows"]:
                if r["filter"] != f:  # the dump's own row (synth records a box filter): not this table's
                    continue
                t = str(r["filter_table"])
                rows.append(dict(scene=scene, filter=f, table=t, precision=r["precision"], spp=spp,
                                 seconds=round(r["wall_s"], 5), rmse=r["rmse"], relmse=r["rel_mse"],
                                 max_abs=r["max_abs"], rmse_estimate=r["rmse_estimate"],
                                 quadrature_error=qerr[(scene, f)]))
                print("%-9s %-8s %-5s %-6s %4d spp  %.4f s  RMSE %.3e  relMSE %.3e  max %.3e" %
                      (scene, f, t, r["precision"], spp, r["wall_s"], r["rmse"], r["rel_mse"], r["max_abs"]), flush=True)

os.makedirs(out_dir, exist_ok=True)
with open(os.path.join(out_dir, "error.csv"), "w", newline="") as fh:
    w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
    w.writeheader()
    w.writerows(rows)
json.dump(rows, open(os.path.join(out_dir, "error.json"), "w"), indent=1)

def get(scene, f, t, spp, prec="double"):
    for r in rows:
        if (r["scene"], r["filter"], r["table"], r["spp"], r["precision"]) == (scene, f, t, spp, prec):
            return r

top = spps[-1]
with open(os.path.join(out_dir, "error.md"), "w") as md:
    md.write("# Run time against error\n\n`scripts/bench-error.sh bench` runs `pbrtfilm bench` on each dump: %s x %s "
             "synthetic scenes (`pbrtfilm synth`, stratified samples, seed 7, one dump per spp), 2 threads, the median of %d "
             "runs of the reconstruction in the process (reading, accumulating, developing; no process start, no image "
             "written). Error against the exactly filtered reference (continuous filter, piecewise Gauss-Legendre; its own "
             "error, max |ref(12) - ref(24)|, is in the last column). Full grid: `bench/error.csv`; the reference-free "
             "estimate of each row is in its `rmse_estimate` column (on these stratified dumps it overstates the error: "
             "docs/ERROR_ESTIMATE.md).\n\n"
             "The constant scene gives 0 at every spp and filter: the image is exactly 0.5 everywhere. The table of "
             "2026-12-14 showed 2.334e-07 for all of them: the default film then took every sample through pbrt-v3's "
             "RGB -> XYZ -> RGB matrices, which are not exact inverses (0.5 grey comes back as 0.50000037, 0.50000004, "
             "0.49999978: an RMSE of 2.4e-07 in float); the default path has had no colour round trip since "
             "(`--precision pbrt-v3` keeps it).\n\n" % (res[0], res[1], repeat))
    md.write("## RMSE against spp (exact filter evaluation)\n\n| scene | filter | " +
             " | ".join("%d spp" % s for s in spps) + " | quadrature error |\n|---|---|" + "---|" * (len(spps) + 1) + "\n")
    for scene in scenes:
        for f in filters:
            md.write("| %s | %s | " % (scene, f) + " | ".join("%.3e" % get(scene, f, "exact", s)["rmse"] for s in spps) +
                     " | %.1e |\n" % qerr[(scene, f)])
    md.write("\n## How much of the error at %d spp is the filter table\n\n| scene | filter | RMSE 16x16 | 64 | 256 | exact | "
             "16x16 excess over exact | time 16x16 | time exact |\n|---|---|---|---|---|---|---|---|---|\n" % top)
    for scene in scenes:
        for f in filters:
            r = {t: get(scene, f, t, top) for t in tables}
            ex = r["exact"]["rmse"]
            md.write("| %s | %s | %.3e | %.3e | %.3e | %.3e | %s | %.3f s | %.3f s |\n" % (
                scene, f, r["16"]["rmse"], r["64"]["rmse"], r["256"]["rmse"], ex,
                ("%+.0f%%" % (100 * (r["16"]["rmse"] - ex) / ex)) if ex > 0 else "n/a",
                r["16"]["seconds"], r["exact"]["seconds"]))

with open(os.path.join(out_dir, "error.md"), "a") as md:
    md.write("\n## Accumulation precision at %d spp (exact filter): pbrt-v3's float sums against double\n\n"
             "| scene | filter | RMSE double | RMSE float | relMSE double | relMSE float |\n|---|---|---|---|---|---|\n" % top)
    for scene in scenes:
        for f in filters:
            d, fl = get(scene, f, "exact", top, "double"), get(scene, f, "exact", top, "float")
            md.write("| %s | %s | %.3e | %.3e | %.3e | %.3e |\n" % (scene, f, d["rmse"], fl["rmse"], d["relmse"], fl["relmse"]))

# plot: RMSE against time, log-log, one series per filter/table, a panel per scene
dat = os.path.join(work, "plot.dat")
series = []
with open(dat, "w") as fh:
    for scene in scenes[:3]:
        for f in filters:
            for t in ["16", "exact"]:
                fh.write("# %s %s %s\n" % (scene, f, t))
                for s in spps:
                    r = get(scene, f, t, s)
                    fh.write("%g %g %d\n" % (r["seconds"], max(r["rmse"], 1e-12), s))
                fh.write("\n\n")
                series.append((scene, f, t))
gp = ["set terminal pngcairo size 1500,520 font 'sans,9'", "set output '%s'" % os.path.join(out_dir, "error.png"),
      "set multiplot layout 1,3 title 'pbrtfilm: RMSE against run time (4..%d spp; solid = 16x16 table, dashed = exact)'" % top,
      "set logscale xy", "set xlabel 'wall time (s)'", "set ylabel 'RMSE vs exact reference'", "set key left bottom font ',8'",
      "set grid"]
colors = {"box": "#1b9e77", "triangle": "#d95f02", "gaussian": "#7570b3", "mitchell": "#e7298a", "sinc": "#66a61e"}
idx = 0
for scene in scenes[:3]:
    parts = []
    for f in filters:
        for t in ["16", "exact"]:
            parts.append("'%s' index %d using 1:2 with linespoints lc rgb '%s' dt %d pt 7 ps 0.6 title '%s %s'" %
                         (dat, idx, colors[f], 1 if t == "16" else 2, f, "16x16" if t == "16" else "exact"))
            idx += 1
    gp.append("set title '%s'" % scene)
    gp.append("plot " + ", ".join(parts))
gp.append("unset multiplot")
subprocess.run(["gnuplot"], input="\n".join(gp), text=True, check=True)
print("wrote %s/error.{csv,json,md,png}" % out_dir)
