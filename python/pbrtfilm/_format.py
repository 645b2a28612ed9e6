"""The sample dump format (docs/SAMPLE_FORMAT.md, versions 1 and 2) and the header
checks of pbrtfilm's C++ reader (src/dump/sample_reader.cpp), with its messages."""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

import numpy as np

MAGIC = b"PBRTSMP\0"
VERSION = 1
VERSION_SETTINGS = 2  #: version 2: extension blocks, the settings record
HEADER_BYTES = 48
SHARD_HEADER_BYTES = 88
SHARD_MAGIC = b"PFSPLIT1"
MAX_RESOLUTION = 1 << 20  # per axis, as the C++ reader
KIND_SAMPLES = 1
KIND_SPLATS = 2
KIND_NAMES = {KIND_SAMPLES: "samples", KIND_SPLATS: "splats"}
COLOR_CODES = {"rgb": 0, "xyz": 1}
COLOR_NAMES = {0: "rgb", 1: "xyz"}

#: One record exactly as stored: f32 px, py, L0, L1, L2, weight (24 bytes, little-endian).
RECORD_DTYPE = np.dtype([("pFilm", "<f4", (2,)), ("L", "<f4", (3,)), ("weight", "<f4")])
assert RECORD_DTYPE.itemsize == 24

_HEAD = struct.Struct("<8sIIii4fII")  # the 48-byte version-1 header
_SHARD = struct.Struct("<8sIIQQ8s")   # pbrtfilm's 40-byte shard extension
_BLOCK = struct.Struct("<II")         # kind, count


class DumpError(ValueError):
    """Bad dump data. ``str(e)`` is the C++ reader's message for the same fault,
    ``FILE:OFFSET: message`` (binary) or ``FILE: JSON.PATH: message`` (JSON);
    ``file``, ``offset`` (or None) and ``path`` (JSON path or None) hold its parts."""

    def __init__(self, file: str, message: str, offset: Optional[int] = None,
                 path: Optional[str] = None) -> None:
        if offset is not None:
            text = f"{file}:{offset}: {message}"
        elif path is not None:
            text = f"{file}: {path if path else '(top level)'}: {message}"
        else:
            text = f"{file}: {message}"
        super().__init__(text)
        self.file = file
        self.offset = offset
        self.path = path
        self.message = message


class DumpWarning(UserWarning):
    """A fault accepted with ``allow_truncated=True`` (what the C++ tool prints as a warning)."""


@dataclass(frozen=True)
class ShardInfo:
    """pbrtfilm's shard extension (bytes 48..87 of a dump written by ``pbrtfilm split``)."""
    index: int
    count: int
    source_hash: int     #: records hash of the whole input the shard was cut from
    source_records: int  #: record count of that input


@dataclass(frozen=True)
class DumpHeader:
    """A dump's header. ``header_bytes`` is None for JSON dumps."""
    resolution: Tuple[int, int]
    crop_window: Tuple[float, float, float, float]
    color: str
    version: int = VERSION
    header_bytes: Optional[int] = HEADER_BYTES
    encoding: str = "binary"  #: "binary" or "json"
    shard: Optional[ShardInfo] = None
    #: The settings record (version 2) as a dict, None when the dump has none.
    settings: Optional[Dict[str, Any]] = None
    #: Its JSON text exactly as stored (binary: the block's payload decoded).
    settings_text: Optional[str] = None

    @property
    def cropped_pixel_bounds(self) -> Tuple[int, int, int, int]:
        """(x0, x1, y0, y1), ends exclusive, as pbrt-v3 computes them (float product, ceil)."""
        return _cropped_bounds(self.resolution, self.crop_window)


def _cropped_bounds(res: Tuple[int, int], crop) -> Tuple[int, int, int, int]:
    w, h = np.float32(res[0]), np.float32(res[1])
    c = [np.float32(v) for v in crop]
    return (int(np.ceil(w * c[0])), int(np.ceil(w * c[1])),
            int(np.ceil(h * c[2])), int(np.ceil(h * c[3])))


def format_float(v: float) -> str:
    """A float as C++'s ``ostream << float`` prints it (printf %g, glibc's nan/-nan)."""
    v = float(v)
    if math.isnan(v):
        return "-nan" if math.copysign(1.0, v) < 0 else "nan"
    return "%g" % v


def format_bytes(b: int) -> str:
    """memory_budget.cpp FormatBytes: B, KiB, ... with %.3g above one KiB."""
    units = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"]
    v = float(b)
    u = 0
    while v >= 1024 and u < 6:
        v /= 1024
        u += 1
    return ("%.0f %s" if u == 0 else "%.3g %s") % (v, units[u])


def header_problem(version: int, resolution: Tuple[int, int], crop, color_code: int
                   ) -> Optional[Tuple[str, str]]:
    """The first problem of a header as FindHeaderProblem reports it: (field, message)
    with field one of "version", "resolution", "crop_window", "color"; None if fine."""
    if version not in (1, 2):
        return "version", f"unknown version {version}, expected 1 or 2"
    w, h = int(resolution[0]), int(resolution[1])
    if w <= 0 or h <= 0:
        return "resolution", f"resolution {w} x {h}, expected both > 0"
    if w > MAX_RESOLUTION or h > MAX_RESOLUTION:
        need = float(w) * float(h) * 32.0
        need_b = int(need) if need < 1.8e19 else 2**64 - 1
        return "resolution", (f"resolution {w} x {h} is absurd (the film would need "
                              f"{format_bytes(need_b)}); at most {MAX_RESOLUTION} per axis")
    c = [float(np.float32(v)) for v in crop]
    shown = " ".join(format_float(v) for v in c)
    if not all(0.0 <= v <= 1.0 for v in c):
        return "crop_window", f"crop window [{shown}] is outside [0, 1]"
    if not (c[0] < c[1]) or not (c[2] < c[3]):
        return "crop_window", (f"crop window [{shown}] is inverted or empty, expected "
                               "x_min < x_max and y_min < y_max")
    x0, x1, y0, y1 = _cropped_bounds((w, h), c)
    if x1 <= x0 or y1 <= y0:
        return "crop_window", f"crop window [{shown}] covers no pixel of the {w} x {h} image"
    if color_code not in COLOR_NAMES:
        return "color", f"unknown colour code {color_code}, expected 0 (rgb) or 1 (xyz)"
    return None


#: Where each header field lies in the binary header (the offset a message names).
FIELD_OFFSETS = {"version": 8, "resolution": 16, "crop_window": 24, "color": 40}


def pack_header(resolution: Tuple[int, int], crop, color_code: int,
                shard: Optional[ShardInfo] = None, version: int = VERSION) -> bytes:
    """The binary header: 48 bytes, or 88 with the shard extension."""
    hb = SHARD_HEADER_BYTES if shard else HEADER_BYTES
    b = _HEAD.pack(MAGIC, version, hb, int(resolution[0]), int(resolution[1]),
                   *[float(np.float32(v)) for v in crop], color_code, 0)
    if shard:
        b += _SHARD.pack(SHARD_MAGIC, shard.index, shard.count, shard.source_hash,
                         shard.source_records, b"\0" * 8)
    return b


def _mix64(z: np.ndarray) -> np.ndarray:
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def records_hash(kind: int, records: np.ndarray) -> int:
    """pbrtfilm's order-independent records hash (src/dump/samples.cpp RecordsHash): the
    sum mod 2^64 of a mix of each record's 24 bytes and its kind (1 or 2). Hashes of
    parts add up (mod 2^64) to the hash of the whole."""
    recs = np.ascontiguousarray(records, dtype=RECORD_DTYPE)
    w = recs.view("<u8").reshape(-1, 3)
    with np.errstate(over="ignore"):
        h = _mix64(w[:, 0] + np.uint64((0x9E3779B97F4A7C15 * kind) % 2**64))
        h = _mix64(h ^ w[:, 1])
        h = _mix64(h ^ w[:, 2])
        return int(h.sum(dtype=np.uint64)) if len(h) else 0
