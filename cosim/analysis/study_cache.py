"""Results of the long studies kept on disk, so that a rerun that would change nothing costs nothing.

The sine dwells (cosim.analysis.frequency_response), the asymmetric-actuator map
(cosim.analysis.asymmetric_map) and the trade-off study (cosim.analysis.tradeoff) each name
everything their result depends on (the SSP's content, the parameters, the settings) as a
``settings`` mapping; one key scheme turns it into a file name, ``<study>_<key>.json`` in the
cache folder, written whole or not at all. A damaged or unreadable entry is computed again.

Typical use::

    rows = cached(out / "cache", "tradeoff", {"ssp": file_digest(ssp), ...}, run_the_study)
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any, Callable, Mapping, TypeVar

from cosim.files import atomic_output

T = TypeVar("T")


def file_digest(path: str | Path) -> str:
    """SHA-256 of a file's content, read in blocks (an SSP archive is tens of MB)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def cache_key(study: str, settings: Mapping[str, Any]) -> str:
    """The key of a study's result: a digest of its name and settings (any JSON-able values; others
    by their text), independent of the settings' order."""
    text = json.dumps({"study": study, "settings": settings}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def cached(folder: Path | None, study: str, settings: Mapping[str, Any], compute: Callable[[], T],
           encode: Callable[[T], Any] = lambda value: value, decode: Callable[[Any], T] = lambda data: data) -> T:
    """``compute()``, or the result a study of the same name and settings left in ``folder`` (None:
    no cache). ``encode`` turns the result into JSON-able data and ``decode`` back."""
    path = folder / f"{study}_{cache_key(study, settings)}.json" if folder is not None else None
    if path is not None and path.is_file():
        try:
            return decode(json.loads(path.read_text()))
        except (OSError, ValueError, TypeError, KeyError):  # a damaged entry is computed again
            pass
    result = compute()
    if path is not None:
        with atomic_output(path) as partial:
            partial.write_text(json.dumps(encode(result), allow_nan=True))
    return result
