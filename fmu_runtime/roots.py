"""A root of a scalar function in a bracket, by Brent's method, with the standard library only.

The plant locates the tire's contact changes and the linear actuator the force's arrival at a
limit on their exact solutions: a bracketed root to about the last bit. This is the algorithm of
scipy.optimize.brentq (Brent 1973, as in netlib's zeroin), written out so that an FMU that needs
nothing else carries no SciPy (143 MB); tests/test_cores.py holds it to SciPy's within 1e-14.

Bundled into every FMU: it imports nothing but ``math``.
"""

from __future__ import annotations

import math
from typing import Callable

EPSILON = 2.220446049250313e-16  # the spacing of doubles at 1.0


def brentq(function: Callable[[float], float], low: float, high: float, xtol: float = 2e-12,
           rtol: float = 4 * EPSILON, maxiter: int = 100) -> float:
    """A root of ``function`` in [low, high], where it changes sign, within xtol + rtol |x|.

    Raises:
        ValueError: if the function has the same sign at both ends, or a tolerance is too small.
        RuntimeError: if ``maxiter`` iterations do not converge.
    """
    if not xtol > 0.0 or rtol < 4 * EPSILON:
        raise ValueError(f"xtol = {xtol!r} must be positive and rtol = {rtol!r} at least {4 * EPSILON!r}")
    previous, current = low, high
    f_previous, f_current = function(previous), function(current)
    if f_previous == 0.0:
        return previous
    if f_current == 0.0:
        return current
    if math.copysign(1.0, f_previous) == math.copysign(1.0, f_current):
        raise ValueError(f"f({low!r}) = {f_previous!r} and f({high!r}) = {f_current!r} have the same sign")
    block = f_block = step = previous_step = 0.0
    for _ in range(maxiter):
        if f_previous != 0.0 and f_current != 0.0 and \
                math.copysign(1.0, f_previous) != math.copysign(1.0, f_current):
            block, f_block = previous, f_previous
            previous_step = step = current - previous
        if abs(f_block) < abs(f_current):  # keep the better end as the current one
            previous, current, block = current, block, current
            f_previous, f_current, f_block = f_current, f_block, f_current
        delta = (xtol + rtol * abs(current)) / 2.0
        bisection = (block - current) / 2.0
        if f_current == 0.0 or abs(bisection) < delta:
            return current
        if abs(previous_step) > delta and abs(f_current) < abs(f_previous):
            if previous == block:  # secant
                trial = -f_current * (current - previous) / (f_current - f_previous)
            else:  # inverse quadratic interpolation
                d_previous = (f_previous - f_current) / (previous - current)
                d_block = (f_block - f_current) / (block - current)
                trial = -f_current * (f_block * d_block - f_previous * d_previous) / (
                    d_block * d_previous * (f_block - f_previous))
            if 2.0 * abs(trial) < min(abs(previous_step), 3.0 * abs(bisection) - delta):
                previous_step, step = step, trial  # a good short step
            else:
                previous_step = step = bisection
        else:
            previous_step = step = bisection
        previous, f_previous = current, f_current
        current += step if abs(step) > delta else (delta if bisection > 0.0 else -delta)
        f_current = function(current)
    raise RuntimeError(f"no root found within {maxiter} iterations in [{low!r}, {high!r}]")
