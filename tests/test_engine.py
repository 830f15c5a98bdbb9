"""The master's step loop in C (cosim/runtime/engine.c) against the Python loop it replaced.

The Python loop (cosim.runtime.master.python_step_loop) is the master's loop as it was before the
engine, kept as the master's way on a machine without a compiler: the same prepared calls of the
propagation schedule, through the FMUs' C functions, step by step in Python. For every coupling
scheme on every shipped configuration the engine's results equal it bit for bit, and an output
interval, progress and Ctrl-C still work.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim import simulate
from cosim.runtime import master
from cosim.runtime.couplings import COUPLINGS

STOP = 0.3  # s: past every shipped road step (0.1 s)


@pytest.fixture(scope="module")
def references(system):
    """The Python loop's results of every configuration and coupling."""
    runs = {}
    saved = master.step_loop
    master.step_loop = master.python_step_loop
    try:
        for configuration in system.configurations:
            for coupling in COUPLINGS:
                runs[configuration, coupling] = simulate(system, configuration, stop_time=STOP, coupling=coupling)
    finally:
        master.step_loop = saved
    return runs


@pytest.mark.parametrize("coupling", COUPLINGS)
def test_every_shipped_configuration_is_the_python_loops_bit_for_bit(system, references, coupling):
    for configuration in system.configurations:
        expected = references[configuration, coupling]
        got = simulate(system, configuration, stop_time=STOP, coupling=coupling)
        assert got.columns == expected.columns
        assert np.array_equal(got.data, expected.data), (configuration, coupling)


def test_an_output_interval_and_progress_go_through_the_engine(system, references):
    """Every 10th point recorded, the progress told every chunk of the engine to the last step."""
    told = []
    got = simulate(system, "thesis-ch4-initial", stop_time=STOP, output_interval=0.01,
                   progress=lambda done, total: told.append((done, total)))
    assert np.array_equal(got.data, references["thesis-ch4-initial", "taylor2"].data[::10])
    assert told[-1] == (300, 300) and len(told) == math.ceil(300 / master_chunk())


def master_chunk() -> int:
    from cosim.runtime.engine import CHUNK

    return CHUNK


def test_ctrl_c_between_chunks_stops_the_run_and_frees_the_fmus(system, monkeypatch):
    """A KeyboardInterrupt raised between the engine's chunks (where Python sees Ctrl-C) ends the
    run; the system runs again after it."""
    from cosim.runtime import engine

    monkeypatch.setattr(engine, "CHUNK", 50)

    def interrupt(done, total):
        if done >= 100:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        simulate(system, "thesis-ch4-initial", stop_time=STOP, progress=interrupt)
    assert simulate(system, "thesis-ch4-initial", stop_time=0.01)["time"][-1] == pytest.approx(0.01)


def test_simulate_runs_on_a_machine_without_a_compiler(built, tmp_path):
    """Issue 37, finding 3: every run compiled the engine on first use and failed without gcc. In a
    namespace where the C compilers are hidden: with the engine the build compiled, the run is as
    ever; with an empty cache the master steps in Python, says so once, and writes the same
    numbers to the last digit."""
    import os
    import subprocess

    from conftest import CLI, SSP, c_compilers, hiding, needs_namespaces

    needs_namespaces()
    compilers = c_compilers()
    environment = {key: value for key, value in os.environ.items() if key != "CC"}
    runs = {}
    for label, cache in (("compiled", None), ("python", tmp_path / "empty-cache")):
        folder = tmp_path / label
        folder.mkdir()
        command = [*hiding(files=compilers), str(CLI), "simulate", "--ssp", str(SSP), "--stop-time", "0.3",
                   "--out", "r.csv"]
        done = subprocess.run(command, cwd=folder, capture_output=True, text=True, timeout=300,
                              env={**environment, **({"XDG_CACHE_HOME": str(cache)} if cache else {})})
        assert done.returncode == 0, done.stderr[-3000:]
        runs[label] = (folder / "r.csv").read_text(), done.stderr
    assert compilers, "no C compiler found to hide"
    assert "no C compiler" not in runs["compiled"][1]
    assert runs["python"][1].count("note: no C compiler") == 1, runs["python"][1]
    assert runs["python"][0] == runs["compiled"][0]
