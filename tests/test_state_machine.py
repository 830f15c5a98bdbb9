"""FMI 2.0's state machine on every FMU we ship, and the system FMU's parameters (issue 40).

The reference is FMI 2.0 itself: the states and, for each function, the states its table of
calling sequences (§4.2.4) allows it in. A call-sequence fuzzer (tests/hosts/fmi_fuzz.c, which
writes that table down on its own, from the standard) runs seeded random sequences of legal and
illegal calls on each component FMU and the system FMU in a C host built with
``-fsanitize=address,undefined``, the FMUs' own binaries (the front library, the system FMU) built
with the sanitizers too: every status must be the state machine's, and no sanitizer may report.
The findings of the issue each have a test of their own: the system FMU killed by a step after
fmi2Terminate, a configuration's parameter value that the host set but that did not count, a
parameter read back wrong, zeros as initial outputs, a component FMU stepping before
initialisation.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from conftest import BARE, FMUS, MODELS, REPOSITORY, SSP, assert_within_peak, compile_c
from cosim import simulate

SYSTEM_FMU = FMUS / "ActiveSuspensionSystem.fmu"
# each system FMU's plan for the fuzzer: (an output with derivatives, outputs); its inputs are its road's
SYSTEM_FUZZ = {"ActiveSuspensionSystem": ("plant.body.z", ("plant.body.a", "plant.wheel.z", "road.z")),
               "ActiveSuspensionFullCar": ("plant.fl.body.z", ("plant.heave.a", "plant.rr.wheel.z", "road.rl.z"))}
SANITIZERS = ("-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-g")
SEQUENCES = 200  # per FMU: 12 FMUs, 2,400 sequences in all (benchmarks/system_fmu_memory.py --fuzz N runs more)
# Python's own allocations are not the subject (and its arenas would be reported as leaks);
# an undefined-behaviour report stops the host, so that it cannot pass unseen.
SANITIZER_ENVIRONMENT = {"ASAN_OPTIONS": "detect_leaks=0:abort_on_error=0:exitcode=99",
                         "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1:exitcode=98"}


@pytest.fixture(scope="session")
def fuzzer(tmp_path_factory) -> Path:
    return compile_c(REPOSITORY / "tests" / "hosts" / "fmi_fuzz.c", tmp_path_factory.mktemp("fuzz") / "fmi_fuzz",
                     *SANITIZERS, "-ldl")


@pytest.fixture(scope="session")
def sanitized_binaries(tmp_path_factory) -> dict[str, Path]:
    """The front library and the system FMUs' binary built with the sanitizers."""
    from cosim.export.front import compile_front
    from cosim.export.system_fmu import compile_system

    folder = tmp_path_factory.mktemp("sanitized")
    return {"front": compile_front(folder, SANITIZERS), "system": compile_system(folder, SANITIZERS)}


def unpacked(fmu: Path, folder: Path, binaries: dict[str, Path]) -> Path:
    """``fmu`` unpacked into ``folder`` with its binaries (and its inner FMUs') the sanitized ones."""
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    for binary in folder.rglob("binaries/linux64/*.so"):
        if binary.name != "pythonfmu-export.so":
            shutil.copy2(binaries["system" if binary.stem in SYSTEM_FUZZ else "front"], binary)
    for binary in folder.rglob("*.so"):
        binary.chmod(0o755)
    return folder


def fuzz_plan(fmu: Path, folder: Path) -> list[str]:
    """The fuzzer's plan for ``fmu``: its Real inputs and outputs, those with derivatives, a
    parameter at its own start value, whether it saves FMU states."""
    description = read_model_description(str(fmu))
    variables = {v.name: v for v in description.modelVariables}
    plan = [f"fmu {folder} {description.coSimulation.modelIdentifier} {description.guid}",
            f"states {int(bool(description.coSimulation.canGetAndSetFMUstate))}", "step 0.001"]
    if fmu.stem in SYSTEM_FUZZ:
        derivative, outputs = SYSTEM_FUZZ[fmu.stem]
        for road in (v for v in variables.values() if v.causality == "input"):
            plan += [f"input {road.valueReference}", f"input-derivative {road.valueReference}"]
        plan += [f"parameter {variables['innerStepSize'].valueReference} 0.001",
                 f"output-derivative {variables[derivative].valueReference}"]
        plan += [f"output {variables[name].valueReference}" for name in outputs]
        return plan
    derivatives = (folder / "resources" / "derivatives.txt").read_text().splitlines()
    for line in derivatives:
        kind, vr, first, *_ = line.split()
        if kind in ("input", "output") and first != "-":
            plan.append(f"{kind}-derivative {vr}")
    plan += [f"input {v.valueReference}" for v in variables.values() if v.causality == "input" and v.type == "Real"]
    plan += [f"output {v.valueReference}" for v in variables.values() if v.causality == "output" and v.type == "Real"]
    real = next(v for v in variables.values() if v.causality == "parameter" and v.type == "Real")
    return [*plan, f"parameter {real.valueReference} {real.start}"]


def run_fuzzer(fuzzer: Path, plan: list[str], folder: Path, seed: int, count: int) -> subprocess.CompletedProcess:
    (folder / "plan.txt").write_text("\n".join(plan) + "\n")
    return subprocess.run([str(fuzzer), str(folder / "plan.txt"), str(seed), str(count)], capture_output=True,
                          text=True, timeout=600, env={**BARE, **SANITIZER_ENVIRONMENT}, cwd=folder)


def statuses(output: str) -> dict[str, list[int]]:
    """The fuzzer's counts per call: [fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal]."""
    return {m[1]: [int(n) for n in m[2].split()] for m in re.finditer(r"^call (\S+) ((?:\d+ ?){5})$", output, re.M)}


@pytest.mark.parametrize("model", [*MODELS, *SYSTEM_FUZZ])
def test_random_call_sequences_get_the_state_machines_statuses_without_a_sanitizer_report(
        built, fuzzer, sanitized_binaries, tmp_path, model):
    fmu = FMUS / f"{model}.fmu"
    folder = unpacked(fmu, tmp_path / "fmu", sanitized_binaries)
    done = run_fuzzer(fuzzer, fuzz_plan(fmu, folder), tmp_path, seed=sum(map(ord, model)), count=SEQUENCES)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
    assert f"sequences {SEQUENCES}, broken 0" in done.stdout
    assert "Sanitizer" not in done.stderr and "runtime error" not in done.stderr, done.stderr[-4000:]
    counts = statuses(done.stdout)
    assert sum(c[4] for c in counts.values()) == 0  # never fmi2Fatal
    assert counts["step"][0] > 0 and counts["step"][3] > 0  # steps taken, and steps refused
    assert counts["get-output"][0] > 0 and counts["reset"][0] > 0


def test_the_fuzzer_finds_a_state_machine_that_lets_an_illegal_call_through(built, fuzzer, tmp_path):
    """The fuzzer's own check: a front library whose fmi2DoStep forgets its state is caught."""
    from cosim.export import front

    broken_source = tmp_path / "source"
    shutil.copytree(front.FRONT_FOLDER, broken_source, ignore=shutil.ignore_patterns("__pycache__"))
    text = (broken_source / "fmi2_states.h").read_text()
    (broken_source / "fmi2_states.h").write_text(text.replace("#define MASK_fmi2DoStep STATE_STEP_COMPLETE",
                                                              "#define MASK_fmi2DoStep STATES_ALIVE"))
    sources = tuple(broken_source / path.name for path in front.FRONT_SOURCES)
    original = front.FRONT_SOURCES
    try:
        front.FRONT_SOURCES = sources
        binary = front.compile_front(tmp_path, SANITIZERS)
    finally:
        front.FRONT_SOURCES = original
    folder = unpacked(FMUS / "LinearActuator.fmu", tmp_path / "fmu", {"front": binary})
    done = run_fuzzer(fuzzer, fuzz_plan(FMUS / "LinearActuator.fmu", folder), tmp_path, seed=1, count=SEQUENCES)
    assert done.returncode == 1 and "BROKEN" in done.stdout, done.stdout[-3000:]
    assert re.search(r"step +in (instantiated|initialization mode|terminated|error).*<- here", done.stdout), \
        done.stdout[-3000:]
    replay = re.search(r"replay: fmi_fuzz PLAN (\d+) 1 (\d+)", done.stdout)
    again = subprocess.run([str(fuzzer), str(tmp_path / "plan.txt"), replay[1], "1", replay[2]], capture_output=True,
                           text=True, timeout=120, env={**BARE, **SANITIZER_ENVIRONMENT})
    assert again.returncode == 1 and "<- here" in again.stdout  # the printed sequence replays the failure


class Slave:
    """An FMU under fmpy's low-level API (FMU2Slave), as a tool drives it: ``fmu``, the value
    references by name, and the messages it logged as (status, text)."""

    def __init__(self, fmu: Path, folder: Path, name: str = "tool", unpacked: bool = False):
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

        description = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in description.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.callbacks = fmi2CallbackFunctions()  # kept: the FMU calls it for as long as it lives
        self.callbacks.logger = fmi2CallbackLoggerTYPE(
            lambda env, instance, status, category, text: self.messages.append((status, text.decode())))
        self.fmu = FMU2Slave(guid=description.guid, unzipDirectory=str(folder) if unpacked else
                             extract(str(fmu), str(folder)), modelIdentifier=description.coSimulation.modelIdentifier,
                             instanceName=name)

    def instantiate(self) -> "Slave":
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        return self

    def texts(self, status: int | None = None) -> list[str]:
        return [text for s, text in self.messages if status is None or s == status]


def _unpacked_system(folder: Path) -> Path:
    with zipfile.ZipFile(SYSTEM_FMU) as archive:
        archive.extractall(folder)
    return folder


# -- the findings ------------------------------------------------------------------------------------

LOW_LEVEL = r'''
import sys
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

path, folder = sys.argv[1], sys.argv[2]
description = read_model_description(path)
vr = {v.name: v.valueReference for v in description.modelVariables}
fmu = FMU2Slave(guid=description.guid, unzipDirectory=extract(path, folder),
                modelIdentifier=description.coSimulation.modelIdentifier, instanceName="tool")
fmu.instantiate()

def attempt(name, call):
    try:
        call()
        print(name, "ok")
    except FMICallException as error:
        print(name, "status", error.status)

def run():
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    rows = []
    for k in range(50):
        fmu.doStep(k * 1e-3, 1e-3)
        rows.append(fmu.getReal([vr["plant.body.a"], vr["plant.wheel.z"]]))
    return rows

first = run()
attempt("second-exit", fmu.exitInitializationMode)
fmu.reset()
print("reset equal", run() == first)
before = fmu.getRealOutputDerivatives([vr["plant.body.z"]], [1])
values = fmu.getReal([vr["plant.body.a"]])
fmu.terminate()
print("after-terminate equal", fmu.getRealOutputDerivatives([vr["plant.body.z"]], [1]) == before,
      fmu.getReal([vr["plant.body.a"]]) == values)
attempt("step-after-terminate", lambda: fmu.doStep(0.05, 1e-3))
attempt("derivatives-in-error", lambda: fmu.getRealOutputDerivatives([vr["plant.body.z"]], [1]))
fmu.reset()
print("reset after error equal", run() == first)
fmu.terminate()
fmu.freeInstance()
print("done")
'''


def test_a_tool_that_steps_after_terminate_gets_an_error_and_reset_runs_again_bit_for_bit(built, tmp_path):
    """Finding 2: through fmpy's low-level API, a second fmi2ExitInitializationMode and a step
    after fmi2Terminate are fmi2Error (no crash); fmi2GetRealOutputDerivatives after fmi2Terminate
    answers the last values; fmi2Reset gives the same run again, to the bit, also after the error."""
    script = tmp_path / "tool.py"
    script.write_text(LOW_LEVEL)
    done = subprocess.run([sys.executable, str(script), str(SYSTEM_FMU), str(tmp_path / "fmu")], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    lines = [line for line in done.stdout.splitlines() if not line.startswith("[")]  # fmpy prints the log as [...]
    assert "[ERROR] fmi2DoStep: illegal call sequence: the instance is in state terminated" in done.stdout
    assert lines == ["second-exit status 3", "reset equal True", "after-terminate equal True True",
                     "step-after-terminate status 3", "derivatives-in-error ok", "reset after error equal True",
                     "done"], done.stdout


def test_a_component_fmu_refuses_a_step_before_initialisation_and_after_terminate(built, tmp_path):
    """Finding 3: QuarterCar answered fmi2OK to each of these."""
    from fmpy.fmi1 import FMICallException

    from cosim.runtime.instance import release_library_state

    car = Slave(FMUS / "QuarterCar.fmu", tmp_path / "q", "car").instantiate()
    fmu = car.fmu
    try:
        with pytest.raises(FMICallException, match="status 3"):
            fmu.doStep(0.0, 1e-3)
        assert "car: fmi2DoStep: illegal call sequence: the instance is in state instantiated" in car.texts()[-1]
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        with pytest.raises(FMICallException, match="status 3"):
            fmu.exitInitializationMode()
        assert "fmi2ExitInitializationMode: illegal call sequence: the instance is in state step complete" in \
            car.texts()[-1]
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 1e-3)
        fmu.terminate()
        with pytest.raises(FMICallException, match="status 3"):
            fmu.doStep(1e-3, 1e-3)
        assert "fmi2DoStep: illegal call sequence: the instance is in state terminated" in car.texts()[-1]
        assert "FMI 2.0 allows fmi2DoStep in step complete" in car.texts()[-1]
    finally:
        release_library_state(fmu)
        fmu.freeInstance()


def test_a_value_the_host_sets_overrides_the_configuration_even_the_fmus_start_value(system, tmp_path):
    """Finding 1: C2 = 0 set on thesis-ch4-initial (whose C2 is -7.297) is what runs, although 0 is
    the start value the model description gives (the default configuration's)."""
    name = "controller.gain.wheel_acceleration"
    start = next(v.start for v in read_model_description(str(SYSTEM_FMU)).modelVariables if v.name == name)
    assert float(start) == 0.0  # the case of the finding: the value set is the FMU's start value
    result = simulate_fmu(str(SYSTEM_FMU), stop_time=0.5, step_size=1e-3, output=["plant.body.a"],
                          start_values={"configuration": "thesis-ch4-initial", name: 0.0})
    master = simulate(system, "thesis-ch4-initial", {name: 0.0}, stop_time=0.5)
    other = simulate(system, "thesis-ch4-initial", stop_time=0.5)
    assert_within_peak(result["plant.body.a"][:, None], master["plant.body.a"][:, None], 1e-12, name)
    assert np.max(np.abs(master["plant.body.a"] - other["plant.body.a"])) > 0.1 * np.max(np.abs(other["plant.body.a"]))


def test_a_parameter_reads_back_as_the_value_in_effect(configuration_parameters, tmp_path):
    """Finding 1: fmi2GetReal of a parameter gives the chosen configuration's value, or the host's."""
    system = Slave(SYSTEM_FMU, tmp_path / "s", "system").instantiate()
    fmu, vr = system.fmu, system.vr
    try:
        fmu.setString([vr["configuration"]], ["thesis-ch4-initial"])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        expected = configuration_parameters["thesis-ch4-initial"]
        names = ["controller.gain.wheel_acceleration", "actuator.time_constant", "plant.body.mass"]
        assert fmu.getReal([vr[n] for n in names]) == [expected[n] for n in names]
        assert expected[names[0]] != 0.0
        fmu.setReal([vr[names[0]]], [0.0])
        assert fmu.getReal([vr[names[0]]]) == [0.0]
        fmu.setString([vr["configuration"]], ["passive"])
        assert fmu.getReal([vr[names[1]]]) == [configuration_parameters["passive"][names[1]]]
        assert fmu.getReal([vr[names[0]]]) == [0.0]  # the host's value stays
        fmu.exitInitializationMode()
        assert fmu.getReal([vr[names[1]]]) == [configuration_parameters["passive"][names[1]]]
    finally:
        fmu.freeInstance()


def test_outputs_read_in_initialization_mode_are_the_initial_values(system, tmp_path):
    """With the road's step at t = 0, the road and the tire force start away from zero: read in
    initialization mode they equal the master's first row."""
    names = ["road.z", "plant.tire.force", "plant.wheel.a", "controller.current"]
    slave = Slave(SYSTEM_FMU, tmp_path / "s", "system").instantiate()
    fmu, vr = slave.fmu, slave.vr
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["road.time"]], [0.0])
        initial = fmu.getReal([vr[n] for n in names])
        fmu.setReal([vr["road.height"]], [0.05])  # a parameter set after a read: the values follow it
        again = fmu.getReal([vr[n] for n in names])
        fmu.exitInitializationMode()
    finally:
        fmu.freeInstance()
    for values, height in ((initial, None), (again, 0.05)):
        overrides = {"road.time": 0.0, **({"road.height": height} if height else {})}
        master = simulate(system, None, overrides, stop_time=0.01)
        assert values == [float(master[n][0]) for n in names], (height, values)
        assert values[0] != 0.0 and values[1] != 0.0


PLAN = "resources/plans/thesis-ch4-optimised/taylor2.txt"


def _first(lines: list[str], record: str) -> int:
    return next(i for i, line in enumerate(lines) if line.startswith(record + " "))


def _call_fmu(lines, i):  # "call KIND FMU N ...": an FMU index the plan does not have
    words = lines[i].split()
    words[2] = "99"
    return " ".join(words)


@pytest.mark.parametrize("record, edit, problem", [
    ("call", _call_fmu, "the FMU index is not one of the plan's FMUs"),
    ("column", lambda lines, i: "column 100000 " + " ".join(lines[i].split()[2:]), "the slot in the row"),
    ("bind", lambda lines, i: "bind 99999 " + " ".join(lines[i].split()[2:]), "among its variables"),
    ("width", lambda lines, i: "", "comes before the width"),
    ("road", lambda lines, i: " ".join(lines[i].split()[:4]), "expected five row slots after the input"),
    ("road", lambda lines, i: "road 1 " + " ".join(lines[i].split()[2:]), "the input one of the system's"),
    ("jacobi", lambda lines, i: "gauss 1", "unknown record"),
], ids=["fmu-index", "slot", "system-vr", "no-width", "short-road", "road-not-an-input", "unknown"])
def test_a_plan_the_reader_cannot_take_is_an_error_naming_its_line(built, tmp_path, record, edit, problem):
    """The plan reader checks every count and index: an edited plan is fmi2Error at
    fmi2ExitInitializationMode, with the file and line, and the host lives."""
    from fmpy.fmi1 import FMICallException

    folder = _unpacked_system(tmp_path / "system")
    plan = folder / PLAN
    lines = plan.read_text().splitlines()
    index = _first(lines, record)
    lines[index] = edit(lines, index)
    plan.write_text("\n".join(lines) + "\n")
    system = Slave(SYSTEM_FMU, folder, "system", unpacked=True).instantiate()
    try:
        system.fmu.setupExperiment(startTime=0.0)
        system.fmu.enterInitializationMode()
        with pytest.raises(FMICallException, match="status 3"):
            system.fmu.exitInitializationMode()
    finally:
        system.fmu.freeInstance()
    messages = system.texts()
    expected = f"{PLAN.removeprefix('resources/')}, line {index + 1}: " if record != "width" else ""
    assert any(expected in m and problem in m for m in messages), messages


def test_a_system_fmu_whose_variables_cannot_be_read_is_not_instantiated(built, tmp_path):
    folder = _unpacked_system(tmp_path / "system")
    variables = folder / "resources" / "variables.txt"
    variables.write_text(variables.read_text().replace("\n1 ", "\n0 ", 1))  # value reference 0 twice
    system = Slave(SYSTEM_FMU, folder, "system", unpacked=True)
    with pytest.raises(Exception, match="Failed to instantiate"):  # fmpy raises a plain Exception here
        system.instantiate()
    assert system.messages and system.messages[0][0] == 4, system.messages  # fmi2Fatal
    assert "variables.txt, line 2: value reference 0 given twice" in system.messages[0][1], system.messages
