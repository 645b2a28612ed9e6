"""DumpWriter: numpy arrays to a binary sample dump (version 1, or 2 with a
settings record), block by block."""
from __future__ import annotations

import errno
import itertools
import numbers
import os
import stat
import sys
import threading
import warnings
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from . import _compress as C
from . import _format as F
from . import _settings as S
from ._input import PathLike

_counter = itertools.count()

# The targets (resolved paths) of this process's open writers: a second writer
# on one of them is refused at open (_claim), before it makes any file.
_open_targets: set = set()
_open_targets_lock = threading.Lock()


def _claim(target: str, shown: str) -> None:
    with _open_targets_lock:
        if target in _open_targets:
            raise OSError(errno.EBUSY, "another DumpWriter of this process is writing this file "
                                       "(close or abort it first)", shown)
        _open_targets.add(target)


def _release(target: str) -> None:
    with _open_targets_lock:
        _open_targets.discard(target)


def _identity(path: str):
    """What a file is, to tell whether someone replaced or rewrote it: None if absent."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    return (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)


def _check_resolution(resolution) -> Tuple[int, int]:
    try:
        w, h = resolution
    except (TypeError, ValueError):
        raise ValueError(f"resolution {resolution!r}, expected (width, height)") from None
    for v in (w, h):
        if isinstance(v, bool) or not isinstance(v, numbers.Integral):
            raise TypeError(f"resolution {resolution!r}, expected two integers")
    w, h = int(w), int(h)
    if not (1 <= w <= F.MAX_RESOLUTION and 1 <= h <= F.MAX_RESOLUTION):
        raise ValueError(f"resolution {w} x {h}, expected 1 .. {F.MAX_RESOLUTION} per axis")
    return w, h


def _check_crop(crop_window, res: Tuple[int, int]) -> Tuple[float, ...]:
    if crop_window is None:
        return (0.0, 1.0, 0.0, 1.0)
    c = np.asarray(crop_window)
    if c.shape != (4,) or c.dtype.kind not in "fiu":
        raise ValueError(f"crop_window {crop_window!r}, expected 4 numbers (x_min, x_max, y_min, y_max)")
    crop = tuple(float(np.float32(v)) for v in c)
    p = F.header_problem(1, res, crop, 0)
    if p:
        raise ValueError(p[1])
    return crop


def _as_columns(name: str, a, cols: int, n: Optional[int]) -> np.ndarray:
    arr = np.asarray(a)
    if arr.dtype.kind not in "fiu":
        raise TypeError(f"{name}: dtype {arr.dtype}, expected real numbers (cast to float32)")
    want = (n if n is not None else "N",) + ((cols,) if cols else ())
    if arr.ndim != len(want) or (cols and arr.shape[-1] != cols) or (n is not None and arr.shape[0] != n):
        raise ValueError(f"{name}: shape {arr.shape}, expected ({', '.join(map(str, want))})")
    return arr


class DumpWriter:
    """Writes a binary sample dump (docs/SAMPLE_FORMAT.md): version 1, or
    version 2 when ``settings`` is given.

    Use as a context manager::

        with DumpWriter("dump.bin", resolution=(64, 48)) as w:
            w.add_samples(pFilm, L, weight)   # N x 2, N x 3, N (or None: 1)
            w.add_splats(pFilm2, L2)

    ``settings`` (a dict: the film settings of the render, docs/SAMPLE_FORMAT.md
    "The settings record", e.g. ``{"renderer": {"name": "mine"}, "filter":
    {"name": "gaussian", "xwidth": 2, "ywidth": 2, "alpha": 2}}``) is written as
    the first block (kind 128, compact JSON in UTF-8) of a version-2 dump. It is
    checked first as pbrtfilm's reader checks it: a field of the wrong type or
    value raises ValueError naming it, before any file is made.

    ``compress=True`` (or a zstd level 1 .. 19; True is 3) writes every block as
    a compressed record block (kind 3, version 2: byte planes and zstd,
    lossless, 2-4x smaller; needs the zstandard module, Debian's
    python3-zstandard).

    Each ``add_*`` call writes its records at once as blocks of at most
    ``block_records`` records, converting one block at a time to float32 (no
    copy of the whole input). The file is written under a temporary name in the
    target's folder (``.pbrtfilm-PID-N.tmp``, created exclusively) and renamed
    onto the target by a clean ``close()`` / end of the ``with`` block; an
    exception inside the block, ``abort()`` or a failed write removes it, leaving
    any old file untouched. A writer garbage-collected unclosed does the same and
    emits a ResourceWarning (its dump is lost).

    A symbolic link as the path: the link's target is written (the temporary
    file in the target's folder, renamed onto the resolved target); the link
    stays a link. One target, one writer: a second DumpWriter of this process
    on a file another one is writing raises OSError (``errno.EBUSY``) at once,
    and ``close()`` refuses to rename over a target that changed since this
    writer opened it (replaced, rewritten or created by another process): it
    raises FileExistsError, discards this dump and keeps the other file. That
    check and the rename are two steps: a writer that lands between them is
    still overwritten.
    ``"-"`` (standard output), an existing FIFO or character device are written
    in place, as the C++ tool does. Every write is checked: a failure raises
    OSError naming the target (a full disk: ``errno.ENOSPC``).
    """

    def __init__(self, path: PathLike, resolution: Sequence[int], crop_window: Optional[Sequence[float]] = None,
                 color: str = "rgb", *, block_records: int = 1 << 20, fsync: bool = False,
                 settings: Optional[dict] = None, compress: Union[bool, int] = False) -> None:
        self.resolution = _check_resolution(resolution)
        self.crop_window = _check_crop(crop_window, self.resolution)
        payload = None if settings is None else S.encode_settings(settings, self.resolution, self.crop_window)
        # compress: True (zstd level 3) or a level 1..19: compressed record blocks (kind 3, version 2)
        if compress is True:
            compress = C.DEFAULT_LEVEL
        if compress is not False and not (isinstance(compress, numbers.Integral) and 1 <= compress <= 19):
            raise ValueError(f"compress {compress!r}, expected True, False or a zstd level 1 .. 19")
        if compress and not C.have_zstd():
            raise RuntimeError("DumpWriter(compress=...) " + C.NEED_ZSTD)
        self.compress = int(compress)
        self.version = F.VERSION if payload is None and not self.compress else F.VERSION_SETTINGS
        if color not in F.COLOR_CODES:
            raise ValueError(f"color {color!r}, expected 'rgb' or 'xyz'")
        self.color = color
        if not (isinstance(block_records, numbers.Integral) and 1 <= block_records <= 0xFFFFFFFF):
            raise ValueError(f"block_records {block_records!r}, expected 1 .. 2^32-1")
        self.block_records = int(block_records)
        self.fsync = fsync
        self.samples_written = 0
        self.splats_written = 0
        self.blocks_written = 0
        self._closed = True  # until the file is open: a writer that failed to open has nothing to clean
        self._fd = -1
        self._tmp: Optional[str] = None
        self._target: Optional[str] = None  # the resolved path renamed onto, claimed in _open_targets
        self._target_was = None
        self._owns_fd = True
        if isinstance(path, str) and path == "-":
            self.path = "-"
            sys.stdout.flush()
            self._fd = sys.stdout.fileno()
            self._owns_fd = False
        else:
            self.path = os.fspath(path)
            if not self.path:
                raise ValueError("empty output path")
            try:
                st = os.stat(self.path)
            except FileNotFoundError:
                st = None
            if st is not None and stat.S_ISDIR(st.st_mode):
                raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), self.path)
            if st is not None and (stat.S_ISFIFO(st.st_mode) or stat.S_ISCHR(st.st_mode)):
                self._fd = os.open(self.path, os.O_WRONLY | os.O_CLOEXEC)
            else:
                # a symbolic link: write its target (the link stays a link)
                target = os.path.realpath(self.path)
                _claim(target, self.path)
                self._target = target
                try:
                    self._target_was = _identity(target)
                    folder = os.path.dirname(target)
                    while self._fd < 0:
                        tmp = os.path.join(folder, f".pbrtfilm-{os.getpid()}-{next(_counter)}.tmp")
                        try:
                            self._fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666)
                            self._tmp = tmp
                        except FileExistsError:
                            continue
                except OSError as e:  # named by the target, not by the temporary file
                    self._release()
                    where = "" if target == os.path.abspath(self.path) else f" (the link's target {target})"
                    raise OSError(e.errno, f"{e.strerror}: cannot create the dump's temporary file in "
                                           f"{folder}{where}", self.path) from None
                except BaseException:
                    self._release()
                    raise
        self._closed = False
        try:
            self._write(F.pack_header(self.resolution, self.crop_window, F.COLOR_CODES[color],
                                      version=self.version))
            if payload is not None:  # the settings record: the first block
                self._write(F._BLOCK.pack(S.KIND_SETTINGS, len(payload)) + payload)
        except BaseException:
            self.abort()
            raise

    # -------------------------------------------------------------- writing
    def _write(self, data) -> None:
        view = memoryview(data).cast("B")
        while view:
            try:
                k = os.write(self._fd, view)
            except InterruptedError:
                continue
            except OSError as e:
                self.abort()
                raise OSError(e.errno, f"{e.strerror} (writing the dump)", self.path) from None
            if k == 0:
                self.abort()
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), self.path)
            view = view[k:]

    def _add(self, kind: int, what: str, pFilm, L, weight) -> int:
        if self._closed:
            raise ValueError(f"{what} on a closed DumpWriter")
        p = _as_columns("pFilm", pFilm, 2, None)
        n = p.shape[0]
        lv = _as_columns("L", L, 3, n)
        if weight is None:
            w = None
        elif np.ndim(weight) == 0:
            w = float(weight)
        else:
            w = _as_columns("weight", weight, 0, n)
        for start in range(0, n, self.block_records):
            end = min(n, start + self.block_records)
            recs = np.empty(end - start, dtype=F.RECORD_DTYPE)
            recs["pFilm"] = p[start:end]
            recs["L"] = lv[start:end]
            recs["weight"] = 1.0 if w is None else (w if isinstance(w, float) else w[start:end])
            if self.compress:
                for i in range(0, len(recs), C.MAX_PACKED_RECORDS):
                    packed = C.pack_records(kind, recs[i:i + C.MAX_PACKED_RECORDS], self.compress)
                    self._write(F._BLOCK.pack(C.KIND_PACKED, len(packed)) + packed)
            else:
                self._write(F._BLOCK.pack(kind, end - start))
                self._write(recs)
            self.blocks_written += 1
        return n

    def add_samples(self, pFilm, L, weight=None) -> None:
        """Camera samples: pFilm (N x 2, raster position in the full image), L (N x 3),
        weight (N, or a scalar; None = 1). Any real dtype; stored as float32."""
        self.samples_written += self._add(F.KIND_SAMPLES, "add_samples", pFilm, L, weight)

    def add_splats(self, pFilm, L, weight=None) -> None:
        """Splats (added unfiltered to the pixel floor(pFilm)): pFilm (N x 2), L (N x 3);
        the optional weight (default 1) multiplies L as the format says."""
        self.splats_written += self._add(F.KIND_SPLATS, "add_splats", pFilm, L, weight)

    # ------------------------------------------------------------- finishing
    def close(self) -> None:
        """Finishes the dump: fsync (if asked), close, rename onto the target."""
        if self._closed:
            return
        try:
            if self.fsync and self._owns_fd:
                try:
                    os.fsync(self._fd)
                except OSError as e:
                    if self._tmp is not None or e.errno not in (errno.EINVAL, errno.EROFS):
                        raise
            fd, self._fd = self._fd, -1
            if self._owns_fd:
                os.close(fd)
            if self._tmp is not None:
                if _identity(self._target) != self._target_was:
                    raise FileExistsError(errno.EEXIST, "changed since this DumpWriter opened it (another writer "
                                                        "wrote it): not overwritten, this dump is discarded",
                                          self.path)
                os.replace(self._tmp, self._target)
                self._tmp = None
                if self.fsync:
                    dfd = os.open(os.path.dirname(self._target), os.O_RDONLY | os.O_DIRECTORY)
                    try:
                        os.fsync(dfd)
                    finally:
                        os.close(dfd)
            self._closed = True
            self._release()
        except BaseException:
            self.abort()
            raise

    def _release(self) -> None:
        if self._target is not None:
            _release(self._target)
            self._target = None

    def abort(self) -> None:
        """Gives up: closes and removes the temporary file (the target stays as it was)."""
        if self._fd >= 0 and self._owns_fd:
            try:
                os.close(self._fd)
            except OSError:
                pass
        self._fd = -1
        if self._tmp is not None:
            try:
                os.unlink(self._tmp)
            except FileNotFoundError:
                pass
            self._tmp = None
        self._closed = True
        self._release()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> "DumpWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()

    def __del__(self) -> None:
        if not getattr(self, "_closed", True):
            try:
                gone = ("its temporary file is removed, no dump was made" if self._tmp is not None
                        else "what it wrote stays incomplete")
                warnings.warn(f"DumpWriter({self.path!r}) was garbage-collected, not closed: {gone}",
                              ResourceWarning, source=self)
            finally:
                self.abort()
