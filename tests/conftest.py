"""Shared fixtures: the built FMUs and SSP (``make test`` builds them first)."""

from __future__ import annotations

import contextlib
import faulthandler
import io
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import venv
import zipfile
from importlib import metadata
from pathlib import Path

import pytest

from cosim.export.components import MODELS  # the one registry of components
from cosim.cli import main

REPOSITORY = Path(__file__).resolve().parent.parent
FMUS = REPOSITORY / "fmus"
SSP = FMUS / "ActiveSuspension.ssp"
CLI = Path(sys.executable).parent / "suspension"

sys.path.insert(0, str(Path(__file__).parent))  # for tests/reference.py


# -- what a crashed test process said ---------------------------------------------------------
# A test process (an xdist worker) that dies of a signal prints faulthandler's report on its
# standard error, long before the summary; a CI that keeps the output's tail loses its head,
# which names the signal and the thread that met it. Each process also writes the report to a
# file of its own, and the summary repeats any that were written.
_CRASHES = "SUSPENSION_TEST_CRASH_REPORTS"


def pytest_configure(config):
    if not hasattr(config, "workerinput") and _CRASHES not in os.environ:  # the controller, or a run without xdist
        config._crash_reports = os.environ[_CRASHES] = tempfile.mkdtemp(prefix="suspension-test-crashes-")


@pytest.hookimpl(trylast=True)  # after pytest's own faulthandler plugin, which writes to stderr
def pytest_sessionstart(session):
    folder = os.environ.get(_CRASHES)
    if folder and os.path.isdir(folder):
        name = getattr(session.config, "workerinput", {}).get("workerid", "main")
        session.config._crash_report = open(Path(folder) / f"{name}-{os.getpid()}.txt", "w")
        faulthandler.enable(file=session.config._crash_report, all_threads=True)


def pytest_terminal_summary(terminalreporter, config):
    folder = getattr(config, "_crash_reports", None)  # only the session that made the folder reads it
    if not folder or not os.path.isdir(folder):
        return
    for report in sorted(Path(folder).glob("*.txt")):
        lines = report.read_text(errors="replace").splitlines()
        if lines:
            terminalreporter.section(f"a test process crashed ({report.stem}): faulthandler's report, its head")
            terminalreporter.write_line("\n".join(lines[:30]))
    shutil.rmtree(folder, ignore_errors=True)


def run_cli(*arguments, cwd) -> subprocess.CompletedProcess:
    """Run ``suspension ARGUMENTS`` in ``cwd``, in this process (``cosim.cli.main``): its exit
    status and what it printed, as a CompletedProcess. (``test_the_console_script_runs``
    starts the installed command itself.)"""
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        try:
            status = main(list(arguments))
        except SystemExit as exit:  # argparse's usage errors and --help
            status = exit.code if isinstance(exit.code, int) else 2
    return subprocess.CompletedProcess(["suspension", *arguments], status, stdout.getvalue(), stderr.getvalue())


def edited_ssp(target: Path, edits: dict) -> Path:
    """A copy of the built SSP at ``target`` with entries edited: {entry name: text -> text}."""
    with zipfile.ZipFile(SSP) as original, zipfile.ZipFile(target, "w") as copy:
        for entry in original.infolist():
            data = original.read(entry)
            if entry.filename in edits:
                data = edits[entry.filename](data.decode()).encode()
            copy.writestr(entry, data)
    return target


def configuration_plan(system, configuration: str) -> dict:
    """What a foreign host needs to co-simulate ``configuration`` of the loaded ``system``:
    ``fmus`` {instance: FMU path}, ``parameters`` {instance: [(type, value reference, value)]},
    ``outputs`` [(instance, value reference)] with their ``columns`` (``instance.variable``), and
    ``connections`` [(source, value reference, target, value reference)]."""
    from cosim import resolve_parameters

    variant = system.for_configuration(configuration)
    parameters = resolve_parameters(variant, configuration)
    plan = {"fmus": {}, "parameters": {}, "outputs": [], "columns": [], "connections": []}
    for name, component in variant.components.items():
        variables = component.variables
        plan["fmus"][name] = str(component.fmu_path)
        plan["parameters"][name] = [(variables[p].type, variables[p].valueReference, value)
                                    for p, value in parameters[name].items()]
        for output in component.names("output"):
            plan["outputs"].append((name, variables[output].valueReference))
            plan["columns"].append(f"{name}.{output}")
    for connection in variant.connections:
        (source, output), (target, name) = connection.source, connection.target
        plan["connections"].append((source, variant.components[source].variables[output].valueReference,
                                    target, variant.components[target].variables[name].valueReference))
    return plan


BARE = {"HOME": os.environ.get("HOME", "/root"), "PATH": "/usr/bin:/bin"}  # env -i HOME=$HOME PATH=/usr/bin:/bin
TOLERANCE = 1e-9  # of each output's peak


def fmpy_headers() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def compile_c(source: Path, target: Path, *flags: str) -> Path:
    subprocess.run(["gcc", "-O2", "-Wall", "-Wno-format-truncation", f"-I{fmpy_headers()}", str(source), "-o",
                    str(target), *flags], check=True, capture_output=True, text=True)
    return target


@pytest.fixture(scope="session")
def c_host(tmp_path_factory) -> Path:
    """The C host of tests/hosts/fmi_host.c, compiled once per session."""
    return compile_c(REPOSITORY / "tests" / "hosts" / "fmi_host.c", tmp_path_factory.mktemp("host") / "fmi_host",
                     "-ldl", "-lz", "-lm")


def run_host(host: Path, plan: list[str], folder: Path, environment: dict | None = None, wrapper: list[str] = ()):
    """Run the C host on ``plan`` (behind ``wrapper``, a command that runs the rest: a private
    namespace); (completed process, result table or None)."""
    import numpy as np

    (folder / "plan.txt").write_text("\n".join(plan) + "\n")
    result = folder / "result.csv"
    done = subprocess.run([*wrapper, str(host), str(folder / "plan.txt"), str(result)], capture_output=True,
                          text=True, env=environment or BARE, timeout=300)
    return done, (np.loadtxt(result, delimiter=",", skiprows=1, ndmin=2) if done.returncode == 0 else None)


def references(fmu: Path) -> dict[str, int]:
    from fmpy import read_model_description

    return {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}


def cross_check_plan(model: str, fmu: Path):
    """(C host plan, expected table, column names) that re-simulate ``fmu`` (an FMU of ``model``)
    over its FMI cross-check inputs, against the reference result written at build time."""
    import numpy as np
    from fmpy.util import read_csv

    from cosim import __version__
    from cosim.export.cross_check import STEP, folder, input_names, stop_time

    directory = folder(FMUS / "cross-check", model, __version__)
    vr = references(fmu)
    reference = read_csv(str(directory / f"{model}_ref.csv"))
    outputs = list(reference.dtype.names[1:])
    plan = [f"fmu m {fmu}", f"step {STEP!r}", f"stop {stop_time(model)!r}",
            *(f"output m {vr[n]}" for n in outputs)]
    if input_names(model):
        plan += [f"inputs {directory / f'{model}_in.csv'}",
                 *(f"input m {vr[n]} {column + 1}" for column, n in enumerate(input_names(model)))]
    return plan, np.column_stack([reference[n] for n in reference.dtype.names]), ["time", *outputs]


def jacobi_plan(configured: dict, stop: float, step: float = 1e-3, fmus: dict | None = None):
    """(C host plan, result columns) co-simulating a configuration_plan by plain Jacobi; ``fmus``
    ({instance: FMU path}) in place of the plan's own FMUs."""
    plan = [f"step {step!r}", f"stop {stop!r}"]
    for name, path in configured["fmus"].items():
        plan.append(f"fmu {name} {(fmus or {}).get(name, path)}")
        for kind, reference, value in configured["parameters"][name]:
            if kind == "String" and value == "":
                continue  # a plan line cannot hold an empty text; the FMUs' empty Strings are their start values
            kind = {"Real": "real", "Integer": "int", "Boolean": "bool", "String": "string"}[kind]
            text = str(int(value)) if kind in ("int", "bool") else repr(value) if kind == "real" else value
            plan.append(f"{kind} {name} {reference} {text}")
    plan += [f"output {name} {reference}" for name, reference in configured["outputs"]]
    plan += ["connect {} {} {} {}".format(*connection) for connection in configured["connections"]]
    return plan, configured["columns"]


def hiding(folders=(), files=()) -> list[str]:
    """A command prefix that runs the rest in a private mount namespace (``unshare -m``, as root)
    where ``folders`` are empty and ``files`` are /dev/null: another machine, for what runs in it."""
    files = dict.fromkeys(Path(file).resolve() for file in files if Path(file).exists())  # before their folders
    mounts = [f"mount --bind /dev/null '{file}'" for file in files]
    mounts += [f"mount -t tmpfs none '{folder}'" for folder in folders if Path(folder).is_dir()]
    return ["unshare", "-m", "sh", "-c", " && ".join([*mounts, 'exec "$@"']), "hiding"]


def c_compilers() -> list[Path]:
    """The C and C++ compilers of this machine (gcc and its cross-named and versioned files, cc,
    c89, c99, g++, c++, clang), for ``hiding``'s files: a machine without a compiler."""
    found = {shutil.which(name) for name in ("gcc", "cc", "c89", "c99", "g++", "c++", "clang")} - {None}
    found |= {str(path) for pattern in ("gcc*", "*-linux-gnu-gcc*", "c89*", "c99*")
              for path in Path("/usr/bin").glob(pattern)}
    return sorted(map(Path, found))


def the_build() -> list[Path]:
    """The folders of the build's interpreter, to hide for "another machine": the project's venv,
    and its base interpreter's prefix unless that is a distribution's (``/usr``: the system the
    namespace itself needs; Debian's Python is then hidden, where a test wants it, with
    every_python's files)."""
    from cosim.export.standalone import SYSTEM_PREFIXES

    base = sys.base_prefix.rstrip("/") or "/"
    return [REPOSITORY / ".venv", *([] if base in SYSTEM_PREFIXES else [Path(base)])]


def every_python() -> tuple[list[Path], list[Path]]:
    """(folders, files) holding every Python of this machine: pyenv's, the project's venv, Debian's
    (its executables, its library folders and libpython)."""
    from glob import glob

    folders = [Path.home() / ".pyenv", REPOSITORY / ".venv", *map(Path, glob("/usr/lib/python3*")),
               *map(Path, glob("/usr/local/lib/python3*"))]
    files = [*map(Path, glob("/usr/bin/python3*")), *map(Path, glob("/usr/local/bin/python3*")),
             *map(Path, glob("/usr/lib/x86_64-linux-gnu/libpython3*")), *map(Path, glob("/usr/local/lib/libpython3*"))]
    return folders, files


def needs_namespaces():
    """Skip unless this process may make private mount namespaces (root with unshare; CI is)."""
    if os.geteuid() != 0 or shutil.which("unshare") is None:
        pytest.skip("a private mount namespace needs root and unshare (CI has both)")


def apt_install(*packages: str) -> None:
    """Install Debian packages with apt-get (as root; CI is): for a test whose subject is a program
    or library of the distribution, or a tool that needs one. The caller says why. Where they
    cannot be had (no root, no apt-get, no package source), the test is skipped with the reason."""
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        pytest.skip(f"needs {', '.join(packages)} from the distribution, which only apt-get as root installs")
    for command in (["apt-get", "update", "-qq"],
                    ["apt-get", "install", "-y", "-qq", "--no-install-recommends", *packages]):
        done = subprocess.run(command, capture_output=True, text=True, timeout=900,
                              env={"PATH": "/usr/sbin:/usr/bin:/sbin:/bin", "DEBIAN_FRONTEND": "noninteractive"})
        if done.returncode:
            pytest.skip(f"needs {', '.join(packages)} from the distribution; {' '.join(command[:2])} failed: "
                        f"{done.stderr.strip()[-300:]}")


def pip_install(pip: Path, *packages: str) -> None:
    """Install packages from the package index into the environment of ``pip``; the test is skipped
    with the reason where the index cannot be reached."""
    done = subprocess.run([str(pip), "install", "--quiet", "--disable-pip-version-check", *packages],
                          capture_output=True, text=True, timeout=900)
    if done.returncode:
        pytest.skip(f"needs {', '.join(packages)} from the package index, which pip could not install: "
                    f"{done.stderr.strip()[-300:]}")


@pytest.fixture(scope="session")
def ecos():
    """ecospy (a test dependency), whose engine links Intel's oneTBB: the wheel does not carry
    libtbb.so.12, so Debian's libtbb12 is installed with apt-get when it is missing (under a lock:
    the test processes may ask at once)."""
    import ctypes
    import fcntl

    with open("/tmp/suspension-tests-apt.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            ctypes.CDLL("libtbb.so.12")
        except OSError:
            apt_install("libtbb12")
    import ecospy

    return ecospy


SCRIPT = REPOSITORY / "tests" / "hosts" / "fmpy_script.py"
PROJECT_MODULES = {"cosim", "fmu_runtime", "plant", "actuator", "controller"}


def _closure(names: list[str]) -> list[metadata.Distribution]:
    """The distributions ``names`` and everything they require (markers evaluated, no extras)."""
    from packaging.requirements import Requirement

    found, queue = {}, list(names)
    while queue:
        name = re.sub(r"[-_.]+", "-", queue.pop()).lower()
        if name in found:
            continue
        found[name] = distribution = metadata.distribution(name)
        for text in distribution.requires or ():
            requirement = Requirement(text)
            if requirement.marker is None or requirement.marker.evaluate({"extra": ""}):
                queue.append(requirement.name)
    return list(found.values())


@pytest.fixture(scope="session")
def clean_python(tmp_path_factory) -> Path:
    """The interpreter of a new virtual environment holding only fmpy, pythonfmu, numpy, scipy."""
    root = tmp_path_factory.mktemp("clean") / "venv"
    venv.create(root, with_pip=False, symlinks=True)
    python = root / "bin" / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    for distribution in _closure(["fmpy", "pythonfmu", "numpy", "scipy"]):
        source = Path(distribution.locate_file(""))
        for top in sorted({Path(f).parts[0] for f in distribution.files or () if not str(f).startswith("..")}):
            if not (site / top).exists() and top not in PROJECT_MODULES:
                (site / top).symlink_to(source / top)
    check = subprocess.run([str(python), "-c", "import fmpy, pythonfmu, numpy, scipy, cosim"], capture_output=True,
                           text=True, cwd=root)
    assert "No module named 'cosim'" in check.stderr, check.stderr  # the project is not there
    return python


def run_script(python: Path, plan: dict, folder: Path) -> dict:
    """Run tests/hosts/fmpy_script.py on ``plan`` with ``python``; its results by name."""
    import numpy as np

    (folder / "plan.json").write_text(json.dumps(plan))
    done = subprocess.run([str(python), str(SCRIPT), str(folder / "plan.json"), str(folder / "result.npz")],
                          capture_output=True, text=True, timeout=600, cwd=folder)
    assert done.returncode == 0, done.stderr[-3000:]
    with np.load(folder / "result.npz") as results:
        return dict(results)


def assert_within_peak(got, expected, tolerance: float, label: str, names=None) -> None:
    """Every column of ``got`` within ``tolerance`` of the peak of the same column of ``expected``."""
    import numpy as np

    assert got.shape == expected.shape, label
    scale = np.maximum(np.max(np.abs(expected), axis=0), 1e-12)
    error = np.max(np.abs(got - expected), axis=0) / scale
    worst = int(np.argmax(error))
    column = names[worst] if names else f"column {worst}"
    assert error[worst] < tolerance, f"{label}: {column} off by {error[worst]:.2e} of its peak"


def libcosim_rows(fmu: Path, configuration: str, step: float, stop: float, names: list[str]):
    """A system FMU of ``configuration`` in libcosim's fixed-step master: ``names`` after each step."""
    import numpy as np
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    execution = CosimExecution.from_step_size(step_size=round(step * 1e9))
    slave = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(fmu), instance_name="system"))
    vr = references(fmu)
    execution.string_initial_value(slave, vr["configuration"], configuration)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    rows = []
    for _ in range(round(stop / step)):
        execution.step(1)
        rows.append(observer.last_real_values(slave, [vr[name] for name in names]))
    return np.array(rows)


def ecos_rows(ecos, fmu: Path, configuration: str, step: float, stop: float, names: list[str]):
    """A system FMU of ``configuration`` in ecos (the ``ecos`` fixture's module): ``names`` at the
    start and after each step."""
    import numpy as np

    structure = ecos.EcosSimulationStructure()
    structure.add_model("system", str(fmu))
    structure.add_parameter_set("chosen", {"system::configuration": configuration})
    rows = []
    with ecos.EcosSimulation(structure=structure, step_size=step) as simulation:
        simulation.init(parameter_set="chosen")
        rows.append([simulation.get_real(f"system::{name}") for name in names])
        for _ in range(round(stop / step)):
            simulation.step()
            rows.append([simulation.get_real(f"system::{name}") for name in names])
    return np.array(rows)


@pytest.fixture(scope="module")
def faulty_fmu(built, tmp_path_factory) -> Path:
    """The controller FMU of tests/faults/faulty_controller_fmu.py (a fault of fault.kind from
    fault.time on), built once per test module, in a folder of its own."""
    from cosim.export.components import ComponentBuild
    from cosim.export.fmus import build_fmu

    folder = tmp_path_factory.mktemp("faulty")
    return build_fmu(ComponentBuild("FaultyController", "tests/faults/faulty_controller_fmu.py", ()), folder)


def with_controller(target: Path, fmu: Path, replaced: str = "FeedbackController.fmu") -> Path:
    """A copy of the built SSP at ``target`` whose SSDs run ``fmu`` in place of ``replaced`` (by
    default the controller's FMU)."""
    with zipfile.ZipFile(SSP) as original, zipfile.ZipFile(target, "w") as copy:
        for entry in original.infolist():
            data = original.read(entry)
            if entry.filename.endswith(".ssd"):
                data = data.replace(f"resources/{replaced}".encode(), f"resources/{fmu.name}".encode())
            copy.writestr(entry, data)
        copy.write(fmu, f"resources/{fmu.name}")
    return target


@pytest.fixture(scope="session")
def built() -> Path:
    """The fmus/ folder; fails (not skips) when the FMUs have not been built."""
    missing = [m for m in MODELS if not (FMUS / f"{m}.fmu").is_file()] + ([] if SSP.is_file() else [SSP.name])
    if missing:
        pytest.fail(f"built FMUs missing ({', '.join(missing)}): run 'make test' or 'suspension build'")
    return FMUS


@pytest.fixture(scope="session")
def system(built):
    from cosim import load_system

    with load_system(SSP) as loaded:
        yield loaded


@pytest.fixture(scope="session")
def configuration_parameters(system):
    """``instance.variable`` -> SI value, for each shipped configuration."""
    from cosim import parameter_values

    return {name: parameter_values(system, name) for name in system.configurations}


@pytest.fixture
def ssp_copy(built, tmp_path) -> Path:
    copy = tmp_path / "copy.ssp"
    shutil.copy2(SSP, copy)
    return copy
