"""FMI cross-check artefacts: a reference result, input and options file for each FMU.

``suspension build`` writes, in the layout of the FMI cross-check repository,

    fmus/cross-check/fmus/2.0/cs/linux64/suspension/<version>/<Model>/
        <Model>.fmu  <Model>_in.csv  <Model>_ref.csv  <Model>_ref.opt  ReadMe.md

so that any importing tool can re-simulate each FMU alone and compare. The inputs are
smooth deterministic signals sampled at the communication points; the reference is
computed by the FMU's own Python slave run in-process (no FMU binary, no importer), with
every parameter at its default, recorded as importers record: an output at t_k+1 is read
after the step, before the inputs of t_k+1 are set. CSVs follow the cross-check rules: a header of quoted
names, ``time`` first, comma-separated numbers.

The system FMUs (cosim.export.system_fmu) have no inputs of their own in their default
configuration (the road is inside): their reference is the master's default coupling of that
configuration, run in-process on the SSP's FMUs (:func:`write_system`), of the outputs in
:data:`SYSTEM_OUTPUTS` (every output of the whole car would pass the 1 MB the rules allow).
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Callable

import numpy as np

from cosim.export.components import component_of, slave_class
from cosim.files import atomic_output, write_csv
from cosim.runtime.master import simulate
from cosim.runtime.system import load_system
from plant.full_car import CORNERS

START, STOP, STEP = 0.0, 2.0, 1e-3
# s: shorter runs where the reference of every output (or the inputs) at every step would pass the
# 1 MB the cross-check rules allow (the full car's 49 outputs over 2 s take 1.9 MB, the VehicleController's
# 24 inputs 1.04 MB); past every signal's step
STOPS = {"FullCar": 0.8, "VehicleController": 1.5}


def stop_time(model: str) -> float:
    """The cross-check run's stop time of ``model`` [s]."""
    return STOPS.get(model, STOP)
TOOL, PLATFORM = "suspension", "linux64"


# The input signals, by connector name, functions of time [s] in SI units: each FMU takes
# those of its inputs.
SIGNALS: dict[str, Callable[[float], float]] = {
    "road.z": lambda t: 0.05 * math.sin(5.0 * t) + 0.02 * (t >= 0.5),
    "actuator.force": lambda t: 500.0 * math.sin(17.0 * t),
    "current": lambda t: 0.004 * math.sin(20.0 * t) + 0.002 * (t >= 1.0),
    "stroke.velocity": lambda t: 0.2 * math.cos(7.0 * t),
    "wheel.z": lambda t: 0.01 * math.sin(3.0 * t), "wheel.v": lambda t: 0.03 * math.cos(3.0 * t),
    "wheel.a": lambda t: -0.09 * math.sin(3.0 * t), "body.z": lambda t: 0.02 * math.sin(t),
    "body.v": lambda t: 0.02 * math.cos(t), "body.a": lambda t: -0.02 * math.sin(t),
}


CORNER_DELAY = 0.05  # s: a full car's corners take their quarter-car signals this much later, one after another


def signal(name: str) -> Callable[[float], float]:
    """The input signal of a connector; a full car's corner connector (``fl.road.z``) takes the
    quarter car's, delayed by the corner's place, so that the corners differ."""
    corner, _, base = name.partition(".")
    if corner in CORNERS:
        delay, function = CORNER_DELAY * CORNERS.index(corner), SIGNALS[base]
        return lambda t: function(t - delay)
    return SIGNALS[name]


def folder(root: Path, model: str, version: str) -> Path:
    """The cross-check folder of ``model`` under ``root``."""
    return root / "fmus" / "2.0" / "cs" / PLATFORM / TOOL / version / model


def input_names(model: str) -> list[str]:
    """The inputs of ``model`` the cross-check drives, in declaration order."""
    return [d.name for d in slave_class(component_of(model)).inputs if not d.internal]


def reference(model: str) -> tuple[list[str], np.ndarray, list[str], np.ndarray]:
    """(input names, input rows, output names, output rows) with ``time`` first, from the slave in-process."""
    slave = slave_class(component_of(model))(instance_name="cross_check")
    variables = {v.name: v for v in slave.vars.values()}
    inputs = input_names(model)
    outputs = [d.name for d in slave.outputs if not d.internal]
    count = round((stop_time(model) - START) / STEP)
    times = START + STEP * np.arange(count + 1)
    signals = [signal(n) for n in inputs]
    input_rows = np.array([[t, *(s(t) for s in signals)] for t in times])
    slave.setup_experiment(START)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    input_references = [variables[n].value_reference for n in inputs]
    output_references = [variables[n].value_reference for n in outputs]
    output_rows = np.empty((count + 1, len(outputs) + 1))
    # As importers such as fmpy record: inputs of t_k set, step, outputs read at t_k+1
    # before the inputs of t_k+1 are set (so outputs with feed-through see the held inputs).
    for k, t in enumerate(times):
        if inputs:
            slave.set_real(input_references, list(input_rows[k, 1:]))
        if k == 0:
            output_rows[0] = [t, *slave.get_real(output_references)]
        if k < count:
            slave.do_step(t, STEP)
            output_rows[k + 1] = [times[k + 1], *slave.get_real(output_references)]
    return ["time", *inputs], input_rows, ["time", *outputs], output_rows


def write(fmu: Path, root: Path, version: str) -> Path:
    """Write the cross-check folder of the built ``fmu``; return it."""
    model = fmu.stem
    target = folder(root, model, version)
    target.mkdir(parents=True, exist_ok=True)
    names, input_rows, output_names, output_rows = reference(model)
    shutil.copy2(fmu, target / fmu.name)
    if len(names) > 1:
        write_csv(target / f"{model}_in.csv", names, input_rows, quote_names=True)
    write_csv(target / f"{model}_ref.csv", output_names, output_rows, quote_names=True)
    _write_text(target / f"{model}_ref.opt",
                f"StepSize,{STEP!r}\nStartTime,{START!r}\nStopTime,{stop_time(model)!r}\nRelTol,1e-4\n")
    _write_text(target / "ReadMe.md", f"# {model}\n\nBuilt by `suspension build` (pythonfmu). Reference: the FMU's "
                                      "Python slave run in-process with default parameters and the inputs of "
                                      f"`{model}_in.csv` held over each {STEP:g} s step.\n")
    return target


# the outputs each system FMU's reference records: the car's motion, its corners, the actuators and the road
SYSTEM_OUTPUTS = {
    "ActiveSuspensionSystem": ("plant.body.a", "plant.body.z", "plant.wheel.z", "plant.suspension.deflection",
                               "plant.tire.force", "actuator.force", "controller.current", "road.z"),
    "ActiveSuspensionFullCar": ("plant.heave.a", "plant.heave.z", "plant.pitch.acceleration", "plant.pitch.angle",
                                "plant.roll.acceleration", "plant.roll.angle",
                                *(f"plant.{c}.{q}" for c in CORNERS for q in ("body.a", "wheel.z", "tire.force")),
                                *(f"actuator_{c}.force" for c in CORNERS), *(f"road.{c}.z" for c in CORNERS)),
}


def write_system(fmu: Path, ssp: Path, root: Path, version: str, configuration: str) -> Path:
    """Write the cross-check folder of the system FMU ``fmu`` (built from ``ssp``), whose default
    configuration is ``configuration``; return it."""
    model = fmu.stem
    target = folder(root, model, version)
    target.mkdir(parents=True, exist_ok=True)
    names = SYSTEM_OUTPUTS[model]
    with load_system(ssp) as system:
        result = simulate(system, configuration, stop_time=STOP, step_size=STEP, start_time=START)
    shutil.copy2(fmu, target / fmu.name)
    write_csv(target / f"{model}_ref.csv", ["time", *names],
              np.column_stack([result["time"], *(result[name] for name in names)]), quote_names=True)
    _write_text(target / f"{model}_ref.opt",
                f"StepSize,{STEP!r}\nStartTime,{START!r}\nStopTime,{STOP!r}\nRelTol,1e-4\n")
    _write_text(target / "ReadMe.md", f"# {model}\n\nBuilt by `suspension build`. Reference: the project's master "
                                      f"(its default coupling, taylor2, at {STEP:g} s) run in-process on the SSP's "
                                      f"component FMUs, configuration `{configuration}` (the FMU's default), "
                                      "every other parameter at its default.\n")
    return target


def _write_text(path: Path, text: str) -> None:
    with atomic_output(path) as partial:
        partial.write_text(text)
