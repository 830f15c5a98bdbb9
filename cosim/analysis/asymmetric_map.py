"""How far an asymmetric actuator can cut J, over a map of the ch. IV gains (C3, C6).

The thesis's ch. V found G_neg = 415, G_pos = 710 lb/mA against a symmetric 360 and read
-33 % of J = integral of x2''^2 dt for +4 in road steps and -17 % for -4 in. Whether any
loop of this model reaches that depends on the wheel-velocity and deflection gains C3 and
C6 it starts from, so this module maps, for each (C3, C6) of a grid (the other gains as
in the base configuration):

* J(+4 in) and J(-4 in) of the symmetric actuator, and the linear loop's gain margin;
* the (G_neg, G_pos) that minimise J(+4 in) + J(-4 in), the thesis's criterion, with the
  two J changes it gives and its gain ratio G_pos / G_neg;
* the least J(+4 in) that any (G_neg, G_pos) reaches, the most the thesis's +4 in figure
  could have been.

The runs are the ch. V road steps with tire lift-off, as the FMUs run them, integrated here
as one vectorised hybrid ODE: every candidate of every cell advances together by classic
Runge-Kutta steps (the state's right-hand side is continuous: lift-off clips the tire force
at -(M1 + M2) g, the asymmetric gain is G_pos i for i > 0 and G_neg i below, the force
limits hold the force). That is what makes a map of tens of thousands of runs take seconds;
:func:`check_against_fmus` measures its J against the co-simulated FMUs, and the report
quotes that difference. The thesis's analog limits (its appendix: |F| <= 2000 lb,
|F'| <= 41,500 lb/s) are an option (``ANALOG_LIMITS``).

The search over (G_neg, G_pos) is a grid of factors on G (``FACTORS``), then ``REFINE``
finer grids around the best point of each criterion. A candidate whose loop diverges
(a state beyond 1 m or not finite) is unstable and has J = inf.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from cosim.analysis.chapter5 import STEP_TIME, STOP_TIME, asymmetric_overrides, gain_margin, simulate_step
from cosim.analysis.defaults import MAP_C3, MAP_C6
from cosim.analysis.linear import LinearModel, LinearParameters
from cosim.analysis.parallel import Engine, loaded_system
from cosim.analysis.study_cache import cached
from cosim.errors import ConfigurationError
from cosim.runtime.parameters import parameter_values
from fmu_runtime.declarations import INCH, LBF, LBF_PER_FT, LBF_PER_MA
from plant.quarter_car import STANDARD_GRAVITY

HEIGHT = 4 * INCH  # m: the thesis's +-4 in steps
INTEGRATION_STEP = 5e-4  # s: J within 0.2 % of the co-simulated FMUs' (check_against_fmus; quoted in the report)
FACTORS = np.geomspace(0.5, 2.0, 9)  # G_neg / G and G_pos / G of the coarse search (1 in the middle)
REFINE = 2  # finer 5 x 5 grids around each criterion's best point, each a third of the previous spacing
ANALOG_LIMITS = {"force": 2000 * LBF, "rate": 41500 * LBF}  # N, N/s: the thesis's analog computer scaling
DIVERGED = 1.0  # m: a displacement beyond this is a loop gone unstable
C3_GRID, C6_GRID = MAP_C3, MAP_C6  # lb s/ft, lb/ft (cosim.analysis.defaults)
_CACHE_VERSION = 2  # 2: one key scheme for the cached studies


@dataclass(frozen=True)
class Loop:
    """The linear loop's parameters (SI) and the static wheel load that lift-off releases."""

    parameters: LinearParameters
    weight: float  # N: (M1 + M2) g

    @classmethod
    def from_values(cls, values: dict) -> "Loop":
        """From a configuration's ``instance.variable`` values."""
        p = LinearModel.from_values(values).parameters
        return cls(p, (p.wheel_mass + p.body_mass) * values.get("plant.gravity", STANDARD_GRAVITY))

    @property
    def gain(self) -> float:
        """G [N/A]."""
        return self.parameters.gain


def road_step_j(loop: Loop, c3, c6, g_neg, g_pos, height: float, limits: dict | None = None,
                    step: float = INTEGRATION_STEP, duration: float = STOP_TIME - STEP_TIME) -> np.ndarray:
    """J = integral of x2''^2 dt [m2/s3] after a road step of ``height`` at rest, for every lane.

    ``c3``, ``c6`` [N s/m, N/m] and ``g_neg``, ``g_pos`` [N/A] broadcast to the lanes;
    ``limits`` (``force`` [N], ``rate`` [N/s]) bound |F| and |F'| like ANALOG_LIMITS.
    """
    c3, c6, g_neg, g_pos = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (c3, c6, g_neg, g_pos)))
    shape = c3.shape
    force_limit = limits["force"] if limits else math.inf
    rate_limit = limits["rate"] if limits else math.inf
    p = loop.parameters
    # The current's terms in the lane's gains; C2 x1'' and C4 x2'' enter through the accelerations.
    c3, c6, g_neg, g_pos = c3 / p.actuator_gain, c6 / p.actuator_gain, g_neg.ravel(), g_pos.ravel()
    c3, c6 = c3.ravel(), c6.ravel()

    def rates(x):
        x1, v1, x2, v2, f = x
        deflection = x1 - x2
        suspension = p.spring * deflection + p.damper * (v1 - v2)
        tire = np.maximum(p.tire * (height - x1), -loop.weight)  # the tire lifts off rather than pull
        a1 = (tire - suspension - f) / p.wheel_mass
        a2 = (suspension + f) / p.body_mass
        current = (p.c2 * a1 + p.c4 * a2 + p.c5 * v2) / p.actuator_gain + c3 * v1 - c6 * deflection
        target = -p.damping * (v2 - v1) + np.where(current >= 0.0, g_pos, g_neg) * current
        rate = np.clip((target - f) / p.time_constant, -rate_limit, rate_limit)
        rate = np.where(((f >= force_limit) & (rate > 0)) | ((f <= -force_limit) & (rate < 0)), 0.0, rate)
        return np.stack([v1, a1, v2, a2, rate]), a2

    x = np.zeros((5, c3.size))
    _, a2 = rates(x)
    total, previous = np.zeros(c3.size), a2 ** 2
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(round(duration / step)):
            k1, _ = rates(x)
            k2, _ = rates(x + 0.5 * step * k1)
            k3, _ = rates(x + 0.5 * step * k2)
            k4, _ = rates(x + step * k3)
            x = x + step / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            x[4] = np.clip(x[4], -force_limit, force_limit)
            _, a2 = rates(x)
            square = a2 ** 2
            total += 0.5 * step * (previous + square)
            previous = square
    diverged = ~np.isfinite(total) | ~np.all(np.isfinite(x), axis=0) | (np.abs(x[2]) > DIVERGED)
    return np.where(diverged, math.inf, total).reshape(shape)


@dataclass(frozen=True)
class Cell:
    """One (C3, C6) of the map; gains in lb/mA, J in m2/s3."""

    c3: float  # lb s/ft
    c6: float  # lb/ft
    gain_margin: float  # factor on G at which the linear loop turns unstable (0: unstable at G)
    symmetric: tuple[float, float]  # J(+4 in), J(-4 in) at G
    best: tuple[float, float]  # (G_neg, G_pos) minimising J(+4 in) + J(-4 in)
    best_j: tuple[float, float]  # their J(+4 in), J(-4 in)
    bump: tuple[float, float]  # (G_neg, G_pos) minimising J(+4 in) alone
    bump_j: float
    one_gain: float  # the one gain for both signs minimising J(+4 in) + J(-4 in)
    one_gain_j: tuple[float, float]

    @property
    def stable(self) -> bool:
        """Whether the loop is stable with the symmetric actuator at G."""
        return self.gain_margin > 1.0

    @property
    def asymmetry_gain(self) -> float:
        """How much the best two-gain actuator lowers J(+4 in) + J(-4 in) below the best one-gain one."""
        return sum(self.best_j) / sum(self.one_gain_j) - 1.0

    def change(self, index: int) -> float:
        """J change of the best (sum) actuator for +4 in (0) or -4 in (1) against the symmetric one at G
        (nan where that one is unstable)."""
        return self.best_j[index] / self.symmetric[index] - 1.0 if self.stable else math.nan

    @property
    def bump_change(self) -> float:
        return self.bump_j / self.symmetric[0] - 1.0 if self.stable else math.nan

    @property
    def ratio(self) -> float:
        return self.best[1] / self.best[0]


def _grid(centre: np.ndarray, spacing: float, symmetric: bool) -> np.ndarray:
    """Per cell, log-spaced factors around ``centre`` (cells x 2): a 5 x 5 grid, or 5 points along
    G_neg = G_pos; cells x n x 2."""
    offsets = np.exp(spacing * np.arange(-2, 3))
    if symmetric:
        steps = np.stack([offsets, offsets], axis=-1)
    else:
        neg, pos = np.meshgrid(offsets, offsets, indexing="ij")
        steps = np.stack([neg.ravel(), pos.ravel()], axis=-1)
    return centre[:, None, :] * steps[None]


# The searches of each cell: (G_neg, G_pos) for the sum and for +4 in alone, and one gain for both signs.
_SEARCHES = {"sum": (lambda j: j[..., 0] + j[..., 1], False), "bump": (lambda j: j[..., 0], False),
             "one_gain": (lambda j: j[..., 0] + j[..., 1], True)}


def map_cells(values: dict, cells: Sequence[tuple[float, float]], limits: dict | None = None,
              factors: np.ndarray = FACTORS, refine: int = REFINE) -> list[Cell]:
    """The map's cells at ``cells`` = [(C3 [lb s/ft], C6 [lb/ft]), ...], the rest from ``values``."""
    loop = Loop.from_values(values)
    c3, c6 = (np.array([cell[i] for cell in cells], dtype=float) * LBF_PER_FT for i in (0, 1))
    count, rows = len(c3), np.arange(len(c3))

    def evaluate(candidates: np.ndarray) -> np.ndarray:
        """J(+4 in) and J(-4 in) (last axis) of each cell's candidate factors (cells x n x 2)."""
        g_neg, g_pos = candidates[..., 0] * loop.gain, candidates[..., 1] * loop.gain
        return np.stack([road_step_j(loop, c3[:, None], c6[:, None], g_neg, g_pos, sign * HEIGHT, limits)
                         for sign in (1, -1)], axis=-1)

    neg, pos = np.meshgrid(factors, factors, indexing="ij")
    coarse = np.stack([neg.ravel(), pos.ravel()], axis=-1)
    candidates = np.broadcast_to(np.concatenate([np.ones((1, 2)), coarse]), (count, 1 + neg.size, 2))
    j = evaluate(candidates)  # the symmetric actuator at G first
    on_diagonal = np.concatenate([[True], coarse[:, 0] == coarse[:, 1]])
    best = {}
    for name, (cost_of, one_gain) in _SEARCHES.items():
        cost = np.where(on_diagonal, cost_of(j), np.inf) if one_gain else cost_of(j)
        index = np.argmin(cost, axis=1)
        best[name] = (candidates[rows, index], j[rows, index])
    spacing = math.log(factors[1] / factors[0])
    for _ in range(refine):
        spacing /= 3.0
        grids = {name: _grid(best[name][0], spacing, one_gain) for name, (_, one_gain) in _SEARCHES.items()}
        fine = np.concatenate(list(grids.values()), axis=1)
        j_fine = evaluate(fine)
        start = 0
        for name, (cost_of, _) in _SEARCHES.items():
            width = grids[name].shape[1]
            part, j_part = fine[:, start:start + width], j_fine[:, start:start + width]
            start += width
            index = np.argmin(cost_of(j_part), axis=1)
            better = cost_of(j_part)[rows, index] < cost_of(best[name][1])
            best[name] = (np.where(better[:, None], part[rows, index], best[name][0]),
                          np.where(better[:, None], j_part[rows, index], best[name][1]))
    gain = loop.gain / LBF_PER_MA  # lb/mA
    result = []
    for i, (cell_c3, cell_c6) in enumerate(cells):
        margin = gain_margin({**values, "controller.gain.wheel_velocity": cell_c3 * LBF_PER_FT,
                              "controller.gain.deflection": cell_c6 * LBF_PER_FT})
        found = {name: (tuple(float(f * gain) for f in best[name][0][i]), tuple(map(float, best[name][1][i])))
                 for name in _SEARCHES}
        result.append(Cell(float(cell_c3), float(cell_c6), float(margin), tuple(map(float, j[i, 0])),
                           *found["sum"], found["bump"][0], found["bump"][1][0], found["one_gain"][0][0],
                           found["one_gain"][1]))
    return result


def _row(system, item) -> list[Cell]:
    """One task of :func:`compute_map`: the cells of one C3."""
    configuration, c3, c6_values, limits = item
    return map_cells(parameter_values(system, configuration), [(c3, c6) for c6 in c6_values], limits)


def compute_map(ssp: Path, configuration: str, c3_values: Sequence[float] = C3_GRID,
                c6_values: Sequence[float] = C6_GRID, limits: dict | None = None, engine: Engine | None = None,
                cache: Path | None = None, progress: bool = True) -> list[Cell]:
    """The map over ``c3_values`` x ``c6_values`` (row-major), one task per C3 on ``engine``.

    The other parameters are those of ``configuration``; with ``cache`` (a folder) a map of the
    same parameters and settings is read back instead of computed.

    Raises:
        ConfigurationError: unless each grid is finite, ascending and evenly spaced (the plot's cells).
    """
    for name, grid in (("C3", c3_values), ("C6", c6_values)):
        steps = {round(b - a, 9) for a, b in zip(grid, grid[1:])}
        if not grid or len(steps) > 1 or any(step <= 0 for step in steps) or not all(map(math.isfinite, grid)):
            raise ConfigurationError(f"{name} grid {' '.join(f'{v:g}' for v in grid)}: expected finite values, "
                                     "ascending and evenly spaced")
    values = parameter_values(loaded_system(ssp), configuration)  # the SSP the in-process engine runs too
    settings = {"version": _CACHE_VERSION, "values": sorted(values.items()), "c3": list(c3_values),
                "c6": list(c6_values), "limits": limits, "factors": [float(f) for f in FACTORS], "refine": REFINE,
                "step": INTEGRATION_STEP, "height": HEIGHT, "stop": STOP_TIME, "start": STEP_TIME}
    items = [(configuration, float(c3), tuple(float(c) for c in c6_values), limits) for c3 in c3_values]

    def run() -> list[Cell]:
        rows = (engine or Engine(1)).map(_row, ssp, items, unit="row", description="asymmetric-actuator map",
                                         progress=progress)
        return [cell for row in rows for cell in row]
    return cached(cache, "asymmetric_map", settings, run, lambda cells: [asdict(cell) for cell in cells],
                  lambda data: [Cell(**{k: tuple(v) if isinstance(v, list) else v for k, v in cell.items()})
                                for cell in data])


def check_against_fmus(system, configuration: str, cell: Cell) -> float:
    """Largest relative difference of this module's J from the co-simulated FMUs' at ``cell``'s
    best actuator, over the +4 in and -4 in steps."""
    overrides = {"controller.gain.wheel_velocity": cell.c3 * LBF_PER_FT,
                 "controller.gain.deflection": cell.c6 * LBF_PER_FT,
                 **asymmetric_overrides(cell.best[0] * LBF_PER_MA, cell.best[1] * LBF_PER_MA)}
    worst = 0.0
    for index, sign in enumerate((1, -1)):
        run = simulate_step(system, configuration, sign * HEIGHT, overrides=overrides)
        cosimulated = run.metrics.integral_square_body_acceleration
        worst = max(worst, abs(cell.best_j[index] / cosimulated - 1.0))
    return worst
