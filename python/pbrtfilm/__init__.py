"""pbrtfilm for Python 3: write, read and check renderer sample dumps
(docs/SAMPLE_FORMAT.md, versions 1 and 2) with numpy, and read pbrtfilm's partial films.

- ``DumpWriter(path, resolution=(w, h), crop_window=None, color="rgb", settings=None)``: a
  context manager with ``add_samples(pFilm, L, weight=None)`` and
  ``add_splats(pFilm, L)``, writing binary blocks as it goes; ``settings`` (a dict,
  the film's settings record) makes a version-2 dump with the record as its first block;
- ``read_header(path)`` -> DumpHeader (``settings``: the record as a dict, or None);
- ``read_dump(path)`` yields ``(kind, records)`` per block, kind ``"samples"`` or
  ``"splats"``, records a structured array (RECORD_DTYPE: ``pFilm`` 2 x float32,
  ``L`` 3 x float32, ``weight`` float32), streaming;
- ``read_partial(path)`` -> Partial, the accumulators of a
  ``pbrtfilm reconstruct --partial`` EXR as float64 arrays (needs OpenImageIO);
- ``records_hash(kind, records)``: pbrtfilm's order-independent records hash.

Bad data raises DumpError (a ValueError) with the C++ reader's message,
``FILE:OFFSET: message``; a version-2 block of an unknown ancillary kind
(129..255) is skipped with a DumpWarning, an unknown critical one (3..127) is
an error. Pure Python on numpy.
"""
from ._format import (KIND_NAMES, MAX_RESOLUTION, RECORD_DTYPE, DumpError, DumpHeader,
                      DumpWarning, ShardInfo, records_hash)
from ._partial import Partial, PartialError, read_partial
from ._reader import read_dump, read_header
from ._writer import DumpWriter

__version__ = "0.1.0"

__all__ = ["DumpWriter", "read_header", "read_dump", "read_partial", "records_hash",
           "DumpError", "DumpWarning", "DumpHeader", "ShardInfo", "Partial", "PartialError",
           "RECORD_DTYPE", "KIND_NAMES", "MAX_RESOLUTION", "__version__"]
