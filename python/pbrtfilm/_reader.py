"""Streaming dump readers: binary versions 1 and 2 (one bounded read per block
piece; version 2's settings record and extension blocks) and JSON, with the
C++ reader's checks and messages (src/dump/sample_reader.cpp)."""
from __future__ import annotations

import json
import warnings
from typing import Iterator, Tuple

import numpy as np

from . import _compress as C
from . import _format as F
from . import _json as J
from . import _settings as S
from ._format import DumpError, DumpHeader, DumpWarning, ShardInfo
from ._input import PEEK_MAX, ByteInput, PathLike

DEFAULT_MAX_RECORDS = 1 << 20

_COMPRESSIONS = (
    ("gzip", b"\x1f\x8b", ""),  # decoded
    ("zstd", b"\x28\xb5\x2f\xfd", ""),
    ("xz", b"\xfd7zXZ\0", "xzcat"),
    ("bzip2", b"BZh", "bzcat"),  # and a block size digit
)
_BLANKS = b" \t\n\r"


def _starts_with(inp: ByteInput, magic: bytes) -> bool:
    return all(inp.peek_byte(i) == magic[i] for i in range(len(magic)))


def _detect(inp: ByteInput) -> str:
    """'binary' or 'json', judged from the first bytes as OpenDump does; gzip and
    zstd streams are decoded (inp.start_decoding), xz and bzip2 refused."""
    for name, magic, tools in _COMPRESSIONS:
        if not _starts_with(inp, magic):
            continue
        if name == "bzip2" and not (ord("1") <= inp.peek_byte(3) <= ord("9")):
            continue
        if inp.decoding:
            raise DumpError(inp.name, f"compressed twice ({name} inside the outer stream): decompress the outer "
                            "one first", 0)
        if name not in ("gzip", "zstd"):
            raise DumpError(inp.name, f"compressed input ({name}): decompress with {tools} and read from -", 0)
        inp.start_decoding(name)
        return _detect(inp)
    i = 3 if _starts_with(inp, b"\xef\xbb\xbf") else 0
    while True:
        if i >= PEEK_MAX:
            return "json"
        c = inp.peek_byte(i)
        if c >= 0 and c in _BLANKS:
            i += 1
            continue
        return "json" if c in (ord("{"), ord("[")) else "binary"


class _BinaryReader:
    def __init__(self, inp: ByteInput, max_records: int, allow_truncated: bool) -> None:
        self.inp = inp
        self.max_records = max_records
        self.allow_truncated = allow_truncated
        self.block = 0
        self._skipped_kinds = set()
        self.header = self._read_header()

    def _fail(self, offset: int, message: str) -> DumpError:
        return DumpError(self.inp.name, message, offset)

    def _read_header(self) -> DumpHeader:
        inp, f = self.inp, self.inp.name
        for i in range(8):
            c = inp.peek_byte(i)
            if c < 0 and i == 0:
                raise self._fail(0, "empty file, expected a sample dump header")
            if c != F.MAGIC[i]:
                raise self._fail(0, 'wrong magic, expected "PBRTSMP\\0" (not a pbrt sample dump)')
        h = inp.read(48)
        if len(h) < 48:
            raise self._fail(len(h), f"header cut off after {len(h)} bytes, expected 48")
        _, version, header_bytes, w, hgt, c0, c1, c2, c3, color, _ = F._HEAD.unpack(h)
        if version not in (1, 2):
            raise self._fail(8, f"unknown version {version}, expected 1 or 2")
        if header_bytes < 48:
            raise self._fail(12, f"header_bytes {header_bytes} is smaller than the 48-byte version-1 header")
        if inp.size is not None and header_bytes > inp.size:
            raise self._fail(12, f"header_bytes {header_bytes} runs past the end of the file ({inp.size} bytes)")
        crop = (c0, c1, c2, c3)
        p = F.header_problem(version, (w, hgt), crop, color)
        if p:
            raise self._fail(F.FIELD_OFFSETS[p[0]], p[1])
        shard = None
        skip_from = 48
        if header_bytes >= 88:
            x = inp.read(40)
            if len(x) < 40:
                raise self._fail(inp.offset, f"header_bytes {header_bytes} runs past the end of the input")
            skip_from = 88
            magic, index, count, src_hash, src_records, _ = F._SHARD.unpack(x)
            if magic == F.SHARD_MAGIC:
                if count == 0 or index >= count:
                    raise self._fail(56, f"shard extension: shard {index} of {count} is not a shard")
                shard = ShardInfo(index, count, src_hash, src_records)
        skip = header_bytes - skip_from
        while skip > 0:
            k = min(skip, 1 << 16)
            if len(inp.read(k)) < k:
                raise self._fail(inp.offset, f"header_bytes {header_bytes} runs past the end of the input")
            skip -= k
        settings = text = None
        first = inp.peek(8) if version >= 2 else b""
        if len(first) == 8 and F._BLOCK.unpack(first)[0] == S.KIND_SETTINGS:
            # Version 2: a settings record is the first block, read with the header.
            at = inp.offset
            _, nbytes = F._BLOCK.unpack(inp.read(8))
            self.block += 1
            where = f"{f}:{at}: block {self.block}: settings"
            if nbytes > S.MAX_SETTINGS_BYTES:
                raise self._settings_error(f"{where}: {nbytes} bytes, more than the {S.MAX_SETTINGS_BYTES} "
                                           "a settings record may have", at)
            payload = inp.read(nbytes)
            if len(payload) < nbytes:
                raise self._settings_error(f"{where}: input ends inside the record ({nbytes} bytes announced)", at)
            try:
                settings = S.parse_settings(payload, where)
                S.check_against_header(settings, (w, hgt), crop, where)
            except S.SettingsError as e:
                raise self._settings_error(str(e), at) from None
            text = payload.decode("utf-8")
        return DumpHeader(resolution=(w, hgt), crop_window=crop, color=F.COLOR_NAMES[color],
                          version=version, header_bytes=header_bytes, encoding="binary", shard=shard,
                          settings=settings, settings_text=text)

    def _settings_error(self, text: str, at: int) -> DumpError:
        """A fault of the settings block: the whole text is the C++ message (it names the block)."""
        e = DumpError(self.inp.name, text[len(self.inp.name) + len(str(at)) + 3:], at)
        assert str(e) == text
        return e

    def _skip_extension(self, kind: int, nbytes: int, at: int) -> None:
        """Version 2's extension blocks (kind 3..255): an unknown ancillary one
        (129..255) is skipped with a warning; a critical one (3..127) is an error."""
        inp, f, block = self.inp, self.inp.name, f"block {self.block}: "
        if kind == S.KIND_SETTINGS:
            raise self._fail(at, block + "a settings record after the first block (it must come first, "
                                         "before every record)")
        if kind < S.KIND_SETTINGS:
            raise self._fail(at, block + f"critical extension kind {kind} ({nbytes} bytes), which this version "
                                         "of pbrtfilm cannot read (a newer writer?): its records cannot be skipped")
        if inp.size is not None and nbytes > inp.size - inp.offset:
            raise self._fail(at, block + f"extension kind {kind} announces {nbytes} bytes but only "
                                         f"{inp.size - inp.offset} remain")
        left = nbytes
        while left > 0:
            k = min(left, 1 << 16)
            if len(inp.read(k)) < k:
                raise self._fail(inp.offset, block + f"input ends inside extension kind {kind}")
            left -= k
        if kind not in self._skipped_kinds:
            self._skipped_kinds.add(kind)
            warnings.warn(f"{f}:{at}: {block}ancillary extension kind {kind} ({nbytes} bytes) unknown to this "
                          "version: skipped (it holds no records)", DumpWarning, stacklevel=4)

    def blocks(self) -> Iterator[Tuple[str, np.ndarray]]:
        inp, f = self.inp, self.inp.name
        v2 = self.header.version >= 2
        while True:
            at = inp.offset
            b = inp.read(8)
            if not b:
                return
            if len(b) < 8:
                if self.allow_truncated:
                    warnings.warn(f"{f}:{at}: {len(b)} trailing bytes after the last block ignored",
                                  DumpWarning, stacklevel=3)
                    return
                raise self._fail(at, f"trailing garbage: {len(b)} bytes after the last block, "
                                     "too short for a block header")
            self.block += 1
            block = self.block
            kind, count = F._BLOCK.unpack(b)
            if v2 and kind == C.KIND_PACKED:  # a compressed record block
                got = C.packed_block(inp, f, block, count, at, self.allow_truncated)
                if got is None:
                    return
                for i in range(0, len(got[1]), self.max_records):
                    yield F.KIND_NAMES[got[0]], got[1][i:i + self.max_records]
                continue
            if v2 and 3 <= kind <= 255:
                self._skip_extension(kind, count, at)
                continue
            if kind not in F.KIND_NAMES:
                raise self._fail(at, f"block {block}: unknown kind {kind}, expected 1 (samples) or 2 (splats)"
                                     + (" or an extension (3 .. 255)" if v2 else ""))
            if inp.size is not None:
                need, have = count * 24, inp.size - inp.offset
                if need > have and not self.allow_truncated:
                    raise self._fail(at, f"block {block}: count {count} needs {need} bytes but only {have} "
                                         "remain (truncated dump; --allow-truncated keeps the complete records)")
            name = F.KIND_NAMES[kind]
            left = count
            first = True
            while left > 0 or first:
                first = False
                n = min(left, self.max_records)
                recs = np.empty(n, dtype=F.RECORD_DTYPE)
                got = inp.readinto(memoryview(recs.view(np.uint8)))
                if got < n * 24:
                    whole = got // 24
                    lost = left - whole
                    if not self.allow_truncated:
                        raise self._fail(inp.offset, f"block {block}: input ends inside the block, {lost} "
                                                     "records missing (truncated dump; --allow-truncated "
                                                     "keeps the complete records)")
                    warnings.warn(f"{f}:{at}: block {block} is truncated: {lost} records lost",
                                  DumpWarning, stacklevel=3)
                    if whole:
                        yield name, recs[:whole]
                    return
                left -= n
                yield name, recs


# ------------------------------------------------------------------- JSON

class _Obj(list):
    """A JSON object as its (key, value) pairs in document order (duplicates kept)."""


def _type_name(v) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, (int, float)):
        return "number"
    if isinstance(v, str):
        return "string"
    if isinstance(v, _Obj):
        return "object"
    return "array"


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _as_double(v) -> float:
    try:
        return float(v)
    except OverflowError:  # an integer beyond double: nlohmann reads it as a float, inf
        return float("inf") if v > 0 else float("-inf")


def _shown(v: str, max_bytes: int = 40) -> str:
    """A value quoted in a message: one line, at most max_bytes of it (Shown in the C++)."""
    raw = v.encode("utf-8", "surrogatepass")
    out = bytearray()
    i = 0
    while i < len(raw) and len(out) < max_bytes:
        c = raw[i]
        out += b"\\x%02x" % c if c < 0x20 or c == 0x7F else bytes([c])
        i += 1
    if i < len(raw):
        while out and (out[-1] & 0xC0) == 0x80:
            out.pop()
        if out and out[-1] >= 0xC0:
            out.pop()
        out += b"..."
    return out.decode("utf-8", "replace")


#: The settings record's limits in a JSON dump (Capture in src/dump/sample_reader_json.cpp).
_SETTINGS_MAX_LEVELS, _SETTINGS_MAX_VALUES = 64, 65536
#: No container of a valid dump lies deeper than this (the top object, then the settings
#: record's levels); the JSON text is cut at the first one that does (J.decode).
_CUT_DEPTH = 1 + _SETTINGS_MAX_LEVELS


def _settings_too_big(v) -> bool:
    """True where the C++ reader's capture of the settings record gives up: a value
    more than 64 levels deep (the record itself is level 1) or over 65536 values."""
    values = 0
    todo = [(v, 1)]
    while todo:
        x, level = todo.pop()
        values += 1
        if values > _SETTINGS_MAX_VALUES or level > _SETTINGS_MAX_LEVELS:
            return True
        if isinstance(x, list):
            todo.extend((y[1] if isinstance(x, _Obj) else y, level + 1) for y in x)
    return False


def _long_strings(v, chars: int) -> set:
    """The strings (keys and values) of a JSON value longer than ``chars`` characters."""
    out = set()
    todo = [v]
    while todo:
        x = todo.pop()
        if isinstance(x, str):
            if len(x) > chars:
                out.add(x)
        elif isinstance(x, _Obj):
            for k, y in x:
                todo += (k, y)
        elif isinstance(x, list):
            todo += x
    return out


_TOP_KEYS = ("format", "version", "resolution", "crop_window", "color", "settings", "samples", "splats")
_HEADER_KEYS = _TOP_KEYS[:6]


class _JsonReader:
    """Parses the whole document with Python's json module (the standard library
    has no streaming JSON parser), then checks it in document order as the C++
    SAX reader does, and hands out records in arrays of at most max_records."""

    def __init__(self, inp: ByteInput, max_records: int) -> None:
        self.file = inp.name
        self.max_records = max_records
        data = inp.read_all()
        bom = 3 if data.startswith(b"\xef\xbb\xbf") else 0
        try:
            text = data[bom:].decode("utf-8")
        except UnicodeDecodeError as e:
            raise DumpError(self.file, "malformed JSON: invalid UTF-8 byte", bom + e.start) from None

        def offset(pos: int) -> int:
            return bom + len(text[:pos].encode("utf-8"))

        start = len(text) - len(text.lstrip(" \t\n\r"))
        try:
            # cut where no dump may nest (deeper than the settings record's 64 levels
            # under the top object): _walk refuses the container found there, as
            # the C++ reader refuses it on reaching it
            self.doc, end, self._cut = J.decode(text, start, _Obj, cut_depth=_CUT_DEPTH)
        except J.JsonFault as e:
            raise DumpError(self.file, ("malformed JSON: " if e.syntax else "") + _shown(e.msg, 240),
                            offset(e.pos)) from None
        self._cut_offset = None if self._cut is None else offset(self._cut)
        if self._cut is not None:
            end = len(text)  # what follows the cut is never reached
        rest = len(text) - len(text[end:].lstrip(" \t\n\r"))
        # A string over 1 MiB is refused by the C++ reader (its token limit); where Python
        # would take one (a settings record), it is found here and refused at its quote.
        self._long_string_at = None
        if len(text) > J.MAX_TOKEN_BYTES and isinstance(self.doc, _Obj):
            for key, v in self.doc:
                if key == "settings" and isinstance(v, _Obj) and not _settings_too_big(v):
                    long = _long_strings(v, J.MAX_TOKEN_BYTES // 6)  # 6 bytes at most per character (\\uXXXX)
                    at = J.first_long_string(text, long) if long else None
                    self._long_string_at = None if at is None else offset(at)
                    break
        self._trailing = offset(rest) if rest < len(text) else None
        self._items = self._walk()
        first = next(self._items)
        assert isinstance(first, DumpHeader)
        self.header = first

    def _fail(self, path: str, message: str) -> DumpError:
        return DumpError(self.file, message, path=path)

    def _settings_fail(self, e: S.SettingsError) -> DumpError:
        prefix = f"{self.file}: settings: "
        text = str(e)
        assert text.startswith(prefix), text
        return self._fail("settings", text[len(prefix):])

    def _header(self, version, resolution, crop, color, settings=None) -> DumpHeader:
        p = F.header_problem(version, resolution, crop, F.COLOR_CODES[color])
        if p:
            raise self._fail(p[0], p[1])
        crop32 = tuple(float(np.float32(c)) for c in crop)
        text = None
        if settings is not None:
            if version < 2:
                raise self._fail("settings", f'a settings record needs "version": 2 (the dump says {version})')
            try:
                S.check_against_header(settings, tuple(resolution), crop32, f"{self.file}: settings")
            except S.SettingsError as e:
                raise self._settings_fail(e) from None
            text = json.dumps(settings, separators=(",", ":"), ensure_ascii=False)
        return DumpHeader(resolution=tuple(resolution), crop_window=crop32, color=color, version=version,
                          header_bytes=None, encoding="json", settings=settings, settings_text=text)

    def _walk(self):
        """Yields the header first, then (kind, records) arrays; raises at the first fault."""
        doc = self.doc
        if not isinstance(doc, _Obj):
            raise self._fail("", f"expected an object, found {_type_name(doc)}")
        seen = set()
        published = False
        version, resolution, crop, color = 1, (0, 0), (0.0, 1.0, 0.0, 1.0), "rgb"
        settings = None
        for key, v in doc:
            if key not in _TOP_KEYS:
                raise self._fail(_shown(key), "unknown key, expected one of format, version, resolution, "
                                              "crop_window, color, settings, samples, splats")
            if key in seen:
                raise self._fail(key, "duplicate key")
            if key in _HEADER_KEYS and published:
                raise self._fail(key, "header key after the records: header keys must come before samples/splats")
            seen.add(key)
            t = _type_name(v)
            if key in ("format", "color"):
                if not isinstance(v, str):
                    raise self._fail(key, f"expected a string, found {t}")
                if key == "format" and v != "pbrt-samples":
                    raise self._fail(key, f'expected "pbrt-samples", found "{_shown(v)}"')
                if key == "color":
                    if v not in F.COLOR_CODES:
                        raise self._fail(key, f'unknown colour "{_shown(v)}", expected "rgb" or "xyz"')
                    color = v
            elif key == "version":
                if not _is_number(v):
                    raise self._fail(key, f"expected an integer, found {t}")
                if isinstance(v, float):
                    raise self._fail(key, "expected an integer, found a fraction")
                version = 0xFFFFFFFF if v < 0 or v > 4e9 else int(v)
                if version not in (1, 2):
                    raise self._fail(key, f"unknown version {version}, expected 1 or 2")
            elif key == "settings":
                if not isinstance(v, _Obj):
                    raise self._fail(key, f"expected an object, found {t}")
                if _settings_too_big(v):
                    raise self._fail(key, f"record nested deeper than {_SETTINGS_MAX_LEVELS} levels or with over "
                                          f"{_SETTINGS_MAX_VALUES} values")
                if self._long_string_at is not None:
                    raise DumpError(self.file, "string longer than 1 MiB", self._long_string_at)
                try:
                    settings = S.check_settings(S._as_dict(v), f"{self.file}: settings")
                except S.SettingsError as e:
                    raise self._settings_fail(e) from None
            elif key in ("resolution", "crop_window"):
                if not isinstance(v, list) or isinstance(v, _Obj):
                    raise self._fail(key, f"expected an array, found {t}")
                for i, x in enumerate(v):
                    if not _is_number(x):
                        raise self._fail(f"{key}[{i}]", f"expected a number, found {_type_name(x)}")
                if key == "resolution":
                    ints = all(isinstance(x, int) for x in v)
                    if len(v) != 2 or not ints:
                        raise self._fail(key, f"expected an array of 2 integers, found {len(v)} values"
                                              + ("" if ints else ", not all integers"))
                    resolution = tuple(_clamp_int(_as_double(x)) for x in v)
                else:
                    if len(v) != 4:
                        raise self._fail(key, f"expected an array of 4 numbers, found {len(v)}")
                    crop = tuple(_as_double(x) for x in v)
            else:  # samples, splats
                if not isinstance(v, list) or isinstance(v, _Obj):
                    raise self._fail(key, f"expected an array, found {t}")
                if not published:
                    missing = [k for k in ("format", "version", "resolution") if k not in seen]
                    if missing:
                        raise self._fail(key, f"records before the header key(s) {', '.join(missing)}: "
                                              "header keys must come before samples/splats")
                    yield self._header(version, resolution, crop, color, settings)
                    published = True
                yield from self._records(key, v)
        for k in ("format", "version", "resolution"):
            if k not in seen:
                raise self._fail("", f'missing key "{k}"')
        if not published:
            yield self._header(version, resolution, crop, color, settings)
        if self._cut_offset is not None:  # not reached: what nests that deep is refused above
            raise DumpError(self.file, "JSON nested too deep", self._cut_offset)
        if self._trailing is not None:
            raise DumpError(self.file, "trailing data after the JSON document", self._trailing)

    def _records(self, key: str, arr: list):
        for start in range(0, max(len(arr), 1), self.max_records):
            part = arr[start:start + self.max_records]
            vals = np.empty((len(part), 6), dtype=np.float64)
            for j, rec in enumerate(part):
                i = start + j
                path = f"{key}[{i}]"
                if not isinstance(rec, _Obj):
                    raise self._fail(path, f"expected an object, found {_type_name(rec)}")
                got = {}
                for k, x in rec:
                    if k not in ("pFilm", "L", "weight"):
                        raise self._fail(f"{path}.{_shown(k)}", "unknown key, expected pFilm, L or weight")
                    if k in got:
                        raise self._fail(f"{path}.{k}", "duplicate key")
                    if k == "weight":
                        if not _is_number(x):
                            raise self._fail(f"{path}.{k}", f"expected a number, found {_type_name(x)}")
                        got[k] = [_as_double(x)]
                        continue
                    if not isinstance(x, list) or isinstance(x, _Obj):
                        raise self._fail(f"{path}.{k}", f"expected an array of numbers, found {_type_name(x)}")
                    for m, y in enumerate(x):
                        if not _is_number(y):
                            raise self._fail(f"{path}.{k}[{m}]", f"expected a number, found {_type_name(y)}")
                    want = 2 if k == "pFilm" else 3
                    if len(x) != want:
                        raise self._fail(f"{path}.{k}", f"expected {want} numbers, found {len(x)}")
                    got[k] = [_as_double(y) for y in x]
                for k in ("pFilm", "L"):
                    if k not in got:
                        raise self._fail(path, f"missing key {k}")
                vals[j] = got["pFilm"] + got["L"] + got.get("weight", [1.0])
            recs = np.empty(len(part), dtype=F.RECORD_DTYPE)
            with np.errstate(over="ignore"):
                f32 = vals.astype(np.float32)
            recs["pFilm"] = f32[:, 0:2]
            recs["L"] = f32[:, 2:5]
            recs["weight"] = f32[:, 5]
            if len(part):
                yield F.KIND_NAMES[F.KIND_SAMPLES if key == "samples" else F.KIND_SPLATS], recs


def _clamp_int(v: float) -> int:
    return 2000000000 if v > 2e9 else -2000000000 if v < -2e9 else int(v)


# ------------------------------------------------------------------ public

def _open(path: PathLike, max_records: int, allow_truncated: bool):
    if max_records < 1:
        raise ValueError(f"max_records {max_records}, expected >= 1")
    inp = ByteInput(path)
    try:
        if _detect(inp) == "json":
            return inp, _JsonReader(inp, max_records)
        return inp, _BinaryReader(inp, max_records, allow_truncated)
    except BaseException:
        inp.close()
        raise


def read_header(path: PathLike) -> DumpHeader:
    """Reads and checks a dump's header (binary or JSON, detected from the content;
    ``"-"`` is stdin). Raises DumpError with the C++ reader's message for a bad
    header. A JSON dump is parsed whole (see read_dump)."""
    inp, reader = _open(path, DEFAULT_MAX_RECORDS, False)
    inp.close()
    return reader.header


def read_dump(path: PathLike, max_records: int = DEFAULT_MAX_RECORDS,
              allow_truncated: bool = False) -> Iterator[Tuple[str, np.ndarray]]:
    """Yields ``(kind, records)`` for each block of a dump, in file order: kind is
    ``"samples"`` or ``"splats"``, records a structured array of RECORD_DTYPE
    (fields ``pFilm`` (2 float32), ``L`` (3 float32), ``weight`` (float32)).

    Binary dumps stream: one bounded read per item, so memory stays at one
    item whatever the file size. A block of more than ``max_records`` records
    comes as several items of at most that many; an empty block is one empty
    item. JSON dumps are parsed whole with Python's json module (its standard
    library has no streaming JSON parser), then handed out one array
    (``samples``, ``splats``) at a time in items of at most ``max_records``.

    Faults raise DumpError, whose text is the C++ reader's for the same fault
    (``FILE:OFFSET: message`` / ``FILE: JSON.PATH: message``), when the
    generator reaches them (a bad header at the first ``next``).
    ``allow_truncated=True`` (the CLI's ``--allow-truncated``) yields the
    complete records of a cut-off last block and warns (DumpWarning) instead.
    Differences from the C++ for JSON: malformed JSON names Python's
    parser's message and position (as a byte offset), a syntax error after a
    structural fault is reported first, and the 1 MiB token limit is applied
    only where Python would take the token (an overflowing number, a string of
    the settings record; a string that long elsewhere is refused anyway). Otherwise the verdicts are nlohmann's
    (_json.py): overflowing numbers and lone surrogates are refused, deep
    nesting is a DumpError, never a RecursionError.
    """
    inp, reader = _open(path, max_records, allow_truncated)
    with inp:
        if isinstance(reader, _JsonReader):
            yield from reader._items
        else:
            yield from reader.blocks()
