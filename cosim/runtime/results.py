"""Simulation results: one row per communication point, ``time`` then ``instance.variable``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim.files import write_csv


class Result:
    """Every output of every component at every communication point (SI units).

    ``result["plant.body.a"]`` is a column; ``result.values`` the structured array. To
    look at it: ``cosim.report.plots.plot_overview(result)``. ``parameters`` holds the
    parameter values the run used, as ``instance.variable`` (empty where unknown).
    """

    def __init__(self, columns: list[str], data: np.ndarray, configuration: str = "", step_size: float = 0.0,
                 parameters: dict | None = None):
        self.columns = list(columns)
        self.data = data
        self.configuration = configuration
        self.step_size = step_size
        self.parameters = dict(parameters or {})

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

    def to_csv(self, path: str | Path) -> Path:
        """Write the CSV whole or not at all (see cosim.files.write_csv)."""
        return write_csv(path, self.columns, self.data)
