"""read_partial: a partial film (``pbrtfilm reconstruct ... --partial``, docs/MERGING.md)
as float64 numpy planes. Needs OpenImageIO's Python bindings (Debian: python3-openimageio),
imported only here."""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Tuple

import numpy as np

from ._input import PathLike

SCHEMA_PREFIX = "pbrtfilm-partial/"
SCHEMA = SCHEMA_PREFIX + "1"


class PartialError(ValueError):
    """The image is not a partial film this module can read."""


@dataclass
class Partial:
    """A partial film's accumulators.

    ``planes`` maps each plane name (``sum.R``, ``sum.G``, ``sum.B``, ``sum.W``,
    ``pos.W``, ``stat.N``, ``splat.R``, ...) to a float64 array of shape
    (height, width) of the data window: ``NAME.hi + NAME.lo``. ``data_window`` is
    (x0, x1, y0, y1) with exclusive ends in full-image pixels (pbrtfilm's cropped
    pixel bounds); ``full_resolution`` is (width, height) of the display window;
    ``metadata`` holds every ``pbrtfilm:*`` attribute (key without the prefix)
    as OpenImageIO gives it, ``provenance`` the parsed ``pbrtfilm:provenance``.
    """
    path: str
    planes: Dict[str, np.ndarray]
    data_window: Tuple[int, int, int, int]
    full_resolution: Tuple[int, int]
    metadata: Dict[str, Any] = field(default_factory=dict)
    provenance: Optional[Dict[str, Any]] = None

    @property
    def schema(self) -> str:
        return str(self.metadata.get("partial", ""))

    def __getitem__(self, plane: str) -> np.ndarray:
        return self.planes[plane]


def _oiio():
    try:
        import OpenImageIO  # noqa: F401
    except ImportError as e:
        raise ImportError("pbrtfilm.read_partial needs OpenImageIO's Python bindings "
                          "(Debian: apt-get install python3-openimageio)") from e
    return OpenImageIO


def read_partial(path: PathLike) -> Partial:
    """Reads a partial film written by ``pbrtfilm reconstruct ... --partial`` (or
    ``merge --partial``). Raises PartialError for an image that is not one (no
    ``pbrtfilm:partial`` attribute of schema pbrtfilm-partial/1, channels that are
    not float NAME.hi/NAME.lo pairs), OSError when it cannot be read."""
    oiio = _oiio()
    name = os.fspath(path)
    inp = oiio.ImageInput.open(name)
    if inp is None:
        raise OSError(f"{name}: cannot open: {oiio.geterror()}")
    try:
        spec = inp.spec()
        attrs = {a.name: a.value for a in spec.extra_attribs}
        schema = attrs.get("pbrtfilm:partial")
        if schema is None:
            raise PartialError(f"{name}: not a partial film (no pbrtfilm:partial attribute); "
                               "write one with pbrtfilm reconstruct ... --partial")
        if schema != SCHEMA:
            raise PartialError(f"{name}: partial film schema {schema!r}, this module reads {SCHEMA}")
        names = list(spec.channelnames)
        formats = list(spec.channelformats) or [spec.format] * len(names)
        if any(f != oiio.FLOAT for f in formats):
            raise PartialError(f"{name}: a partial film's channels are float, this one has "
                               f"{sorted(set(str(f) for f in formats))}")
        index = {n: i for i, n in enumerate(names)}
        planes_order = []
        for n in names:
            base, dot, part = n.rpartition(".")
            if not dot or part not in ("hi", "lo"):
                raise PartialError(f"{name}: channel {n!r} is not NAME.hi or NAME.lo")
            if base + ".hi" not in index or base + ".lo" not in index:
                raise PartialError(f"{name}: channel {n!r} has no {base}.{'lo' if part == 'hi' else 'hi'}")
            if part == "hi":
                planes_order.append(base)
        pixels = inp.read_image(0, 0, 0, len(names), oiio.FLOAT)
        if pixels is None:
            raise OSError(f"{name}: cannot read the pixels: {inp.geterror()}")
        pixels = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, len(names))
        planes = {p: pixels[:, :, index[p + ".hi"]].astype(np.float64) + pixels[:, :, index[p + ".lo"]]
                  for p in planes_order}
        meta = {k[len("pbrtfilm:"):]: v for k, v in attrs.items() if k.startswith("pbrtfilm:")}
        prov = None
        if isinstance(meta.get("provenance"), str):
            try:
                prov = json.loads(meta["provenance"])
            except ValueError:
                raise PartialError(f"{name}: pbrtfilm:provenance is not JSON") from None
        return Partial(path=name, planes=planes,
                       data_window=(spec.x, spec.x + spec.width, spec.y, spec.y + spec.height),
                       full_resolution=(spec.full_width, spec.full_height), metadata=meta, provenance=prov)
    finally:
        inp.close()
