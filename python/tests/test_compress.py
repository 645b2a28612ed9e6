"""Compressed dumps in Python: DumpWriter(compress=...) writes kind-3 blocks
the C++ tool reads (the same image as the plain dump), read_dump reads them
and gzip / zstd streams bit for bit, and a cut-off stream is the C++ reader's
error."""
import gzip
import os
import tempfile
import unittest
import warnings

import numpy as np

from _util import needs_binary, run_pbrtfilm, cli_error  # noqa: E402 (sets sys.path)
import pbrtfilm as pf  # noqa: E402
from pbrtfilm import _compress as C  # noqa: E402


def slurp(path) -> bytes:
    with open(path, "rb") as f:
        return f.read()


def records(path, **kw):
    out = {"samples": [], "splats": []}
    for k, r in pf.read_dump(path, **kw):
        out[k].append(r.copy())
    return {k: (np.concatenate(v) if v else np.empty(0, pf.RECORD_DTYPE)) for k, v in out.items()}


@unittest.skipUnless(C.have_zstd(), "no zstandard module (Debian: python3-zstandard)")
class Compressed(unittest.TestCase):
    def setUp(self) -> None:
        self._d = tempfile.TemporaryDirectory()
        self.dir = self._d.name
        rng = np.random.default_rng(3)
        self.p = rng.uniform(0, 32, (3000, 2))
        self.L = rng.uniform(0, 2, (3000, 3))
        self.L[::97] = np.nan  # NaN and -0 survive bit for bit
        self.L[1::89] = -0.0
        self.plain = self.path("plain.bin")
        self.packed = self.path("packed.bin")
        for path, compress in ((self.plain, False), (self.packed, True)):
            with pf.DumpWriter(path, (32, 24), block_records=700, compress=compress) as w:
                w.add_samples(self.p, self.L, 0.5)
                w.add_splats(self.p[:100], self.L[:100])

    def tearDown(self) -> None:
        self._d.cleanup()

    def path(self, name):
        return os.path.join(self.dir, name)

    def test_round_trip_bit_for_bit(self) -> None:
        a, b = records(self.plain), records(self.packed)
        for k in ("samples", "splats"):
            self.assertEqual(a[k].tobytes(), b[k].tobytes())
        self.assertEqual(len(a["samples"]), 3000)
        self.assertLess(os.path.getsize(self.packed), os.path.getsize(self.plain))
        self.assertEqual(pf.read_header(self.packed).version, 2)
        # blocks kept: 5 of samples (700 each at most), 1 of splats
        self.assertEqual([len(r) for _, r in pf.read_dump(self.packed)], [700, 700, 700, 700, 200, 100])
        # max_records cuts a compressed block as it cuts a plain one
        self.assertEqual(max(len(r) for _, r in pf.read_dump(self.packed, max_records=64)), 64)
        with self.assertRaisesRegex(ValueError, "compress 20"):
            pf.DumpWriter(self.path("x.bin"), (4, 4), compress=20)

    def test_streams(self) -> None:
        raw = slurp(self.plain)
        import zstandard
        streams = {
            "d.bin.gz": gzip.compress(raw),
            "d.bin.zst": zstandard.ZstdCompressor(write_checksum=True).compress(raw),
            # two frames, two members
            "d2.bin.zst": b"".join(zstandard.ZstdCompressor().compress(raw[i:i + 5000])
                                   for i in range(0, len(raw), 5000)),
            "d2.bin.gz": gzip.compress(raw[:1000]) + gzip.compress(raw[1000:]),
            "k3.bin.gz": gzip.compress(slurp(self.packed)),
        }
        want = records(self.plain)
        for name, data in streams.items():
            with open(self.path(name), "wb") as f:
                f.write(data)
            got = records(self.path(name))
            for k in ("samples", "splats"):
                self.assertEqual(got[k].tobytes(), want[k].tobytes(), name)
        # cut off: an error, never fewer records
        for name in ("d.bin.gz", "d.bin.zst"):
            data = streams[name]
            for cut in (len(data) // 3, len(data) - 1):
                with open(self.path("cut"), "wb") as f:
                    f.write(data[:cut])
                with self.assertRaisesRegex(pf.DumpError, r"\(compressed \d+\): (gzip|zstd): |cut\:\d+: "):
                    records(self.path("cut"))

    def test_truncated_kind3(self) -> None:
        data = slurp(self.packed)
        with open(self.path("cut.bin"), "wb") as f:
            f.write(data[:len(data) - 10])
        with self.assertRaisesRegex(pf.DumpError, "block 6: compressed block: "):
            records(self.path("cut.bin"))
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            got = records(self.path("cut.bin"), allow_truncated=True)
        self.assertEqual(len(got["samples"]), 3000)
        self.assertEqual(len(got["splats"]), 0)
        self.assertIn("(compressed) is truncated", str(w[0].message))

    @needs_binary
    def test_the_tool_reads_what_python_writes(self) -> None:
        out = {}
        for name in (self.plain, self.packed):
            out[name] = self.path(os.path.basename(name) + ".pfm")
            run_pbrtfilm("reconstruct", name, "-o", out[name], "--filter", "gaussian", "-q")
        self.assertEqual(slurp(out[self.plain]), slurp(out[self.packed]))
        # and Python reads what the tool writes
        run_pbrtfilm("compress", self.plain, "-o", self.path("tool.bin"), "-q")
        self.assertEqual(records(self.path("tool.bin"))["samples"].tobytes(), records(self.plain)["samples"].tobytes())
        # a cut-off stream: the same message from both readers
        data = gzip.compress(slurp(self.plain))
        with open(self.path("c.gz"), "wb") as f:
            f.write(data[:len(data) // 2])
        with self.assertRaises(pf.DumpError) as e:
            records(self.path("c.gz"))
        self.assertEqual(str(e.exception), cli_error("info", self.path("c.gz")))


if __name__ == "__main__":
    unittest.main()
