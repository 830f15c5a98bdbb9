"""The master's step loop in C (cosim/runtime/engine.c) against the Python loop it replaced.

The Python loop below is the master's loop as it was before the engine, kept only as this test's
reference: the same prepared calls of the propagation schedule, through the FMUs' C functions,
step by step in Python. For every coupling scheme on every shipped configuration the engine's
results equal it bit for bit, and an output interval, progress and Ctrl-C still work.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim import simulate
from cosim.runtime import master
from cosim.runtime.couplings import COUPLINGS
from cosim.runtime.instance import FmuFailure

STOP = 0.3  # s: past every shipped road step (0.1 s)


def python_step_loop(instances, calls, run, jacobi, row, previous) -> None:
    """The master's Python loop before the engine (its _run_propagated and _run_jacobi steps)."""
    prepared = [(operation.reads, master.fast_call(next(i for i in instances if i.name == operation.instance),
                                                   operation), operation.slots) for operation in calls]
    steppers = [instance.stepper() for instance in instances]
    data, start_time, step_size, k = run.data, run.start_time, run.step_size, 0
    try:
        for k in range(run.steps):
            if jacobi:
                for reads, call, slots in prepared:
                    if not reads:
                        call(previous, slots)
            for do_step in steppers:
                do_step(start_time + k * step_size, step_size)
            row[0] = start_time + (k + 1) * step_size
            for reads, call, slots in prepared:
                if reads:
                    row.put(slots, call())
                elif not jacobi:
                    call(row, slots)
            if not math.isfinite(row.sum()):
                raise master.NonFiniteOutput(k, row)
            if (k + 1) % run.stride == 0:
                data[(k + 1) // run.stride, 1:] = row[1:]
            if jacobi:
                previous, row = row, previous
            if run.progress is not None:
                run.progress(k + 1, run.steps)
    except FmuFailure as failure:
        failure.completed = k
        raise


@pytest.fixture(scope="module")
def references(system):
    """The Python loop's results of every configuration and coupling."""
    runs = {}
    saved = master.step_loop
    master.step_loop = python_step_loop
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
