"""Ctrl-C: a real SIGINT to a child process stops its run or study at once (issue 37).

The FMUs' Python runs in the host's main thread, so Ctrl-C raises KeyboardInterrupt inside the
model; the front library gives it back to the host (fmu_runtime/front/direct.c) instead of taking
it for the model's failure. Each test starts a run far longer than the test (900 s simulated, or
a study of many cases), sends SIGINT once the run is under way, and checks: the process ends
within a few seconds (the run itself would take minutes), ``suspension`` exits 130 and writes
nothing that looks complete, a study says how many cases had finished.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import CLI, FMUS, SSP, references, run_host, with_controller

LATE = 20.0  # s: far above the latency measured (well under a second), far below the runs' own minutes


def _as_from_a_terminal() -> None:
    """The child takes SIGINT as a program started from a terminal does: a test run in the background
    of a shell (``make test &``) inherits it ignored, and Python then leaves Ctrl-C alone."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def interrupted(command: list[str], folder: Path, started: str) -> tuple[subprocess.CompletedProcess, float]:
    """Run ``command`` in ``folder``, send SIGINT once its standard error matches ``started`` (a
    regular expression); the finished process and the seconds from the signal to its end."""
    process = subprocess.Popen(command, cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               bufsize=1, preexec_fn=_as_from_a_terminal)
    seen = ""
    deadline = time.monotonic() + 300
    while not re.search(started, seen) and time.monotonic() < deadline and process.poll() is None:
        seen += process.stderr.read(1)
    assert re.search(started, seen), f"never started: {seen[-2000:]}"
    time.sleep(1.0)  # well into the run
    sent = time.monotonic()
    process.send_signal(signal.SIGINT)
    try:
        stdout, stderr = process.communicate(timeout=LATE * 3)
    except subprocess.TimeoutExpired:
        process.kill()
        stdout, stderr = process.communicate()
        raise AssertionError(f"still running {LATE * 3} s after SIGINT: {stderr[-2000:]}") from None
    return subprocess.CompletedProcess(command, process.returncode, stdout, seen + stderr), time.monotonic() - sent


def test_ctrl_c_stops_a_long_simulate_and_writes_nothing(built, tmp_path):
    done, latency = interrupted([str(CLI), "simulate", "--ssp", str(SSP), "--stop-time", "900", "--out", "r.csv"],
                                tmp_path, "simulat")
    assert done.returncode == 130, done.stderr[-3000:]
    assert latency < LATE, latency
    assert "interrupted" in done.stderr
    assert not any(tmp_path.glob("r.csv*")), list(tmp_path.iterdir())  # nothing that looks complete


def test_ctrl_c_stops_a_sweep_on_a_local_cluster_and_says_what_had_finished(built, tmp_path):
    done, latency = interrupted([str(CLI), "sweep", "--ssp", str(SSP), "--grid", "plant.body.mass=250:350:40",
                                 "--stop-time", "20", "--workers", "2", "--out-dir", "out"], tmp_path,
                                r" [1-9]\d*/80 ")  # the progress bar: a case has finished
    assert done.returncode == 130, done.stderr[-3000:]
    assert latency < LATE, latency
    assert "cases had finished; the others were cancelled on the cluster" in done.stderr, done.stderr[-3000:]
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


SYSTEM_IN_FMPY = """
import os, sys
from fmpy import extract, simulate_fmu
unpacked = extract(sys.argv[1], os.path.abspath("unpacked"))  # in the test's folder: fmpy's would outlive Ctrl-C
print("stepping", file=sys.stderr, flush=True)
simulate_fmu(unpacked, stop_time=900.0, step_size=1e-3, output=[sys.argv[2]])
print("RUN-FINISHED", file=sys.stderr)
"""


@pytest.mark.parametrize("model", ["ActiveSuspensionSystem", "ActiveSuspensionFullCar"])
def test_ctrl_c_stops_the_system_fmu_in_fmpy(built, tmp_path, model):
    from cosim.export.cross_check import SYSTEM_OUTPUTS

    done, latency = interrupted([sys.executable, "-c", SYSTEM_IN_FMPY, str(FMUS / f"{model}.fmu"),
                                 SYSTEM_OUTPUTS[model][0]], tmp_path, "stepping")
    assert done.returncode != 0 and "KeyboardInterrupt" in done.stderr, done.stderr[-3000:]
    assert "RUN-FINISHED" not in done.stderr
    assert latency < LATE, latency


@pytest.fixture(scope="module")
def faulty_ssp(faulty_fmu):
    """The shipped SSP with the controller replaced by the faulty one."""
    return with_controller(faulty_fmu.parent / "faulty.ssp", faulty_fmu)


@pytest.mark.parametrize("kind", ["interrupt", "interrupt-read", "interrupt-init"])
def test_a_keyboard_interrupt_in_the_models_python_reaches_the_host(faulty_ssp, tmp_path, kind):
    """Where the signal lands is chance; here the interrupt is raised where Ctrl-C most often lands,
    in the model's own Python (its step, its outputs read directly by the front library, its model
    built by pythonfmu's export library as it leaves initialization mode): each time the command
    exits 130, at the point of the interrupt, not at the run's end, and writes nothing. Before, the
    front library cleared it (a read repeated through the export library, the run went on; a step
    ended as a model failure, exit 2) and pythonfmu took it for a Python exception of the model."""
    started = time.monotonic()
    done = subprocess.run([str(CLI), "simulate", "--ssp", str(faulty_ssp), "--stop-time", "300",
                           "--set", f"controller.fault.kind={kind}", "--set", "controller.fault.time=0.05",
                           "--out", "r.csv"], cwd=tmp_path, capture_output=True, text=True, timeout=600,
                          preexec_fn=_as_from_a_terminal)
    assert done.returncode == 130, done.stderr[-3000:]
    assert "interrupted" in done.stderr
    assert time.monotonic() - started < 60  # the 300 s run is not taken to its end (minutes)
    assert not any(tmp_path.glob("r.csv*")), list(tmp_path.iterdir())


@pytest.mark.parametrize("kind", ["interrupt", "interrupt-read", "interrupt-init"])
def test_a_keyboard_interrupt_reaches_a_host_that_ignores_sigint(faulty_ssp, tmp_path, kind):
    """A process that ignores SIGINT (started in the background of a shell) has no Ctrl-C to give
    back; a KeyboardInterrupt raised in the model's Python is then kept and restored for the host's
    call to raise: still exit 130, at the point of the interrupt."""
    done = subprocess.run([str(CLI), "simulate", "--ssp", str(faulty_ssp), "--stop-time", "300",
                           "--set", f"controller.fault.kind={kind}", "--set", "controller.fault.time=0.05",
                           "--out", "r.csv"], cwd=tmp_path, capture_output=True, text=True, timeout=600,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    assert done.returncode == 130, done.stderr[-3000:]
    assert not any(tmp_path.glob("r.csv*")), list(tmp_path.iterdir())


# fmpy alone, in a process that ignores SIGINT: each FMI call goes through ctypes.CDLL, which does
# not look for an exception left set, so the front has the host's Python raise it as its next
# bytecode runs (Py_AddPendingCall)
FMPY_IGNORING_SIGINT = """
import os, signal, sys
signal.signal(signal.SIGINT, signal.SIG_IGN)
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
fmu, kind = sys.argv[1], sys.argv[2]
description = read_model_description(fmu)
refs = {v.name: v.valueReference for v in description.modelVariables}
slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(fmu, os.path.abspath("unpacked")), modelIdentifier=
                  description.coSimulation.modelIdentifier, instanceName="controller")
slave.instantiate()
slave.setupExperiment(startTime=0.0)
slave.enterInitializationMode()
slave.setString([refs["fault.kind"]], [kind])
slave.setReal([refs["fault.time"]], [0.002])
time = 0.0
try:
    slave.exitInitializationMode()
    for _ in range(100):
        slave.getReal([refs["current"]])
        slave.doStep(time, 1e-3)
        time += 1e-3
except KeyboardInterrupt:
    print(f"KeyboardInterrupt at t = {time:.3f}", flush=True)
    sys.exit(0)
except Exception as error:
    print(f"not a KeyboardInterrupt: {error!r}", flush=True)
    sys.exit(3)
print("RUN-FINISHED", flush=True)
sys.exit(4)
"""


@pytest.mark.parametrize("kind, at", [("interrupt", 0.001), ("interrupt-read", 0.002), ("interrupt-init", 0.0)])
def test_a_keyboard_interrupt_reaches_fmpy_in_a_process_that_ignores_sigint(faulty_fmu, tmp_path, kind, at):
    """Issue 37: with SIGINT ignored, a KeyboardInterrupt that pythonfmu's export library took for the
    model's failure (raised as it builds the model) was lost: the front asked Python to raise the
    signal, which Python ignores. Here each one surfaces in fmpy's own call, where it was raised
    (the step of 0.001 to 0.002, the read at 0.002, leaving initialization mode), not as an
    FMICallException, and the run goes no further."""
    done = subprocess.run([sys.executable, "-c", FMPY_IGNORING_SIGINT, str(faulty_fmu), kind], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr[-3000:]
    assert f"KeyboardInterrupt at t = {at:.3f}" in done.stdout, done.stdout


def test_a_keyboard_interrupt_in_a_c_host_is_the_models_failure(faulty_fmu, c_host, tmp_path):
    """In a C host the Python is the one the FMU started: no host code to give a KeyboardInterrupt
    to. The model's raising one is then its failure, reported as pythonfmu reports an exception of
    the model (fmi2Fatal with its message), never said to be the host's interrupt, and the host
    ends at once."""
    refs = references(faulty_fmu)
    plan = [f"fmu controller {faulty_fmu}", f"string controller {refs['fault.kind']} interrupt-read",
            f"real controller {refs['fault.time']} 0.01", f"output controller {refs['current']}",
            "step 0.001", "stop 1"]
    done, _ = run_host(c_host, plan, tmp_path)
    assert done.returncode == 1, done.stderr[-3000:]
    assert "KeyboardInterrupt" in done.stderr and "interrupted by the host" not in done.stderr, done.stderr[-3000:]
