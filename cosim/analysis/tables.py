"""The result table of a study of many cases (``sweep``, ``tradeoff``): one row per case.

Written twice, as Parquet (typed columns, for pandas or pyarrow) and as CSV (for anything), each
whole or not at all. The columns are every name any row has, in the order they first appear; a
row without a column has an empty cell there (null in Parquet).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

from cosim.files import atomic_output, write_csv


def table_columns(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Every column name of ``rows``, in the order they first appear."""
    return list(dict.fromkeys(name for row in rows for name in row))


def write_table(rows: Sequence[Mapping[str, Any]], out_dir: Path, stem: str) -> tuple[Path, Path]:
    """``<stem>.parquet`` and ``<stem>.csv`` in ``out_dir``: one row per case."""
    import pyarrow as pa
    import pyarrow.parquet

    columns = table_columns(rows)
    paths = Path(out_dir) / f"{stem}.parquet", Path(out_dir) / f"{stem}.csv"
    table = pa.table({name: [row.get(name) for row in rows] for name in columns})
    with atomic_output(paths[0]) as partial:
        pyarrow.parquet.write_table(table, str(partial))
    write_csv(paths[1], columns, [["" if row.get(name) is None else row[name] for name in columns] for row in rows])
    return paths
