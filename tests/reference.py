"""Independent references, written from SPEC.md alone (no code shared with the cores).

* :func:`monolithic_step`: the whole closed loop (quarter car, eq. 4.4 actuator, linear
  feedback) as one ODE, solved by scipy at tight tolerance, for a road step.
* :func:`hybrid_step`: the same loop with the ch. V nonlinearities (tire lift-off,
  asymmetric actuator gains, force limits) as a hybrid system: each mode integrated
  by DOP853 until scipy's event location finds the next mode change.
* :func:`passive_body_response`: the corrected eq. 2.4, |X2/X0| of the passive car.
* :func:`iso8608_displacement_psd`: ISO 8608's road classes, G_d(n0) as the standard's table gives
  them.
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


def hybrid_step(p: dict[str, float], height: float, step_time: float, times: np.ndarray) -> dict[str, np.ndarray]:
    """Like :func:`monolithic_step`, with lift-off (``plant.tire.liftoff``), G(i) and force limits.

    Modes: tire in contact or airborne; actuator force free, held at F_max or at F_min.
    Also returns ``tire.contact`` and ``actuator.force``.
    """
    m1, m2 = p["plant.wheel.mass"], p["plant.body.mass"]
    k1, k2, b = p["plant.tire.stiffness"], p["plant.spring.stiffness"], p["plant.damper.damping"]
    liftoff = bool(p.get("plant.tire.liftoff", False))
    weight = (m1 + m2) * p.get("plant.gravity", 9.80665)
    tau, c1, g = p["actuator.time_constant"], p["actuator.damping"], p["actuator.gain"]
    g_pos = p.get("actuator.gain_positive", 0.0) or g
    g_neg = p.get("actuator.gain_negative", 0.0) or g
    f_max, f_min = p.get("actuator.force_max", 1e9), p.get("actuator.force_min", -1e9)
    c2, c3 = p["controller.gain.wheel_acceleration"], p["controller.gain.wheel_velocity"]
    c4, c5 = p["controller.gain.body_acceleration"], p["controller.gain.body_velocity"]
    c6, g_nom = p["controller.gain.deflection"], p["controller.actuator_gain"]

    def load(x):
        return weight + k1 * (height - x[0])

    def accelerations(x, contact):
        x1, v1, x2, v2, force = x
        suspension = k2 * (x1 - x2) + b * (v1 - v2)
        tire = k1 * (height - x1) if contact else -weight
        return (tire - suspension - force) / m1, (suspension + force) / m2

    def target(x, contact):
        x1, v1, x2, v2, force = x
        a1, a2 = accelerations(x, contact)
        current = (c2 * a1 + c3 * v1 + c4 * a2 + c5 * v2 - c6 * (x1 - x2)) / g_nom
        return -c1 * (v2 - v1) + (g_pos if current >= 0 else g_neg) * current

    def rhs(x, contact, saturated):
        a1, a2 = accelerations(x, contact)
        rate = 0.0 if saturated else (target(x, contact) - x[4]) / tau
        return np.array([x[1], a1, x[3], a2, rate])

    def events(contact, saturated):
        """(function, direction, new mode) of each way out of the mode."""
        found = []
        if liftoff:
            found.append((lambda t, x: load(x), -1 if contact else 1, (not contact, saturated)))
        if saturated == 0:
            found += [(lambda t, x: x[4] - f_max, 1, (contact, 1)), (lambda t, x: x[4] - f_min, -1, (contact, -1))]
        else:
            limit = f_max if saturated > 0 else f_min
            found.append((lambda t, x: target(x, contact) - limit, -saturated, (contact, 0)))
        return found

    mode = (not liftoff or load(np.zeros(5)) > 0, 0)
    t, x, segments = step_time, np.zeros(5), []
    while t < times[-1]:
        candidates = events(*mode)
        functions = []
        for function, direction, _ in candidates:
            function.terminal, function.direction = True, direction
            functions.append(function)
        solution = solve_ivp(lambda _, y: rhs(y, *mode), (t, times[-1]), x, method="DOP853", rtol=1e-11,
                             atol=1e-13, dense_output=True, events=functions)
        segments.append((t, solution.t[-1], solution.sol, mode))
        if solution.status != 1:
            break
        fired = next(i for i, hit in enumerate(solution.t_events) if hit.size)
        t, x, mode = solution.t[-1], solution.y[:, -1].copy(), candidates[fired][2]
        if mode[1]:
            x[4] = f_max if mode[1] > 0 else f_min

    names = ("wheel.z", "wheel.a", "body.z", "body.a", "tire.contact", "actuator.force")
    out = {name: np.zeros_like(times) for name in names}
    out["tire.contact"][:] = 1.0
    for begin, end, dense, (contact, _) in segments:
        inside = (times >= begin - 1e-12) & (times <= end + 1e-12)
        if not inside.any():
            continue
        states = np.column_stack([dense(time) for time in times[inside]])
        a1, a2 = accelerations(states, contact)
        out["wheel.z"][inside], out["body.z"][inside], out["actuator.force"][inside] = states[0], states[2], states[4]
        out["wheel.a"][inside], out["body.a"][inside] = a1, a2
        out["tire.contact"][inside] = 1.0 if contact else 0.0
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


def hydraulic_step(p: dict[str, float], height: float, step_time: float, times: np.ndarray) -> dict[str, np.ndarray]:
    """Like :func:`monolithic_step` with the ch. III HydraulicActuator in the loop: states
    [x1, x1', x2, x2', pA, pB] as one stiff ODE (Radau at tight tolerance). The chamber
    equations are the core's own right-hand side (this reference checks the coupling, not
    the hydraulics); a chamber at zero absolute pressure cannot fall further."""
    from actuator.hydraulic_actuator import HydraulicActuator, HydraulicActuatorParameters
    from fmu_runtime.declarations import from_fmi_values

    values = {k.partition(".")[2]: v for k, v in p.items() if k.startswith("actuator.")}
    actuator = HydraulicActuator(from_fmi_values(HydraulicActuatorParameters, values))
    area = actuator.parameters.ram_area
    m1, m2 = p["plant.wheel.mass"], p["plant.body.mass"]
    k1, k2, b = p["plant.tire.stiffness"], p["plant.spring.stiffness"], p["plant.damper.damping"]
    c2, c3 = p["controller.gain.wheel_acceleration"], p["controller.gain.wheel_velocity"]
    c4, c5 = p["controller.gain.body_acceleration"], p["controller.gain.body_velocity"]
    c6, g_nom = p["controller.gain.deflection"], p["controller.actuator_gain"]

    def accelerations(x):
        x1, v1, x2, v2, pa, pb = x
        force = area * (pa - pb)
        suspension = k2 * (x1 - x2) + b * (v1 - v2)
        return (k1 * (height - x1) - suspension - force) / m1, (suspension + force) / m2

    def rhs(_, x):
        x1, v1, x2, v2, pa, pb = x
        a1, a2 = accelerations(x)
        current = (c2 * a1 + c3 * v1 + c4 * a2 + c5 * v2 - c6 * (x1 - x2)) / g_nom
        (ra, rb), _ = actuator._rates(actuator.spool_position(current), v2 - v1, max(pa, 0.0), max(pb, 0.0))
        return [v1, a1, v2, a2, 0.0 if pa <= 0.0 and ra < 0.0 else ra, 0.0 if pb <= 0.0 and rb < 0.0 else rb]

    centre = 0.5 * (actuator.parameters.supply_pressure + actuator.parameters.return_pressure)
    start = np.array([0.0, 0.0, 0.0, 0.0, centre, centre])
    scale = np.array([1e-12, 1e-10, 1e-12, 1e-10, 1e-3, 1e-3])
    solution = solve_ivp(rhs, (step_time, times[-1]), start, method="Radau", rtol=1e-10, atol=scale, dense_output=True)
    out = {name: np.zeros_like(times) for name in ("wheel.z", "wheel.a", "body.z", "body.a", "actuator.force")}
    after = times >= step_time - 1e-12
    states = solution.sol(times[after])
    a1, a2 = accelerations(states)
    out["wheel.z"][after], out["body.z"][after] = states[0], states[2]
    out["wheel.a"][after], out["body.a"][after] = a1, a2
    out["actuator.force"][after] = area * (states[4] - states[5])
    return out


# ISO 8608:2016, Table 3 (displacement PSD of the road classes, geometric means, waviness w = 2):
# G_d(n0) in 10^-6 m^3 at n0 = 0.1 cycles/m, over the classification's band 0.011 to 2.83 cycles/m.
ISO8608_TABLE = {"A": 16, "B": 64, "C": 256, "D": 1024, "E": 4096, "F": 16384, "G": 65536, "H": 262144}
ISO8608_N0, ISO8608_RANGE = 0.1, (0.011, 2.83)


def iso8608_displacement_psd(n, road_class: str):
    """G_d(n) = G_d(n0) (n / n0)^-2 [m^3] of ``road_class`` at spatial frequencies ``n`` [cycles/m]."""
    return ISO8608_TABLE[road_class] * 1e-6 * (np.asarray(n, dtype=float) / ISO8608_N0) ** -2.0
