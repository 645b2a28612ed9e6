"""Against the C++ tool ($PBRTFILM; skipped when unset): the same messages for the
same faulty files, numpy -> DumpWriter -> `pbrtfilm reconstruct` -> the per-pixel
mean, splats, JSON dumps, shards of `split`, and partial films."""
import json
import os
import struct
import tempfile
import threading
import unittest
import warnings

import numpy as np

from _util import (block, box_means, cli_error, header_bytes, needs_binary, read_pfm, run_pbrtfilm,
                   samples_off_edges, to_output_rgb)
import pbrtfilm as pf  # noqa: E402
from _cases import BINARY_CASES, JSON_CASES, MALFORMED_JSON_CASES  # noqa: E402

try:
    import OpenImageIO as oiio
except ImportError:  # read_partial's tests need it
    oiio = None

# A float32 pixel that pbrtfilm develops in double and rounds once: the expected value,
# computed in double (XYZ dumps: with pbrt-v3's XYZ -> RGB coefficients), is within 1-2 ulp of it.
RTOL = 3e-7


def expected_image(pFilm, L, weight, res, color, splat_sum=None) -> np.ndarray:
    """pbrtfilm's box-filter image (radius 0.5): per pixel sum(L * weight) / count in the
    dump's colour space, to RGB (XYZ dumps only; an RGB dump's mean is its pixel), max(0, .), + splats."""
    s, n = box_means(pFilm, L, weight, res)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(n[..., None] > 0, s / n[..., None], 0.0)
    rgb = np.maximum(to_output_rgb(mean, color), 0.0)
    if splat_sum is not None:
        rgb = rgb + to_output_rgb(splat_sum, color)
    return rgb


def read_exr(path: str) -> np.ndarray:
    inp = oiio.ImageInput.open(path)
    assert inp is not None, oiio.geterror()
    try:
        return np.asarray(inp.read_image(oiio.FLOAT))
    finally:
        inp.close()


@needs_binary
class SameMessages(unittest.TestCase):
    """`pbrtfilm info FILE` and pbrtfilm.read_dump name the same fault the same way."""

    def setUp(self) -> None:
        self._d = tempfile.TemporaryDirectory()
        self.dir = self._d.name

    def tearDown(self) -> None:
        self._d.cleanup()

    def python_error(self, path: str) -> str:
        with self.assertRaises(pf.DumpError) as cm:
            for _ in pf.read_dump(path):
                pass
        return str(cm.exception)

    def test_every_fault(self) -> None:
        cases = BINARY_CASES + [(n, t.encode(), e) for n, t, e in JSON_CASES]
        for name, data, _ in cases:
            with self.subTest(name):
                path = os.path.join(self.dir, name)
                with open(path, "wb") as f:
                    f.write(data)
                self.assertEqual(self.python_error(path), cli_error("info", path))

    def test_ancillary_warning(self) -> None:
        # An unknown ancillary block (version 2) is skipped with the same warning by both.
        path = os.path.join(self.dir, "anc.bin")
        with open(path, "wb") as f:
            f.write(header_bytes(version=2) + struct.pack("<II", 200, 3) + b"xyz"
                    + block(1, [(1.5, 1.5, 1.0, 1.0, 1.0, 1.0)]))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            self.assertEqual([len(r) for _, r in pf.read_dump(path)], [1])
        info = json.loads(run_pbrtfilm("info", "--json", path).stdout)
        self.assertEqual([str(w.message) for w in caught], info["warnings"])
        self.assertEqual(len(caught), 1)

    def test_malformed_json_faults(self) -> None:
        # Lone surrogates, a bad escape: the same file and byte offset (the words are Python's / nlohmann's).
        for name, text, expected in MALFORMED_JSON_CASES:
            with self.subTest(name):
                path = os.path.join(self.dir, name)
                with open(path, "w") as f:
                    f.write(text)
                py, cpp = self.python_error(path), cli_error("info", path)
                self.assertEqual(py, expected.format(f=path))
                self.assertEqual(py.split(": malformed JSON: ")[0], cpp.split(": malformed JSON: ")[0])
                if name.startswith("surrogate"):  # nlohmann's words are those of the Python reader
                    self.assertIn(py.split(": malformed JSON: ")[1].split(": ")[-1], cpp)

    def test_binary_settings_verdicts(self) -> None:
        # Accepted by both (nested deeper than Python's json recurses), refused by both at the same block.
        deep = b'{"renderer": {"name": "mine"}, "zeta": ' + b"[" * 100000 + b"]" * 100000 + b"}"
        for name, payload, ok in [("deep", deep, True), ("inf", b'{"zeta": -1e999}', False),
                                  ("sur", b'{"zeta": "\\udc00"}', False)]:
            with self.subTest(name):
                path = os.path.join(self.dir, name + ".bin")
                with open(path, "wb") as f:
                    f.write(header_bytes(version=2) + struct.pack("<II", 128, len(payload)) + payload
                            + struct.pack("<II6f", 1, 1, 1.5, 1.5, 1, 1, 1, 1))
                if ok:
                    run_pbrtfilm("info", path)
                    self.assertEqual(sum(len(r) for _, r in pf.read_dump(path)), 1)
                else:
                    py, cpp = self.python_error(path), cli_error("info", path)
                    self.assertEqual(py.split(": malformed JSON: ")[0], cpp.split(": malformed JSON: ")[0])

    def test_malformed_json_offset(self) -> None:
        path = os.path.join(self.dir, "m.json")
        with open(path, "wb") as f:
            f.write(b'\xef\xbb\xbf{"format": "pbrt-samples", "version": 1, "resolution": [2, 2], "samples": [{"pFilm": }')
        py, cpp = self.python_error(path), cli_error("info", path)
        self.assertEqual(py.split(": malformed JSON: ")[0], cpp.split(": malformed JSON: ")[0])

    def test_cut_off_pipe(self) -> None:
        data = header_bytes() + block(1, [(1.5, 1.5, 1, 1, 1, 1)] * 5)[:-30]
        fifo = os.path.join(self.dir, "fifo")
        os.mkfifo(fifo)

        def feed() -> None:
            with open(fifo, "wb") as f:
                f.write(data)

        msgs = []
        for reader in (lambda: cli_error("info", fifo), lambda: self.python_error(fifo)):
            t = threading.Thread(target=feed)
            t.start()
            msgs.append(reader())
            t.join()
        self.assertEqual(msgs[0], msgs[1])
        self.assertIn("input ends inside the block, 2 records missing", msgs[0])


@needs_binary
class RoundTrip(unittest.TestCase):
    RES = (13, 7)

    def setUp(self) -> None:
        self._d = tempfile.TemporaryDirectory()
        self.dir = self._d.name
        rng = np.random.default_rng(20240601)
        self.pFilm = samples_off_edges(rng, self.RES, 5)
        rng.shuffle(self.pFilm)
        n = len(self.pFilm)
        self.L = rng.uniform(0.0, 4.0, (n, 3)).astype(np.float32)
        self.weight = rng.uniform(0.25, 2.0, n).astype(np.float32)

    def tearDown(self) -> None:
        self._d.cleanup()

    def file(self, name: str) -> str:
        return os.path.join(self.dir, name)

    def reconstruct(self, dump: str, *extra: str) -> np.ndarray:
        out = self.file("out.pfm")
        run_pbrtfilm("reconstruct", dump, "-o", out, "--filter", "box", "-q", *extra)
        return read_pfm(out)

    def test_settings_dump_is_read_by_the_cli(self) -> None:
        # A Python-written version-2 dump: the CLI reads its record and reconstructs it.
        # The record's filter is the box of radius 0.5, so the image is the same whether
        # or not the CLI takes the record's settings as its defaults.
        settings = {"renderer": {"name": "pbrtfilm python test"},
                    "full_resolution": list(self.RES), "crop_window": [0, 1, 0, 1],
                    "filter": {"name": "box", "xwidth": 0.5, "ywidth": 0.5},
                    "scale": 1, "splat_scale": 1, "max_sample_luminance": None}
        v2, v1 = self.file("v2.bin"), self.file("v1.bin")
        for path, s in ((v2, settings), (v1, None)):
            with pf.DumpWriter(path, self.RES, settings=s) as w:
                w.add_samples(self.pFilm, self.L, self.weight)
        info = json.loads(run_pbrtfilm("info", "--json", v2).stdout)
        self.assertEqual(info["version"], 2)
        if "settings" in info:  # pbrtfilm info reports the record
            self.assertEqual(info["settings"], settings)
        out = self.file("v2.pfm")
        run_pbrtfilm("reconstruct", v2, "-o", out, "-q")
        img = read_pfm(out)
        np.testing.assert_array_equal(img, self.reconstruct(v1))
        np.testing.assert_allclose(img, expected_image(self.pFilm, self.L, self.weight, self.RES, "rgb"),
                                   rtol=RTOL, atol=0)

    def test_settings_are_the_defaults(self) -> None:
        # A record with a Gaussian filter and a scale: reconstruct without options
        # gives what the same options give.
        settings = {"renderer": {"name": "pbrtfilm python test"},
                    "filter": {"name": "gaussian", "xwidth": 1.5, "ywidth": 1.5, "alpha": 3}, "scale": 2}
        v2, v1 = self.file("g2.bin"), self.file("g1.bin")
        for path, s in ((v2, settings), (v1, None)):
            with pf.DumpWriter(path, self.RES, settings=s) as w:
                w.add_samples(self.pFilm, self.L, self.weight)
        info = json.loads(run_pbrtfilm("info", "--json", v2).stdout)
        self.assertEqual(info["settings"]["scale"], 2)
        self.assertEqual(info["filter"]["source"], "dump")
        a, b = self.file("g2.pfm"), self.file("g1.pfm")
        run_pbrtfilm("reconstruct", v2, "-o", a, "-q")
        run_pbrtfilm("reconstruct", v1, "-o", b, "-q", "--filter", "gaussian", "--xradius", "1.5",
                     "--yradius", "1.5", "--alpha", "3", "--scale", "2")
        with open(a, "rb") as fa, open(b, "rb") as fb:
            self.assertEqual(fa.read(), fb.read())

    def test_samples_to_pixel_means(self) -> None:
        for color in ("rgb", "xyz"):
            with self.subTest(color=color):
                dump = self.file(f"{color}.bin")
                with pf.DumpWriter(dump, self.RES, color=color, block_records=100) as w:
                    half = len(self.pFilm) // 2
                    w.add_samples(self.pFilm[:half], self.L[:half], self.weight[:half])
                    w.add_samples(self.pFilm[half:], self.L[half:], self.weight[half:])
                img = self.reconstruct(dump)
                self.assertEqual(img.shape, (self.RES[1], self.RES[0], 3))
                want = expected_image(self.pFilm, self.L, self.weight, self.RES, color)
                np.testing.assert_allclose(img, want, rtol=RTOL, atol=0)
                s, n = box_means(self.pFilm, self.L, self.weight, self.RES)
                if color == "rgb":  # the pixel is the mean itself, rounded once to float
                    np.testing.assert_array_equal(img, (s / n[..., None]).astype(np.float32))
                # The sample weight scales L; the filter weight alone divides (pbrt-v3's film):
                # the weight-normalised mean sum(L w) / sum(w) is another image altogether.
                wn = np.bincount((np.floor(self.pFilm[:, 1]) * self.RES[0] + np.floor(self.pFilm[:, 0])).astype(int),
                                 weights=self.weight.astype(np.float64)).reshape(self.RES[1], self.RES[0])
                other = np.maximum(to_output_rgb(s / wn[..., None], color), 0)
                self.assertGreater(np.max(np.abs(img - other)), 100 * RTOL * np.max(other))
                # and a pixel mapping off by one (pixel centres instead of floor) fails by far
                shifted = expected_image(self.pFilm + 0.5, self.L, self.weight, (self.RES[0] + 1, self.RES[1] + 1),
                                         color)[:-1, :-1]
                self.assertGreater(np.max(np.abs(img - shifted)), 0.01 * np.max(shifted))

    def test_splats(self) -> None:
        rng = np.random.default_rng(5)
        sp = samples_off_edges(rng, self.RES, 2)
        sL = rng.uniform(0, 0.5, (len(sp), 3)).astype(np.float32)
        dump = self.file("splats.bin")
        with pf.DumpWriter(dump, self.RES) as w:
            w.add_splats(sp[:7], sL[:7])
            w.add_samples(self.pFilm, self.L, self.weight)
            w.add_splats(sp[7:], sL[7:])
        got = [(k, r.copy()) for k, r in pf.read_dump(dump)]
        self.assertEqual([k for k, _ in got], ["splats", "samples", "splats"])
        back = np.concatenate([got[0][1], got[2][1]])
        np.testing.assert_array_equal(back["pFilm"], sp)
        np.testing.assert_array_equal(back["L"], sL)
        np.testing.assert_array_equal(back["weight"], 1)
        np.testing.assert_array_equal(got[1][1]["weight"], self.weight)
        ssum, _ = box_means(sp, sL, np.ones(len(sp), np.float32), self.RES)  # splats: sum into floor(pFilm)
        img = self.reconstruct(dump)
        np.testing.assert_allclose(img, expected_image(self.pFilm, self.L, self.weight, self.RES, "rgb", ssum),
                                   rtol=RTOL, atol=0)
        img2 = self.reconstruct(dump, "--splat-scale", "2")
        self.assertGreater(np.min(img2 - img), 0)

    def test_json_dump(self) -> None:
        n = 40
        doc = {"format": "pbrt-samples", "version": 1, "resolution": list(self.RES), "crop_window": [0, 1, 0, 1],
               "color": "rgb",
               "samples": [{"pFilm": self.pFilm[i].tolist(), "L": self.L[i].tolist(), "weight": float(self.weight[i])}
                           for i in range(n)],
               "splats": [{"pFilm": [2.5, 3.5], "L": [1.0, 0.5, 0.25]}]}
        jpath = self.file("d.json")
        with open(jpath, "w") as f:
            json.dump(doc, f)
        got = list(pf.read_dump(jpath))
        self.assertEqual([(k, len(r)) for k, r in got], [("samples", n), ("splats", 1)])
        np.testing.assert_array_equal(got[0][1]["pFilm"], self.pFilm[:n])
        np.testing.assert_array_equal(got[0][1]["L"], self.L[:n])
        bpath = self.file("d.bin")
        with pf.DumpWriter(bpath, self.RES) as w:
            for kind, recs in got:
                (w.add_samples if kind == "samples" else w.add_splats)(recs["pFilm"], recs["L"], recs["weight"])
        self.assertTrue(np.array_equal(self.reconstruct(jpath), self.reconstruct(bpath)))

    def test_crop_window(self) -> None:
        dump = self.file("crop.bin")
        crop = (0.25, 0.75, 0.3, 1.0)
        with pf.DumpWriter(dump, self.RES, crop_window=crop) as w:
            w.add_samples(self.pFilm, self.L, self.weight)
        x0, x1, y0, y1 = pf.read_header(dump).cropped_pixel_bounds
        img = self.reconstruct(dump)
        self.assertEqual(img.shape, (y1 - y0, x1 - x0, 3))
        want = expected_image(self.pFilm, self.L, self.weight, self.RES, "rgb")[y0:y1, x0:x1]
        np.testing.assert_allclose(img, want, rtol=RTOL, atol=0)

    def test_synth_and_split(self) -> None:
        dump, prefix = self.file("synth.bin"), self.file("shard")
        run_pbrtfilm("synth", "zoneplate", "-o", dump, "--resolution", "24", "16", "--spp", "3", "-q")
        h = pf.read_header(dump)
        self.assertEqual((h.resolution, h.shard, h.header_bytes), ((24, 16), None, 48))
        info = json.loads(run_pbrtfilm("info", dump, "--json").stdout)
        counts = {"samples": 0, "splats": 0}
        whole = 0
        for kind, recs in pf.read_dump(dump, max_records=500):
            counts[kind] += len(recs)
            whole += pf.records_hash(1 if kind == "samples" else 2, recs)
        self.assertEqual((counts["samples"], counts["splats"]), (info["samples"], info["splats"]))
        run_pbrtfilm("split", dump, "-n", "3", "-o", prefix, "-q")
        total, hsum = 0, 0
        for i in range(3):
            shard = f"{prefix}-{i}.bin"
            sh = pf.read_header(shard)
            self.assertEqual(sh.header_bytes, 88)
            self.assertEqual((sh.shard.index, sh.shard.count), (i, 3))
            self.assertEqual((sh.shard.source_records, sh.shard.source_hash), (sum(counts.values()), whole % 2**64))
            for kind, recs in pf.read_dump(shard):
                total += len(recs)
                hsum += pf.records_hash(1 if kind == "samples" else 2, recs)
        self.assertEqual((total, hsum % 2**64), (sum(counts.values()), whole % 2**64))


@needs_binary
@unittest.skipUnless(oiio, "OpenImageIO's Python bindings are missing (python3-openimageio)")
class Partials(unittest.TestCase):
    RES = (11, 9)

    def setUp(self) -> None:
        self._d = tempfile.TemporaryDirectory()
        self.dir = self._d.name
        rng = np.random.default_rng(99)
        self.pFilm = samples_off_edges(rng, self.RES, 4)
        self.L = rng.uniform(0, 3, (len(self.pFilm), 3)).astype(np.float32)
        self.weight = rng.uniform(0.5, 1.5, len(self.pFilm)).astype(np.float32)
        self.sp = samples_off_edges(rng, self.RES, 1)
        self.sL = rng.uniform(0, 1, (len(self.sp), 3)).astype(np.float32)
        self.dump = os.path.join(self.dir, "d.bin")
        with pf.DumpWriter(self.dump, self.RES) as w:
            w.add_samples(self.pFilm, self.L, self.weight)
            w.add_splats(self.sp, self.sL)

    def tearDown(self) -> None:
        self._d.cleanup()

    def test_partial_planes_develop_to_the_image(self) -> None:
        part, dev = os.path.join(self.dir, "part.exr"), os.path.join(self.dir, "dev.exr")
        run_pbrtfilm("reconstruct", self.dump, "-o", part, "--partial", "-q")
        run_pbrtfilm("reconstruct", self.dump, "-o", dev, "-q")
        p = pf.read_partial(part)
        self.assertEqual(p.schema, "pbrtfilm-partial/1")
        self.assertEqual((p.data_window, p.full_resolution), ((0, 11, 0, 9), self.RES))
        for name in ("sum.R", "sum.G", "sum.B", "sum.W", "stat.N", "splat.R", "splat.G", "splat.B"):
            self.assertIn(name, p.planes)
            self.assertEqual((p[name].shape, p[name].dtype), ((9, 11), np.float64))
        self.assertEqual((p.metadata["filter"], p.metadata["color"]), ("box", "rgb"))
        self.assertEqual(p.provenance["components"][0]["records"], len(self.pFilm) + len(self.sp))
        # the accumulators themselves: sum of L * weight (hi + lo holds 48 bits) and the count
        s, n = box_means(self.pFilm, self.L, self.weight, self.RES)
        np.testing.assert_array_equal(p["sum.W"], n)
        np.testing.assert_allclose(np.stack([p["sum.R"], p["sum.G"], p["sum.B"]], -1), s, rtol=1e-13)
        # sum / W (to output RGB, plus the splats) is the developed pixel, to float rounding
        mean = np.stack([p["sum.R"], p["sum.G"], p["sum.B"]], -1) / p["sum.W"][..., None]
        splat = np.stack([p["splat.R"], p["splat.G"], p["splat.B"]], -1)
        want = np.maximum(to_output_rgb(mean, "rgb"), 0) + to_output_rgb(splat, "rgb")
        img = read_exr(dev)
        np.testing.assert_allclose(img, want, rtol=RTOL, atol=0)
        with self.assertRaisesRegex(pf.PartialError, "not a partial film"):
            pf.read_partial(dev)

    def test_crop_partial(self) -> None:
        part = os.path.join(self.dir, "crop.exr")
        run_pbrtfilm("reconstruct", self.dump, "-o", part, "--partial", "-q", "--crop", "0.5", "1", "0", "0.5")
        p = pf.read_partial(part)
        x0, x1, y0, y1 = p.data_window
        self.assertEqual(p.data_window, (6, 11, 0, 5))
        self.assertEqual(p.metadata["cropped_pixel_bounds"], "6 11 0 5")
        _, n = box_means(self.pFilm, self.L, self.weight, self.RES)
        np.testing.assert_array_equal(p["sum.W"], n[y0:y1, x0:x1])


if __name__ == "__main__":
    unittest.main()
