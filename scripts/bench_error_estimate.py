#!/usr/bin/env python3
"""The half-buffer error estimate (reconstruct --estimate-error) against the true
error (--reference: synth's exactly filtered image, clamped at 0 as the film
develops it: the converged image of the film), for the four synth scenes,
the five filters and 4, 16, 64, 256 spp (docs/ERROR_ESTIMATE.md).

Three sample sets per scene:
  random      one 256-spp dump of independent uniform samples (synth --sampling
              random); the K-spp images come from it with --spp K
  stratified  synth's default jittered strata, a dump of each N (not --spp: its
              samples are in stratum order, so the first K of a pixel are its
              top strata and the K-spp image of it is biased)
  strat-spp   the stratified 256-spp dump cut with --spp K (shown to make that
              point; not in the stated factor)

The random set is rendered with --seeds S seeds (default 4): "one run" is the
ratio of each image's estimate to its own true RMSE; "mean of S" compares the
mean estimated MSE with the mean true MSE over the seeds (the estimate is of
the expected error; where a few pixels carry the error, hdrdisc's, one image's
true error and estimate both have few degrees of freedom and scatter).

   scripts/bench_error_estimate.py [--res N] [--seeds S] [--check FACTOR] [--md OUT.md] [PBRTFILM]
--check: exit 1 unless every "mean of S" ratio of the random set is within
[1/FACTOR, FACTOR] (the constant scene: both below 1e-6)."""
import json, os, subprocess, sys, tempfile

args = sys.argv[1:]
def opt(name, default):
    if name in args:
        i = args.index(name)
        v = args[i + 1]
        del args[i:i + 2]
        return v
    return default
res = opt("--res", "64")
seeds = int(opt("--seeds", "4"))
check = float(opt("--check", "0"))
md = opt("--md", "")
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
pf = args[0] if args else os.path.join(root, "build", "pbrtfilm")
scenes = ["zoneplate", "edge", "hdrdisc", "constant"]
filters = ["box", "triangle", "gaussian", "mitchell", "sinc"]
spps = [4, 16, 64, 256]
work = tempfile.mkdtemp(prefix="pbrtfilm-est-")

def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("failed: %s\n%s" % (" ".join(cmd), p.stderr))
    return p.stdout

def synth(scene, spp, sampling, path, ref=None, f=None, seed=7):
    cmd = [pf, "synth", scene, "-o", path, "--resolution", res, res, "--spp", str(spp), "--sampling", sampling,
           "--seed", str(seed), "-q"]
    if ref:
        cmd += ["--reference", ref, "--filter", f]
    run(cmd)

def measure(dump, f, ref, k):
    cmd = [pf, "reconstruct", dump, "-o", os.path.join(work, "out.exr"), "--filter", f, "--reference", ref,
           "--estimate-error", "--stats-json", "-", "-q"]
    if k:
        cmd += ["--spp", str(k)]
    d = json.loads(run(cmd))
    return d["error"]["rmse"], d["error_estimate"]["rmse"]

rows = []
for scene in scenes:
    refs = {}
    for f in filters:
        refs[f] = os.path.join(work, "ref-%s-%s.exr" % (scene, f))
        raw = os.path.join(work, "raw-%s-%s.exr" % (scene, f))
        synth(scene, 1, "random", os.path.join(work, "tmp.bin"), raw, f)
        # the converged film: the film develops max(0, value) (pbrt-v3's WriteImage), so a filter's negative
        # lobes' ringing (sinc, mitchell around hdrdisc) converges to 0, not to synth's negative reference
        run(["oiiotool", raw, "--clamp:min=0", "-o", refs[f]])
    rnd = []
    for k in range(seeds):
        rnd.append(os.path.join(work, "%s-random-256-%d.bin" % (scene, k)))
        synth(scene, 256, "random", rnd[-1], seed=7 + k)
    strat = os.path.join(work, "%s-stratified-256.bin" % scene)
    synth(scene, 256, "stratified", strat)
    for n in spps:
        direct = os.path.join(work, "%s-strat-%d.bin" % (scene, n))
        synth(scene, n, "stratified", direct)
        for f in filters:
            m = [measure(d, f, refs[f], n) for d in rnd]
            rows.append(("random", scene, f, n, m))
            rows.append(("stratified", scene, f, n, [measure(direct, f, refs[f], 0)]))
            rows.append(("strat-spp", scene, f, n, [measure(strat, f, refs[f], n)]))

def ratio(t, e):
    return e / t if t > 1e-6 else None

lines = ["| set | scene | filter | spp | true RMSE | estimate | one run: estimate / true | mean of %d: estimate / true |" % seeds,
         "|---|---|---|---|---|---|---|---|"]
worst, worst1 = {}, {}
ok = True
def widen(d, k, r):
    lo, hi = d.get(k, (r, r))
    d[k] = (min(lo, r), max(hi, r))
for name, scene, f, n, m in rows:
    t, e = m[0]
    one = [ratio(a, b) for a, b in m]
    tm = (sum(a * a for a, _ in m) / len(m)) ** 0.5
    em = (sum(b * b for _, b in m) / len(m)) ** 0.5
    mean = ratio(tm, em) if len(m) > 1 else None
    txt1 = "-" if None in one else "%.3f" % one[0] if len(one) == 1 else "%.3f .. %.3f" % (min(one), max(one))
    lines.append("| %s | %s | %s | %d | %.4g | %.4g | %s | %s |" % (name, scene, f, n, t, e, txt1,
                                                                 "%.3f" % mean if mean else "-"))
    if None in one:
        if check and name == "random" and not all(a < 1e-6 and b < 1e-6 for a, b in m):
            ok = False
            print("FAIL %s %s %s %d: true %s estimate %s (expected both ~0)" % (name, scene, f, n, m, m))
        continue
    for r in one:
        widen(worst1, name, r)
    if mean:
        widen(worst, name, mean)
        if check and name == "random" and not (1 / check <= mean <= check):
            ok = False
            print("FAIL %s %s %s %d: mean estimate/true %.3f outside [1/%g, %g]" % (name, scene, f, n, mean, check, check))
summary = ["%s, one run: estimate/true in [%.3f, %.3f]" % (k, v[0], v[1]) for k, v in worst1.items()]
summary += ["%s, mean of %d seeds: estimate/true in [%.3f, %.3f]" % (k, seeds, v[0], v[1]) for k, v in worst.items()]
print("\n".join(summary))
if md:
    with open(md, "w") as fp:
        fp.write("<!-- scripts/bench_error_estimate.py --res %s --seeds %d --md %s -->\n" % (res, seeds, md))
        fp.write("\n".join("- " + x for x in summary) + "\n\n" + "\n".join(lines) + "\n")
sys.exit(0 if ok else 1)
