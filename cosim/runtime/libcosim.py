"""Run the SSP in libcosim (the Open Simulation Platform's engine, ``pip install libcosimpy``):
its fixed-step master (:func:`run_libcosim`), and its error-controlled one, ECCO (:func:`run_ecco`).

libcosim reads the archive with its own SSP loader: the unpacked archive's
``<configuration>.ssd`` (one variant SSD per configuration, see cosim.export.fmus) is handed
to ``CosimExecution.from_ssp_file`` with a fixed step, and every Real output is read
after each step. The result has the same columns as :func:`cosim.runtime.master.simulate`, so
the two engines can be compared directly; the master's ``coupling="jacobi"`` is the
same scheme as libcosim's fixed-step algorithm.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from cosim.errors import ConfigurationError, SimulationError
from cosim.runtime.archive import safe_extract
from cosim.runtime.master import communication_steps
from cosim.runtime.parameters import resolve_parameters
from cosim.runtime.results import Result
from cosim.runtime.system import System

_NANOSECONDS = 1_000_000_000


def run_libcosim(ssp: str | Path, configuration: str, stop_time: float, step_size: float = 1e-3) -> Result:
    """Co-simulate ``configuration`` of the SSP in libcosim from t = 0; every Real output per step.

    Raises:
        ConfigurationError: libcosimpy is not installed, the archive has no SSD for
            ``configuration``, or the step is not a whole number of nanoseconds.
        SimulationError: libcosim failed to load or to step the system.
    """
    try:
        from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
    except ImportError:
        raise ConfigurationError("libcosim is not installed: pip install 'libcosimpy>=0.0.6,<0.1'") from None
    steps = communication_steps(0.0, stop_time, step_size)
    nanoseconds = round(step_size * _NANOSECONDS)
    if abs(nanoseconds - step_size * _NANOSECONDS) > 1e-6 * nanoseconds:
        raise ConfigurationError(f"step size = {step_size!r} s: libcosim needs a whole number of nanoseconds")
    directory = Path(tempfile.mkdtemp(prefix="suspension_libcosim_"))
    execution = None
    try:
        safe_extract(Path(ssp), directory)
        ssd = directory / f"{configuration}.ssd"
        if not ssd.is_file():
            raise ConfigurationError(f"{ssp} has no {configuration}.ssd for libcosim to load")
        log_output_level(CosimLogLevel.WARNING)
        execution = CosimExecution.from_ssp_file(ssp_path=str(ssd), step_size=nanoseconds)
        observer = CosimObserver.create_last_value()
        execution.add_observer(observer)
        outputs = {}
        for slave in sorted(execution.slave_infos(), key=lambda s: s.index):
            variables = [v for v in execution.slave_variables(slave.index)
                         if v.causality == CosimVariableCausality.OUTPUT.value and v.type == CosimVariableType.REAL.value]
            outputs[slave.index] = (slave.name.decode(), [v.name.decode() for v in variables],
                                    [v.reference for v in variables])
        columns = [f"{name}.{variable}" for name, names, _ in outputs.values() for variable in names]
        data = np.zeros((steps, len(columns) + 1))
        for k in range(steps):
            if not execution.step():
                raise SimulationError(f"libcosim failed to step {configuration} at t = {k * step_size:.6g} s")
            data[k, 0] = (k + 1) * step_size
            values = [observer.last_real_values(index, references) for index, (_, _, references) in outputs.items()]
            data[k, 1:] = np.concatenate(values)
        return Result(["time", *columns], data, configuration=configuration, step_size=step_size)
    finally:
        execution = None  # the last reference: libcosim unloads the FMUs before their folder goes
        shutil.rmtree(directory, ignore_errors=True)


# ECCO's steps [s]: it starts at ECCO_STEP and stays within these bounds (EccoParams' defaults, 10 ms
# and 0.1 ms to 0.1 s, are for slower systems: the suspension's wheel hop is at 10 Hz)
ECCO_STEP, ECCO_MIN_STEP, ECCO_MAX_STEP = 1e-4, 1e-5, 1e-2
_SERIES = 4_000_000  # samples a time series keeps: past any run of ECCO_MIN_STEP over 30 s


@dataclass(frozen=True)
class EccoRun:
    """One run of libcosim's error-controlled master: the watched outputs at the end of each step."""

    times: np.ndarray  # s
    values: dict[str, np.ndarray]  # instance.variable -> its value at each of times
    steps: int
    seconds: float  # wall time of the run, loading the FMUs not counted


def power_bonds(system: System) -> list[tuple[str, str, str, str, str, str]]:
    """ECCO's power bonds of ``system``: for each actuator (an instance with a ``force`` output and a
    ``stroke.velocity`` input) wired to the plant, (actuator, force, stroke.velocity, plant, the
    plant's suspension velocity output that feeds the stroke, the plant's force input that the force
    feeds): force times velocity is the power the actuator puts into the wheel station."""
    feeds = {c.target: c.source for c in system.connections}
    bonds = []
    for connection in system.connections:
        (actuator, output), (plant, force_input) = connection.source, connection.target
        velocity = feeds.get((actuator, "stroke.velocity"))
        if output == "force" and velocity and velocity[0] == plant:
            bonds.append((actuator, "force", "stroke.velocity", plant, velocity[1], force_input))
    return bonds


def run_ecco(system: System, configuration: str, stop_time: float, tolerance: float,
             watched: Sequence[str], min_step: float = ECCO_MIN_STEP) -> EccoRun:
    """Co-simulate ``configuration`` in libcosim with ECCO (Sadjina and Pedersen, "Energy
    conservation and coupling error reduction in non-iterative co-simulations", Engineering with
    Computers 36, 2020) at absolute and relative ``tolerance``, its steps from ``min_step`` [s] to
    ECCO_MAX_STEP, a power bond at each actuator (:func:`power_bonds`); the ``watched`` outputs at
    every step's end.

    Raises:
        ConfigurationError: libcosimpy is not installed, or the system has no actuator to bond.
        SimulationError: libcosim failed to run.
    """
    try:
        from libcosimpy.CosimAlgorithm import CosimAlgorithm, EccoParams
        from libcosimpy.CosimEnums import CosimVariableType
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
        from libcosimpy.CosimSlave import CosimLocalSlave
    except ImportError:
        raise ConfigurationError("libcosim is not installed: pip install 'libcosimpy>=0.0.6,<0.1'") from None
    variant = system.for_configuration(configuration)
    bonds = power_bonds(variant)
    if not bonds:
        raise ConfigurationError(f"{configuration}: no actuator wired to the plant, nothing for ECCO to bond")
    log_output_level(CosimLogLevel.ERROR)
    algorithm = CosimAlgorithm.create_ecco_algorithm(EccoParams(
        step_size=max(ECCO_STEP, min_step), min_step_size=min_step, max_step_size=ECCO_MAX_STEP,
        abs_tolerance=tolerance, rel_tolerance=tolerance))
    execution = CosimExecution.from_algorithm(algorithm)
    index = {name: execution.add_local_slave(CosimLocalSlave(fmu_path=str(component.fmu_path), instance_name=name))
             for name, component in variant.components.items()}

    def reference(instance: str, name: str) -> int:
        return variant.components[instance].variables[name].valueReference

    setters = {"Real": (execution.real_initial_value, float), "Integer": (execution.integer_initial_value, int),
               "Boolean": (execution.boolean_initial_value, bool), "String": (execution.string_initial_value, str)}
    for instance, values in resolve_parameters(variant, configuration).items():
        for name, value in values.items():
            setter, kind = setters[variant.components[instance].variables[name].type]
            setter(index[instance], reference(instance, name), kind(value))
    for connection in variant.connections:
        execution.connect_real_variables(index[connection.source[0]], reference(*connection.source),
                                         index[connection.target[0]], reference(*connection.target))
    for actuator, force, stroke, plant, velocity, force_input in bonds:
        algorithm.add_power_bond(index[actuator], reference(actuator, force), reference(actuator, stroke),
                                 index[plant], reference(plant, velocity), reference(plant, force_input))
    execution.add_observer(CosimObserver.create_last_value())  # ECCO reads the bonds' inputs: all exposed
    series = CosimObserver.create_time_series(buffer_size=_SERIES)
    execution.add_observer(series)
    pairs = [name.split(".", 1) for name in watched]
    for instance, name in pairs:
        series.start_time_series(index[instance], reference(instance, name), CosimVariableType.REAL)
    start = time.perf_counter()
    if not execution.simulate_until(round(stop_time * _NANOSECONDS)):
        raise SimulationError(f"libcosim's ECCO failed to run {configuration} to t = {stop_time:g} s")
    seconds = time.perf_counter() - start
    values, times = {}, None
    for (instance, name), qualified in zip(pairs, watched):
        nanoseconds, steps, samples = series.time_series_real_samples(index[instance], reference(instance, name), 0,
                                                                      _SERIES)
        times = np.asarray(nanoseconds, dtype=float) / _NANOSECONDS
        values[qualified] = np.asarray(samples, dtype=float)
    if times is None or times.size >= _SERIES:
        raise SimulationError(f"ECCO took {_SERIES} steps or more: past what is recorded")
    execution = algorithm = None  # libcosim unloads the FMUs here
    return EccoRun(times, values, int(times.size), seconds)
