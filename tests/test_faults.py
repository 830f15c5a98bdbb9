"""Fault injection (issue 8): an FMU that fails mid-run stops the master cleanly.

Whatever the failure (a refused step, fmi2Error or fmi2Fatal status, an exception in the
FMU's Python code, a NaN passed on to the next FMU), the master stops at once, frees every
FMU, and keeps the results up to the last complete communication point; the message names
the failing component and the time; the command line writes those results to
FILE.incomplete.csv, never FILE.csv, and exits with status 2.
"""

from __future__ import annotations

import ctypes
import os
import re
import subprocess
import sys
import tempfile

import numpy as np
import pytest

from conftest import FMUS, SSP, run_cli, with_controller
from cosim import load_system, simulate
from cosim.errors import SimulationError
from cosim.runtime.instance import FmuInstance

FAULT_TIME = 0.05  # s
STEPS = round(FAULT_TIME / 1e-3)


@pytest.fixture(scope="module")
def faulty_ssp(faulty_fmu):
    """The shipped SSP with the controller replaced by the faulty one."""
    return with_controller(faulty_fmu.parent / "faulty.ssp", faulty_fmu)


@pytest.fixture
def instances(monkeypatch):
    """Every FmuInstance created during the test."""
    created = []
    original = FmuInstance.__init__

    def record(self, *args, **kwargs):
        original(self, *args, **kwargs)
        created.append(self)
    monkeypatch.setattr(FmuInstance, "__init__", record)
    return created


def _assert_stopped_cleanly(error: SimulationError, instances, component: str):
    assert component in str(error)
    assert f"t = {FAULT_TIME - 1e-3:.6g}" in str(error) or f"t = {FAULT_TIME:.6g}" in str(error), str(error)
    partial = error.partial
    assert partial is not None and partial.data.shape[1] == len(partial.columns)
    assert partial["time"][-1] == pytest.approx(FAULT_TIME - 1e-3, abs=1.5e-3)
    assert np.all(np.isfinite(partial.data)), "the kept rows are whole and valid"
    assert instances and all(not instance._alive for instance in instances), "every FMU freed"


@pytest.mark.parametrize("kind, component, expected", [
    ("discard", "controller", "injected fault"),
    ("logged", "controller", "(controller: fmi2DoStep error (logged) at t = 0.049 s)"),
    ("exception", "controller", "ZeroDivisionError: injected fault"),
    ("nan", "controller", "output controller.current = nan"),
])
def test_a_failing_fmu_stops_the_master(faulty_ssp, instances, kind, component, expected):
    with load_system(faulty_ssp) as system:
        with pytest.raises(SimulationError) as caught:
            simulate(system, "thesis-ch4-optimised", {"controller.fault.kind": kind,
                                                      "controller.fault.time": FAULT_TIME}, stop_time=0.2)
    assert expected in str(caught.value)
    _assert_stopped_cleanly(caught.value, instances, component)


@pytest.mark.parametrize("status, label", [(2, "discard"), (3, "error"), (4, "fatal")])
@pytest.mark.parametrize("call", ["fmi2DoStep", "fmi2GetReal"])
def test_each_error_status_of_each_call_stops_the_master(built, instances, monkeypatch, status, label, call):
    """fmi2Error cannot come from a pythonfmu FMU, so the statuses are injected where the master's
    step engine calls the FMU's C functions: the plant's doStep or getReal from t = 0.05 s, through
    C-callable wrappers in place of the library's functions. (Status 0 with an error logged is the
    faulty controller's kind "logged", through the real logging route.)"""
    import ctypes
    from ctypes import POINTER, c_double, c_int, c_size_t, c_uint, c_void_p

    do_step_type = ctypes.CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int)
    get_real_type = ctypes.CFUNCTYPE(c_int, c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double))
    clock, wrappers, original = {"time": 0.0}, [], FmuInstance.function_address

    def injected(instance, real_status: int) -> int:
        """The injected status, in place of the FMU's own."""
        return status

    def failing(self, name):
        address = original(self, name)
        if self.name != "plant" or name not in ("fmi2DoStep", "fmi2GetReal"):
            return address
        if name == "fmi2DoStep":
            real_step = do_step_type(address)

            def do_step(component, time, step_size, flag):
                clock["time"] = time + step_size if call == "fmi2GetReal" else time
                if call == name and clock["time"] >= FAULT_TIME - 1e-12:
                    return injected(self, real_step(component, time, step_size, flag))
                return real_step(component, time, step_size, flag)
            wrapper = do_step_type(do_step)
        else:
            real_get = get_real_type(address)

            def get_real(component, vr, n, value):
                if call == name and clock["time"] >= FAULT_TIME - 1e-12:
                    return injected(self, real_get(component, vr, n, value))
                return real_get(component, vr, n, value)
            wrapper = get_real_type(get_real)
        wrappers.append(wrapper)  # alive as long as the engine may call it
        return ctypes.cast(wrapper, c_void_p).value

    monkeypatch.setattr(FmuInstance, "function_address", failing)
    with load_system(SSP) as system:
        with pytest.raises(SimulationError) as caught:
            simulate(system, "thesis-ch4-optimised", stop_time=0.2)
    assert f"plant: {call} {label}" in str(caught.value)
    _assert_stopped_cleanly(caught.value, instances, "plant")


@pytest.mark.parametrize("kind", ["discard", "exception", "nan"])
def test_cli_keeps_the_results_in_a_file_marked_incomplete(faulty_ssp, tmp_path, kind):
    completed = run_cli("simulate", "--ssp", str(faulty_ssp), "--configuration", "thesis-ch4-optimised",
                        "--set", f"controller.fault.kind={kind}", "--set", f"controller.fault.time={FAULT_TIME}",
                        "--stop-time", "0.2", "--out", "result.csv", cwd=tmp_path)
    assert completed.returncode == 2, completed.stderr
    assert "Traceback" not in completed.stderr
    assert re.search(r"t = 0\.0[45]", completed.stderr) and "result.incomplete.csv" in completed.stderr
    assert not (tmp_path / "result.csv").exists()
    data = np.loadtxt(tmp_path / "result.incomplete.csv", delimiter=",", skiprows=1)
    assert len(data) in (STEPS, STEPS + 1) and np.all(np.isfinite(data))
    assert not list(tmp_path.glob(".*partial"))  # no temporary file left behind


def test_a_run_that_fails_after_its_first_step_frees_its_fmus_and_the_next_run_gets_fresh_ones(faulty_ssp, instances):
    """After fmi2Error or fmi2Fatal an FMU may only be freed (FMI 2.0): the failed run's instances
    never go back to the pool, however far the run got, and the next run of the same open system
    instantiates anew."""
    with load_system(faulty_ssp) as system:
        for kind in ("discard", "exception"):
            with pytest.raises(SimulationError):
                simulate(system, "thesis-ch4-optimised", {"controller.fault.kind": kind,
                                                          "controller.fault.time": FAULT_TIME}, stop_time=0.2)
            assert all(not instance._alive for instance in instances), f"{kind}: every FMU of the failed run freed"
            after = len(instances)
            simulate(system, "thesis-ch4-optimised", stop_time=0.01)
            fresh = instances[after:]
            assert sorted(i.name for i in fresh) == sorted(system.components), f"{kind}: the next run got new FMUs"
            assert all(instance._alive for instance in fresh), "a whole run keeps its FMUs for the next"


def _messages(fmu, logging_on: bool, debug_logging=()) -> tuple[list[tuple[int, str]], list[int]]:
    """Step the faulty controller (fault.kind chatty: a warning and an error logged at each step)
    twice in fmpy with a logger of our own; (status and text of each message, statuses of the
    fmi2SetDebugLogging calls ``debug_logging`` lists as (on, categories))."""
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy

    description = read_model_description(str(fmu))
    refs = {v.name: v.valueReference for v in description.modelVariables}
    seen = []
    libc = ctypes.CDLL(None)
    libc.calloc.restype, libc.calloc.argtypes = ctypes.c_void_p, [ctypes.c_size_t, ctypes.c_size_t]
    libc.free.argtypes = [ctypes.c_void_p]
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda environment, instance, status, category, message:
                                              seen.append((status, message.decode())))
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(libc.calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(libc.free)
    addLoggerProxy(ctypes.byref(callbacks))
    with tempfile.TemporaryDirectory(prefix="chatty-") as unpacked:  # the FMU unpacked, and removed after
        slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(fmu), unpacked),
                          modelIdentifier=description.coSimulation.modelIdentifier, instanceName="chatty")
        slave.instantiate(loggingOn=logging_on, callbacks=callbacks)
        statuses = []
        for on, names in debug_logging:
            array = (ctypes.c_char_p * max(len(names), 1))(*[n.encode() for n in names])
            try:
                statuses.append(slave.fmi2SetDebugLogging(slave.component, on, len(names), array))
            except FMICallException as error:
                statuses.append(error.status)
        if any(statuses):  # after fmi2Error only fmi2Reset and fmi2FreeInstance are left
            slave.freeInstance()
            return seen, statuses
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setString([refs["fault.kind"]], ["chatty"])
        slave.setReal([refs["fault.time"]], [0.0])
        slave.exitInitializationMode()
        slave.doStep(0.0, 1e-3)
        slave.doStep(1e-3, 1e-3)
        slave.terminate()
        slave.freeInstance()
        return seen, statuses


def _kinds(seen: list[tuple[int, str]]) -> list[str]:
    return ["warning" if "a warning at" in text else "error" for _, text in seen if " at t = " in text]


def test_the_front_filters_the_models_log_as_the_host_asks(faulty_fmu):
    """Issue 37: the front instantiated pythonfmu's export library with the host's loggingOn, and
    pythonfmu then logs nothing, not even the fmi2Fatal that tells the front of a KeyboardInterrupt
    (lost in fmpy's default loggingOn=False). The export library now always logs and the front
    filters: errors always reach the host; other messages with debug logging on in their category
    (FMI 2.0's fmi2SetDebugLogging: loggingOn applies to every category for nCategories = 0, else to
    those listed); an unknown category is fmi2Error, naming it."""
    seen, _ = _messages(faulty_fmu, False)
    assert _kinds(seen) == ["error", "error"], seen
    seen, _ = _messages(faulty_fmu, True)
    assert _kinds(seen) == ["warning", "error", "warning", "error"], seen
    seen, statuses = _messages(faulty_fmu, False, [(True, ["logStatusWarning"])])
    assert statuses == [0] and _kinds(seen) == ["warning", "error", "warning", "error"], seen
    seen, statuses = _messages(faulty_fmu, True, [(False, [])])
    assert statuses == [0] and _kinds(seen) == ["error", "error"], seen
    seen, statuses = _messages(faulty_fmu, True, [(False, ["logAll"])])
    assert statuses == [0] and _kinds(seen) == ["error", "error"], seen
    seen, statuses = _messages(faulty_fmu, True, [(True, ["logStatusWarnings"])])
    assert statuses == [3]  # fmi2Error
    assert any('unknown log category "logStatusWarnings"' in text and "logStatusWarning," in text
               for _, text in seen), seen


_KEPT_AFTER_FMPY = """
import gc, sys
from fmpy import simulate_fmu
from cosim import load_system, simulate
from cosim.errors import SuspensionError
ssp, road = sys.argv[1:3]
with load_system(ssp) as system:
    simulate(system, "thesis-ch4-initial", stop_time=0.01)  # its FMUs are kept for the next run
    simulate_fmu(road, stop_time=0.01, step_size=1e-3, logger=lambda *message: None)  # fmpy's logger, then gone
    gc.collect()
    for overrides in ({"plant.body.mass": -5.0}, {"road.profile": "csv", "road.file": "100%-missing.csv"}):
        try:
            simulate(system, "thesis-ch4-initial", overrides, stop_time=0.01)
        except SuspensionError as error:
            print(error)
"""


@pytest.mark.parametrize("engine", ["compiled", "none"])
def test_kept_fmus_log_their_errors_after_fmpy_ran_another_fmu_in_the_process(built, tmp_path, engine):
    """fmpy's logger proxy keeps one logger for the whole process: that of the FMU fmpy instantiated
    last. One fmpy.simulate_fmu between two runs of a system left it pointing at a logger gone with
    that FMU, and the kept FMUs of the next run logged their error through it: the process died of a
    segmentation fault in fmi2GetReal (the test process that ran two runs in threads died so, in a
    suite run), or the message was lost. Both runs' errors now arrive whole, the '%' in one too,
    with the engine's formatting logger, and without the engine (no compiler, an empty cache) with
    fmpy's proxy pointed back at the master at every reset. In a child process: a crash fails this
    test only."""
    environment = dict(os.environ)
    if engine == "none":
        environment.update(CC=str(tmp_path / "no-compiler"), XDG_CACHE_HOME=str(tmp_path / "empty-cache"))
    done = subprocess.run([sys.executable, "-c", _KEPT_AFTER_FMPY, str(SSP), str(FMUS / "RoadProfile.fmu")],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path, env=environment)
    assert done.returncode == 0, f"exit status {done.returncode}:\n{done.stderr[-3000:]}"
    lines = done.stdout.splitlines()
    assert len(lines) == 2, done.stdout
    assert lines[0].startswith("plant.body.mass = -5.0: expected a finite number in (0, inf) kg"), lines[0]
    assert lines[1].startswith("road.file = '100%-missing.csv': expected a CSV file"), lines[1]
    assert ("no C compiler" in done.stderr) == (engine == "none"), done.stderr
