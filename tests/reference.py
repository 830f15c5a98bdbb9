"""Independent references, written from SPEC.md alone (no code shared with the cores).

* :func:`monolithic_step`: the whole closed loop (quarter car, eq. 4.4 actuator, linear
  feedback) as one ODE, solved by scipy at tight tolerance, for a road step.
* :func:`passive_body_response`: the corrected eq. 2.4, |X2/X0| of the passive car.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp


def _closed_loop(p: dict[str, float]):
    """The closed loop's right-hand side f(state, road), state = [x1, x1', x2, x2', F]."""
    m1, m2 = p["plant.wheel.mass"], p["plant.body.mass"]
    k1, k2, b = p["plant.tire.stiffness"], p["plant.spring.stiffness"], p["plant.damper.damping"]
    tau, c1, g = p["actuator.time_constant"], p["actuator.damping"], p["actuator.gain"]
    c2, c3 = p["controller.gain.wheel_acceleration"], p["controller.gain.wheel_velocity"]
    c4, c5 = p["controller.gain.body_acceleration"], p["controller.gain.body_velocity"]
    c6, g_nom = p["controller.gain.deflection"], p["controller.actuator_gain"]

    def accelerations(state, road):
        x1, v1, x2, v2, force = state
        suspension = k2 * (x1 - x2) + b * (v1 - v2)
        return (k1 * (road - x1) - suspension - force) / m1, (suspension + force) / m2

    def rhs(state, road):
        x1, v1, x2, v2, force = state
        a1, a2 = accelerations(state, road)
        current = (c2 * a1 + c3 * v1 + c4 * a2 + c5 * v2 - c6 * (x1 - x2)) / g_nom
        return np.array([v1, a1, v2, a2, (-c1 * (v2 - v1) + g * current - force) / tau])

    return rhs, accelerations


def closed_loop_matrices(p: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """A, B of the linear closed loop (columns of the linear right-hand side)."""
    rhs, _ = _closed_loop(p)
    a = np.column_stack([rhs(unit, 0.0) for unit in np.eye(5)])
    return a, rhs(np.zeros(5), 1.0)[:, None]


def monolithic_step(p: dict[str, float], height: float, step_time: float, times: np.ndarray) -> dict[str, np.ndarray]:
    """Body/wheel displacement and acceleration for a road step, at ``times``.

    ``p`` holds ``instance.variable`` SI values as in the SSP's parameter sets.
    """
    rhs, accelerations = _closed_loop(p)

    out = {name: np.zeros_like(times) for name in ("wheel.z", "wheel.a", "body.z", "body.a")}
    after = times >= step_time - 1e-12
    solution = solve_ivp(lambda t, x: rhs(x, height), (step_time, times[-1]), np.zeros(5), method="DOP853",
                         rtol=1e-11, atol=1e-13, dense_output=True)
    states = solution.sol(times[after])
    a1, a2 = accelerations(states, height)
    out["wheel.z"][after], out["body.z"][after] = states[0], states[2]
    out["wheel.a"][after], out["body.a"][after] = a1, a2
    return out


def passive_body_response(p: dict[str, float], omega: np.ndarray) -> np.ndarray:
    """|X2/X0| of the passive quarter car at ``omega`` [rad/s], eq. 2.4 corrected (SPEC 5.1-5.2)."""
    m1, m2 = p["plant.wheel.mass"], p["plant.body.mass"]
    k1, k2, b = p["plant.tire.stiffness"], p["plant.spring.stiffness"], p["plant.damper.damping"]
    s = 1j * np.asarray(omega, dtype=float)
    numerator = k1 * (b * s + k2)
    denominator = (m1 * m2 * s**4 + (m1 + m2) * b * s**3 + (m1 * k2 + m2 * k1 + m2 * k2) * s**2
                   + b * k1 * s + k1 * k2)
    return np.abs(numerator / denominator)
