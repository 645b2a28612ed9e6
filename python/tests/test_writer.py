"""DumpWriter: what it writes, what it refuses, bounded blocks and memory, and the
temporary file renamed only on a clean close (full disks included)."""
import errno
import json
import struct
import os
import subprocess
import sys
import tempfile
import tracemalloc
import unittest

import numpy as np

from _util import HERE  # noqa: E402 (sets sys.path)
import pbrtfilm as pf  # noqa: E402


def all_records(path):
    return [(k, r.copy()) for k, r in pf.read_dump(path)]


class Base(unittest.TestCase):
    def setUp(self) -> None:
        self._d = tempfile.TemporaryDirectory()
        self.dir = self._d.name
        self.path = os.path.join(self.dir, "dump.bin")
        rng = np.random.default_rng(7)
        self.p = rng.uniform(0, 16, (50, 2))
        self.L = rng.uniform(0, 2, (50, 3))
        self.w = rng.uniform(0.5, 1.5, 50)

    def tearDown(self) -> None:
        self._d.cleanup()

    def leftovers(self):
        return sorted(n for n in os.listdir(self.dir) if n.endswith(".tmp"))


class Writing(Base):
    def test_header_and_records(self) -> None:
        with pf.DumpWriter(self.path, resolution=(16, 9), crop_window=(0.25, 0.75, 0.0, 0.5), color="xyz") as w:
            w.add_samples(self.p, self.L, self.w)
            w.add_splats(self.p[:3], self.L[:3])
            w.add_samples(self.p[:2], self.L[:2])  # weight None = 1
        self.assertEqual((w.samples_written, w.splats_written, w.blocks_written), (52, 3, 3))
        h = pf.read_header(self.path)
        self.assertEqual((h.resolution, h.crop_window, h.color, h.version, h.header_bytes),
                         ((16, 9), (0.25, 0.75, 0.0, 0.5), "xyz", 1, 48))
        got = all_records(self.path)
        self.assertEqual([(k, len(r)) for k, r in got], [("samples", 50), ("splats", 3), ("samples", 2)])
        np.testing.assert_array_equal(got[0][1]["pFilm"], self.p.astype(np.float32))
        np.testing.assert_array_equal(got[0][1]["L"], self.L.astype(np.float32))
        np.testing.assert_array_equal(got[0][1]["weight"], self.w.astype(np.float32))
        np.testing.assert_array_equal(got[1][1]["weight"], [1, 1, 1])
        np.testing.assert_array_equal(got[2][1]["weight"], [1, 1])
        self.assertEqual(os.path.getsize(self.path), 48 + 3 * 8 + 55 * 24)
        self.assertEqual(self.leftovers(), [])

    def test_inputs_are_cast(self) -> None:
        with pf.DumpWriter(self.path, (4, 4)) as w:
            w.add_samples([[1, 2], [3, 3]], np.array([[1, 2, 3], [4, 5, 6]], dtype=np.int16), 2)
            w.add_splats(np.float16([[0.5, 0.5]]), [[0.25, 0.5, 1.0]], weight=[4.0])
        (_, s), (_, sp) = all_records(self.path)
        self.assertEqual(s.dtype, pf.RECORD_DTYPE)
        np.testing.assert_array_equal(s["L"], [[1, 2, 3], [4, 5, 6]])
        np.testing.assert_array_equal(s["weight"], [2, 2])
        np.testing.assert_array_equal(sp["weight"], [4])

    def test_blocks_are_bounded(self) -> None:
        with pf.DumpWriter(self.path, (16, 16), block_records=20) as w:
            w.add_samples(self.p, self.L, self.w)
            w.add_samples(self.p[:0], self.L[:0])  # nothing: no block
        got = all_records(self.path)
        self.assertEqual([len(r) for _, r in got], [20, 20, 10])
        np.testing.assert_array_equal(np.concatenate([r["L"] for _, r in got]), self.L.astype(np.float32))
        self.assertEqual(os.path.getsize(self.path), 48 + 3 * 8 + 50 * 24)

    def test_no_copy_of_the_whole_input(self) -> None:
        n = 300_000
        p = np.full((n, 2), 3.5)  # float64: 4.8 MB, a float32 copy would be 7.2 MB of records
        L = np.ones((n, 3))
        tracemalloc.start()
        try:
            with pf.DumpWriter(self.path, (8, 8), block_records=4096) as w:
                w.add_samples(p, L)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        self.assertLess(peak, 1_000_000)
        self.assertEqual(os.path.getsize(self.path), 48 + 74 * 8 + n * 24)

    def test_stdout(self) -> None:
        code = ("import pbrtfilm as pf, sys\n"
                "with pf.DumpWriter('-', (3, 2)) as w:\n"
                "    w.add_splats([[0.5, 0.5]], [[1, 2, 3]])\n")
        r = subprocess.run([sys.executable, "-c", code], capture_output=True,
                           env=dict(os.environ, PYTHONPATH=os.path.dirname(HERE)))
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(self.path, "wb") as f:
            f.write(r.stdout)
        self.assertEqual([(k, len(x)) for k, x in pf.read_dump(self.path)], [("splats", 1)])


class Refusals(Base):
    def refused(self, exc, **kw) -> str:
        args = dict(path=self.path, resolution=(4, 4))
        args.update(kw)
        with self.assertRaises(exc) as cm:
            pf.DumpWriter(**args)
        self.assertFalse(os.path.exists(self.path))
        self.assertEqual(self.leftovers(), [])
        return str(cm.exception)

    def test_header_values(self) -> None:
        self.assertIn("expected 1 .. 1048576", self.refused(ValueError, resolution=(0, 4)))
        self.assertIn("expected 1 .. 1048576", self.refused(ValueError, resolution=(4, (1 << 20) + 1)))
        self.refused(ValueError, resolution=(4,))
        self.refused(TypeError, resolution=(4.0, 4))
        self.refused(TypeError, resolution=(True, 4))
        self.assertEqual(self.refused(ValueError, crop_window=(0, 1.5, 0, 1)), "crop window [0 1.5 0 1] is outside [0, 1]")
        self.assertIn("inverted", self.refused(ValueError, crop_window=(0.5, 0.5, 0, 1)))
        self.assertIn("covers no pixel of the 4 x 4 image", self.refused(ValueError, crop_window=(0.1, 0.2, 0, 1)))
        self.assertIn("outside", self.refused(ValueError, crop_window=(float("nan"), 1, 0, 1)))
        self.refused(ValueError, crop_window=(0, 1, 0))
        self.assertIn("'rgb' or 'xyz'", self.refused(ValueError, color="srgb"))
        self.refused(ValueError, block_records=0)
        pf.DumpWriter(self.path, (1 << 20, 1)).abort()  # the largest resolution is fine

    def test_record_arrays(self) -> None:
        with pf.DumpWriter(self.path, (4, 4)) as w:
            for args, exc in [((self.p[:, :1], self.L), ValueError), ((self.p, self.L[:, :2]), ValueError),
                              ((self.p, self.L[:10]), ValueError), ((self.p, self.L, self.w[:3]), ValueError),
                              ((self.p, self.L, self.w[:, None]), ValueError), ((self.p[0], self.L[0]), ValueError),
                              ((self.p.astype(complex), self.L), TypeError), ((self.p, self.L.astype(str)), TypeError),
                              ((self.p, self.L, self.w.astype(object)), TypeError)]:
                with self.subTest(shapes=[np.shape(a) for a in args]):
                    with self.assertRaises(exc):
                        w.add_samples(*args)
            with self.assertRaisesRegex(ValueError, r"L: shape \(50, 2\), expected \(50, 3\)"):
                w.add_splats(self.p, self.L[:, :2])
        self.assertEqual(all_records(self.path), [])  # the refusals wrote nothing
        with self.assertRaisesRegex(ValueError, "closed"):
            w.add_samples(self.p, self.L)

    def test_output_path(self) -> None:
        with self.assertRaises(IsADirectoryError):
            pf.DumpWriter(self.dir, (4, 4))
        with self.assertRaises(FileNotFoundError):
            pf.DumpWriter(os.path.join(self.dir, "no", "such.bin"), (4, 4))


class Atomic(Base):
    OLD = b"the old file\n"

    def old_file(self) -> None:
        with open(self.path, "wb") as f:
            f.write(self.OLD)

    def test_temporary_file_beside_the_target(self) -> None:
        self.old_file()
        w = pf.DumpWriter(self.path, (4, 4))
        w.add_samples(self.p, self.L)
        [tmp] = self.leftovers()
        self.assertTrue(tmp.startswith(f".pbrtfilm-{os.getpid()}-"))
        with open(self.path, "rb") as f:
            self.assertEqual(f.read(), self.OLD)  # not replaced before close
        w.close()
        self.assertEqual(self.leftovers(), [])
        self.assertEqual(sum(len(r) for _, r in pf.read_dump(self.path)), 50)
        w.close()  # twice is fine

    def test_exception_in_with_keeps_the_old_file(self) -> None:
        self.old_file()
        with self.assertRaisesRegex(RuntimeError, "renderer died"):
            with pf.DumpWriter(self.path, (4, 4)) as w:
                w.add_samples(self.p, self.L)
                raise RuntimeError("renderer died")
        with open(self.path, "rb") as f:
            self.assertEqual(f.read(), self.OLD)
        self.assertEqual(self.leftovers(), [])
        self.assertTrue(w.closed)

    def test_exception_leaves_no_file(self) -> None:
        with self.assertRaises(KeyboardInterrupt):
            with pf.DumpWriter(self.path, (4, 4)) as w:
                w.add_samples(self.p, self.L)
                raise KeyboardInterrupt
        self.assertFalse(os.path.exists(self.path))
        self.assertEqual(self.leftovers(), [])

    def test_abort(self) -> None:
        w = pf.DumpWriter(self.path, (4, 4))
        w.add_samples(self.p, self.L)
        w.abort()
        self.assertFalse(os.path.exists(self.path))
        self.assertEqual(self.leftovers(), [])

    def test_fsync(self) -> None:
        with pf.DumpWriter(self.path, (4, 4), fsync=True) as w:
            w.add_samples(self.p, self.L)
        self.assertEqual(sum(len(r) for _, r in pf.read_dump(self.path)), 50)

    @unittest.skipUnless(os.path.exists("/dev/full"), "no /dev/full")
    def test_dev_full(self) -> None:
        # A character device is written in place (as the C++ tool does): every write is checked.
        with self.assertRaises(OSError) as cm:
            with pf.DumpWriter("/dev/full", (4, 4)) as w:
                w.add_samples(self.p, self.L)
        self.assertEqual(cm.exception.errno, errno.ENOSPC)
        self.assertEqual(cm.exception.filename, "/dev/full")

    def test_full_disk(self) -> None:
        """A 64 KiB tmpfs (root only, where mounting is allowed): ENOSPC raises, the old
        file stays, the temporary file is gone."""
        mnt = os.path.join(self.dir, "full")
        os.mkdir(mnt)
        if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", mnt],
                                               capture_output=True).returncode != 0:
            self.skipTest("cannot mount a tmpfs here (not root, or not allowed)")
        try:
            target = os.path.join(mnt, "dump.bin")
            with open(target, "wb") as f:
                f.write(self.OLD)
            big = np.ones((10_000, 2))  # 240 KB of records
            with self.assertRaises(OSError) as cm:
                with pf.DumpWriter(target, (4, 4), block_records=1000) as w:
                    w.add_samples(big, np.ones((10_000, 3)))
            self.assertEqual(cm.exception.errno, errno.ENOSPC)
            self.assertEqual(cm.exception.filename, target)
            with open(target, "rb") as f:
                self.assertEqual(f.read(), self.OLD)
            self.assertEqual(os.listdir(mnt), ["dump.bin"])
        finally:
            subprocess.run(["umount", mnt], check=True)


if __name__ == "__main__":
    unittest.main()


SETTINGS = {"renderer": {"name": "pbrtfilm python test", "version": "1"},
            "full_resolution": [16, 9], "crop_window": [0, 1, 0, 1],
            "filter": {"name": "mitchell", "xwidth": 2, "ywidth": 2, "B": 0.2, "C": 0.4},
            "splat_scale": 0.0625, "splat_scale_from": "1 / 16 samples per pixel (bdpt, sampler \"halton\")",
            "scale": 1, "max_sample_luminance": None, "samples_per_pixel": 16,
            "sampler": "halton", "integrator": "bdpt", "scene_file": "scene \u00e9.pbrt", "denoiser": {"x": 1}}


class Settings(Base):
    """settings=dict: version 2 with the record as the first block; version 1 without."""

    def test_round_trip(self) -> None:
        with pf.DumpWriter(self.path, (16, 9), settings=SETTINGS) as w:
            w.add_samples(self.p, self.L, self.w)
            w.add_splats(self.p[:3], self.L[:3])
        h = pf.read_header(self.path)
        self.assertEqual(h.version, 2)
        self.assertEqual(h.settings, SETTINGS)  # unknown fields ("denoiser") kept
        text = json.dumps(SETTINGS, separators=(",", ":"), ensure_ascii=False)
        self.assertEqual(h.settings_text, text)
        payload = text.encode("utf-8")
        with open(self.path, "rb") as f:
            data = f.read()
        # The record is the first block: kind 128, its byte count, compact UTF-8 JSON.
        self.assertEqual(data[48:56], struct.pack("<II", 128, len(payload)))
        self.assertEqual(data[56:56 + len(payload)], payload)
        self.assertEqual(len(data), 48 + 8 + len(payload) + 2 * 8 + 53 * 24)
        got = all_records(self.path)
        self.assertEqual([(k, len(r)) for k, r in got], [("samples", 50), ("splats", 3)])
        np.testing.assert_array_equal(got[0][1]["L"], self.L.astype(np.float32))

    def test_no_settings_is_version_1(self) -> None:
        with pf.DumpWriter(self.path, (16, 9)) as w:
            w.add_samples(self.p, self.L)
        h = pf.read_header(self.path)
        self.assertEqual((h.version, h.settings, h.settings_text), (1, None, None))
        self.assertEqual(os.path.getsize(self.path), 48 + 8 + 50 * 24)

    def test_empty_record_and_no_records(self) -> None:
        with pf.DumpWriter(self.path, (16, 9), settings={}):
            pass
        h = pf.read_header(self.path)
        self.assertEqual((h.version, h.settings), (2, {}))
        self.assertEqual(all_records(self.path), [])

    def test_hostile_settings_are_refused_before_any_file(self) -> None:
        cases = [
            ([1, 2], "settings: expected a JSON object, found an array"),
            ("gaussian", "settings: expected a JSON object, found a string"),
            ({"filter": {"name": "mitchell", "B": "0.2"}}, "settings: filter.B: expected a number, found a string"),
            ({"filter": {"name": "gaussian", "alpha": 0}}, "settings: filter: gaussian alpha must be a finite number > 0"),
            ({"samples_per_pixel": 2.5}, "settings: samples_per_pixel: expected an integer, found a fraction"),
            ({"samples_per_pixel": True}, "settings: samples_per_pixel: expected an integer, found a boolean"),
            ({"renderer": ["pbrt-v3"]}, 'settings: renderer: expected an object {"name", "version"}, found an array'),
            ({"scale": float("nan")}, "settings: cannot be written as JSON: Out of range float values are not "
                                      "JSON compliant"),
            ({"scale": {1, 2}}, "settings: cannot be written as JSON: Object of type set is not JSON serializable"),
            ({"full_resolution": [16, 10]}, "settings: full_resolution 16 x 10 differs from the header's 16 x 9"),
            ({"crop_window": (0, 0.5, 0, 1)}, "settings: crop_window 0 0.5 0 1 differs from the header's 0 1 0 1"),
            ({"sampler": "x" * 5000}, "settings: sampler: string longer than 4096 bytes"),
            ({"x": "y" * (1 << 20)}, "settings: 1048584 bytes, more than the 1048576 a settings record may have"),
        ]
        for settings, message in cases:
            with self.subTest(message):
                with self.assertRaises(ValueError) as cm:
                    pf.DumpWriter(self.path, (16, 9), settings=settings)
                self.assertEqual(str(cm.exception), message)
                self.assertEqual(os.listdir(self.dir), [])


class Misuse(Base):
    """A writer dropped unclosed, two writers on one target, a missing folder, a symbolic link."""

    def test_dropped_unclosed_warns_and_leaves_nothing(self) -> None:
        import gc
        import warnings
        w = pf.DumpWriter(self.path, (4, 4))
        w.add_samples(self.p, self.L)
        self.assertEqual(len(self.leftovers()), 1)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            del w
            gc.collect()
        msgs = [str(c.message) for c in caught if issubclass(c.category, ResourceWarning)]
        self.assertEqual(len(msgs), 1, [str(c.message) for c in caught])
        self.assertIn(self.path, msgs[0])
        self.assertIn("not closed", msgs[0])
        self.assertFalse(os.path.exists(self.path))   # no final file
        self.assertEqual(self.leftovers(), [])        # no temporary file

    def test_a_writer_that_failed_to_open_does_not_warn(self) -> None:
        import gc
        import warnings
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with self.assertRaises(OSError):
                pf.DumpWriter(os.path.join(self.dir, "no", "such.bin"), (4, 4))
            gc.collect()
        self.assertEqual([c for c in caught if issubclass(c.category, ResourceWarning)], [])

    def test_second_writer_on_an_open_target_is_refused(self) -> None:
        first = pf.DumpWriter(self.path, (4, 4))
        first.add_samples(self.p, self.L)
        for name in (self.path, os.path.join(self.dir, ".", "dump.bin")):  # the same file, however named
            with self.subTest(name):
                with self.assertRaises(OSError) as cm:
                    pf.DumpWriter(name, (8, 8))
                self.assertEqual(cm.exception.errno, errno.EBUSY)
                self.assertEqual(cm.exception.filename, name)
        self.assertEqual(len(self.leftovers()), 1)    # the refused one made no file
        first.close()
        self.assertEqual(pf.read_header(self.path).resolution, (4, 4))
        with pf.DumpWriter(self.path, (8, 8)) as again:  # free once the first is closed
            again.add_samples(self.p, self.L)
        self.assertEqual(pf.read_header(self.path).resolution, (8, 8))

    def test_target_changed_since_open_is_not_overwritten(self) -> None:
        for before in (None, b"the old file\n"):
            with self.subTest(old_file=before is not None):
                if before is not None:
                    with open(self.path, "wb") as f:
                        f.write(before)
                elif os.path.exists(self.path):
                    os.unlink(self.path)
                w = pf.DumpWriter(self.path, (4, 4))
                w.add_samples(self.p, self.L)
                # another process (the C++ tool, another interpreter) writes the target meanwhile
                subprocess.run([sys.executable, "-c", "import sys; open(sys.argv[1], 'wb').write(b'theirs')",
                                self.path], check=True)
                with self.assertRaises(FileExistsError) as cm:
                    w.close()
                self.assertEqual(cm.exception.filename, self.path)
                self.assertIn("changed since", str(cm.exception))
                self.assertTrue(w.closed)
                with open(self.path, "rb") as f:
                    self.assertEqual(f.read(), b"theirs")  # the other writer's file is kept
                self.assertEqual(self.leftovers(), [])

    def test_missing_folder_names_the_target(self) -> None:
        target = os.path.join(self.dir, "no", "such.bin")
        with self.assertRaises(FileNotFoundError) as cm:
            pf.DumpWriter(target, (4, 4))
        self.assertEqual(cm.exception.filename, target)
        self.assertNotIn(".tmp", str(cm.exception))

    def test_symbolic_link_target_is_written_through_the_link(self) -> None:
        real_dir = os.path.join(self.dir, "real")
        os.mkdir(real_dir)
        real = os.path.join(real_dir, "dump.bin")
        with open(real, "wb") as f:
            f.write(b"old")
        link = os.path.join(self.dir, "link.bin")
        os.symlink(os.path.join("real", "dump.bin"), link)
        w = pf.DumpWriter(link, (4, 4))
        w.add_samples(self.p, self.L)
        tmps = [n for n in os.listdir(real_dir) if n.endswith(".tmp")]
        self.assertEqual(len(tmps), 1)                # the temporary file is in the target's folder
        self.assertEqual(self.leftovers(), [])
        w.close()
        self.assertTrue(os.path.islink(link))         # the link stays a link ...
        self.assertEqual(os.readlink(link), os.path.join("real", "dump.bin"))
        self.assertEqual(sum(len(r) for _, r in pf.read_dump(real)), 50)  # ... onto the new dump
        self.assertEqual([n for n in os.listdir(real_dir) if n.endswith(".tmp")], [])
        # a dangling link: its target is created
        os.unlink(real)
        with pf.DumpWriter(link, (4, 4)) as w:
            w.add_samples(self.p, self.L)
        self.assertTrue(os.path.islink(link))
        self.assertEqual(pf.read_header(real).resolution, (4, 4))
