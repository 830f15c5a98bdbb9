"""Throughput of one co-simulated step, side by side, in one run (the machine is shared: read ratios).

    (a) the master on the full system (four FMUs, thesis-ch4-optimised, 1 ms, 10 s simulated), with
        the coupling scheme of --coupling (default: the master's default, taylor2), and (a') with
        --coupling jacobi (inputs held over the step)
    (b) the FMI-call floor: the same get, set and doStep calls in the same order, straight to the
        C functions of FMUs that do nothing (built here from the real FMUs' variable lists), from a
        Python loop; (b') the master itself on those null FMUs
    (c) libcosim on the same variant SSD at the same step
    (d) a monolithic NumPy reference of the same linear equations (exact discretisation)
    (e) ecos (ecospy) on the same variant SSD, with its thread pool on every core, and (e') pinned
        to one core (its pool then has one thread: faster here, where the FMUs share one Python)
    (f) the C host of tests/hosts on the four FMUs, inputs held (as a C tool wires them), and
        (g) on fmus/ActiveSuspensionSystem.fmu (the master's taylor2 coupling inside, 1 ms inner
        steps), each from a bare environment, timed by the host around its stepping loop (loading
        the FMUs and starting their Python are not counted)
    (h) libcosim's error-controlled master, ECCO (a power bond at each actuator; tolerance 1e-3,
        steps from 0.1 ms), over at most 1 s: its own steps, their number and cost, its real-time
        factor (cosim.runtime.libcosim.run_ecco; benchmarks/work_precision.py sets its error beside)

Prints microseconds per step (the best of --repeat interleaved runs; of the master, its steps:
a run less a short one, as the other engines' stepping alone is timed, its set-up printed
apart), the ratios the performance issues aim at, and the real-time factor.
With --system full-car: the whole car (ten FMUs) in the master, libcosim and ecos instead, and the
quarter car's master beside it (the ratio of their steps).
Run:  .venv/bin/python benchmarks/throughput.py [--stop-time 10] [--repeat 3] [--coupling gauss-seidel]
      [--system full-car]
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

REPOSITORY = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPOSITORY / "tests"))  # the tests' C host and its plans (tests/conftest.py)
SSP = REPOSITORY / "fmus" / "ActiveSuspension.ssp"
CONFIGURATION = "thesis-ch4-optimised"
FULL_CAR = "full-car-thesis-ch4-optimised"  # --system full-car: ten FMUs, the thesis's law at each corner
STEP = 1e-3

NULL_SLAVE = '''
"""{model} that does nothing: the real wrapper's variables, derivative interface and FMI layer,
with a model that keeps every output at 0."""

from {module} import {wrapper} as _Real


class _Nothing:
    pass


class Null{model}(_Real):
    model_name = "{model}"

    def create_model(self, parameters):
        self._zeros = {{d.name: 0.0 for d in self.outputs}}
        return _Nothing()

    def advance(self, time, step_size):
        pass

    def evaluate_outputs(self):
        return self._zeros

    def evaluate_all(self):
        return self._zeros
'''


def build_null_ssp(folder: Path) -> Path:
    """A copy of the SSP whose FMUs do nothing but have every variable and the same FMI layer
    (built by the project's build: front library, derivative interface, private package)."""
    from cosim.export.components import COMPONENTS, ComponentBuild, slave_class
    from cosim.export.fmus import build_fmu

    null_ssp = folder / "Null.ssp"
    null = {}
    for component in COMPONENTS:
        script = folder / f"null_{component.model.lower()}.py"
        script.write_text(NULL_SLAVE.format(model=component.model, module=component.module,
                                            wrapper=slave_class(component).__name__))
        built = build_fmu(ComponentBuild(component.model, str(script), ()), folder / "null")
        null[component.model] = built.read_bytes()
    with zipfile.ZipFile(SSP) as original, zipfile.ZipFile(null_ssp, "w") as copy:
        for entry in original.infolist():
            data = original.read(entry)
            if entry.filename.endswith(".fmu"):
                data = null[Path(entry.filename).stem]
            copy.writestr(entry, data)
    return null_ssp


def per_step(seconds: float, steps: int) -> float:
    return seconds / steps * 1e6


SHORT = 10  # steps of the short run whose time, a run's set-up, the master's figures leave out


def master(ssp: Path, steps: int, coupling: str, configuration: str = CONFIGURATION) -> float:
    """µs per step of the master's steps: a run of ``steps`` less a run of SHORT steps, so that its
    set-up (the FMUs' reset and initialisation, the result table; SETUP keeps it) is not counted, as
    the other engines' stepping alone is timed."""
    from cosim import load_system, simulate

    with load_system(ssp) as system:
        simulate(system, configuration, stop_time=0.05, step_size=STEP, coupling=coupling)  # warm-up
        times = []
        for count in (SHORT, steps):
            start = time.perf_counter()
            simulate(system, configuration, stop_time=count * STEP, step_size=STEP, coupling=coupling)
            times.append(time.perf_counter() - start)
        key = (configuration, coupling, ssp.name)
        SETUP[key] = min(SETUP.get(key, math.inf), times[0])
        return per_step(times[1] - times[0], steps - SHORT)


SETUP: dict[tuple, float] = {}  # (configuration, coupling, SSP): the fastest short run's seconds


def call_floor(null_ssp: Path, steps: int, coupling: str) -> float:
    """The master's calls, in its order, as a bare loop over prepared ctypes calls."""
    from cosim import load_system
    from cosim.runtime.instance import FmuInstance
    from cosim.runtime.master import fast_call
    from cosim.runtime.parameters import resolve_parameters
    from cosim.runtime.schedule import EXCHANGED_ORDER, propagation_schedule

    with load_system(null_ssp) as system:
        system = system.for_configuration(CONFIGURATION)
        parameters = resolve_parameters(system, CONFIGURATION)
        _, operations = propagation_schedule(system, EXCHANGED_ORDER[coupling])
        instances = {name: FmuInstance(component) for name, component in system.components.items()}
        try:
            for name, instance in instances.items():
                instance.enter_initialization(parameters[name], 0.0)
                instance.exit_initialization()
            steppers = [instance.stepper() for instance in instances.values()]
            calls = [(o.reads, fast_call(instances[o.instance], o), o.slots) for o in operations]
            row = np.zeros(max(int(o.slots.max()) for o in operations) + 1)
            start = time.perf_counter()
            for k in range(steps):
                for do_step in steppers:
                    do_step(k * STEP, STEP)
                for is_get, call, slots in calls:
                    if is_get:
                        call()
                    else:
                        call(row, slots)
            return per_step(time.perf_counter() - start, steps)
        finally:
            for instance in instances.values():
                instance.free()


def ecos(steps: int, variant: Path, pinned: bool, configuration: str = CONFIGURATION) -> float:
    """ecos in a process of its own (its thread pool is sized when it starts), on one core if ``pinned``."""
    with ProcessPoolExecutor(1, mp_context=get_context("spawn")) as child:
        return child.submit(_ecos_in_child, steps, str(variant), pinned, configuration).result()


def _ecos_in_child(steps: int, variant: str, pinned: bool, configuration: str) -> float:
    if pinned:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    from ecospy import EcosSimulation

    with EcosSimulation(step_size=STEP, ssp_path=variant) as simulation:
        simulation.init(parameter_set=configuration)  # the .ssv files' ParameterSet name
        simulation.step(10)  # warm-up
        start = time.perf_counter()
        simulation.step(steps)
        return per_step(time.perf_counter() - start, steps)


def c_host_plans(folder: Path) -> dict[str, callable]:
    """The tests' C host, compiled here, and its plans as functions of the number of steps: the
    four FMUs wired with held inputs, and the system FMU; each records the body acceleration."""
    from conftest import compile_c, configuration_plan, jacobi_plan, references
    from cosim import load_system

    host = compile_c(REPOSITORY / "tests" / "hosts" / "fmi_host.c", folder / "fmi_host", "-ldl", "-lz", "-lm")
    with load_system(SSP) as system:
        configured = configuration_plan(system, CONFIGURATION)
    body = next(o for o, c in zip(configured["outputs"], configured["columns"]) if c == "plant.body.a")
    configured = {**configured, "outputs": [body], "columns": ["plant.body.a"]}
    built = {name: SSP.with_name(Path(path).name) for name, path in configured["fmus"].items()}  # the SSP's, built
    system_fmu = SSP.with_name("ActiveSuspensionSystem.fmu")
    vr = references(system_fmu)
    return {
        "held": lambda n: (host, jacobi_plan(configured, n * STEP, STEP, built)[0]),
        "system": lambda n: (host, [f"fmu sys {system_fmu}", f"string sys {vr['configuration']} {CONFIGURATION}",
                                    f"step {STEP!r}", f"stop {n * STEP!r}", f"output sys {vr['plant.body.a']}"]),
    }


def in_c_host(plan_of, steps: int, folder: Path) -> float:
    """µs per step of the C host's stepping loop (its own clock: loading the FMUs and starting
    their Python are not counted), from a bare environment."""
    from conftest import BARE

    host, plan = plan_of(steps)
    (folder / "plan.txt").write_text("\n".join(plan) + "\n")
    done = subprocess.run([str(host), str(folder / "plan.txt"), str(folder / "result.csv")], check=True,
                          env={**BARE, "FMI_HOST_TIMING": "1"}, capture_output=True, text=True, timeout=600)
    seconds = float(done.stderr.split("stepping: ")[1].split()[3])
    return per_step(seconds, steps)


def libcosim(steps: int, folder: Path, configuration: str = CONFIGURATION) -> float:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.WARNING)
    unpacked = folder / "unpacked"
    zipfile.ZipFile(SSP).extractall(unpacked)
    execution = CosimExecution.from_ssp_file(str(unpacked / f"{configuration}.ssd"), step_size=round(STEP * 1e9))
    execution.step(10)  # warm-up
    start = time.perf_counter()
    execution.step(steps)
    elapsed = time.perf_counter() - start
    del execution
    return per_step(elapsed, steps)


def monolithic(steps: int) -> float:
    """The closed loop of the same parameters as one discrete linear system, in a NumPy loop."""
    from scipy.linalg import expm

    from cosim import load_system
    from cosim.analysis.linear import LinearModel

    with load_system(SSP) as system:
        model = LinearModel.of(system, CONFIGURATION)
    n = len(model.b)
    augmented = np.zeros((n + 1, n + 1))
    augmented[:n, :n], augmented[:n, n] = model.a, model.b
    transition = expm(augmented * STEP)
    ad, bd = transition[:n, :n], transition[:n, n]
    state, outputs = np.zeros(n), np.empty((steps, len(model.d)))
    start = time.perf_counter()
    for k in range(steps):
        road = 0.1016 if k >= 100 else 0.0
        state = ad @ state + bd * road
        outputs[k] = model.c @ state + model.d * road
    return per_step(time.perf_counter() - start, steps)


ECCO_TOLERANCE, ECCO_SMALLEST = 1e-3, 1e-4


def ecco(configuration: str, stop_time: float) -> tuple[int, float]:
    """(h): libcosim's ECCO on ``configuration`` over ``stop_time``: (steps, wall seconds)."""
    from cosim.runtime.libcosim import run_ecco
    from cosim.runtime.system import load_system

    with load_system(SSP) as system:
        watched = "plant.body.a" if configuration == CONFIGURATION else "plant.heave.a"
        run = run_ecco(system, configuration, stop_time, ECCO_TOLERANCE, [watched], min_step=ECCO_SMALLEST)
    return run.steps, run.seconds


def print_setup() -> None:
    """The master's set-up per run (SETUP), which its figures above leave out."""
    for (configuration, coupling, ssp), seconds in SETUP.items():
        if ssp == SSP.name:
            print(f"the master's set-up of a run ({configuration}, {coupling}; a run of {SHORT} steps): "
                  f"{seconds * 1e3:.1f} ms")


def print_ecco(configuration: str, stop_time: float, reference: float, label: str) -> None:
    """(h)'s lines: ECCO's steps, their cost, and its cost per simulated second against ``reference``'s
    (µs per 1 ms step of the row named ``label``)."""
    stop = min(stop_time, 1.0)
    steps, seconds = ecco(configuration, stop)
    print(f"\n(h) libcosim's ECCO (tolerance {ECCO_TOLERANCE:g}, steps from {ECCO_SMALLEST * 1e3:g} ms), {stop:g} s: "
          f"{steps / stop:,.0f} steps per simulated second, {seconds / steps * 1e6:.1f} us per step, "
          f"{stop / seconds:.2f} x real time")
    print(f"(h) / {label}, per simulated second = {seconds / stop / (reference * 1e-6 / STEP):.1f}")


def full_car(steps: int, coupling: str, repeat: int) -> None:
    """The whole car's ten FMUs: the master (its coupling and Jacobi), libcosim and ecos on the same variant SSD."""
    from cosim.analysis.importers import variant_ssp

    folder = Path(tempfile.mkdtemp(prefix="throughput_"))
    try:
        variant = variant_ssp(SSP, FULL_CAR, folder / "variant")
        measures = {
            f"master, {coupling}": lambda: master(SSP, steps, coupling, FULL_CAR),
            f"master, {coupling}, the quarter car": lambda: master(SSP, steps, coupling),
            "master, --coupling jacobi": lambda: master(SSP, steps, "jacobi", FULL_CAR),
            "libcosim, same SSD": lambda: libcosim(steps, folder, FULL_CAR),
            "ecos, same SSD, every core": lambda: ecos(steps, variant, False, FULL_CAR),
            "ecos, same SSD, one core": lambda: ecos(steps, variant, True, FULL_CAR),
        }
        figures = {label: float("inf") for label in measures}
        for _ in range(repeat):
            for label, measure in measures.items():
                figures[label] = min(figures[label], measure())
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print(f"\n{steps} steps of {STEP * 1000:g} ms, {FULL_CAR} (ten FMUs), best of {repeat}\n")
    print(f"{'':46s} {'us/step':>9s} {'x real time':>12s}")
    for label, value in figures.items():
        print(f"{label:46s} {value:9.1f} {STEP * 1e6 / value:12.1f}")
    ours = figures[f"master, {coupling}"]
    print(f"\nreal time = {STEP * 1e6 / ours:.1f} x   (aim >= 10)")
    print(f"whole car / quarter car, per step = {ours / figures[f'master, {coupling}, the quarter car']:.2f}   "
          "(aim <= 2.5)")
    for label in ("libcosim, same SSD", "ecos, same SSD, every core", "ecos, same SSD, one core"):
        print(f"{label} / master = {figures[label] / ours:.2f}")
    print_setup()
    print_ecco(FULL_CAR, steps * STEP, ours, "the master")


def main() -> None:
    from cosim.runtime.schedule import COUPLINGS, DEFAULT_COUPLING

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=10.0, help="simulated seconds (default: %(default)s)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each, the fastest counts (default: %(default)s)")
    parser.add_argument("--coupling", choices=COUPLINGS[:3], default=DEFAULT_COUPLING,
                        help="scheme of (a) and (b) (default: %(default)s)")
    parser.add_argument("--system", choices=("quarter-car", "full-car"), default="quarter-car",
                        help=f"the quarter car ({CONFIGURATION}, every engine) or the whole car ({FULL_CAR}: the "
                             "master, libcosim and ecos) (default: %(default)s)")
    arguments = parser.parse_args()
    coupling = arguments.coupling
    steps = round(arguments.stop_time / STEP)
    if arguments.system == "full-car":
        full_car(steps, coupling, arguments.repeat)
        return
    folder = Path(tempfile.mkdtemp(prefix="throughput_"))
    try:
        print("building null FMUs ...", flush=True)
        null_ssp = build_null_ssp(folder)
        from cosim.analysis.importers import variant_ssp

        variant = variant_ssp(SSP, CONFIGURATION, folder / "variant")
        plans = c_host_plans(folder)
        measures = {
            "(a) master, full system": lambda: master(SSP, steps, coupling),
            "(a') master, --coupling jacobi": lambda: master(SSP, steps, "jacobi"),
            "(b) FMI-call floor (null FMUs, bare calls)": lambda: call_floor(null_ssp, steps, coupling),
            "(b') master on the null FMUs": lambda: master(null_ssp, steps, coupling),
            "(c) libcosim, same SSD": lambda: libcosim(steps, folder),
            "(d) monolithic NumPy": lambda: monolithic(steps),
            "(e) ecos, same SSD, every core": lambda: ecos(steps, variant, pinned=False),
            "(e') ecos, same SSD, one core": lambda: ecos(steps, variant, pinned=True),
            "(f) C host, four FMUs, held inputs": lambda: in_c_host(plans["held"], steps, folder),
            "(g) C host, the system FMU": lambda: in_c_host(plans["system"], steps, folder),
        }
        figures = {label: float("inf") for label in measures}
        for _ in range(arguments.repeat):  # interleaved, best of each: the machine is shared
            for label, measure in measures.items():
                figures[label] = min(figures[label], measure())
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print(f"\n{steps} steps of {STEP * 1000:g} ms ({arguments.stop_time:g} s simulated), {CONFIGURATION}, "
          f"coupling {coupling}, best of {arguments.repeat}\n")
    print(f"{'':46s} {'us/step':>9s} {'x real time':>12s}")
    for label, value in figures.items():
        print(f"{label:46s} {value:9.1f} {STEP * 1e6 / value:12.1f}")
    a, jacobi, b = (figures[k] for k in ("(a) master, full system", "(a') master, --coupling jacobi",
                                         "(b) FMI-call floor (null FMUs, bare calls)"))
    c = figures["(c) libcosim, same SSD"]
    ecos_default, ecos_pinned = figures["(e) ecos, same SSD, every core"], figures["(e') ecos, same SSD, one core"]
    system_fmu = figures["(g) C host, the system FMU"]
    print(f"\n(a) / (b)              = {a / b:.2f}   (aim <= 1.2)")
    print(f"(a) / (e), (a) / (e')  = {a / ecos_default:.2f}, {a / ecos_pinned:.2f}   (aim: (a) / (e') <= 1)")
    print(f"(e) / (a'), (e') / (a')  = {ecos_default / jacobi:.2f}, {ecos_pinned / jacobi:.2f}   "
          "(aim: (e') / (a') >= 2)")
    print(f"(g) / (a)              = {system_fmu / a:.2f}   (aim <= 1: the system FMU no dearer than the master)")
    print(f"(c) / (a)              = {c / a:.1f}   (aim >= 8)")
    print(f"real time              = {STEP * 1e6 / a:.1f} x   (aim >= 25)")
    print_setup()
    print_ecco(CONFIGURATION, arguments.stop_time, a, "(a)")


if __name__ == "__main__":
    main()
