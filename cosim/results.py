"""Simulation results: one row per communication point, ``time`` then ``instance.variable``."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

import numpy as np


class Result:
    """Every output of every component at every communication point (SI units).

    ``result["plant.body.a"]`` is a column; ``result.values`` the structured array.
    """

    def __init__(self, columns: list[str], data: np.ndarray, configuration: str = "", step_size: float = 0.0):
        self.columns = list(columns)
        self.data = data
        self.configuration = configuration
        self.step_size = step_size

    @property
    def values(self) -> np.ndarray:
        """The results as a structured array with a ``time`` field first."""
        dtype = np.dtype([(name, np.float64) for name in self.columns])
        return np.rec.fromarrays(self.data.T, dtype=dtype)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"no result column {name!r}; columns: {', '.join(self.columns)}") from None

    def plot(self):
        """A matplotlib Figure of body, suspension and actuator response (see cosim.plots)."""
        from cosim.plots import plot_overview

        return plot_overview(self)

    def to_csv(self, path: str | Path) -> Path:
        """Write the CSV whole or not at all (temporary file, then rename)."""
        path = Path(path)
        with atomic_output(path) as partial:
            np.savetxt(partial, self.data, delimiter=",", header=",".join(self.columns), comments="", fmt="%.17g")
        return path


@contextlib.contextmanager
def atomic_output(path: Path):
    """Yield a temporary path in ``path``'s folder that replaces ``path`` on success only."""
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
