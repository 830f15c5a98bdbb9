"""Electrohydraulic actuator, the physical model of thesis ch. III (eqs. 3.1-3.15).

A solenoid moves the spool of a four-way open-centre (underlapped) valve, x = k0 i,
limited to |x| <= x_max. Four metering edges of port width w and underlap U join the
supply pressure Ps, the ram chambers A and B and the return Pr; each passes the orifice
flow of eq. 3.1, q = Cd a sqrt(2 dP / rho), through the open area

    a1 = w max(U + x, 0)   supply -> A        a2 = w max(U - x, 0)   A -> return
    a3 = w max(U - x, 0)   supply -> B        a4 = w max(U + x, 0)   B -> return

Chamber A extends the ram (pushes the body up and the wheel down). Each chamber holds a
compressible volume V of bulk modulus beta (eqs. 3.6-3.8) and leaks L (pA - pB) across
the piston (eq. 3.9); stroke velocity Y' displaces A Y' (eq. 3.10):

    pA' = beta / V (q1 - q2 - A Y' - L (pA - pB))
    pB' = beta / V (q3 - q4 + A Y' + L (pA - pB))
    F = A (pA - pB)                                   (eq. 3.13)

Pressures are absolute. A chamber cannot fall below zero absolute pressure: there the
fluid cavitates and the pressure stays at zero until flow refills it. The orifice law is
regularised as dP / (dP^2 + p_t^2)^(1/4) with p_t = 1e-4 (Ps - Pr), which is sqrt(|dP|)
except within a few kPa of zero pressure drop, where the conductance would be infinite.

Linearised at the centre (x = 0, pA = pB = (Ps + Pr)/2) this is eq. 3.14 with the
equivalent volume V/2 of the load pressure: Cx = 2 Cd w sqrt(dPs / rho),
Cp = Cd w U / sqrt(rho dPs) (dPs = Ps - Pr), and eqs. 4.5-4.7 give
tau = V / (2 beta (L + Cp)), C1 = A^2 / (L + Cp), G = Cx A k0 / (L + Cp).

Integration: the chamber pressures are stiff where an orifice's pressure drop is small
(its conductance grows without bound) and where cavitation starts, so each
communication step is split into sub-steps of at most ``solver.max_step`` and advanced by
the L-stable second-order Rosenbrock method ROS2 with the exact 2x2 Jacobian. The
inputs are held, or the quadratics of their input derivatives evaluated at each
stage's time (ROS2 keeps its order for any Jacobian, so time enters only through f).

The actuator reports der(force) = A (pA' - pB') and der(der(force)) for the current inputs
and their derivatives, from the same right-hand side and its Jacobian.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fmu_runtime.declarations import INCH, OUTPUT, Variable, parameter, validate_fields
from fmu_runtime.errors import ParameterError

# What this actuator reports besides the shared connectors (actuator.connectors)
HYDRAULIC_OUTPUTS = (
    Variable("pressure", OUTPUT, "Pa", "Load pressure pA - pB across the ram (F = A (pA - pB))"),
    Variable("flow", OUTPUT, "m3/s", "Valve load flow into chamber A, q1 - q2 (eq. 3.5's q), at the spool of "
             "the last step's end"),
    Variable("supply.flow", OUTPUT, "m3/s", "Flow drawn from the supply, q1 + q3, at the spool of the last "
             "step's end"),
    Variable("spool.position", OUTPUT, "m", "Spool displacement x = k0 i within its travel, at the end of the "
             "last step"),
)

_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)  # ROS2 (Verwer et al. 1999): L-stable, second order
_TRANSITION = 1e-4  # regularisation pressure of the orifice law, as a fraction of Ps - Pr


@dataclass(frozen=True)
class HydraulicActuatorParameters:
    """Physical parameters (SI); the defaults are sized to the thesis's ch. IV actuator
    (tau = 1.2 ms, C1 = 84 lb s/ft, G = 360 lb/mA) by ``suspension size-actuator``."""

    ram_area: float = parameter("ram.area", 1.0 * INCH ** 2, "m2", "Effective ram area (A)",
                                minimum=0.0, maximum=1.0, exclusive=True)
    chamber_volume: float = parameter("chamber.volume", 0.0011408364943965741, "m3",
                                      "Compressible fluid volume of each chamber (V)", minimum=0.0,
                                      maximum=1.0, exclusive=True)
    bulk_modulus: float = parameter("fluid.bulk_modulus", 1.4e9, "Pa", "Effective bulk modulus (beta)",
                                    minimum=0.0, maximum=1e11, exclusive=True)
    density: float = parameter("fluid.density", 850.0, "kg/m3", "Fluid density (rho)", minimum=0.0,
                               maximum=2e4, exclusive=True)
    discharge_coefficient: float = parameter("valve.discharge_coefficient", 0.61, "1",
                                             "Orifice discharge coefficient (Cd)", minimum=0.0, maximum=1.0,
                                             exclusive=True)
    port_width: float = parameter("valve.port_width", 0.26489119521528, "m",
                                  "Metering port width (w), all ports of an edge", minimum=0.0, maximum=10.0,
                                  exclusive=True)
    underlap: float = parameter("valve.underlap", 0.00022922408658626538, "m", "Spool underlap per edge (U)",
                                minimum=0.0, maximum=0.01, exclusive=True)
    spool_travel: float = parameter("spool.travel", 0.015 * INCH, "m", "Spool travel limit |x| <= x_max",
                                    minimum=0.0, maximum=0.01, exclusive=True)
    solenoid_gain: float = parameter("solenoid.gain", 0.0008 * INCH * 1000.0, "m/A", "Solenoid gain (k0)",
                                     minimum=0.0, maximum=1.0, exclusive=True)
    supply_pressure: float = parameter("pressure.supply", 14.1e6, "Pa", "Supply pressure, absolute (Ps)",
                                       minimum=0.0, maximum=1e9, exclusive=True)
    return_pressure: float = parameter("pressure.return", 1.0e5, "Pa", "Return pressure, absolute (Pr)",
                                       minimum=0.0, maximum=1e9)
    leakage: float = parameter("leakage", 0.0, "m3/(s.Pa)", "Leakage across the piston (L)", minimum=0.0,
                               maximum=1e-6)
    max_step: float = parameter("solver.max_step", 1e-4, "s", "Longest integration sub-step", minimum=0.0,
                                maximum=0.01, exclusive=True)

    def __post_init__(self):
        validate_fields(self)
        if not self.return_pressure < self.supply_pressure:
            raise ParameterError([("pressure.return", self.return_pressure,
                                       f"a pressure below pressure.supply = {self.supply_pressure!r} Pa")])

    def linearised(self) -> dict[str, float]:
        """Cx, Cp and the eq. 4.5-4.7 equivalents tau, C1, G at the centre (SI)."""
        drop = self.supply_pressure - self.return_pressure
        cx = 2.0 * self.discharge_coefficient * self.port_width * math.sqrt(drop / self.density)
        cp = self.discharge_coefficient * self.port_width * self.underlap / math.sqrt(self.density * drop)
        total = self.leakage + cp
        return {"flow_gain": cx, "pressure_coefficient": cp,
                "time_constant": self.chamber_volume / (2.0 * self.bulk_modulus * total),
                "damping": self.ram_area ** 2 / total,
                "gain": cx * self.ram_area * self.solenoid_gain / total}


class HydraulicActuator:
    """Chamber pressures of the ram and their step for held current and stroke velocity."""

    def __init__(self, parameters: HydraulicActuatorParameters):
        self.parameters = parameters
        centre = 0.5 * (parameters.supply_pressure + parameters.return_pressure)
        self.pressures = (centre, centre)
        self.spool = 0.0
        self._stroke_velocity = 0.0
        self._transition = _TRANSITION * (parameters.supply_pressure - parameters.return_pressure)
        self._orifice = parameters.discharge_coefficient * math.sqrt(2.0 / parameters.density)
        self._stiffness = parameters.bulk_modulus / parameters.chamber_volume

    def spool_position(self, current: float) -> float:
        """x = k0 i within the spool travel [m]."""
        travel = self.parameters.spool_travel
        return min(max(self.parameters.solenoid_gain * current, -travel), travel)

    def _flow(self, area: float, drop: float) -> tuple[float, float]:
        """Regularised orifice flow through ``area`` for ``drop`` [Pa], and d flow / d drop."""
        if area <= 0.0:
            return 0.0, 0.0
        square = drop * drop + self._transition ** 2
        root = square ** 0.25
        return (self._orifice * area * drop / root,
                self._orifice * area * (0.5 * drop * drop + self._transition ** 2) / (square * root))

    def valve_flows(self, spool: float, pressure_a: float, pressure_b: float):
        """(q1, q2, q3, q4) and their derivatives by pA and pB of the four metering edges."""
        p = self.parameters
        opening, closing = p.port_width * max(p.underlap + spool, 0.0), p.port_width * max(p.underlap - spool, 0.0)
        q1, d1 = self._flow(opening, p.supply_pressure - pressure_a)
        q2, d2 = self._flow(closing, pressure_a - p.return_pressure)
        q3, d3 = self._flow(closing, p.supply_pressure - pressure_b)
        q4, d4 = self._flow(opening, pressure_b - p.return_pressure)
        return (q1, q2, q3, q4), (d1, d2, d3, d4)

    def _rates(self, spool: float, stroke_velocity: float, pressure_a: float, pressure_b: float):
        """(pA', pB') and their Jacobian ((dA/dpA, dA/dpB), (dB/dpA, dB/dpB))."""
        p = self.parameters
        (q1, q2, q3, q4), (d1, d2, d3, d4) = self.valve_flows(spool, pressure_a, pressure_b)
        displaced = p.ram_area * stroke_velocity
        leak = p.leakage * (pressure_a - pressure_b)
        k = self._stiffness
        rate_a = k * (q1 - q2 - displaced - leak)
        rate_b = k * (q3 - q4 + displaced + leak)
        jacobian = ((k * (-d1 - d2 - p.leakage), k * p.leakage), (k * p.leakage, k * (-d3 - d4 - p.leakage)))
        return (rate_a, rate_b), jacobian

    def get_state(self) -> dict:
        """The complete internal state as plain floats."""
        return {"pressures": list(self.pressures), "spool": self.spool, "stroke_velocity": self._stroke_velocity}

    def set_state(self, state: dict) -> None:
        self.pressures = tuple(float(p) for p in state["pressures"])
        self.spool = float(state["spool"])
        self._stroke_velocity = float(state["stroke_velocity"])

    def step(self, current: float, stroke_velocity: float, step_size: float,
             current_rates: tuple[float, float] = (0.0, 0.0), velocity_rates: tuple[float, float] = (0.0, 0.0)) -> None:
        """Advance the chamber pressures over ``step_size`` seconds for the inputs
        u + r s + q s^2 / 2 with ``*_rates`` = (r, q); held inputs by default."""
        count = max(1, math.ceil(step_size / self.parameters.max_step - 1e-9))
        h = step_size / count
        (ir, iq), (vr, vq) = current_rates, velocity_rates

        def inputs(s: float) -> tuple[float, float]:
            return (self.spool_position(current + s * (ir + 0.5 * s * iq)),
                    stroke_velocity + s * (vr + 0.5 * s * vq))

        pressure_a, pressure_b = self.pressures
        stage = inputs(0.0)
        for n in range(count):
            end = inputs((n + 1) * h)
            pressure_a, pressure_b = self._ros2(stage, end, pressure_a, pressure_b, h)
            stage = end
        self.spool, self._stroke_velocity = stage
        self.pressures = (pressure_a, pressure_b)

    def _ros2(self, begin: tuple[float, float], end: tuple[float, float], pressure_a: float, pressure_b: float,
              h: float):
        """One ROS2 step; ``begin`` and ``end`` are (spool, stroke velocity) at its two stages."""
        (fa, fb), ((jaa, jab), (jba, jbb)) = self._rates(*begin, pressure_a, pressure_b)
        # (I - gamma h J) is the same for both stages: solve 2x2 by Cramer's rule.
        m11, m12, m21, m22 = 1.0 - _GAMMA * h * jaa, -_GAMMA * h * jab, -_GAMMA * h * jba, 1.0 - _GAMMA * h * jbb
        determinant = m11 * m22 - m12 * m21
        k1a, k1b = (m22 * fa - m12 * fb) / determinant, (m11 * fb - m21 * fa) / determinant
        (ga, gb), _ = self._rates(*end, max(pressure_a + h * k1a, 0.0), max(pressure_b + h * k1b, 0.0))
        ra, rb = ga - 2.0 * k1a, gb - 2.0 * k1b
        k2a, k2b = (m22 * ra - m12 * rb) / determinant, (m11 * rb - m21 * ra) / determinant
        # Zero absolute pressure is the floor: below it the fluid cavitates.
        return (max(pressure_a + h * (1.5 * k1a + 0.5 * k2a), 0.0),
                max(pressure_b + h * (1.5 * k1b + 0.5 * k2b), 0.0))

    def force_derivatives(self, current: float, stroke_velocity: float, current_rate: float,
                          stroke_acceleration: float) -> tuple[float, float]:
        """(F', F'') for the current pressures and inputs: A (pA' - pB') and its time
        derivative through the Jacobian, the spool's motion and the stroke acceleration.
        A chamber on the cavitation floor that would fall further has rate 0."""
        p = self.parameters
        spool = self.spool_position(current)
        pressure_a, pressure_b = self.pressures
        (fa, fb), ((jaa, jab), (jba, jbb)) = self._rates(spool, stroke_velocity, pressure_a, pressure_b)
        fa = 0.0 if pressure_a <= 0.0 and fa < 0.0 else fa
        fb = 0.0 if pressure_b <= 0.0 and fb < 0.0 else fb
        spool_rate = p.solenoid_gain * current_rate if abs(p.solenoid_gain * current) < p.spool_travel else 0.0
        # d(pA', pB')/d spool: each edge's flow per unit of opening, where the edge is open
        edge = p.port_width
        per_opening = [self._flow(edge, drop)[0] for drop in (p.supply_pressure - pressure_a, pressure_a - p.return_pressure,
                                                             p.supply_pressure - pressure_b, pressure_b - p.return_pressure)]
        opening, closing = p.underlap + spool > 0.0, p.underlap - spool > 0.0
        dq = (per_opening[0] if opening else 0.0, -per_opening[1] if closing else 0.0,
              -per_opening[2] if closing else 0.0, per_opening[3] if opening else 0.0)
        k = self._stiffness
        da_dspool, db_dspool = k * (dq[0] - dq[1]), k * (dq[2] - dq[3])
        rate_a = jaa * fa + jab * fb + da_dspool * spool_rate - k * p.ram_area * stroke_acceleration
        rate_b = jba * fa + jbb * fb + db_dspool * spool_rate + k * p.ram_area * stroke_acceleration
        return p.ram_area * (fa - fb), p.ram_area * (rate_a - rate_b)

    def values(self) -> dict[str, float]:
        """The outputs other than the derivative outputs, for the current state."""
        p = self.parameters
        pressure_a, pressure_b = self.pressures
        (q1, q2, q3, _), _ = self.valve_flows(self.spool, pressure_a, pressure_b)
        return {"force": p.ram_area * (pressure_a - pressure_b), "pressure": pressure_a - pressure_b,
                "flow": q1 - q2, "supply.flow": q1 + q3, "spool.position": self.spool}

    def outputs(self, current: float = 0.0, stroke_velocity: float = 0.0,
                current_rates: tuple[float, float] = (0.0, 0.0),
                velocity_rates: tuple[float, float] = (0.0, 0.0)) -> dict[str, float]:
        """Force [N] and the hydraulic states, which follow from the state and the spool of
        the last step's end, and the force's derivatives for the given inputs."""
        rate, second = self.force_derivatives(current, stroke_velocity, current_rates[0], velocity_rates[0])
        return {**self.values(), "der(force)": rate, "der(der(force))": second}
