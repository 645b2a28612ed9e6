"""Faulty dumps and the C++ reader's message for each ({f} = the file name).
test_reader checks the Python reader's text against these; test_cli checks
that `pbrtfilm info` prints the same for the same file."""
import json
import struct

from _util import block, header_bytes

_R = (1.5, 1.5, 0.25, 0.5, 1.0, 1.0)
_OK = header_bytes()
_JHEAD = '"format": "pbrt-samples", "version": 1, "resolution": [4, 3]'
_JHEAD2 = '"format": "pbrt-samples", "version": 2, "resolution": [4, 3]'


_V2 = header_bytes(version=2)


def _ext(kind: int, payload: bytes, count=None) -> bytes:
    """A version-2 extension block: kind, payload bytes, payload."""
    return struct.pack("<II", kind, len(payload) if count is None else count) + payload


def _set(record, **json_kw) -> bytes:
    """A version-2 dump (4 x 3) whose first block is this settings record (a dict, or raw bytes)."""
    payload = record if isinstance(record, bytes) else json.dumps(record, **json_kw).encode()
    return _V2 + _ext(128, payload) + block(1, [_R])


def _shard(index: int, count: int) -> bytes:
    return header_bytes(hb=88) + struct.pack("<8sIIQQ8s", b"PFSPLIT1", index, count, 1, 2, b"\0" * 8)


BINARY_CASES = [
    ("empty", b"", "{f}:0: empty file, expected a sample dump header"),
    ("magic", header_bytes(magic=b"PBRTSMQ\0"),
     '{f}:0: wrong magic, expected "PBRTSMP\\0" (not a pbrt sample dump)'),
    ("short_magic", b"PBRT", '{f}:0: wrong magic, expected "PBRTSMP\\0" (not a pbrt sample dump)'),
    ("blanks", b"   \n", '{f}:0: wrong magic, expected "PBRTSMP\\0" (not a pbrt sample dump)'),
    ("header_cut", _OK[:30], "{f}:30: header cut off after 30 bytes, expected 48"),
    ("version", header_bytes(version=3), "{f}:8: unknown version 3, expected 1 or 2"),
    ("version0", header_bytes(version=0), "{f}:8: unknown version 0, expected 1 or 2"),
    ("header_small", header_bytes(hb=40), "{f}:12: header_bytes 40 is smaller than the 48-byte version-1 header"),
    ("header_past_end", header_bytes(hb=1000) + block(1, [_R]),
     "{f}:12: header_bytes 1000 runs past the end of the file (80 bytes)"),
    ("resolution", header_bytes(resolution=(0, 3)), "{f}:16: resolution 0 x 3, expected both > 0"),
    ("resolution_negative", header_bytes(resolution=(4, -2)), "{f}:16: resolution 4 x -2, expected both > 0"),
    ("resolution_absurd", header_bytes(resolution=(1 << 21, 1 << 21)),
     "{f}:16: resolution 2097152 x 2097152 is absurd (the film would need 128 TiB); at most 1048576 per axis"),
    ("resolution_absurd2", header_bytes(resolution=(3000000, 7)),
     "{f}:16: resolution 3000000 x 7 is absurd (the film would need 641 MiB); at most 1048576 per axis"),
    ("crop_outside", header_bytes(crop=(0.0, 1.5, 0.0, 1.0)), "{f}:24: crop window [0 1.5 0 1] is outside [0, 1]"),
    ("crop_negative", header_bytes(crop=(-0.125, 1.0, 0.0, 1.0)),
     "{f}:24: crop window [-0.125 1 0 1] is outside [0, 1]"),
    ("crop_nan", header_bytes(crop=(float("nan"), 1.0, 0.0, 1.0)), "{f}:24: crop window [nan 1 0 1] is outside [0, 1]"),
    ("crop_inverted", header_bytes(crop=(0.5, 0.2, 0.0, 1.0)),
     "{f}:24: crop window [0.5 0.2 0 1] is inverted or empty, expected x_min < x_max and y_min < y_max"),
    ("crop_no_pixel", header_bytes(crop=(0.1, 0.2, 0.0, 1.0)),
     "{f}:24: crop window [0.1 0.2 0 1] covers no pixel of the 4 x 3 image"),
    ("color", header_bytes(color=5), "{f}:40: unknown colour code 5, expected 0 (rgb) or 1 (xyz)"),
    ("kind", _OK + block(1, [_R]) + block(7, [_R]),
     "{f}:80: block 2: unknown kind 7, expected 1 (samples) or 2 (splats)"),
    ("kind0", _OK + block(0, []), "{f}:48: block 1: unknown kind 0, expected 1 (samples) or 2 (splats)"),
    ("count_past_end", _OK + block(2, [_R, _R], count=10),
     "{f}:48: block 1: count 10 needs 240 bytes but only 48 remain "
     "(truncated dump; --allow-truncated keeps the complete records)"),
    ("cut_record", _OK + block(1, [_R, _R])[:-5],
     "{f}:48: block 1: count 2 needs 48 bytes but only 43 remain "
     "(truncated dump; --allow-truncated keeps the complete records)"),
    ("trailing", _OK + block(1, [_R]) + b"\1\0\0\0\0",
     "{f}:80: trailing garbage: 5 bytes after the last block, too short for a block header"),
    ("shard", _shard(3, 2), "{f}:56: shard extension: shard 3 of 2 is not a shard"),
    ("shard_zero", _shard(0, 0), "{f}:56: shard extension: shard 0 of 0 is not a shard"),
    # gzip and zstd streams are decoded: these are cut off
    ("gzip", b"\x1f\x8b\x08\0\0\0\0\0",
     "{f}:0 (compressed 8): gzip: the input ends inside a compressed frame (truncated compressed stream)"),
    ("zstd", b"\x28\xb5\x2f\xfd\0\0",
     "{f}:0 (compressed 6): zstd: the input ends inside a compressed frame (truncated compressed stream)"),
    ("xz", b"\xfd7zXZ\0\0\0", "{f}:0: compressed input (xz): decompress with xzcat and read from -"),
    ("bzip2", b"BZh91AY&SY", "{f}:0: compressed input (bzip2): decompress with bzcat and read from -"),
    ("bzip_not", b"BZhx", '{f}:0: wrong magic, expected "PBRTSMP\\0" (not a pbrt sample dump)'),
    # Version 2: extension blocks (kind, payload bytes, payload) and the settings record.
    ("v1_extension", _OK + _ext(129, b"abcd"),
     "{f}:48: block 1: unknown kind 129, expected 1 (samples) or 2 (splats)"),
    ("v2_critical", _V2 + block(1, [_R]) + _ext(7, b"abc"),
     "{f}:80: block 2: critical extension kind 7 (3 bytes), which this version of pbrtfilm cannot read "
     "(a newer writer?): its records cannot be skipped"),
    # kind 3, the compressed record block: its sub-header is checked
    ("v2_packed_short", _V2 + _ext(3, b""),
     "{f}:52: block 1: compressed block: 0 payload bytes, fewer than its 16-byte sub-header"),
    ("v2_packed_layout", _V2 + _ext(3, struct.pack("<IIII", 2, 1, 1, 0) + b"x"),
     "{f}:56: block 1: compressed block: layout 2 unknown to this version (expected 1, byte planes)"),
    ("v2_packed_kind", _V2 + _ext(3, struct.pack("<IIII", 1, 4, 1, 0) + b"x"),
     "{f}:56: block 1: compressed block: record kind 4, expected 1 (samples) or 2 (splats)"),
    ("v2_packed_count", _V2 + _ext(3, struct.pack("<IIII", 1, 1, 0, 0) + b"x"),
     "{f}:56: block 1: compressed block: record count 0, expected 1 .. 1048576"),
    ("v2_packed_cut", _V2 + _ext(3, struct.pack("<IIII", 1, 1, 5, 0) + b"x", count=40),
     "{f}:48: block 1: compressed block: 40 payload bytes announced but only 17 remain (truncated dump; "
     "--allow-truncated drops the block's 5 records)"),
    ("v2_packed_frame", _V2 + _ext(3, struct.pack("<IIII", 1, 1, 5, 0) + b"not a frame"),
     "{f}:72: block 1: compressed block: zstd: not a zstd frame"),
    ("v2_kind256", _V2 + _ext(256, b""),
     "{f}:48: block 1: unknown kind 256, expected 1 (samples) or 2 (splats) or an extension (3 .. 255)"),
    ("v2_kind0", _V2 + block(0, []),
     "{f}:48: block 1: unknown kind 0, expected 1 (samples) or 2 (splats) or an extension (3 .. 255)"),
    ("v2_ext_past_end", _V2 + _ext(130, b"abcd", count=100),
     "{f}:48: block 1: extension kind 130 announces 100 bytes but only 4 remain"),
    ("v2_settings_late", _V2 + block(1, [_R]) + _ext(128, b"{}"),
     "{f}:80: block 2: a settings record after the first block (it must come first, before every record)"),
    ("v2_settings_twice", _V2 + _ext(128, b"{}") + _ext(128, b"{}"),
     "{f}:58: block 2: a settings record after the first block (it must come first, before every record)"),
    ("settings_big", _V2 + _ext(128, b"{}", count=2000000),
     "{f}:48: block 1: settings: 2000000 bytes, more than the 1048576 a settings record may have"),
    ("settings_cut", _V2 + _ext(128, b'{"a"', count=10),
     "{f}:48: block 1: settings: input ends inside the record (10 bytes announced)"),
    ("settings_array", _set([1]), "{f}:48: block 1: settings: expected a JSON object, found an array"),
    ("settings_string", _set("x"), "{f}:48: block 1: settings: expected a JSON object, found a string"),
    ("settings_renderer", _set({"renderer": "pbrt-v3"}),
     '{f}:48: block 1: settings: renderer: expected an object {{"name", "version"}}, found a string'),
    ("settings_renderer_name", _set({"renderer": {"name": 3}}),
     "{f}:48: block 1: settings: renderer.name: expected a string, found a number"),
    ("settings_B", _set({"filter": {"name": "mitchell", "B": "0.5"}}),
     "{f}:48: block 1: settings: filter.B: expected a number, found a string"),
    ("settings_B_inf", _set({"filter": {"name": "mitchell", "B": 1e39}}),
     "{f}:48: block 1: settings: filter.B: number inf is not a finite float"),
    ("settings_filter_type", _set({"filter": "gaussian"}),
     "{f}:48: block 1: settings: filter: expected an object, found a string"),
    ("settings_filter_noname", _set({"filter": {"alpha": 2}}),
     '{f}:48: block 1: settings: filter: missing key "name"'),
    ("settings_filter_name", _set({"filter": {"name": "cubic"}}),
     '{f}:48: block 1: settings: filter.name: unknown filter "cubic" (box, triangle, gaussian, mitchell, sinc)'),
    ("settings_radius", _set({"filter": {"name": "box", "xwidth": 0}}),
     "{f}:48: block 1: settings: filter: filter radius 0 is unusable, expected 0 < radius <= 1024"),
    ("settings_alpha", _set({"filter": {"name": "gaussian", "alpha": -1}}),
     "{f}:48: block 1: settings: filter: gaussian alpha must be a finite number > 0"),
    ("settings_sigma", _set({"renderer": {"name": "pbrt-v4"}, "filter": {"name": "gaussian", "sigma": 0}}),
     "{f}:48: block 1: settings: filter.sigma: must be positive"),
    ("settings_spp", _set({"samples_per_pixel": 1.5}),
     "{f}:48: block 1: settings: samples_per_pixel: expected an integer, found a fraction"),
    ("settings_spp0", _set({"samples_per_pixel": 0}),
     "{f}:48: block 1: settings: samples_per_pixel: must be at least 1"),
    ("settings_msl", _set({"max_sample_luminance": 0}),
     "{f}:48: block 1: settings: max_sample_luminance: must be positive (null: no clamp)"),
    ("settings_scale", _set({"scale": None}), "{f}:48: block 1: settings: scale: expected a number, found null"),
    ("settings_sampler_long", _set({"sampler": "x" * 5000}),
     "{f}:48: block 1: settings: sampler: string longer than 4096 bytes"),
    ("settings_full_resolution", _set({"full_resolution": [4, 3.0]}),
     "{f}:48: block 1: settings: full_resolution[1]: expected an integer, found a fraction"),
    ("settings_full_resolution_bad", _set({"full_resolution": [0, 3]}),
     "{f}:48: block 1: settings: full_resolution: 0 x 3 is not a resolution (1 .. 2^20 per axis)"),
    ("settings_resolution_differs", _set({"full_resolution": [5, 3]}),
     "{f}:48: block 1: settings: full_resolution 5 x 3 differs from the header's 4 x 3"),
    ("settings_crop_differs", _set({"crop_window": [0, 0.5, 0, 1]}),
     "{f}:48: block 1: settings: crop_window 0 0.5 0 1 differs from the header's 0 1 0 1"),
    ("settings_crop_short", _set({"crop_window": [0, 1, 0]}),
     "{f}:48: block 1: settings: crop_window: expected an array of 4 numbers"),
    # Keys in sorted order, as the C++ reader (nlohmann::json) visits them: scale before splat_scale.
    ("settings_order", _set({"splat_scale": "a", "scale": "b"}),
     "{f}:48: block 1: settings: scale: expected a number, found a string"),
]

JSON_CASES = [
    ("top_array", "[1, 2]", "{f}: (top level): expected an object, found array"),
    ("unknown_key", "{" + _JHEAD + ', "size": 3}',
     "{f}: size: unknown key, expected one of format, version, resolution, crop_window, color, settings, samples, "
     "splats"),
    ("duplicate", "{" + _JHEAD + ', "version": 1}', "{f}: version: duplicate key"),
    ("format", '{"format": "pbrt-x", "version": 1}', '{f}: format: expected "pbrt-samples", found "pbrt-x"'),
    ("format_type", '{"format": 3}', "{f}: format: expected a string, found number"),
    ("version", '{"format": "pbrt-samples", "version": 3}', "{f}: version: unknown version 3, expected 1 or 2"),
    ("version_fraction", '{"format": "pbrt-samples", "version": 1.0}',
     "{f}: version: expected an integer, found a fraction"),
    ("version_type", '{"version": "1"}', "{f}: version: expected an integer, found string"),
    ("resolution_short", '{"resolution": [4]}', "{f}: resolution: expected an array of 2 integers, found 1 values"),
    ("resolution_float", '{"resolution": [4.5, 3]}',
     "{f}: resolution: expected an array of 2 integers, found 2 values, not all integers"),
    ("resolution_elem", '{"resolution": [4, "3"]}', "{f}: resolution[1]: expected a number, found string"),
    ("resolution_type", '{"resolution": {"x": 4}}', "{f}: resolution: expected an array, found object"),
    ("resolution_zero", "{" + _JHEAD.replace("[4, 3]", "[0, 3]") + "}",
     "{f}: resolution: resolution 0 x 3, expected both > 0"),
    ("crop_short", '{"crop_window": [0, 1, 0]}', "{f}: crop_window: expected an array of 4 numbers, found 3"),
    ("crop_outside", "{" + _JHEAD + ', "crop_window": [0, 2, 0, 1], "samples": []}',
     "{f}: crop_window: crop window [0 2 0 1] is outside [0, 1]"),
    ("color", '{"color": "srgb"}', '{f}: color: unknown colour "srgb", expected "rgb" or "xyz"'),
    ("color_null", '{"color": null}', "{f}: color: expected a string, found null"),
    ("records_first", '{"format": "pbrt-samples", "version": 1, "samples": []}',
     "{f}: samples: records before the header key(s) resolution: header keys must come before samples/splats"),
    ("records_first2", '{"splats": []}',
     "{f}: splats: records before the header key(s) format, version, resolution: "
     "header keys must come before samples/splats"),
    ("header_after", "{" + _JHEAD + ', "samples": [], "color": "xyz"}',
     "{f}: color: header key after the records: header keys must come before samples/splats"),
    ("samples_type", "{" + _JHEAD + ', "samples": {}}', "{f}: samples: expected an array, found object"),
    ("record_type", "{" + _JHEAD + ', "samples": [[1, 2]]}', "{f}: samples[0]: expected an object, found array"),
    ("L_count", "{" + _JHEAD + ', "samples": [{"pFilm": [1, 1], "L": [1, 1, 1]}, {"pFilm": [1, 1], "L": [1, 1]}]}',
     "{f}: samples[1].L: expected 3 numbers, found 2"),
    ("pFilm_elem", "{" + _JHEAD + ', "samples": [{"pFilm": [1, "a"], "L": [1, 1, 1]}]}',
     "{f}: samples[0].pFilm[1]: expected a number, found string"),
    ("pFilm_type", "{" + _JHEAD + ', "samples": [{"pFilm": 1, "L": [1, 1, 1]}]}',
     "{f}: samples[0].pFilm: expected an array of numbers, found number"),
    ("missing_L", "{" + _JHEAD + ', "samples": [{"pFilm": [1, 1]}]}', "{f}: samples[0]: missing key L"),
    ("missing_pFilm", "{" + _JHEAD + ', "splats": [{"L": [1, 1, 1]}]}', "{f}: splats[0]: missing key pFilm"),
    ("record_key", "{" + _JHEAD + ', "samples": [{"pFilm": [1, 1], "L": [1, 1, 1], "w": 2}]}',
     "{f}: samples[0].w: unknown key, expected pFilm, L or weight"),
    ("record_dup", "{" + _JHEAD + ', "samples": [{"pFilm": [1, 1], "pFilm": [1, 1]}]}',
     "{f}: samples[0].pFilm: duplicate key"),
    ("weight_type", "{" + _JHEAD + ', "splats": [{"pFilm": [1, 1], "L": [1, 1, 1], "weight": true}]}',
     "{f}: splats[0].weight: expected a number, found boolean"),
    ("missing_resolution", '{"format": "pbrt-samples", "version": 1}', '{f}: (top level): missing key "resolution"'),
    ("trailing", "{" + _JHEAD + "}\n  x", "{f}:65: trailing data after the JSON document"),
    # Version 2: the "settings" header key.
    ("settings_v1", "{" + _JHEAD + ', "settings": {}}',
     '{f}: settings: a settings record needs "version": 2 (the dump says 1)'),
    ("settings_number", "{" + _JHEAD2 + ', "settings": 3}', "{f}: settings: expected an object, found number"),
    ("settings_array", "{" + _JHEAD2 + ', "settings": []}', "{f}: settings: expected an object, found array"),
    ("settings_null", "{" + _JHEAD2 + ', "settings": null}', "{f}: settings: expected an object, found null"),
    ("settings_field", "{" + _JHEAD2 + ', "settings": {"scale": "1"}}',
     "{f}: settings: scale: expected a number, found a string"),
    ("settings_filter", "{" + _JHEAD2 + ', "settings": {"filter": {"name": "mitchell", "C": [1]}}, "samples": []}',
     "{f}: settings: filter.C: expected a number, found an array"),
    ("settings_after", "{" + _JHEAD2 + ', "samples": [], "settings": {}}',
     "{f}: settings: header key after the records: header keys must come before samples/splats"),
    ("settings_resolution", "{" + _JHEAD2 + ', "settings": {"full_resolution": [5, 3]}}',
     "{f}: settings: full_resolution 5 x 3 differs from the header's 4 x 3"),
    ("settings_dup", "{" + _JHEAD2 + ', "settings": {}, "settings": {}}', "{f}: settings: duplicate key"),
]

# Hostile JSON: what Python's json module accepts or cannot parse but nlohmann
# refuses (or reads otherwise). Same message from both readers (test_cli).
_DEEP = 100000
_J2HEAD = _JHEAD.replace('"version": 1', '"version": 2')


def _settings_doc(value: str) -> str:
    return "{" + _J2HEAD + ', "settings": {"x": ' + value + "}}"


JSON_CASES += [
    ("deep_top", "[" * _DEEP + "]" * _DEEP, "{f}: (top level): expected an object, found array"),
    ("deep_format", '{"format": ' + "[" * _DEEP + "]" * _DEEP + "}", "{f}: format: expected a string, found array"),
    ("deep_samples", "{" + _JHEAD + ', "samples": ' + "[" * _DEEP + "]" * _DEEP + "}",
     "{f}: samples[0]: expected an object, found array"),
    ("deep_objects", "{" + _JHEAD + ', "samples": ' + '{"a": ' * _DEEP + "1" + "}" * _DEEP + "}",
     "{f}: samples: expected an array, found object"),
    ("deep_pFilm", "{" + _JHEAD + ', "samples": [{"pFilm": ' + "[" * _DEEP + "]" * _DEEP + ', "L": [1, 1, 1]}]}',
     "{f}: samples[0].pFilm[0]: expected a number, found array"),
    # never closed: the C++ reader stops at the first array it cannot take, before the end
    ("deep_unclosed", "{" + _JHEAD + ', "samples": [{"pFilm": [' + "[" * _DEEP,
     "{f}: samples[0].pFilm[0]: expected a number, found array"),
    ("deep_settings", _settings_doc("[" * _DEEP + "]" * _DEEP),
     "{f}: settings: record nested deeper than 64 levels or with over 65536 values"),
    # the record is level 1: 64 levels hold; a value on level 65 does not
    ("settings_65_levels", _settings_doc("[" * 63 + "1" + "]" * 63),
     "{f}: settings: record nested deeper than 64 levels or with over 65536 values"),
    ("settings_65537_values", _settings_doc("[" + ", ".join(["1"] * 65535) + "]"),
     "{f}: settings: record nested deeper than 64 levels or with over 65536 values"),
    ("overflow", "{" + _JHEAD + ', "samples": [{"pFilm": [1e999, 1], "L": [1, 1, 1]}]}',
     "{f}:90: malformed JSON: number overflow parsing '1e999'"),
    ("overflow_negative", "{" + _JHEAD + ', "splats": [{"pFilm": [1, 1], "L": [1, -1E+400, 1]}]}',
     "{f}:107: malformed JSON: number overflow parsing '-1E+400'"),
    ("overflow_weight", "{" + _JHEAD + ', "samples": [{"pFilm": [1, 1], "L": [1, 1, 1], "weight": 2e308}]}',
     "{f}:123: malformed JSON: number overflow parsing '2e308'"),
    ("overflow_crop", "{" + _JHEAD + ', "crop_window": [0, 1e999, 0, 1]}',
     "{f}:86: malformed JSON: number overflow parsing '1e999'"),
    ("overflow_settings", _settings_doc("1e999"), "{f}:85: malformed JSON: number overflow parsing '1e999'"),
    ("overflow_integer", "{" + _JHEAD + ', "samples": [{"pFilm": [1' + "0" * 400 + ", 1]}]}",
     "{f}:486: malformed JSON: number overflow parsing '1" + "0" * 214 + "..."),
    ("number_over_1MiB", "{" + _JHEAD + ', "samples": [{"pFilm": [1' + "0" * (1 << 20) + ", 1]}]}",
     "{f}:86: number longer than 1 MiB"),
    # beyond 64 bits an integer is a double, as nlohmann reads it
    ("version_beyond_64_bits", '{"format": "pbrt-samples", "version": 1' + "0" * 30 + "}",
     "{f}: version: expected an integer, found a fraction"),
    ("resolution_beyond_64_bits", '{"format": "pbrt-samples", "version": 1, "resolution": [1' + "0" * 30 + ", 3]}",
     "{f}: resolution: expected an array of 2 integers, found 2 values, not all integers"),
    ("surrogate_escaped_backslash", '{"format": "\\\\ud800", "version": 1}',
     '{f}: format: expected "pbrt-samples", found "\\ud800"'),
    ("surrogate_pair", '{"format": "\\ud83d\\ude00", "version": 1}',
     '{f}: format: expected "pbrt-samples", found "\U0001F600"'),
]

# Malformed JSON where the C++ reader names the same byte offset with nlohmann's
# words: (name, text, the Python reader's message). test_cli compares the offsets.
_HIGH = "malformed JSON: invalid string: surrogate U+D800..U+DBFF must be followed by U+DC00..U+DFFF"
_LOW = "malformed JSON: invalid string: surrogate U+DC00..U+DFFF must follow U+D800..U+DBFF"
MALFORMED_JSON_CASES = [
    ("surrogate_alone", '{"format": "\\ud800", "version": 1}', "{f}:18: " + _HIGH),
    ("surrogate_at_end", '{"format": "ab\\uD800"}', "{f}:20: " + _HIGH),
    ("surrogate_low_alone", '{"format": "\\udc00x"}', "{f}:17: " + _LOW),
    ("surrogate_low_first", '{"format": "\\ude00\\ud83d"}', "{f}:17: " + _LOW),
    ("surrogate_two_high", '{"format": "\\ud800\\ud800"}', "{f}:23: " + _HIGH),
    ("surrogate_then_escape", '{"format": "\\ud800\\n"}', "{f}:19: " + _HIGH),
    ("surrogate_key", "{" + _JHEAD + ', "\\ud800": 1}', "{f}:70: " + _HIGH),
    ("surrogate_record_key", "{" + _JHEAD + ', "samples": [{"pFilm": [1, 1], "\\udbff": 1}]}', "{f}:100: " + _HIGH),
    ("surrogate_settings", _settings_doc('"\\ud800"'), "{f}:88: " + _HIGH),
    ("surrogate_in_array", "{" + _JHEAD + ', "samples": [{"pFilm": [1, "\\udfff"]}]}', "{f}:95: " + _LOW),
    ("bad_escape", '{"format": "\\x41"}', "{f}:13: malformed JSON: Invalid \\escape"),
]

# The C++ reader's 1 MiB token limit, where Python would take the string (a settings record).
JSON_CASES += [
    ("settings_string_over_1MiB", _settings_doc('"' + "a" * (1 << 20) + 'b"'), "{f}:81: string longer than 1 MiB"),
    ("settings_key_over_1MiB", "{" + _J2HEAD + ', "settings": {"' + "\\u00e9" * 180000 + '": 1}}',
     "{f}:76: string longer than 1 MiB"),
]
