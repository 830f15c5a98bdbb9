"""Shared fixtures: the built FMUs and SSP (``make test`` builds them first)."""

from __future__ import annotations

import contextlib
import io
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from cosim.export.components import MODELS  # the one registry of components
from cosim.cli import main

REPOSITORY = Path(__file__).resolve().parent.parent
FMUS = REPOSITORY / "fmus"
SSP = FMUS / "ActiveSuspension.ssp"
CLI = Path(sys.executable).parent / "suspension"

sys.path.insert(0, str(Path(__file__).parent))  # for tests/reference.py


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


def assert_within_peak(got, expected, tolerance: float, label: str, names=None) -> None:
    """Every column of ``got`` within ``tolerance`` of the peak of the same column of ``expected``."""
    import numpy as np

    assert got.shape == expected.shape, label
    scale = np.maximum(np.max(np.abs(expected), axis=0), 1e-12)
    error = np.max(np.abs(got - expected), axis=0) / scale
    worst = int(np.argmax(error))
    column = names[worst] if names else f"column {worst}"
    assert error[worst] < tolerance, f"{label}: {column} off by {error[worst]:.2e} of its peak"


def with_controller(target: Path, fmu: Path) -> Path:
    """A copy of the built SSP at ``target`` whose SSDs run ``fmu`` in place of FeedbackController.fmu."""
    with zipfile.ZipFile(SSP) as original, zipfile.ZipFile(target, "w") as copy:
        for entry in original.infolist():
            data = original.read(entry)
            if entry.filename.endswith(".ssd"):
                data = data.replace(b"resources/FeedbackController.fmu", f"resources/{fmu.name}".encode())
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
