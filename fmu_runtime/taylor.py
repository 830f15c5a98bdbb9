"""The polynomial an input follows over a communication step, and what the step's pieces need of it.

With input derivatives set (fmi2SetRealInputDerivatives) a component takes an input over the
step as ``x(s) = c0 + c1 s + c2 s^2 / 2`` of the time ``s`` since the step began. The plant holds
the coefficients of all its inputs as arrays, the actuator as floats: these work on either.

Bundled into every FMU: it imports nothing.
"""

from __future__ import annotations


def taylor_value(c0, c1, c2, s):
    """c0 + c1 s + c2 s^2 / 2."""
    return c0 + s * (c1 + 0.5 * s * c2)


def shifted(c0, c1, c2, s) -> tuple:
    """(c0, c1, c2) of the same polynomial re-expanded ``s`` seconds later."""
    return taylor_value(c0, c1, c2, s), c1 + s * c2, c2
