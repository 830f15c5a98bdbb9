"""The matrix exponential with NumPy only: scaling and squaring with Padé approximants.

The plant's exact step is the exponential of its system matrix augmented by the inputs'
polynomial (at initialisation, for each step size, and on the exact solution at located contact
changes). This is Higham's algorithm (SIAM J. Matrix Anal. Appl. 26, 2005: Padé degree 3, 5, 7, 9
or 13 by the 1-norm, then scaling and squaring), which scipy.linalg.expm refines, written out so
that the plant's FMU needs NumPy and no SciPy (143 MB); tests/test_cores.py holds it to SciPy's
within 1e-12 relative on the plant's matrices and random ones.
"""

from __future__ import annotations

import math

import numpy as np

# Padé coefficients b_0 .. b_m of degree m, and the largest 1-norm for which degree m is accurate to
# double precision (Higham 2005, Table 2.3).
_PADE = {
    3: (120.0, 60.0, 12.0, 1.0),
    5: (30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0),
    7: (17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0),
    9: (17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0, 2162160.0, 110880.0, 3960.0, 90.0,
        1.0),
    13: (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0, 129060195264000.0,
         10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0, 40840800.0, 960960.0, 16380.0, 182.0, 1.0),
}
_THETA = {3: 1.495585217958292e-2, 5: 2.539398330063230e-1, 7: 9.504178996162932e-1, 9: 2.097847961257068e0,
          13: 5.371920351148152e0}


def expm(a: np.ndarray) -> np.ndarray:
    """exp(a) of a square real matrix."""
    a = np.asarray(a, dtype=float)
    norm = float(np.max(np.sum(np.abs(a), axis=0))) if a.size else 0.0
    for degree in (3, 5, 7, 9):
        if norm <= _THETA[degree]:
            return _pade(a, degree)
    squarings = max(0, math.ceil(math.log2(norm / _THETA[13]))) if norm > 0.0 else 0
    result = _pade(a / 2.0 ** squarings, 13)
    for _ in range(squarings):
        result = result @ result
    return result


def _pade(a: np.ndarray, degree: int) -> np.ndarray:
    """The [degree/degree] Padé approximant of exp(a): (V - U)^-1 (V + U)."""
    b = _PADE[degree]
    identity = np.eye(a.shape[0])
    a2 = a @ a
    if degree < 13:
        powers = [identity, a2]
        while len(powers) <= degree // 2:
            powers.append(powers[-1] @ a2)
        u = a @ sum(b[2 * k + 1] * powers[k] for k in range(degree // 2 + 1))
        v = sum(b[2 * k] * powers[k] for k in range(degree // 2 + 1))
    else:
        a4 = a2 @ a2
        a6 = a2 @ a4
        u = a @ (a6 @ (b[13] * a6 + b[11] * a4 + b[9] * a2) + b[7] * a6 + b[5] * a4 + b[3] * a2 + b[1] * identity)
        v = a6 @ (b[12] * a6 + b[10] * a4 + b[8] * a2) + b[6] * a6 + b[4] * a4 + b[2] * a2 + b[0] * identity
    return np.linalg.solve(v - u, v + u)
