"""JSON text read as nlohmann::json (the C++ reader's parser) reads it, with
Python's json module doing the work where it can.

Python's json accepts what nlohmann refuses and fails where nlohmann does not:

- a number that overflows a double (``1e999``, a 400-digit integer) reads as
  ``inf`` or an int; nlohmann refuses it: "number overflow parsing '1e999'";
- an integer beyond the 64-bit range reads as an int; nlohmann reads it as a
  double (so ``"resolution": [1e30-as-digits, 4]`` is "not all integers");
- a lone surrogate escape (``"\\ud800"``) reads as a lone surrogate; nlohmann
  refuses it;
- NaN / Infinity literals are refused through ``parse_constant`` (as before);
- deep nesting raises RecursionError (the C scanner recurses); nlohmann's
  parser is iterative. Here the document is then read again by an iterative
  parser (`_IterParser`), whole or cut where it nests deeper than asked.

``decode`` returns the document or raises `JsonFault` (a character index and a
message) at the first such fault; the callers turn it into their error type.
"""
from __future__ import annotations

import json
import re
from json.decoder import scanstring
from typing import Any, Callable, List, Optional, Tuple

_INT64_MIN, _UINT64_MAX = -(1 << 63), (1 << 64) - 1
MAX_TOKEN_BYTES = 1 << 20

_WS = re.compile(r"[ \t\n\r]*")
_NUMBER = re.compile(r"(-?(?:0|[1-9]\d*))(\.\d+)?([eE][-+]?\d+)?")
_STRING_OR_NUMBER = re.compile(r'"(?:[^"\\]|\\.)*"|-?(?:0|[1-9]\d*)(?:\.\d+)?(?:[eE][-+]?\d+)?')
_MAYBE_SURROGATE = re.compile(r"\\u[dD][89a-fA-F]")
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"?')
_ESCAPE = re.compile(r"\\(u[0-9a-fA-F]{4}|.)", re.S)


class JsonFault(Exception):
    """A fault at character index ``pos`` of the text; ``msg`` is without "malformed JSON: ",
    which ``syntax`` says to put before it (False for the 1 MiB token limit, as the C++)."""

    def __init__(self, pos: int, msg: str, syntax: bool = True) -> None:
        super().__init__(f"{msg} (at {pos})")
        self.pos = pos
        self.msg = msg
        self.syntax = syntax


class _Numbers:
    """parse_int / parse_float hooks: nlohmann's number types, overflow noted (not raised,
    so that the fault is located afterwards and the earliest one reported)."""

    def __init__(self) -> None:
        self.overflow = False

    def parse_int(self, s: str):
        if len(s) <= 20:  # within Python's int digit limit in any case
            v = int(s)
            if _INT64_MIN <= v <= _UINT64_MAX:
                return v
        f = float(s)  # beyond 64 bits: nlohmann reads a double (float() has no digit limit)
        if f in (float("inf"), float("-inf")):
            self.overflow = True
        return f

    def parse_float(self, s: str):
        f = float(s)
        if f in (float("inf"), float("-inf")):
            self.overflow = True
        return f


def _reject_constant(name: str):
    raise ValueError(f"invalid literal {name}")


def _first_overflow(text: str, limit: int) -> Optional[JsonFault]:
    """The first number token before ``limit`` that overflows a double, as nlohmann
    reports it (at the token's last character; a token over 1 MiB at its start)."""
    for m in _STRING_OR_NUMBER.finditer(text, 0, limit):
        tok = m.group()
        if tok.startswith('"'):
            continue
        if len(tok) > MAX_TOKEN_BYTES:
            return JsonFault(m.start(), "number longer than 1 MiB", syntax=False)
        if float(tok) in (float("inf"), float("-inf")):
            return JsonFault(m.end() - 1, f"number overflow parsing '{tok}'")
    return None


def _first_lone_surrogate(text: str, limit: int) -> Optional[JsonFault]:
    """The first lone surrogate escape in a string before ``limit``, at the
    character where nlohmann's lexer gives up (the last one it read)."""
    if not _MAYBE_SURROGATE.search(text, 0, limit):
        return None
    pos = 0
    while True:  # strings in document order (outside strings JSON has no quote)
        q = text.find('"', pos, limit)
        if q < 0:
            return None
        m = _STRING.match(text, q)
        body_end = m.end()
        i = q + 1
        while True:
            e = _ESCAPE.search(text, i, body_end)
            if not e:
                break
            i = e.end()
            esc = e.group(1)
            if len(esc) != 5:
                continue
            cp = int(esc[1:], 16)
            if 0xDC00 <= cp <= 0xDFFF:
                return JsonFault(e.end() - 1, "invalid string: surrogate U+DC00..U+DFFF must follow U+D800..U+DBFF")
            if 0xD800 <= cp <= 0xDBFF:
                bad = "invalid string: surrogate U+D800..U+DBFF must be followed by U+DC00..U+DFFF"
                if text.startswith("\\u", i):
                    low = text[i + 2:i + 6]
                    if len(low) == 4 and all(c in "0123456789abcdefABCDEF" for c in low):
                        if 0xDC00 <= int(low, 16) <= 0xDFFF:
                            i += 6
                            continue
                        return JsonFault(i + 5, bad)
                    return JsonFault(i + 1, bad)  # not a \uXXXX escape: json reports that too
                return JsonFault(i + 1 if text.startswith("\\", i) else i, bad)
        if body_end >= limit or not m.group().endswith('"') or body_end == q + 1:
            return None
        pos = body_end


def first_long_string(text: str, wanted: set) -> Optional[int]:
    """The index of the opening quote of the first string token whose raw bytes
    between the quotes exceed 1 MiB (the C++ reader's token limit) and whose value
    is one of ``wanted``; None if there is none."""
    pos = 0
    while True:
        q = text.find('"', pos)
        if q < 0:
            return None
        m = _STRING.match(text, q)
        body = m.end() - q - 2
        if body * 4 > MAX_TOKEN_BYTES and len(text[q + 1:m.end() - 1].encode("utf-8", "surrogatepass")) > MAX_TOKEN_BYTES:
            try:
                if scanstring(text, q + 1, True)[0] in wanted:
                    return q
            except ValueError:
                pass
        if m.end() == q + 1 or not m.group().endswith('"'):
            return None
        pos = m.end()


class _IterParser:
    """A JSON parser without recursion, for what Python's json cannot nest. Grammar,
    strings (json's scanstring) and numbers as json's; objects as ``object_pairs_hook``
    of their (key, value) pairs. With ``max_depth``, a container that opens deeper is
    read as an empty one and the document ends there (``cut`` is its index)."""

    def __init__(self, text: str, numbers: _Numbers, pairs_hook: Callable[[list], Any],
                 max_depth: Optional[int]) -> None:
        self.text = text
        self.numbers = numbers
        self.pairs_hook = pairs_hook
        self.max_depth = max_depth
        self.cut: Optional[int] = None

    def _err(self, msg: str, pos: int) -> json.JSONDecodeError:
        return json.JSONDecodeError(msg, self.text, pos)

    def _scalar(self, i: int) -> Tuple[Any, int]:
        t = self.text
        c = t[i:i + 1]
        if c == '"':
            return scanstring(t, i + 1, True)
        for lit, v in (("null", None), ("true", True), ("false", False)):
            if t.startswith(lit, i):
                return v, i + len(lit)
        for lit in ("NaN", "Infinity", "-Infinity"):
            if t.startswith(lit, i):
                _reject_constant(lit)
        m = _NUMBER.match(t, i)
        if not m:
            raise self._err("Expecting value", i)
        if m.group(2) or m.group(3):
            return self.numbers.parse_float(m.group()), m.end()
        return self.numbers.parse_int(m.group()), m.end()

    def parse(self, i: int) -> Tuple[Any, int]:
        t = self.text
        # stack of [is_object, container list, pending key]
        stack: List[list] = []
        while True:
            if stack:  # as raw_decode: no blanks before the document's value
                i = _WS.match(t, i).end()
            c = t[i:i + 1]
            if c in ("[", "{"):
                if self.max_depth is not None and len(stack) >= self.max_depth:
                    self.cut = i
                    value: Any = [] if c == "[" else self.pairs_hook([])
                    while stack:  # close everything: the document ends here
                        value = self._put(stack, value)
                    return value, i
                stack.append([c == "{", [], None])
                i += 1
                j = _WS.match(t, i).end()
                if t[j:j + 1] == ("}" if c == "{" else "]"):
                    value, i = stack.pop()[1], j + 1
                    if c == "{":
                        value = self.pairs_hook(value)
                else:
                    if c == "{":
                        i = self._key(stack[-1], j)
                    continue
            else:
                value, i = self._scalar(i)
            # a value is complete: put it in its container, close what ends
            while True:
                if not stack:
                    return value, i
                top = stack[-1]
                self._append(top, value)
                i = _WS.match(t, i).end()
                c = t[i:i + 1]
                if c == ",":
                    i += 1
                    if top[0]:
                        i = self._key(top, _WS.match(t, i).end())
                    break
                if c == ("}" if top[0] else "]"):
                    stack.pop()
                    value = self.pairs_hook(top[1]) if top[0] else top[1]
                    i += 1
                    continue
                raise self._err("Expecting ',' delimiter", i)

    def _key(self, top: list, i: int) -> int:
        t = self.text
        if t[i:i + 1] != '"':
            raise self._err("Expecting property name enclosed in double quotes", i)
        top[2], i = scanstring(t, i + 1, True)
        i = _WS.match(t, i).end()
        if t[i:i + 1] != ":":
            raise self._err("Expecting ':' delimiter", i)
        return i + 1

    @staticmethod
    def _append(top: list, value: Any) -> None:
        if top[0]:
            top[1].append((top[2], value))
        else:
            top[1].append(value)

    def _put(self, stack: List[list], value: Any) -> Any:
        top = stack.pop()
        self._append(top, value)
        return self.pairs_hook(top[1]) if top[0] else top[1]


def decode(text: str, start: int = 0, pairs_hook: Optional[Callable[[list], Any]] = None,
           cut_depth: Optional[int] = None) -> Tuple[Any, int, Optional[int]]:
    """The JSON value at ``text[start:]`` as (value, end index, cut index or None).

    Raises JsonFault at the first fault nlohmann would report: Python's syntax
    error (its wording), an overflowing number, a lone surrogate, a NaN/Infinity
    literal, whichever comes first. A document nested too deep for Python's json
    is read iteratively; with ``cut_depth`` it is cut at the first container
    deeper than that (the caller refuses what it got there, see _IterParser)."""
    numbers = _Numbers()
    hook = pairs_hook or dict
    dec = json.JSONDecoder(object_pairs_hook=hook, parse_constant=_reject_constant,
                           parse_int=numbers.parse_int, parse_float=numbers.parse_float)
    cut = None
    fault: Optional[JsonFault] = None
    value, end = None, start
    try:
        try:
            value, end = dec.raw_decode(text, start)
        except RecursionError:
            numbers.overflow = False
            p = _IterParser(text, numbers, hook, cut_depth)
            value, end = p.parse(start)
            cut = p.cut
    except json.JSONDecodeError as e:
        # json names the backslash of a bad escape; nlohmann the character after it
        fault = JsonFault(e.pos + 1 if e.msg.startswith("Invalid \\escape") else e.pos, e.msg)
    except ValueError as e:  # NaN, Infinity: at the first such literal outside strings
        at = start
        for m in re.finditer(r'"(?:[^"\\]|\\.)*"|-?Infinity|NaN', text):
            if not m.group().startswith('"'):
                at = m.start() + m.group().startswith("-")
                break
        fault = JsonFault(at, str(e))
    limit = fault.pos if fault else end
    found = [f for f in (fault,
                         _first_overflow(text, limit) if numbers.overflow or fault else None,
                         _first_lone_surrogate(text, limit)) if f is not None]
    if found:
        raise min(found, key=lambda f: f.pos)
    return value, end, cut
