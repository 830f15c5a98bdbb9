"""Run the SSP in libcosim (the Open Simulation Platform's engine, ``pip install libcosimpy``).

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
from pathlib import Path

import numpy as np

from cosim.errors import ConfigurationError, SimulationError
from cosim.runtime.master import communication_steps
from cosim.runtime.results import Result
from cosim.runtime.archive import safe_extract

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
