"""read_header / read_dump on hand-made dumps: fields, streaming, and the C++
reader's messages for every fault (the binary itself is compared in test_cli)."""
import os
import struct
import subprocess
import sys
import tempfile
import threading
import tracemalloc
import unittest
import warnings

import numpy as np

from _util import HERE, block, header_bytes  # noqa: E402 (sets sys.path)
import pbrtfilm as pf  # noqa: E402
from _cases import BINARY_CASES, JSON_CASES, MALFORMED_JSON_CASES  # noqa: E402

R1 = (1.5, 1.5, 0.25, 0.5, 1.0, 1.0)
R2 = (2.25, 0.75, 1.0, 2.0, 3.0, 0.5)


class Tmp(unittest.TestCase):
    def setUp(self) -> None:
        self._d = tempfile.TemporaryDirectory()
        self.dir = self._d.name

    def tearDown(self) -> None:
        self._d.cleanup()

    def put(self, name: str, data) -> str:
        path = os.path.join(self.dir, name)
        with open(path, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        return path

    def error(self, path: str, **kw) -> pf.DumpError:
        with self.assertRaises(pf.DumpError) as cm:
            for _ in pf.read_dump(path, **kw):
                pass
        return cm.exception


class Messages(Tmp):
    def test_binary_faults(self) -> None:
        for name, data, expected in BINARY_CASES:
            with self.subTest(name):
                path = self.put(name + ".bin", data)
                e = self.error(path)
                self.assertEqual(str(e), expected.format(f=path))
                self.assertIsInstance(e, ValueError)
                self.assertEqual(e.file, path)
                self.assertIsInstance(e.offset, int)

    def test_json_faults(self) -> None:
        for name, text, expected in JSON_CASES:
            with self.subTest(name):
                path = self.put(name + ".json", text)
                self.assertEqual(str(self.error(path)), expected.format(f=path))

    def test_malformed_json_faults(self) -> None:
        # lone surrogates: refused where Python's json would read them (nlohmann refuses them)
        for name, text, expected in MALFORMED_JSON_CASES:
            with self.subTest(name):
                path = self.put(name + ".json", text)
                self.assertEqual(str(self.error(path)), expected.format(f=path))

    def test_hostile_json_is_a_dump_error(self) -> None:
        # Deep nesting is a DumpError naming the file and the place, never a RecursionError,
        # from read_header as from read_dump; so is an overflowing number.
        for name, text in [("deep", '{"format": ' + "[" * 100000), ("inf", '{"format": "pbrt-samples", "version": 1e999}')]:
            with self.subTest(name):
                path = self.put(name + ".json", text)
                with self.assertRaises(pf.DumpError) as cm:
                    pf.read_header(path)
                self.assertTrue(str(cm.exception).startswith(path + ":"), str(cm.exception))

    def test_header_faults_from_read_header(self) -> None:
        path = self.put("v.bin", header_bytes(version=3))
        with self.assertRaises(pf.DumpError) as cm:
            pf.read_header(path)
        self.assertEqual(str(cm.exception), f"{path}:8: unknown version 3, expected 1 or 2")
        self.assertEqual(cm.exception.offset, 8)

    def test_malformed_json_names_a_byte_offset(self) -> None:
        # Python's parser's words (not nlohmann's), but the file and the byte offset of the fault.
        # (the C++ reader names the same offsets: test_cli)
        path = self.put("m.json", '\ufeff{"format": "pbrt-samples", "version": }')
        e = self.error(path)
        self.assertTrue(str(e).startswith(f"{path}:41: malformed JSON: "), str(e))
        doc = '{"format": "pbrt-samples", "version": 1, "resolution": [2, 2], "samples": [{"pFilm": [1, 1]}'
        path = self.put("u.json", doc)  # cut off: the fault is at the end, byte len(doc)
        self.assertTrue(str(self.error(path)).startswith(f"{path}:{len(doc)}: malformed JSON: "))
        doc = '{"format": "pbrt-samples", "version": 1, "resolution": [2, 2], "color": "\u00e9\u00e9", "samples": ['
        path = self.put("u8.json", doc)  # byte offsets, not character positions
        self.assertEqual(len(doc.encode()), len(doc) + 2)
        self.assertTrue(str(self.error(path)).startswith(f"{path}:{len(doc) + 2}: malformed JSON: "))
        path = self.put("nan.json", '{"format": "pbrt-samples", "version": NaN}')
        self.assertEqual(str(self.error(path)), f"{path}:38: malformed JSON: invalid literal NaN")

    def test_truncated_pipe(self) -> None:
        # From a FIFO the size is unknown: the cut shows on reading, at the offset reached.
        data = header_bytes() + block(1, [R1, R2, R1])[:-5]
        fifo = os.path.join(self.dir, "fifo")
        os.mkfifo(fifo)

        def feed() -> None:
            with open(fifo, "wb") as f:
                f.write(data)

        t = threading.Thread(target=feed)
        t.start()
        e = self.error(fifo)
        t.join()
        self.assertEqual(str(e), f"{fifo}:{len(data)}: block 1: input ends inside the block, 1 records missing "
                                 "(truncated dump; --allow-truncated keeps the complete records)")

    def test_allow_truncated(self) -> None:
        path = self.put("t.bin", header_bytes() + block(1, [R1]) + block(2, [R1, R2, R1])[:-30])
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            got = list(pf.read_dump(path, allow_truncated=True))
        self.assertEqual([(k, len(r)) for k, r in got], [("samples", 1), ("splats", 1)])
        self.assertEqual([str(x.message) for x in w], [f"{path}:80: block 2 is truncated: 2 records lost"])
        self.assertTrue(issubclass(w[0].category, pf.DumpWarning))
        path = self.put("g.bin", header_bytes() + block(1, [R1]) + b"\0\0")
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            self.assertEqual(len(list(pf.read_dump(path, allow_truncated=True))), 1)
        self.assertEqual(str(w[0].message), f"{path}:80: 2 trailing bytes after the last block ignored")


class Binary(Tmp):
    def test_header_fields(self) -> None:
        path = self.put("h.bin", header_bytes((640, 480), (0.25, 0.75, 0.125, 1.0), color=1))
        h = pf.read_header(path)
        self.assertEqual(h.resolution, (640, 480))
        self.assertEqual(h.crop_window, (0.25, 0.75, 0.125, 1.0))
        self.assertEqual((h.color, h.version, h.header_bytes, h.encoding, h.shard), ("xyz", 1, 48, "binary", None))
        self.assertEqual(h.cropped_pixel_bounds, (160, 480, 60, 480))
        self.assertEqual(list(pf.read_dump(path)), [])

    def test_grown_header_is_skipped(self) -> None:
        # header_bytes > 48: the reader skips to it (a later minor revision), with or without
        # an 88-byte area that is not pbrtfilm's shard extension.
        for hb in (60, 88, 100):
            with self.subTest(hb=hb):
                path = self.put("g.bin", header_bytes(hb=hb) + b"\x7f" * (hb - 48) + block(1, [R1]))
                h = pf.read_header(path)
                self.assertEqual((h.header_bytes, h.shard), (hb, None))
                [(kind, recs)] = list(pf.read_dump(path))
                self.assertEqual(tuple(recs["pFilm"][0]) + tuple(recs["L"][0]) + (recs["weight"][0],), R1)

    def test_shard_extension(self) -> None:
        ext = struct.pack("<8sIIQQ8s", b"PFSPLIT1", 2, 5, 0xFEDCBA9876543210, 12345, b"\0" * 8)
        path = self.put("s.bin", header_bytes(hb=88) + ext + block(2, [R2]))
        h = pf.read_header(path)
        self.assertEqual(h.shard, pf.ShardInfo(2, 5, 0xFEDCBA9876543210, 12345))
        self.assertEqual([k for k, _ in pf.read_dump(path)], ["splats"])

    def test_blocks_in_order_with_fields(self) -> None:
        path = self.put("b.bin", header_bytes() + block(1, [R1, R2]) + block(1, []) + block(2, [R2]) + block(1, [R1]))
        got = list(pf.read_dump(path))
        self.assertEqual([(k, len(r)) for k, r in got], [("samples", 2), ("samples", 0), ("splats", 1), ("samples", 1)])
        recs = got[0][1]
        self.assertEqual(recs.dtype, pf.RECORD_DTYPE)
        self.assertEqual(recs.dtype.names, ("pFilm", "L", "weight"))
        np.testing.assert_array_equal(recs["pFilm"], [[1.5, 1.5], [2.25, 0.75]])
        np.testing.assert_array_equal(recs["L"], [[0.25, 0.5, 1.0], [1.0, 2.0, 3.0]])
        np.testing.assert_array_equal(recs["weight"], [1.0, 0.5])
        self.assertEqual(recs["pFilm"].dtype, np.float32)

    def test_large_block_comes_in_bounded_pieces(self) -> None:
        path = self.put("l.bin", header_bytes() + block(1, [R1] * 2500))
        self.assertEqual([len(r) for _, r in pf.read_dump(path, max_records=1000)], [1000, 1000, 500])
        with self.assertRaises(ValueError):
            list(pf.read_dump(path, max_records=0))

    def test_streaming_memory_is_one_piece(self) -> None:
        n = 400_000  # 9.6 MB of records in one block
        recs = np.zeros(n, dtype=pf.RECORD_DTYPE)
        recs["pFilm"] = 1.5
        path = self.put("big.bin", header_bytes() + struct.pack("<II", 1, n) + recs.tobytes())
        del recs
        tracemalloc.start()
        try:
            total = 0
            for _, r in pf.read_dump(path, max_records=4096):
                total += len(r)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        self.assertEqual(total, n)
        self.assertLess(peak, 1_000_000, "read_dump held more than a few pieces of 4096 records")

    def test_stdin(self) -> None:
        data = header_bytes() + block(1, [R1, R2])
        code = ("import pbrtfilm as pf; print(pf.read_header('-').resolution, "
                "[len(r) for _, r in pf.read_dump('-')])")
        # read_header consumes stdin: the second read sees an empty input
        r = subprocess.run([sys.executable, "-c", code], input=data, capture_output=True,
                           env=dict(os.environ, PYTHONPATH=os.path.dirname(HERE)))
        self.assertIn(b"<stdin>:0: empty file", r.stderr)
        code = "import pbrtfilm as pf; print([len(r) for _, r in pf.read_dump('-')])"
        r = subprocess.run([sys.executable, "-c", code], input=data, capture_output=True,
                           env=dict(os.environ, PYTHONPATH=os.path.dirname(HERE)))
        self.assertEqual(r.stdout.strip(), b"[2]", r.stderr)

    def test_records_hash_adds_up(self) -> None:
        recs = np.zeros(10, dtype=pf.RECORD_DTYPE)
        recs["pFilm"] = np.arange(20, dtype=np.float32).reshape(10, 2)
        whole = pf.records_hash(1, recs)
        self.assertEqual((pf.records_hash(1, recs[:3]) + pf.records_hash(1, recs[3:])) % 2**64, whole)
        self.assertEqual(pf.records_hash(1, recs[::-1].copy()), whole)
        self.assertNotEqual(pf.records_hash(2, recs), whole)
        self.assertEqual(pf.records_hash(1, recs[:0]), 0)


class Json(Tmp):
    DOC = ('\ufeff \n{"format": "pbrt-samples", "version": 1, "color": "xyz", "resolution": [8, 4],\n'
           ' "samples": [{"pFilm": [1.25, 2.5], "L": [0.1, 0.2, 0.3], "weight": 2},\n'
           '             {"weight": 0.5, "L": [1, 2, 3], "pFilm": [7.75, 0.5]},\n'
           '             {"pFilm": [3, 3], "L": [1e-3, 0, 4]}],\n'
           ' "splats": [{"pFilm": [2.5, 1.5], "L": [5, 6, 7]}, {"pFilm": [0, 0], "L": [1, 1, 1], "weight": 3}]}\n')

    def test_hand_written_dump(self) -> None:
        path = self.put("d.json", self.DOC)
        h = pf.read_header(path)
        self.assertEqual((h.resolution, h.crop_window, h.color, h.encoding, h.header_bytes),
                         ((8, 4), (0.0, 1.0, 0.0, 1.0), "xyz", "json", None))
        got = list(pf.read_dump(path))
        self.assertEqual([(k, len(r)) for k, r in got], [("samples", 3), ("splats", 2)])
        s, sp = got[0][1], got[1][1]
        self.assertEqual(s.dtype, pf.RECORD_DTYPE)
        np.testing.assert_array_equal(s["pFilm"], [[1.25, 2.5], [7.75, 0.5], [3, 3]])
        np.testing.assert_array_equal(s["L"], np.float32([[0.1, 0.2, 0.3], [1, 2, 3], [1e-3, 0, 4]]))
        np.testing.assert_array_equal(s["weight"], [2, 0.5, 1])
        np.testing.assert_array_equal(sp["weight"], [1, 3])

    def test_json_pieces_are_bounded(self) -> None:
        recs = ", ".join('{"pFilm": [%d.5, 0.5], "L": [1, 1, 1]}' % (i % 4) for i in range(25))
        path = self.put("p.json", '{"format": "pbrt-samples", "version": 1, "resolution": [4, 1], '
                                  '"samples": [%s], "splats": []}' % recs)
        self.assertEqual([len(r) for _, r in pf.read_dump(path, max_records=10)], [10, 10, 5])

    def test_crop_window_is_float32(self) -> None:
        path = self.put("c.json", '{"format": "pbrt-samples", "version": 1, "resolution": [10, 10], '
                                  '"crop_window": [0.1, 0.9, 0, 1]}')
        self.assertEqual(pf.read_header(path).crop_window, (float(np.float32(0.1)), float(np.float32(0.9)), 0.0, 1.0))


if __name__ == "__main__":
    unittest.main()


def _ext(kind: int, payload: bytes) -> bytes:
    return struct.pack("<II", kind, len(payload)) + payload


class Version2(Tmp):
    """The settings record and the extension blocks of format version 2."""

    def test_settings_record(self) -> None:
        rec = b'{"renderer":{"name":"pbrt-v3","version":"13d871f"},"filter":{"name":"gaussian","alpha":2},"zeta":[1]}'
        path = self.put("s.bin", header_bytes(version=2) + _ext(128, rec) + block(1, [R1]) + block(2, [R2]))
        h = pf.read_header(path)
        self.assertEqual(h.version, 2)
        self.assertEqual(h.settings, {"renderer": {"name": "pbrt-v3", "version": "13d871f"},
                                      "filter": {"name": "gaussian", "alpha": 2}, "zeta": [1]})
        self.assertEqual(h.settings_text, rec.decode())
        got = list(pf.read_dump(path))
        self.assertEqual([k for k, _ in got], ["samples", "splats"])
        self.assertEqual(tuple(float(x) for x in got[1][1]["L"][0]), R2[2:5])

    def test_version_2_without_a_record(self) -> None:
        path = self.put("n.bin", header_bytes(version=2) + block(1, [R1]))
        h = pf.read_header(path)
        self.assertEqual((h.version, h.settings), (2, None))
        self.assertEqual(len(list(pf.read_dump(path))), 1)

    def test_unknown_ancillary_blocks_are_skipped_with_a_warning(self) -> None:
        data = (header_bytes(version=2) + _ext(128, b"{}") + block(1, [R1]) + _ext(200, b"xyz")
                + block(2, [R2]) + _ext(200, b"") + _ext(255, b"abcdefgh") + block(1, [R1, R2]))
        path = self.put("a.bin", data)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            got = [(k, len(r)) for k, r in pf.read_dump(path)]
        self.assertEqual(got, [("samples", 1), ("splats", 1), ("samples", 2)])
        # Once per kind, naming the block and its offset (the C++ reader's words).
        self.assertEqual([str(w.message) for w in caught], [
            f"{path}:90: block 3: ancillary extension kind 200 (3 bytes) unknown to this version: "
            "skipped (it holds no records)",
            f"{path}:141: block 6: ancillary extension kind 255 (8 bytes) unknown to this version: "
            "skipped (it holds no records)"])
        self.assertTrue(all(issubclass(w.category, pf.DumpWarning) for w in caught))

    def test_binary_settings_as_nlohmann_reads_them(self) -> None:
        # A record nested deeper than Python's json can recurse is read (nlohmann's parser is
        # iterative: the C++ reader accepts it); an overflowing number or a lone surrogate is refused.
        deep = b'{"renderer": {"name": "mine"}, "zeta": ' + b"[" * 100000 + b"]" * 100000 + b"}"
        path = self.put("deep.bin", header_bytes(version=2) + _ext(128, deep) + block(1, [R1]))
        self.assertEqual(pf.read_header(path).settings["renderer"], {"name": "mine"})
        self.assertEqual(len(list(pf.read_dump(path))), 1)
        path = self.put("top.bin", header_bytes(version=2) + _ext(128, b"[" * 100000 + b"]" * 100000))
        self.assertEqual(str(self.error(path)), f"{path}:48: block 1: settings: expected a JSON object, found an array")
        for name, payload, message in [
                ("inf", b'{"zeta": 1e999}', "malformed JSON: number overflow parsing '1e999'"),
                ("sur", b'{"renderer": {"name": "\\ud800"}}',
                 "malformed JSON: invalid string: surrogate U+D800..U+DBFF must be followed by U+DC00..U+DFFF")]:
            with self.subTest(name):
                path = self.put(name + ".bin", header_bytes(version=2) + _ext(128, payload))
                self.assertEqual(str(self.error(path)), f"{path}:48: block 1: settings: {message}")

    def test_json_settings(self) -> None:
        doc = ('{"format": "pbrt-samples", "version": 2, "resolution": [4, 3], '
               '"settings": {"filter": {"name": "box", "xwidth": 0.5, "xwidth": 1}, "scale": 2}, '
               '"samples": [{"pFilm": [1, 1], "L": [1, 2, 3]}]}')
        path = self.put("s.json", doc)
        h = pf.read_header(path)
        self.assertEqual(h.version, 2)
        self.assertEqual(h.settings, {"filter": {"name": "box", "xwidth": 1}, "scale": 2})  # last duplicate wins
        self.assertEqual(len(list(pf.read_dump(path))), 1)
        path = self.put("v2.json", '{"format": "pbrt-samples", "version": 2, "resolution": [4, 3]}')
        self.assertEqual(pf.read_header(path).settings, None)
