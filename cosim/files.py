"""Writing result files: whole or not at all, and every table through one CSV writer."""

from __future__ import annotations

import contextlib
import csv
import os
import tempfile
from pathlib import Path
from typing import Iterable, Sequence


@contextlib.contextmanager
def atomic_output(path: Path):
    """Yield a temporary path in ``path``'s folder that replaces ``path`` on success only."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, partial = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".partial")
    os.close(handle)
    try:
        yield Path(partial)
        os.chmod(partial, 0o644)
        os.replace(partial, path)
    finally:
        if os.path.exists(partial):
            os.unlink(partial)


def write_csv(path: str | Path, columns: Sequence[str], rows: Iterable[Sequence], quote_names: bool = False) -> Path:
    """Write a CSV table whole or not at all and return its path.

    ``columns`` is the header row; ``rows`` any rows of numbers and text (a 2-D NumPy
    array too). Numbers are written exactly (the shortest text that reads back to the same
    float), text is quoted where CSV needs it. ``quote_names`` quotes every column name,
    as the FMI cross-check files have them.
    """
    path = Path(path)
    if hasattr(rows, "tolist"):
        rows = rows.tolist()  # NumPy rows as Python floats, which csv writes by repr()
    with atomic_output(path) as partial, partial.open("w", newline="") as handle:
        csv.writer(handle, quoting=csv.QUOTE_ALL if quote_names else csv.QUOTE_MINIMAL,
                   lineterminator="\n").writerow(columns)
        csv.writer(handle, lineterminator="\n").writerows(rows)
    return path
