"""A file or stdin read with bounded reads, knowing its name, offset and size
(as ByteInput in src/dump/sample_reader.cpp): the encoding is judged from the first
bytes as they arrive, records are read straight into numpy arrays."""
from __future__ import annotations

import io
import os
import stat
import sys
from typing import Optional, Union

PathLike = Union[str, "os.PathLike[str]"]

_CHUNK = 1 << 20
PEEK_MAX = 4096


class ByteInput:
    """Unbuffered file descriptor plus a small look-ahead buffer."""

    def __init__(self, path: PathLike) -> None:
        if isinstance(path, str) and path == "-":
            self.name = "<stdin>"
            self._raw = io.FileIO(os.dup(sys.stdin.fileno()), "rb", closefd=True)
        else:
            self.name = os.fspath(path)
            if os.path.isdir(self.name):
                raise IsADirectoryError(21, "Is a directory, expected a sample dump", self.name)
            self._raw = io.FileIO(self.name, "rb")
        st = os.fstat(self._raw.fileno())
        #: bytes of a regular file; None for a pipe or device (truncation then shows on reading)
        self.size: Optional[int] = st.st_size if stat.S_ISREG(st.st_mode) else None
        self.offset = 0  # bytes consumed
        self._buf = bytearray()
        self.decoding = False  # a gzip or zstd stream, decoded (start_decoding)

    def close(self) -> None:
        self._raw.close()

    def start_decoding(self, codec: str) -> None:
        """From here on the decoded gzip or zstd stream (nothing consumed yet):
        offsets count decoded bytes, the size is unknown (_compress.Decoder)."""
        from ._compress import Decoder
        self._raw = Decoder(self._raw, codec, bytes(self._buf), self.name)
        self._buf = bytearray()
        self.size = None
        self.decoding = True

    def __enter__(self) -> "ByteInput":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _fill(self) -> bool:
        """One read() into the look-ahead buffer (what has arrived); False at end of input."""
        b = self._raw.read(PEEK_MAX)  # look-ahead only: bulk reads go straight into their arrays
        if not b:
            return False
        self._buf += b
        return True

    def peek_byte(self, i: int) -> int:
        """The byte i places ahead without consuming it, or -1 at end of input."""
        if i >= PEEK_MAX:
            return -1
        while len(self._buf) <= i:
            if not self._fill():
                return -1
        return self._buf[i]

    def peek(self, n: int) -> bytes:
        n = min(n, PEEK_MAX)
        while len(self._buf) < n:
            if not self._fill():
                break
        return bytes(self._buf[:n])

    def read(self, n: int) -> bytes:
        """Up to n bytes; short only at end of input."""
        out = bytearray(self._buf[:n])
        del self._buf[:len(out)]
        while len(out) < n:
            b = self._raw.read(n - len(out))
            if not b:
                break
            out += b
        self.offset += len(out)
        return bytes(out)

    def readinto(self, dst: memoryview) -> int:
        """Fills dst (a byte view) as far as the input goes; returns the byte count."""
        n = len(dst)
        k = min(n, len(self._buf))
        dst[:k] = self._buf[:k]
        del self._buf[:k]
        while k < n:
            got = self._raw.readinto(dst[k:])
            if not got:
                break
            k += got
        self.offset += k
        return k

    def read_all(self) -> bytes:
        """The rest of the input (the JSON reader's whole document)."""
        out = bytearray(self._buf)
        self._buf = bytearray()
        while True:
            b = self._raw.read(_CHUNK)
            if not b:
                break
            out += b
        self.offset += len(out)
        return bytes(out)
