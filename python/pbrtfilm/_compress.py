"""Compressed dumps (docs/SAMPLE_FORMAT.md "Compressed dumps"), as
src/dump/compress.cpp reads and writes them: gzip and zstd streams decoded as the
bytes arrive, and the compressed record block (kind 3: the records' bytes as
24 planes, one zstd frame). zstd needs the ``zstandard`` module (Debian:
python3-zstandard); gzip needs only the standard library."""
from __future__ import annotations

import struct
import zlib
from typing import Optional

import numpy as np

try:  # Debian's python3-zstandard
    import zstandard as _zstd
except ImportError:  # pragma: no cover - depends on the system
    _zstd = None

from ._format import DumpError

KIND_PACKED = 3
LAYOUT_PLANES = 1
SUB_HEADER = struct.Struct("<IIII")  # layout, kind, count, reserved
MAX_PACKED_RECORDS = 1 << 20
DEFAULT_LEVEL = 3
NEED_ZSTD = "needs the zstandard module (Debian: python3-zstandard)"


def have_zstd() -> bool:
    return _zstd is not None


def _compress_bound(size: int) -> int:
    """ZSTD_compressBound."""
    return size + (size >> 8) + (((128 << 10) - size) >> 11 if size < (128 << 10) else 0)


def max_payload(count: int) -> int:
    return SUB_HEADER.size + _compress_bound(count * 24) + 64


def sub_header_problem(layout: int, kind: int, count: int, reserved: int, payload_bytes: int) -> str:
    """PackedHeaderProblem in src/dump/compress.cpp: '' or what is wrong."""
    if layout != LAYOUT_PLANES:
        return f"layout {layout} unknown to this version (expected 1, byte planes)"
    if kind not in (1, 2):
        return f"record kind {kind}, expected 1 (samples) or 2 (splats)"
    if count == 0 or count > MAX_PACKED_RECORDS:
        return f"record count {count}, expected 1 .. {MAX_PACKED_RECORDS}"
    if reserved != 0:
        return f"reserved field {reserved}, expected 0"
    if payload_bytes > max_payload(count):
        return f"{payload_bytes} payload bytes, more than {count} records can compress to"
    return ""


def pack_records(kind: int, recs: np.ndarray, level: int = DEFAULT_LEVEL) -> bytes:
    """A kind-3 payload: the sub-header, then one zstd frame of the byte planes."""
    if _zstd is None:
        raise RuntimeError("compressed blocks " + NEED_ZSTD)
    n = len(recs)
    planes = np.ascontiguousarray(recs).view(np.uint8).reshape(n, 24).T.tobytes()
    c = _zstd.ZstdCompressor(level=level, write_checksum=True, write_content_size=True)
    return SUB_HEADER.pack(LAYOUT_PLANES, kind, n, 0) + c.compress(planes)


def unpack_records(frame: bytes, count: int) -> tuple:
    """(records as uint8 rows of 24, '') or (None, what is wrong)."""
    want = count * 24
    try:
        size = _zstd.frame_content_size(frame)
    except _zstd.ZstdError:
        return None, "zstd: not a zstd frame"
    if size < 0:
        return None, "zstd: the frame does not state its size"
    if size != want:
        return None, f"zstd: the frame holds {size} bytes, expected {want} ({count} records)"
    try:
        d = _zstd.ZstdDecompressor().decompressobj()
        planes = d.decompress(frame)
        if not d.eof or len(planes) != want:
            return None, "zstd: the frame is cut off or corrupt"
        if d.unused_data:
            return None, f"{len(d.unused_data)} bytes after the zstd frame, inside the block"
    except _zstd.ZstdError as e:
        return None, "zstd: " + _zstd_message(e)
    return np.frombuffer(planes, dtype=np.uint8).reshape(24, count).T, ""


def _zstd_message(e: Exception) -> str:
    m = str(e)
    for p in ("zstd decompress error: ", "zstd decompressor error: ", "decompression error: "):
        if m.startswith(p):
            return m[len(p):]
    return m


class Decoder:
    """Decodes a gzip or zstd stream (members / frames one after the other)
    read from ``raw`` (an io.RawIOBase); ``primed`` is what the reader already
    looked at. Errors name the offset in the decoded stream and the compressed
    one, as StreamDecoder does."""

    def __init__(self, raw, codec: str, primed: bytes, name: str) -> None:
        if codec == "zstd" and _zstd is None:
            raise DumpError(name, "compressed input (zstd): reading it " + NEED_ZSTD + "; or decompress with "
                            "zstdcat and read from -", 0)
        self.raw, self.codec, self.name = raw, codec, name
        self.consumed = 0   # compressed bytes fed to the decoder
        self.produced = 0   # decoded bytes
        self._in = bytes(primed)
        self._out = bytearray()
        self._eof = False
        self._d = self._new()
        self._started = False  # the current member / frame has had input

    def _new(self):
        return zlib.decompressobj(31) if self.codec == "gzip" else _zstd.ZstdDecompressor().decompressobj()

    def _fail(self, what: str) -> DumpError:
        e = DumpError(self.name, f"{self.codec}: {what}", self.produced)
        e.args = (f"{self.name}:{self.produced} (compressed {self.consumed}): {self.codec}: {what}",)
        return e

    def _step(self) -> bool:
        """Decodes some more into _out; False at the end of the stream."""
        while True:
            if not self._in and not self._eof:
                self._in = self.raw.read(1 << 18) or b""
                if not self._in:
                    self._eof = True
            if not self._in:
                if self._started and not self._d.eof:
                    raise self._fail("the input ends inside a compressed frame (truncated compressed stream)")
                return False
            data, self._in = self._in, b""
            if self._d.eof:  # another member or frame follows
                self._d = self._new()
            self._started = True
            try:
                out = self._d.decompress(data)
            except zlib.error as e:
                m = str(e)
                raise self._fail(m.split(": ", 1)[1] if ": " in m else m) from None
            except Exception as e:  # zstandard.ZstdError
                raise self._fail(_zstd_message(e)) from None
            rest = self._d.unused_data if self._d.eof else b""
            self.consumed += len(data) - len(rest)
            self._in = bytes(rest)
            if out:
                self.produced += len(out)
                self._out += out
                return True

    def read(self, n: int) -> bytes:
        """Up to n bytes, what one read of the input gave (short before the end, as a pipe's read)."""
        while not self._out and self._step():
            pass
        b = bytes(self._out[:n])
        del self._out[:n]
        return b

    def readinto(self, dst) -> int:
        while not self._out and self._step():
            pass
        k = min(len(dst), len(self._out))
        dst[:k] = self._out[:k]
        del self._out[:k]
        return k

    def close(self) -> None:
        self.raw.close()

    def fileno(self) -> int:
        return self.raw.fileno()


def packed_block(inp, name: str, block: int, nbytes: int, at: int, allow_truncated: bool) -> Optional[tuple]:
    """Reads a kind-3 block's payload from ``inp`` (a ByteInput): (kind, records
    as a RECORD_DTYPE array) or None when it is cut off under allow_truncated
    (the caller stops). Messages are the C++ reader's."""
    import warnings

    from ._format import RECORD_DTYPE, DumpWarning

    pre = f"block {block}: compressed block: "
    if nbytes < SUB_HEADER.size:
        raise DumpError(name, pre + f"{nbytes} payload bytes, fewer than its 16-byte sub-header", at + 4)

    def cut(count: int):
        lost = f"{count} records" if count else "its records"
        if not allow_truncated:
            raise DumpError(name, pre + f"input ends inside the block, {lost} lost (truncated dump; "
                            "--allow-truncated keeps the blocks before it)", at)
        warnings.warn(f"{name}:{at}: block {block} (compressed) is truncated: {lost} lost", DumpWarning, stacklevel=4)
        return None

    sub = inp.read(SUB_HEADER.size)
    if len(sub) < SUB_HEADER.size:
        return cut(0)
    layout, kind, count, reserved = SUB_HEADER.unpack(sub)
    p = sub_header_problem(layout, kind, count, reserved, nbytes)
    if p:
        raise DumpError(name, pre + p, at + 8)
    frame_bytes = nbytes - SUB_HEADER.size
    if inp.size is not None and frame_bytes > inp.size - inp.offset and not allow_truncated:
        raise DumpError(name, pre + f"{nbytes} payload bytes announced but only "
                        f"{inp.size - inp.offset + SUB_HEADER.size} remain (truncated dump; --allow-truncated "
                        f"drops the block's {count} records)", at)
    frame = inp.read(frame_bytes)
    if len(frame) < frame_bytes:
        return cut(count)
    if _zstd is None:
        raise DumpError(name, pre + "reading it " + NEED_ZSTD, at)
    rows, err = unpack_records(frame, count)
    if err:
        raise DumpError(name, pre + err, at + 8 + SUB_HEADER.size)
    return kind, np.ascontiguousarray(rows).view(RECORD_DTYPE).reshape(count)
