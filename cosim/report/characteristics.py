"""The thesis's nonlinear characteristics (Figs. 14, 16, 18) drawn from the built FMUs through fmpy.

* Figs. 16 and 18: the LinearActuator.fmu alone under fmpy, its current ramped slowly
  (RAMP seconds from -CURRENT to +CURRENT, stroke velocity 0) so that its force follows the
  static characteristic G(i) i within [F_min, F_max]: symmetric, the ch. V asymmetric gains,
  the limits for both steps (saturation) and those for the dip (F_min = 0, the diode).
* Fig. 14: the tire force the QuarterCar.fmu reports against the tire deflection x0 - x1 over
  the co-simulated ch. V -4 in step with lift-off (the characteristic as the run traces it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from fmpy import simulate_fmu
from matplotlib.figure import Figure

from cosim.analysis.chapter5 import simulate_step
from cosim.analysis.defaults import ASYMMETRIC, CANCELLATION, CANCELLATION_DIP, CH5_BASE
from cosim.report.plots import save_figure
from cosim.runtime.parameters import parameter_values
from cosim.runtime.system import load_system
from fmu_runtime.declarations import INCH, LBF

RAMP = 4.0  # s: 3300 actuator time constants, so the force is the static characteristic within 0.1 %
CURRENT = 0.010  # A: +-10 mA covers the limits of the ch. V configurations
ACTUATOR_NAMES = ("gain", "gain_negative", "gain_positive", "force_max", "force_min", "time_constant", "damping")
CURVES = {CH5_BASE: "symmetric G (Fig. 16)", ASYMMETRIC: "asymmetric gains (Fig. 16)",
          CANCELLATION: "limits for both steps (Fig. 18, saturation)",
          CANCELLATION_DIP: "limits for the dip, F_min = 0 (Fig. 18, diode)"}


def actuator_characteristic(fmu: Path, parameters: dict) -> tuple[np.ndarray, np.ndarray]:
    """(current [A], force [N]) of the actuator FMU under a slow current ramp, through fmpy."""
    time = np.array([0.0, RAMP])
    signals = np.array(list(zip(time, [-CURRENT, CURRENT], [0.0, 0.0])),
                       dtype=[("time", float), ("current", float), ("stroke.velocity", float)])
    start = {name: value for name, value in parameters.items() if name in ACTUATOR_NAMES}
    result = simulate_fmu(str(fmu), start_time=0.0, stop_time=RAMP, step_size=1e-3, output_interval=1e-3,
                          start_values=start, input=signals, output=["force"])
    current = np.interp(result["time"], time, [-CURRENT, CURRENT])
    return current, result["force"]


def characteristics_section(ssp: Path, out_dir: Path) -> list[str]:
    """Markdown lines and the figures ``characteristics.png``."""
    fmu = ssp.parent / "LinearActuator.fmu"
    with load_system(ssp) as system:
        values = {name: parameter_values(system, name) for name in CURVES}
        liftoff = simulate_step(system, CH5_BASE, -4 * INCH)
    figure = Figure(figsize=(11, 4.5), constrained_layout=True)
    left, right = figure.subplots(1, 2)
    skip = int(0.02 / 1e-3)  # the first 20 ms: the force still rising from 0 to the characteristic
    for name, label in CURVES.items():
        actuator = {key[len("actuator."):]: value for key, value in values[name].items() if key.startswith("actuator.")}
        current, force = actuator_characteristic(fmu, actuator)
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
        "Not drawn: Fig. 3's SAE comfort limits are given only as the figure (the text cites SAE reference 6 and "
        "prints no values), so they cannot be redrawn without reading numbers off an image. Fig. 5's valve "
        "characteristics (load flow against spool position at fixed load pressures) are internal to the "
        "HydraulicActuator.fmu: its chamber pressures are states and its flows are not outputs at a load pressure "
        "a host can set, so no FMI sweep can hold the pressure the figure holds.", "",
    ]
