"""Sizing the hydraulic actuator from the linear one: eqs. 4.5-4.7 turned round.

Given the linear actuator (tau, C1, G) and the designer's choices (ram area A, supply and
return pressure, solenoid gain k0, spool travel, leakage L, fluid), the valve and the
chambers follow (dPs = Ps - Pr):

    L + Cp = A^2 / C1                                  (eq. 4.6)
    U = 2 dPs Cp A k0 / (G (L + Cp))                    (eq. 4.7 with Cx = 2 dPs Cp / U)
    w = Cp sqrt(rho dPs) / (Cd U)                       (Cp of a sharp-edged underlapped spool)
    V = 2 beta tau (L + Cp)                             (eq. 4.5, V per chamber)

and with them the flows and powers the design asks of its supply.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from actuator.hydraulic_actuator import HydraulicActuatorParameters
from fmu_runtime.declarations import INCH, LBF_PER_FT, LBF_PER_MA
from fmu_runtime.errors import ParameterError

THESIS_CH4 = {"time_constant": 0.0012, "damping": 84 * LBF_PER_FT, "gain": 360 * LBF_PER_MA}

# Solenoid gains of small control valves, thesis ch. III: 0.0002-0.0008 in/mA.
SOLENOID_GAIN_RANGE = (0.0002 * INCH * 1000.0, 0.0008 * INCH * 1000.0)  # m/A


@dataclass(frozen=True)
class Choices:
    """The designer's choices, SI; defaults are those of the shipped parameter set."""

    ram_area: float = 1.0 * INCH ** 2  # m2: A (Ps - Pr) = 9.0 kN covers the 8.4 kN of a +4 in step
    supply_pressure: float = 14.1e6  # Pa absolute: 14 MPa (about 2000 psi) above the return
    return_pressure: float = 1.0e5  # Pa absolute
    # m/A: 0.0008 in/mA, the thesis's largest, keeps full spool travel nearest pressure saturation
    solenoid_gain: float = 0.0008 * INCH * 1000.0
    spool_travel: float = 0.015 * INCH  # m
    leakage: float = 0.0  # m3/(s Pa)
    bulk_modulus: float = 1.4e9  # Pa, mineral oil with a little entrained air
    density: float = 850.0  # kg/m3
    discharge_coefficient: float = 0.61


@dataclass(frozen=True)
class Sizing:
    """A sized actuator and what it asks of the hardware (SI)."""

    parameters: HydraulicActuatorParameters
    rated_current: float  # A: the current of full spool travel
    force_limit: float  # N: A (Ps - Pr)
    saturation_current: float  # A: where G i reaches the force limit
    quiescent_flow: float  # m3/s: supply flow at the centre (open centre)
    peak_flow: float  # m3/s: supply flow at full spool travel, no load
    peak_ram_speed: float  # m/s: no-load stroke speed at full travel
    quiescent_power: float  # W
    peak_power: float  # W
    chamber_length: float  # m: V / A, the fluid column each chamber must hold


def size(time_constant: float, damping: float, gain: float, choices: Choices = Choices()) -> Sizing:
    """Size the valve and chambers so that the centre linearisation is (tau, C1, G).

    Raises:
        ParameterError: for a non-positive target or choice, a solenoid gain outside the
            thesis's range, or a leakage that alone exceeds A^2 / C1.
    """
    for name, value in (("time_constant", time_constant), ("damping", damping), ("gain", gain)):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError([(name, value, "a positive number")])
    low, high = SOLENOID_GAIN_RANGE
    if not low * (1 - 1e-9) <= choices.solenoid_gain <= high * (1 + 1e-9):
        raise ParameterError([("solenoid_gain", choices.solenoid_gain,
                               f"{low:.4g} to {high:.4g} m/A (0.0002 to 0.0008 in/mA, thesis ch. III)")])
    drop = choices.supply_pressure - choices.return_pressure
    if not drop > 0:
        raise ParameterError([("supply_pressure", choices.supply_pressure,
                               f"a pressure above return_pressure = {choices.return_pressure!r} Pa")])
    total = choices.ram_area ** 2 / damping
    cp = total - choices.leakage
    if not cp > 0:
        raise ParameterError([("leakage", choices.leakage, f"below A^2 / C1 = {total:.4g} m3/(s.Pa)")])
    underlap = 2.0 * drop * cp * choices.ram_area * choices.solenoid_gain / (gain * total)
    width = cp * math.sqrt(choices.density * drop) / (choices.discharge_coefficient * underlap)
    volume = 2.0 * choices.bulk_modulus * time_constant * total
    parameters = HydraulicActuatorParameters(
        ram_area=choices.ram_area, chamber_volume=volume, bulk_modulus=choices.bulk_modulus,
        density=choices.density, discharge_coefficient=choices.discharge_coefficient, port_width=width,
        underlap=underlap, spool_travel=choices.spool_travel, solenoid_gain=choices.solenoid_gain,
        supply_pressure=choices.supply_pressure, return_pressure=choices.return_pressure, leakage=choices.leakage)
    return _assess(parameters, gain)


def _assess(p: HydraulicActuatorParameters, gain: float) -> Sizing:
    drop = p.supply_pressure - p.return_pressure
    edge = p.discharge_coefficient * p.port_width * math.sqrt(drop / p.density)  # per metre of opening, at dPs/2
    quiescent = 2.0 * edge * p.underlap
    opened, closed = p.underlap + p.spool_travel, max(p.underlap - p.spool_travel, 0.0)
    peak = edge * (opened + closed)
    force_limit = p.ram_area * drop
    return Sizing(p, p.spool_travel / p.solenoid_gain, force_limit, force_limit / gain, quiescent, peak,
                  edge * (opened - closed) / p.ram_area, drop * quiescent, drop * peak,
                  p.chamber_volume / p.ram_area)

