"""The exchanged FMUs in hosts that are not this project: a C host started with a bare
environment (as Simulink, Dymola or Silver load an FMU), and the interpreter the FMU finds
or is pointed at.

The C host (tests/hosts/fmi_host.c) unpacks each FMU, dlopens its binary with RTLD_LOCAL
and calls the FMI functions; it knows nothing of Python, so the FMU's front library loads
the interpreter recorded at build time.
"""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.util import read_csv

from conftest import FMUS, MODELS, REPOSITORY, assert_within_peak, configuration_plan
from cosim import __version__, simulate
from cosim.export.cross_check import STEP, STOP, folder, input_names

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
    return compile_c(REPOSITORY / "tests" / "hosts" / "fmi_host.c", tmp_path_factory.mktemp("host") / "fmi_host",
                     "-ldl", "-lz", "-lm")


def run_host(host: Path, plan: list[str], folder: Path, environment: dict | None = None):
    """Run the C host on ``plan``; (completed process, result table or None)."""
    (folder / "plan.txt").write_text("\n".join(plan) + "\n")
    result = folder / "result.csv"
    done = subprocess.run([str(host), str(folder / "plan.txt"), str(result)], capture_output=True, text=True,
                          env=environment or BARE, timeout=300)
    return done, (np.loadtxt(result, delimiter=",", skiprows=1, ndmin=2) if done.returncode == 0 else None)


def references(fmu: Path) -> dict[str, int]:
    return {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}


@pytest.mark.parametrize("model", MODELS)
def test_the_c_host_reproduces_each_cross_check_reference_from_a_bare_environment(built, c_host, tmp_path, model):
    directory = folder(FMUS / "cross-check", model, __version__)
    fmu = directory / f"{model}.fmu"
    vr = references(fmu)
    reference = read_csv(str(directory / f"{model}_ref.csv"))
    outputs = list(reference.dtype.names[1:])
    plan = [f"fmu m {fmu}", f"step {STEP!r}", f"stop {STOP!r}", *(f"output m {vr[n]}" for n in outputs)]
    if input_names(model):
        plan += [f"inputs {directory / f'{model}_in.csv'}",
                 *(f"input m {vr[n]} {column + 1}" for column, n in enumerate(input_names(model)))]
    done, result = run_host(c_host, plan, tmp_path)
    assert done.returncode == 0, done.stderr
    expected = np.column_stack([reference[n] for n in reference.dtype.names])
    assert_within_peak(result, expected, TOLERANCE, model, ["time", *outputs])
    assert np.ptp(expected[:, 1:], axis=0).max() > 0  # the reference exercises the model


def _signals(step: float, stop: float):
    """Smooth inputs with their exact first and second derivatives: rows of (t, u, u', u'')."""
    t = np.arange(round(stop / step) + 1) * step
    return t, (0.03 * np.sin(6 * t), 0.18 * np.cos(6 * t), -1.08 * np.sin(6 * t)), \
        (400 * np.cos(11 * t), -4400 * np.sin(11 * t), -48400 * np.cos(11 * t))


def test_the_c_host_drives_the_standard_derivative_functions(built, c_host, tmp_path):
    """QuarterCar with its inputs given as values and first and second derivatives
    (fmi2SetRealInputDerivatives, one call for both inputs and orders), its output
    derivatives read by fmi2GetRealOutputDerivatives: the same as the Python slave in-process
    given the same polynomials, and the exact solution's derivatives as the core reports them."""
    from cosim.export.components import component_of, slave_class

    fmu = FMUS / "QuarterCar.fmu"
    vr = references(fmu)
    step, stop = 1e-3, 0.5
    t, road, force = _signals(step, stop)
    table = np.column_stack([t, *road, *force])
    np.savetxt(tmp_path / "inputs.csv", table, delimiter=",", header="t,z,dz,ddz,f,df,ddf", comments="")
    derivatives = [("wheel.a", 1), ("wheel.a", 2), ("body.a", 1), ("body.a", 2), ("wheel.z", 1), ("body.v", 2)]
    plan = [f"fmu plant {fmu}", f"step {step!r}", f"stop {stop!r}", f"inputs {tmp_path / 'inputs.csv'}",
            f"input plant {vr['road.z']} 1", f"derivative plant {vr['road.z']} 1 2",
            f"derivative plant {vr['road.z']} 2 3", f"input plant {vr['actuator.force']} 4",
            f"derivative plant {vr['actuator.force']} 1 5", f"derivative plant {vr['actuator.force']} 2 6",
            f"output plant {vr['body.a']}", f"output plant {vr['wheel.z']}",
            *(f"output-derivative plant {vr[n]} {k}" for n, k in derivatives)]
    done, result = run_host(c_host, plan, tmp_path)
    assert done.returncode == 0, done.stderr

    slave = slave_class(component_of("QuarterCar"))(instance_name="reference")
    internal = {v.name: r for r, v in slave.vars.items()}
    names = {("wheel.a", 1): "der(wheel.a)", ("wheel.a", 2): "der(der(wheel.a))", ("body.a", 1): "der(body.a)",
             ("body.a", 2): "der(der(body.a))", ("wheel.z", 1): "wheel.v", ("body.v", 2): "der(body.a)"}
    slave.setup_experiment(0.0)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    inputs = ["road.z", "der(road.z)", "der(der(road.z))", "actuator.force", "der(actuator.force)",
              "der(der(actuator.force))"]
    read = ["body.a", "wheel.z", *(names[d] for d in derivatives)]
    expected = np.empty_like(result)
    get = [internal[n] for n in read]
    slave.set_real([internal[n] for n in inputs], list(table[0, 1:]))
    expected[0] = [0.0, *slave.get_real(get)]
    for k in range(len(t) - 1):  # as the host: the inputs of t_k over the step, outputs read at t_k+1
        slave.set_real([internal[n] for n in inputs], list(table[k, 1:]))
        slave.do_step(t[k], step)
        expected[k + 1] = [t[k + 1], *slave.get_real(get)]
    assert_within_peak(result, expected, TOLERANCE, "QuarterCar derivatives", ["time", *read])
    assert np.all(np.abs(result[:, 3:]).max(axis=0) > 0)


@pytest.mark.parametrize("configuration", ["thesis-ch4-initial", "thesis-ch5-asymmetric",
                                           "thesis-ch4-optimised-hydraulic"])
def test_a_c_host_co_simulates_all_four_fmus_as_the_masters_jacobi(system, c_host, tmp_path, configuration):
    """All four FMUs of a configuration in one C process, plain Jacobi: the master's
    ``--coupling jacobi`` to 1e-9 of each output's peak."""
    stop, configured = 1.0, configuration_plan(system, configuration)
    plan = [f"step {1e-3!r}", f"stop {stop!r}"]
    for name, path in configured["fmus"].items():
        plan.append(f"fmu {name} {path}")
        for kind, reference, value in configured["parameters"][name]:
            kind = {"Real": "real", "Boolean": "bool", "String": "string"}[kind]
            text = str(int(value)) if kind == "bool" else repr(value) if kind == "real" else value
            plan.append(f"{kind} {name} {reference} {text}")
    plan += [f"output {name} {reference}" for name, reference in configured["outputs"]]
    plan += ["connect {} {} {} {}".format(*connection) for connection in configured["connections"]]
    columns = configured["columns"]
    done, result = run_host(c_host, plan, tmp_path)
    assert done.returncode == 0, done.stderr
    master = simulate(system, configuration, stop_time=stop, coupling="jacobi")
    expected = np.column_stack([master["time"], *(master[c] for c in columns)])
    assert_within_peak(result, expected, TOLERANCE, configuration, ["time", *columns])


def test_a_missing_interpreter_is_fmi2fatal_with_the_way_out_and_the_host_lives(built, c_host, tmp_path):
    fmu = FMUS / "FeedbackController.fmu"
    plan = [f"fmu ctl {fmu}", "step 0.001", "stop 0.01"]
    done, _ = run_host(c_host, plan, tmp_path, {**BARE, "SUSPENSION_FMU_PYTHON": "/nowhere/python3"})
    assert done.returncode == 1, done.stderr  # the host reports the failed call and exits by itself
    assert "(status 4)" in done.stderr  # fmi2Fatal
    assert ("SUSPENSION_FMU_PYTHON=/nowhere/python3 is not a usable Python interpreter (no executable file there). "
            "Point the FMU at an interpreter") in done.stderr
    assert "'suspension build --python /path/to/python3'" in done.stderr

    # the interpreter recorded at build time gone (an FMU taken to another machine)
    moved = tmp_path / "moved.fmu"
    with zipfile.ZipFile(fmu) as original, zipfile.ZipFile(moved, "w") as copy:
        for entry in original.infolist():
            data = original.read(entry)
            if entry.filename == "resources/interpreter.txt":
                data = data.decode().replace("library=", "library=/gone").encode()
            copy.writestr(entry, data)
    done, _ = run_host(c_host, [f"fmu ctl {moved}", "step 0.001", "stop 0.01"], tmp_path)
    assert done.returncode == 1 and "(status 4)" in done.stderr
    assert "recorded at build time" in done.stderr and "/gone" in done.stderr and "SUSPENSION_FMU_PYTHON" in done.stderr


def test_the_override_interpreter_runs_the_fmu(built, c_host, tmp_path):
    """SUSPENSION_FMU_PYTHON names the interpreter to load in place of the recorded one."""
    directory = folder(FMUS / "cross-check", "RoadProfile", __version__)
    fmu = directory / "RoadProfile.fmu"
    vr = references(fmu)
    plan = [f"fmu road {fmu}", f"step {STEP!r}", f"stop {STOP!r}", f"output road {vr['z']}"]
    done, result = run_host(c_host, plan, tmp_path, {**BARE, "SUSPENSION_FMU_PYTHON": sys.executable})
    assert done.returncode == 0, done.stderr
    reference = read_csv(str(directory / "RoadProfile_ref.csv"))
    assert_within_peak(result, np.column_stack([reference["time"], reference["z"]]), TOLERANCE, "RoadProfile",
                       ["time", "z"])


def test_the_build_refuses_an_interpreter_that_cannot_run_the_fmus():
    from cosim.export.fmus import interpreter_record
    from cosim.errors import ConfigurationError

    with pytest.raises(ConfigurationError, match="--python /nowhere/python: cannot run it"):
        interpreter_record("/nowhere/python")
    with pytest.raises(ConfigurationError, match="cannot import no_such_module, which the FMUs need"):
        interpreter_record(sys.executable, ("no_such_module",))


def test_an_interpreter_without_shared_libpython_is_refused_or_recorded_with_a_warning(tmp_path):
    """Asked for with --python, it is an error; as the build's own interpreter, a warning (the
    FMUs then run in Python hosts only)."""
    from cosim.export.fmus import interpreter_record
    from cosim.errors import ConfigurationError

    static = tmp_path / "python"
    static.write_text("#!/bin/sh\nprintf 'executable=/x/python\\nlibrary=\\nhome=/x\\npath=\\nversion=3.11\\n"
                      "missing=\\n'\n")
    static.chmod(0o755)
    with pytest.raises(ConfigurationError, match="without a shared libpython"):
        interpreter_record(static)
    warnings = []
    assert "library=\n" in interpreter_record(static, warn=warnings.append)
    assert len(warnings) == 1 and "Python hosts only" in warnings[0]
