"""What a tool user gets: the system run the ways FMI importers run it, against the master at 0.1 ms.

Most FMI tools import FMUs, not SSPs, and couple them with inputs held over each communication
step. Three ways a user of such a tool takes this project's system, each run here on one
configuration and set beside the master's default coupling:

- the four FMUs wired in the tool with held inputs: the master's ``--coupling jacobi``, which is
  what libcosim gives (tests/test_interop.py) and what the container below gives bit for bit;
- a container FMU of the four, built from the SSP by Renault's FMU Manipulation Toolbox
  (``fmucontainer``), run by fmpy; fmucontainer 2.0 does not read the SSD's parameter bindings
  (``.ssv``), so the configuration's values are given to it as start values, as its user would;
- ``fmus/ActiveSuspensionSystem.fmu``, which carries the master's coupling inside, run by fmpy at
  communication steps of 1 ms and 10 ms (1 ms inner steps);
- the four FMUs in libcosim's error-controlled master, ECCO, the strongest peer an FMI user can
  pick instead of held inputs (a power bond at the actuator, tolerance :data:`ECCO_TOLERANCE`,
  steps from :data:`ECCO_SMALLEST`; cosim.runtime.libcosim.run_ecco): its error at its own
  steps, its communication step the median of them, its cost its run's alone.

Each row's error is the largest difference of the body acceleration from the master's at 0.1 ms,
as a fraction of that run's peak; its cost is the wall time per millisecond simulated, in the
host named beside it (fmpy's ``simulate_fmu`` loop included), of a whole run less a short one (so
that loading and instantiating the FMUs is not counted), from one run on a shared machine.
"""

from __future__ import annotations

import logging
import tempfile
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
from fmpy import read_model_description, simulate_fmu

from cosim.paths import SYSTEM_MODEL
from cosim.runtime.archive import safe_extract
from cosim.runtime.libcosim import run_ecco
from cosim.runtime.master import simulate
from cosim.runtime.parameters import resolve_parameters
from cosim.runtime.schedule import DEFAULT_COUPLING
from cosim.runtime.system import System, load_system

FINE_STEP = 1e-4  # s: the reference, the master's default coupling (0.005 % of the peak from its 1 ms run)
STEP = 1e-3  # s: the tools' communication step
STOP_TIME = 3.0  # s: the SSD's default experiment, the thesis's step response
SHORT_TIME = 0.1  # s: the short run whose time, less than a whole run's, leaves the cost of the steps
WATCHED = "plant.body.a"
ECCO_TOLERANCE, ECCO_SMALLEST = 1e-3, 1e-4  # ECCO's tolerance, and its smallest step [s] (its own default)
_CONTAINER_LOGGER = "fmu_manipulation_toolbox"


@dataclass(frozen=True)
class ToolRun:
    """One way of running the system, its error against the master at 0.1 ms and its cost."""

    way: str
    host: str
    communication_step: float  # s
    error: float  # of the peak body acceleration
    cost: float  # µs of wall time per ms simulated
    body_acceleration: np.ndarray  # m/s2, at each communication point from t = 0


def variant_ssp(ssp: Path, configuration: str, folder: Path) -> Path:
    """``folder/<configuration>.ssp``: a copy of the SSP whose SystemStructure.ssd is the
    configuration's SSD, for a tool that opens an SSP's default SSD only."""
    folder.mkdir(parents=True, exist_ok=True)
    copy = folder / f"{configuration}.ssp"
    with zipfile.ZipFile(ssp) as original, zipfile.ZipFile(copy, "w", zipfile.ZIP_DEFLATED) as variant:
        for name in original.namelist():
            if name != "SystemStructure.ssd":
                variant.writestr(name, original.read(name))
        variant.writestr("SystemStructure.ssd", original.read(f"{configuration}.ssd"))
    return copy


def container_fmu(ssp: Path, system: System, configuration: str, folder: Path, step_size: float = STEP) -> Path:
    """``folder/<configuration>.fmu``: fmucontainer's container of the configuration's FMUs, built from
    the SSP with that configuration's SSD as its SystemStructure.ssd and its parameter values as
    start values (fmucontainer 2.0 reads the SSD's connections, not its ``.ssv`` bindings)."""
    from fmu_manipulation_toolbox.assembly import Assembly

    copy = variant_ssp(ssp, configuration, folder)
    logging.getLogger(_CONTAINER_LOGGER).setLevel(logging.ERROR)  # its notes on unconnected outputs
    assembly = Assembly(copy.name, default_step_size=step_size, fmu_directory=folder)
    embedded = dict(zip(system.components, assembly.root.fmu_names_list))  # in the SSD's order, as the system
    for instance, values in resolve_parameters(system, configuration).items():
        for name, value in values.items():
            assembly.root.add_start_value(embedded[instance], name, _start_text(value))
    assembly.make_fmu(fmi_version=2)
    return folder / f"{configuration}.fmu"


def _start_text(value) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    return repr(value) if isinstance(value, float) else str(value)


def container_variable(fmu: Path, name: str) -> str:
    """The container's name for the system variable ``instance.variable``: fmucontainer names each
    embedded FMU's variables after the FMU's model, lower-cased (``quartercar.body.a``)."""
    variable = name.split(".", 1)[1]
    names = [v.name for v in read_model_description(str(fmu)).modelVariables if v.name.endswith(f".{variable}")]
    if len(names) != 1:
        raise LookupError(f"{fmu.name}: {len(names)} variables named *.{variable}: {names}")
    return names[0]


def run_fmu(fmu: Path | str, stop_time: float, step_size: float, output: str,
            start_values: dict | None = None) -> tuple[np.ndarray, float]:
    """fmpy's ``simulate_fmu`` of an unpacked FMU: ``output`` at each communication point, and the
    wall time of the run in seconds."""
    start = time.perf_counter()
    result = simulate_fmu(str(fmu), stop_time=stop_time, step_size=step_size, output_interval=step_size,
                          output=[output], start_values=start_values or {})
    return np.asarray(result[output], dtype=float), time.perf_counter() - start


@dataclass(frozen=True)
class ToolComparison:
    """The ways of running one configuration, and the reference they are held to."""

    configuration: str
    rows: list[ToolRun]  # held inputs, the container, the system FMU at 1 ms and 10 ms, this master, ECCO
    reference: np.ndarray  # m/s2: the master's body acceleration at 0.1 ms, at 1 ms intervals


def system_defaults(fmu: Path) -> tuple[str, float]:
    """The system FMU's default configuration and inner step [s], as its model description
    states them to any importer."""
    start = {v.name: v.start for v in read_model_description(str(fmu)).modelVariables}
    return start["configuration"], float(start["innerStepSize"])


def tool_runs(ssp: Path, configuration: str | None = None, stop_time: float = STOP_TIME,
              report=print) -> ToolComparison:
    """Every way of running ``configuration`` (by default the system FMU's): held inputs, the
    container, the system FMU at 1 ms and 10 ms, this master, ECCO; against the master at 0.1 ms."""
    ssp = Path(ssp)
    system_fmu = ssp.with_name(f"{SYSTEM_MODEL}.fmu")
    if not system_fmu.is_file():
        raise FileNotFoundError(f"{system_fmu}: not built (make fmus, or suspension build)")
    default, inner_step = system_defaults(system_fmu)
    configuration = configuration or default

    def row(way, host, step, run) -> ToolRun:
        """The row of ``run(stop) -> (values, seconds)``: its error, and its cost (run_cost) per
        simulated millisecond."""
        values, cost = run_cost(run, stop_time)
        reference = fine[::round(step / FINE_STEP)]
        if values.size != reference.size:
            raise RuntimeError(f"{way}: {values.size} communication points where {reference.size} were expected")
        error = float(np.max(np.abs(values - reference))) / peak
        return ToolRun(way, host, step, error, cost * 1e3, values)

    with tempfile.TemporaryDirectory(prefix="importers-") as scratch, load_system(ssp) as system:
        scratch = Path(scratch)
        report(f"importers: the master at {FINE_STEP * 1e3:g} ms, {configuration}")
        fine, _ = master_run(system, configuration, stop_time, FINE_STEP, DEFAULT_COUPLING)
        peak = float(np.max(np.abs(fine)))

        def master(coupling):
            return lambda stop: master_run(system, configuration, stop, STEP, coupling)

        held, ours = (row(way, f"this master, --coupling {coupling}", STEP, master(coupling))
                      for coupling, way in (("jacobi", "the four FMUs, inputs held (Jacobi)"),
                                            (DEFAULT_COUPLING, f"the four FMUs in this master ({DEFAULT_COUPLING})")))
        report("importers: fmucontainer of the four FMUs, in fmpy")
        container = container_fmu(ssp, system, configuration, scratch / "container")
        unpacked, variable = _unpacked(container, scratch), container_variable(container, WATCHED)
        contained = row("a container of them (fmucontainer)", "fmpy", STEP,
                        lambda stop: run_fmu(unpacked, stop, STEP, variable))
        report(f"importers: {SYSTEM_MODEL}.fmu, in fmpy")
        carrier = _unpacked(system_fmu, scratch)
        carried = [row(f"the system FMU, {inner_step * 1e3:g} ms inner steps", "fmpy", step,
                       lambda stop, step=step: run_fmu(carrier, stop, step, WATCHED, {"configuration": configuration}))
                   for step in (STEP, 10 * inner_step)]
        report(f"importers: the four FMUs in libcosim's ECCO, tolerance {ECCO_TOLERANCE:g}")
        ecco = run_ecco(system, configuration, stop_time, ECCO_TOLERANCE, [WATCHED], min_step=ECCO_SMALLEST)
        values = ecco.values[WATCHED]
        grid = np.arange(round(stop_time / STEP) + 1) * STEP
        error = float(np.max(np.abs(values - np.interp(ecco.times, grid_fine(fine), fine)))) / peak
        steps = float(np.median(np.diff(ecco.times)))  # the first sample is the start
        controlled = ToolRun(f"the four FMUs in ECCO (tolerance {ECCO_TOLERANCE:g}, power bond)", "libcosim", steps,
                             error, ecco.seconds / (stop_time * 1e3) * 1e6,
                             np.interp(grid, ecco.times, values))
    return ToolComparison(configuration, [held, contained, *carried, ours, controlled],
                          fine[::round(STEP / FINE_STEP)])


def grid_fine(fine: np.ndarray) -> np.ndarray:
    """The times of the reference's points [s]."""
    return np.arange(fine.size) * FINE_STEP


def run_cost(run: Callable[[float], tuple], stop_time: float, whole_runs: int = 2,
             short_time: float = SHORT_TIME) -> tuple:
    """``run(stop) -> (values, seconds)``: the first whole run's values, and the cost of its steps
    in wall seconds per simulated second, the faster of ``whole_runs`` runs to ``stop_time`` (the
    first may warm up) less the faster of two to ``short_time`` (loading and instantiating the
    FMUs, the same in both, not counted). A shared machine can make the short run the slower: the
    whole run's cost then, loading included."""
    runs = [run(stop_time) for _ in range(whole_runs)]
    seconds = min(s for _, s in runs)
    short = min(run(short_time)[1] for _ in range(2))
    cost = (seconds - short) / (stop_time - short_time) if seconds > short else seconds / stop_time
    return runs[0][0], cost


def master_run(system: System, configuration: str, stop_time: float, step: float, coupling: str,
               watched: str = WATCHED) -> tuple[np.ndarray, float]:
    """This master's run of ``configuration``: ``watched`` at each communication point from t = 0,
    and the run's wall time in seconds."""
    start = time.perf_counter()
    result = simulate(system, configuration, stop_time=stop_time, step_size=step, coupling=coupling)
    return np.asarray(result[watched], dtype=float), time.perf_counter() - start


def _unpacked(fmu: Path, scratch: Path) -> Path:
    """The FMU unpacked once, so that a run's time is the run's, not the archive's."""
    folder = scratch / fmu.stem
    safe_extract(fmu, folder)
    return folder


def tool_table(rows: list[ToolRun]) -> list[str]:
    """The rows as a Markdown table."""
    return ["| way | host | communication step [ms] | error of body acceleration [% of peak] | "
            "cost [µs per ms simulated] |",
            "|---|---|---|---|---|",
            *(f"| {r.way} | {r.host} | {r.communication_step * 1e3:g} | {100 * r.error:.3g} | {r.cost:.0f} |"
              for r in rows)]
