"""The thesis's nonlinear characteristics (Figs. 14, 16, 18) drawn from the built FMUs through fmpy.

* Figs. 16 and 18: the LinearActuator.fmu alone under fmpy, its current ramped slowly
  (RAMP seconds from -CURRENT to +CURRENT, stroke velocity 0) so that its force follows the
  static characteristic G(i) i within [F_min, F_max]: symmetric, the ch. V asymmetric gains,
  the limits for both steps (saturation) and those for the dip (F_min = 0, the diode).
* Fig. 14: the tire force the QuarterCar.fmu reports against the tire deflection x0 - x1 over
  the co-simulated ch. V -4 in step with lift-off (the characteristic as the run traces it).
* Fig. 5: the valve's pressure-flow curves, from the HydraulicActuator.fmu alone under fmpy:
  each current held (a spool position), the stroke velocity ramped slowly, so the load flow
  the FMU reports is the valve's flow at the load pressure it reports; points beyond the
  supply pressure (the ram driven faster than the valve passes oil) are off the curves.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from fmpy import simulate_fmu
from matplotlib.figure import Figure

from cosim.analysis.chapter5 import simulate_step
from actuator.hydraulic_actuator import HydraulicActuatorParameters
from cosim.analysis.actuator_sizing import HYDRAULIC_CONFIGURATION
from cosim.analysis.defaults import ASYMMETRIC, CANCELLATION, CANCELLATION_DIP, CH5_BASE
from cosim.report.plots import save_figure
from cosim.runtime.parameters import resolve_parameters
from cosim.runtime.system import load_system
from fmu_runtime.declarations import INCH, LBF, from_fmi_values

RAMP = 4.0  # s: 3300 actuator time constants, so the force is the static characteristic within 0.1 %
CURRENT = 0.010  # A: +-10 mA covers the limits of the ch. V configurations
CURVES = {CH5_BASE: "symmetric G (Fig. 16)", ASYMMETRIC: "asymmetric gains (Fig. 16)",
          CANCELLATION: "limits for both steps (Fig. 18, saturation)",
          CANCELLATION_DIP: "limits for the dip, F_min = 0 (Fig. 18, diode)"}


def actuator_characteristic(fmu: Path, parameters: dict) -> tuple[np.ndarray, np.ndarray]:
    """(current [A], force [N]) of the actuator FMU with ``parameters`` (its own names) under a slow
    current ramp, through fmpy."""
    time = np.array([0.0, RAMP])
    signals = np.array(list(zip(time, [-CURRENT, CURRENT], [0.0, 0.0])),
                       dtype=[("time", float), ("current", float), ("stroke.velocity", float)])
    result = simulate_fmu(str(fmu), start_time=0.0, stop_time=RAMP, step_size=1e-3, output_interval=1e-3,
                          start_values=parameters, input=signals, output=["force"])
    current = np.interp(result["time"], time, [-CURRENT, CURRENT])
    return current, result["force"]


SPOOL = (-1.0, -0.5, 0.0, 0.5, 1.0)  # spool positions of Fig. 5, as fractions of the spool travel
VALVE_RAMP = 2.0  # s: over 1600 hydraulic time constants


def valve_characteristic(fmu: Path, parameters: dict, current: float) -> tuple[np.ndarray, np.ndarray]:
    """(load pressure [Pa], load flow [m3/s]) of the hydraulic actuator FMU at ``current``, its
    stroke velocity ramped across the valve's no-load flow, through fmpy; only points with
    |load pressure| below the supply pressure above return."""
    p = parameters
    no_load = (p["valve.discharge_coefficient"] * p["valve.port_width"] * (p["spool.travel"] + p["valve.underlap"])
               * np.sqrt(2 * (p["pressure.supply"] - p["pressure.return"]) / p["fluid.density"]))
    velocity = 1.2 * no_load / p["ram.area"]
    signals = np.array([(0.0, current, -velocity), (VALVE_RAMP, current, velocity)],
                       dtype=[("time", float), ("current", float), ("stroke.velocity", float)])
    result = simulate_fmu(str(fmu), start_time=0.0, stop_time=VALVE_RAMP, step_size=1e-3, output_interval=1e-3,
                          start_values=parameters, input=signals, output=["pressure", "flow"])
    inside = np.abs(result["pressure"]) < 0.98 * (p["pressure.supply"] - p["pressure.return"])
    inside &= result["time"] > 0.02 * VALVE_RAMP  # the pressures still rising from their start at the centre
    return result["pressure"][inside], result["flow"][inside]


def valve_curves(fmu: Path, parameters: dict) -> dict[float, tuple[np.ndarray, np.ndarray]]:
    """Fig. 5's curves: spool fraction -> (load pressure, load flow)."""
    rated = parameters["spool.travel"] / parameters["solenoid.gain"]
    return {fraction: valve_characteristic(fmu, parameters, fraction * rated) for fraction in SPOOL}


def centre_gradients(curves: dict, parameters: dict) -> tuple[float, float]:
    """(Cx [m2/s], Cp [m3/(s Pa)]) read off the curves at zero load pressure (eqs. 3.3-3.4): the flow
    step between the half-open curves per spool step, and minus the centre curve's slope."""
    def at_zero(fraction: float) -> float:
        pressure, flow = curves[fraction]
        order = np.argsort(pressure)
        return float(np.interp(0.0, pressure[order], flow[order]))

    cx = (at_zero(0.5) - at_zero(-0.5)) / parameters["spool.travel"]
    pressure, flow = curves[0.0]
    near = np.abs(pressure) < 0.05 * (parameters["pressure.supply"] - parameters["pressure.return"])
    cp = -float(np.polyfit(pressure[near], flow[near], 1)[0])
    return cx, cp


def valve_figure(curves: dict, parameters: dict) -> Figure:
    figure = Figure(figsize=(8, 5.5), constrained_layout=True)
    axis = figure.subplots()
    rated = parameters["spool.travel"] / parameters["solenoid.gain"]
    for fraction, (pressure, flow) in curves.items():
        axis.plot(pressure / 1e6, flow * 60000, ".", markersize=2,
                  label=f"x = {fraction * parameters['spool.travel'] * 1000:+.3f} mm ({fraction * rated * 1000:+.2f} mA)")
    axis.set_xlabel("load pressure pA - pB [MPa]")
    axis.set_ylabel("load flow q1 - q2 [l/min]")
    axis.grid(True, alpha=0.3)
    axis.legend(fontsize=8)
    figure.suptitle(f"Valve pressure-flow curves (thesis Fig. 5), HydraulicActuator.fmu under fmpy\n"
                    f"({HYDRAULIC_CONFIGURATION})", fontsize=10)
    return figure


def characteristics_section(ssp: Path, out_dir: Path) -> list[str]:
    """Markdown lines and the figures ``characteristics.png`` and ``fig5_valve.png``."""
    fmu = ssp.parent / "LinearActuator.fmu"
    with load_system(ssp) as system:
        actuators = {name: resolve_parameters(system, name)["actuator"] for name in (*CURVES, HYDRAULIC_CONFIGURATION)}
        liftoff = simulate_step(system, CH5_BASE, -4 * INCH)
    hydraulic = actuators[HYDRAULIC_CONFIGURATION]
    curves = valve_curves(ssp.parent / "HydraulicActuator.fmu", hydraulic)
    save_figure(valve_figure(curves, hydraulic), out_dir / "fig5_valve.png")
    cx, cp = centre_gradients(curves, hydraulic)
    linear = from_fmi_values(HydraulicActuatorParameters, hydraulic, "actuator").linearised()
    figure = Figure(figsize=(11, 4.5), constrained_layout=True)
    left, right = figure.subplots(1, 2)
    skip = int(0.02 / 1e-3)  # the first 20 ms: the force still rising from 0 to the characteristic
    for name, label in CURVES.items():
        current, force = actuator_characteristic(fmu, actuators[name])
        left.plot(current[skip:] * 1000, force[skip:] / LBF, label=f"{name}: {label}")
    left.set_xlabel("current i [mA]")
    left.set_ylabel("actuator force F [lb]")
    left.set_title("LinearActuator.fmu under fmpy, current ramped slowly", fontsize=9)
    r = liftoff.result
    right.plot((r["road.z"] - r["plant.wheel.z"]) / INCH, r["plant.tire.force"] / LBF, ".", markersize=2)
    right.set_xlabel("tire deflection x0 - x1 [in]")
    right.set_ylabel("tire force (dynamic part) [lb]")
    right.set_title(f"QuarterCar.fmu over the -4 in step of {CH5_BASE}, lift-off on", fontsize=9)
    for axis in (left, right):
        axis.grid(True, alpha=0.3)
    left.legend(fontsize=7)
    figure.suptitle("Nonlinear characteristics (thesis Figs. 14, 16, 18) from the built FMUs")
    save_figure(figure, out_dir / "characteristics.png")
    return [
        "", "### Nonlinear characteristics (Figs. 14, 16, 18; Figs. 3 and 5)", "",
        f"Left: the built LinearActuator.fmu run alone by fmpy with its current ramped from {-CURRENT * 1000:g} to "
        f"{CURRENT * 1000:g} mA over {RAMP:g} s, so its force is its static characteristic, for the parameters of "
        "each ch. V configuration. Right: the QuarterCar.fmu's tire force against the tire deflection over a "
        "co-simulated -4 in step with lift-off: linear in contact, held at -(M1 + M2) g once the wheel leaves "
        "the road.", "",
        "![characteristics](characteristics.png)", "",
        f"The valve of {HYDRAULIC_CONFIGURATION} (Fig. 5, the thesis's 'typical set of curves for an open "
        "center spool valve'): the HydraulicActuator.fmu alone under fmpy, each current held and the stroke "
        f"velocity ramped over {VALVE_RAMP:g} s, so the load flow it reports is the valve's at the load pressure "
        "it reports. The curves stop at the supply pressure above return, beyond which the ram is driven faster "
        "than the valve passes oil. Read off the curves at zero load pressure (eqs. 3.3-3.4): Cx = "
        f"{cx:.4g} m²/s and Cp = {cp:.4g} m³/(s Pa), against {linear['flow_gain']:.4g} and "
        f"{linear['pressure_coefficient']:.4g} of the linearisation the sizing uses "
        f"({cx / linear['flow_gain'] - 1:+.2%}, {cp / linear['pressure_coefficient'] - 1:+.2%}; the curves' "
        "secants over half the spool travel and 5 % of the pressure range, not tangents).", "",
        "![valve characteristics](fig5_valve.png)", "",
        "Not drawn: Fig. 3's SAE comfort limits are given only as the figure (the text cites SAE reference 6 and "
        "prints no values), so they cannot be redrawn without reading numbers off an image.", "",
    ]
