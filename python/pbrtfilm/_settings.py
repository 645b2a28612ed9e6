"""The settings record of format version 2 (docs/SAMPLE_FORMAT.md "Version 2"):
one JSON object saying what film recorded a dump. parse_settings checks it as
the C++ reader does (src/dump/dump_settings.cpp ParseSettings), with its messages
("WHERE: filter.B: expected a number, found a string")."""
from __future__ import annotations

import json
import math
from typing import Any, Dict, List, Tuple

import numpy as np

MAX_SETTINGS_BYTES = 1 << 20  # the payload of a settings block, at most
KIND_SETTINGS = 128

# pbrtfilm's filters (src/filter/filters.cpp): name -> (default radius, parameters
# [(name, default, must be positive)]).
_FILTERS = {
    "box": (0.5, []),
    "triangle": (2.0, []),
    "gaussian": (2.0, [("alpha", 2.0, True)]),
    "mitchell": (2.0, [("B", 1 / 3, False), ("C", 1 / 3, False)]),
    "sinc": (4.0, [("tau", 3.0, True)]),
}

_INT64_MIN, _UINT64_MAX = -(1 << 63), (1 << 64) - 1


class SettingsError(ValueError):
    """A settings record that fails its checks; ``str(e)`` is the full message."""


def float_text(v: float) -> str:
    """The shortest decimal that reads back as the same float32 (C++ FloatText)."""
    f = np.float32(v)
    s = ""
    for p in range(1, 10):
        s = "%.*g" % (p, float(f))
        if np.float32(float(s)) == f or math.isnan(f):
            break
    # a whole number below 2^24 in full ("2000", not "2e+03"), as FloatText
    if "e" in s and math.isfinite(f) and abs(f) < 16777216 and f == math.trunc(f):
        s = "%.0f" % float(f)
    return s


def _type_name(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, (int, float)):
        return "a number"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, list):
        return "an array"
    return "an object"


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_integer(v: Any) -> bool:
    """nlohmann's is_number_integer: an integer token within int64 .. uint64 (larger ones read as floats)."""
    return isinstance(v, int) and not isinstance(v, bool) and _INT64_MIN <= v <= _UINT64_MAX


class _Checker:
    def __init__(self, where: str) -> None:
        self.where = where

    def fail(self, path: str, msg: str) -> SettingsError:
        return SettingsError(f"{self.where}: {path}: {msg}")

    def string(self, v: Any, path: str) -> str:
        if not isinstance(v, str):
            raise self.fail(path, f"expected a string, found {_type_name(v)}")
        if len(v.encode("utf-8", "surrogatepass")) > 4096:
            raise self.fail(path, "string longer than 4096 bytes")
        return v

    def float(self, v: Any, path: str) -> float:
        if not _is_number(v):
            raise self.fail(path, f"expected a number, found {_type_name(v)}")
        try:
            d = float(v)
        except OverflowError:
            d = math.inf if v > 0 else -math.inf
        with np.errstate(over="ignore"):
            f = np.float32(d)
        if not np.isfinite(f):
            raise self.fail(path, f"number {float_text(f)} is not a finite float")
        return float(f)

    def integer(self, v: Any, path: str) -> int:
        if not _is_integer(v):
            raise self.fail(path, "expected an integer, found " + ("a fraction" if _is_number(v) else _type_name(v)))
        return v - (1 << 64) if v >= (1 << 63) else v  # get<long long>() of a large unsigned wraps


def _to_float32(v: float) -> float:
    return float(np.float32(v))


def _check_filter(f: Any, c: _Checker, v4: bool) -> None:
    if not isinstance(f, dict):
        raise c.fail("filter", f"expected an object, found {_type_name(f)}")
    if "name" not in f:
        raise c.fail("filter", 'missing key "name"')
    name = c.string(f["name"], "filter.name")
    kind = "sinc" if name == "lanczos" else name
    if kind not in _FILTERS:
        raise c.fail("filter.name", f'unknown filter "{name}" (box, triangle, gaussian, mitchell, sinc)')
    default_radius, params = _FILTERS[kind]
    radius = [1.5, 1.5] if v4 and kind == "gaussian" else [default_radius, default_radius]
    values = {p: d for p, d, _ in params}
    xr, yr = ("xradius", "yradius") if v4 else ("xwidth", "ywidth")
    for key in sorted(f):  # nlohmann::json keeps its keys sorted
        value, path = f[key], "filter." + key
        if key == "name":
            continue
        if key == xr:
            radius[0] = c.float(value, path)
        elif key == yr:
            radius[1] = c.float(value, path)
        elif v4 and kind == "gaussian" and key == "sigma":
            c.float(value, path)
            sigma = float(value)
            if not sigma > 0:
                raise c.fail(path, "must be positive")
            values["alpha"] = 1.0 / (2.0 * sigma * sigma)
        elif key in values and not (v4 and key == "alpha"):
            values[key] = c.float(value, path)
    for r in radius:
        r = _to_float32(r)
        if not (r > 0 and math.isfinite(r) and r <= 1024):
            raise c.fail("filter", "filter radius %s is unusable, expected 0 < radius <= 1024" % float_text(r))
    finite = " and ".join(p for p, _, pos in params if not pos)
    for p, _, positive in params:
        v = _to_float32(values[p])
        if not math.isfinite(v) or (positive and not v > 0):
            raise c.fail("filter", f"{kind} " + (f"{p} must be a finite number > 0" if positive
                                                 else f"{finite} must be finite"))


def check_settings(s: Any, where: str) -> Dict[str, Any]:
    """Checks a settings record (a parsed JSON object) as the C++ reader does;
    raises SettingsError naming WHERE and the field. Returns it unchanged.
    Fields this version does not know are accepted (a newer writer's)."""
    c = _Checker(where)
    if not isinstance(s, dict):
        raise SettingsError(f"{where}: expected a JSON object, found {_type_name(s)}")
    renderer_name = ""
    if "renderer" in s:  # first: it decides the filter's parameter names
        r = s["renderer"]
        if not isinstance(r, dict):
            raise c.fail("renderer", 'expected an object {"name", "version"}, found ' + _type_name(r))
        for key in sorted(r):
            if key == "name":
                renderer_name = c.string(r[key], "renderer.name")
            elif key == "version":
                c.string(r[key], "renderer.version")
    for key in sorted(s):
        v = s[key]
        if key == "full_resolution":
            if not isinstance(v, list) or len(v) != 2:
                raise c.fail(key, "expected an array of 2 integers")
            w, h = c.integer(v[0], key + "[0]"), c.integer(v[1], key + "[1]")
            if w < 1 or h < 1 or w > (1 << 20) or h > (1 << 20):
                raise c.fail(key, f"{w} x {h} is not a resolution (1 .. 2^20 per axis)")
        elif key == "crop_window":
            if not isinstance(v, list) or len(v) != 4:
                raise c.fail(key, "expected an array of 4 numbers")
            for i in range(4):
                c.float(v[i], f"{key}[{i}]")
        elif key == "filter":
            _check_filter(v, c, renderer_name.startswith("pbrt-v4"))
        elif key in ("splat_scale", "scale"):
            c.float(v, key)
        elif key == "max_sample_luminance":
            if v is not None and not c.float(v, key) > 0:
                raise c.fail(key, "must be positive (null: no clamp)")
        elif key == "samples_per_pixel":
            if c.integer(v, key) < 1:
                raise c.fail(key, "must be at least 1")
        elif key in ("splat_scale_from", "sampler", "integrator", "scene_file"):
            c.string(v, key)
    return s


def parse_settings(payload: bytes, where: str) -> Dict[str, Any]:
    """A settings block's payload (UTF-8 JSON) parsed as nlohmann parses it (_json:
    an overflowing number or a lone surrogate is refused, deep nesting is read) and checked."""
    from . import _json as J
    try:
        text = payload.decode("utf-8")
    except UnicodeDecodeError:
        raise SettingsError(f"{where}: malformed JSON: invalid UTF-8 byte") from None
    try:
        s, end, _ = J.decode(text, J._WS.match(text).end())
        if J._WS.match(text, end).end() != len(text):
            raise J.JsonFault(end, "Extra data")
    except J.JsonFault as e:
        raise SettingsError(f"{where}: {'malformed JSON: ' if e.syntax else ''}{e.msg}") from None
    return check_settings(s, where)


def check_against_header(s: Dict[str, Any], resolution: Tuple[int, int], crop: Tuple[float, ...],
                         where: str) -> None:
    """The record's full_resolution and crop_window must be the header's (CheckSettingsAgainstHeader)."""
    fr = s.get("full_resolution")
    if fr is not None and (fr[0] != resolution[0] or fr[1] != resolution[1]):
        raise SettingsError(f"{where}: full_resolution {fr[0]} x {fr[1]} differs from the header's "
                            f"{resolution[0]} x {resolution[1]}")
    cw = s.get("crop_window")
    if cw is not None:
        a = [np.float32(x) for x in cw]
        b = [np.float32(x) for x in crop]
        if a != b:
            raise SettingsError(f"{where}: crop_window {' '.join(float_text(x) for x in a)} differs from the "
                                f"header's {' '.join(float_text(x) for x in b)}")


def encode_settings(settings: Any, resolution: Tuple[int, int], crop: Tuple[float, ...]) -> bytes:
    """A settings dict as the payload DumpWriter writes: compact JSON, UTF-8,
    checked as a reader will check it. Raises SettingsError (a ValueError)."""
    try:
        text = json.dumps(settings, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise SettingsError(f"settings: cannot be written as JSON: {e}") from None
    payload = text.encode("utf-8", "surrogatepass")
    if len(payload) > MAX_SETTINGS_BYTES:
        raise SettingsError(f"settings: {len(payload)} bytes, more than the {MAX_SETTINGS_BYTES} "
                            "a settings record may have")
    # Checked as read back (tuples become arrays, int keys strings, ...).
    s = parse_settings(payload, "settings")
    check_against_header(s, resolution, crop, "settings")
    return payload


def _as_dict(v: Any) -> Any:
    """The JSON reader's (key, value) pair lists as dicts (a duplicate key: the last wins, as nlohmann)."""
    from ._reader import _Obj
    if isinstance(v, _Obj):
        return {k: _as_dict(x) for k, x in v}
    if isinstance(v, list):
        return [_as_dict(x) for x in v]
    return v


def unknown_fields(s: Dict[str, Any]) -> List[str]:
    """The fields of a record this version does not know ("denoiser", "filter.zeta")."""
    known = {"renderer", "full_resolution", "crop_window", "filter", "splat_scale", "splat_scale_from", "scale",
             "max_sample_luminance", "samples_per_pixel", "sampler", "integrator", "scene_file"}
    out = [k for k in sorted(s) if k not in known]
    if isinstance(s.get("renderer"), dict):
        out += ["renderer." + k for k in sorted(s["renderer"]) if k not in ("name", "version")]
    return out

