"""Shared helpers of the pbrtfilm Python tests: the binary (from $PBRTFILM), a PFM
reader and pbrtfilm's development rules (colour matrices) in numpy."""
from __future__ import annotations

import os
import subprocess
import sys
import unittest
from typing import List, Optional, Tuple

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
# python/, so the tests run from any cwd; PBRTFILM_TEST_INSTALLED=1 tests the
# module found on PYTHONPATH instead (an install prefix).
if os.environ.get("PBRTFILM_TEST_INSTALLED") != "1":
    sys.path.insert(0, os.path.dirname(HERE))

PBRTFILM: Optional[str] = os.environ.get("PBRTFILM") or None


def needs_binary(cls_or_fn):
    """Skips a test (or class) that runs the C++ tool when $PBRTFILM is not set."""
    return unittest.skipUnless(PBRTFILM, "PBRTFILM is not set: the path of the pbrtfilm binary "
                                         "(the round-trip tests against the C++ tool are skipped)")(cls_or_fn)


def run_pbrtfilm(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    assert PBRTFILM
    r = subprocess.run([PBRTFILM, *args], capture_output=True, text=True, timeout=120)
    if check and r.returncode != 0:
        raise AssertionError(f"pbrtfilm {' '.join(args)} exited {r.returncode}: {r.stderr}")
    return r


def cli_error(*args: str) -> str:
    """The message of a failing pbrtfilm command, without its 'pbrtfilm: error: ' prefix."""
    r = run_pbrtfilm(*args, check=False)
    assert r.returncode == 1, (r.returncode, r.stderr)
    lines = [l for l in r.stderr.splitlines() if l.startswith("pbrtfilm: error: ")]
    assert len(lines) == 1, r.stderr
    return lines[0][len("pbrtfilm: error: "):]


def read_pfm(path: str) -> np.ndarray:
    """A colour PFM as (height, width, 3) float32, top row first."""
    with open(path, "rb") as f:
        assert f.readline().strip() == b"PF"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    assert data.size == w * h * 3
    return data.reshape(h, w, 3)[::-1].astype(np.float32)


# pbrt-v3's XYZ -> RGB coefficients as decimals in double (src/base/color.cpp XYZToRGBExact).
_XYZ_TO_RGB = np.array([[3.240479, -1.537150, -0.498535],
                        [-0.969256, 1.875991, 0.041556],
                        [0.055648, -0.204043, 1.057311]], dtype=np.float64)


def to_output_rgb(v: np.ndarray, color: str) -> np.ndarray:
    """pbrtfilm's colour step (film.cpp ToOutputRGB) on (..., 3) float64: an RGB
    dump's mean is the pixel (no colour round trip); XYZ is converted once."""
    return v if color == "rgb" else v @ _XYZ_TO_RGB.T


def box_means(pFilm: np.ndarray, L: np.ndarray, weight: np.ndarray, res: Tuple[int, int]
              ) -> Tuple[np.ndarray, np.ndarray]:
    """Per pixel (floor(pFilm)), in float64: the sum of L * weight and the sample count
    (the box filter of radius 0.5 gives each sample filter weight 1 in that pixel)."""
    w, h = res
    px = np.floor(pFilm.astype(np.float64)).astype(np.int64)
    idx = px[:, 1] * w + px[:, 0]
    s = np.zeros((h * w, 3))
    for c in range(3):
        s[:, c] = np.bincount(idx, weights=L[:, c].astype(np.float64) * weight.astype(np.float64),
                              minlength=h * w)
    n = np.bincount(idx, minlength=h * w).astype(np.float64)
    return s.reshape(h, w, 3), n.reshape(h, w)


def samples_off_edges(rng: np.random.Generator, res: Tuple[int, int], spp: int) -> np.ndarray:
    """spp positions in every pixel, at least 0.01 away from its edges."""
    w, h = res
    ys, xs = np.mgrid[0:h, 0:w]
    base = np.stack([xs.ravel(), ys.ravel()], axis=1).repeat(spp, axis=0).astype(np.float64)
    return (base + rng.uniform(0.01, 0.99, base.shape)).astype(np.float32)


def header_bytes(resolution=(4, 3), crop=(0.0, 1.0, 0.0, 1.0), color=0, version=1, hb=48,
                 magic=b"PBRTSMP\0") -> bytes:
    import struct
    return struct.pack("<8sIIii4fII", magic, version, hb, resolution[0], resolution[1], *crop, color, 0)


def block(kind: int, records: List[Tuple[float, ...]], count: Optional[int] = None) -> bytes:
    import struct
    b = struct.pack("<II", kind, len(records) if count is None else count)
    for r in records:
        b += struct.pack("<6f", *r)
    return b
