"""The master's scheduling and time grid, on the real system and on small synthetic ones."""

from __future__ import annotations

from types import SimpleNamespace as Namespace

import numpy as np
import pytest

from cosim.errors import ConfigurationError
from cosim.runtime.master import communication_steps, simulate
from cosim.runtime.schedule import propagation_schedule
from cosim.runtime.system import Component, Connection, System


def _component(name, inputs, outputs):
    """A component with Real ``inputs`` and ``outputs`` ({output: [inputs it depends on]})."""
    variables = {n: Namespace(name=n, causality="input", type="Real") for n in inputs}
    variables.update({n: Namespace(name=n, causality="output", type="Real") for n in outputs})
    description = Namespace(outputs=[Namespace(variable=variables[o], dependencies=[variables[d] for d in deps])
                                     for o, deps in outputs.items()])
    return Component(name, None, description, variables)


def _system(components, connections):
    return System(None, {c.name: c for c in components}, [Connection(*c) for c in connections], {}, None)


def test_feed_through_outputs_are_read_after_their_inputs_are_set(system):
    _, operations = propagation_schedule(system)
    order = [(o.instance, o.kind, name) for o in operations for name in o.names]
    position = {entry: i for i, entry in enumerate(order)}
    assert position[("plant", "set", "actuator.force")] < position[("plant", "get", "body.a")]
    assert position[("plant", "set", "road.z")] < position[("plant", "get", "wheel.a")]
    assert position[("plant", "get", "body.a")] < position[("controller", "set", "body.a")]
    assert position[("controller", "set", "wheel.a")] < position[("controller", "get", "current")]
    assert position[("controller", "get", "current")] < position[("actuator", "set", "current")]


def test_algebraic_loop_is_reported_with_its_variables():
    a = _component("a", ["u"], {"y": ["u"]})
    b = _component("b", ["u"], {"y": ["u"]})
    loop = _system([a, b], [(("a", "y"), ("b", "u")), (("b", "y"), ("a", "u"))])
    with pytest.raises(ConfigurationError, match=r"algebraic loop.*a\.(u|y).*b\.(u|y)"):
        propagation_schedule(loop)


def test_a_state_output_breaks_the_loop():
    a = _component("a", ["u"], {"y": []})  # y is a state: no direct feed-through
    b = _component("b", ["u"], {"y": ["u"]})
    columns, operations = propagation_schedule(_system([a, b], [(("a", "y"), ("b", "u")), (("b", "y"), ("a", "u"))]))
    assert columns == ["a.y", "b.y"]
    assert [(o.instance, o.kind) for o in operations] == [("a", "get"), ("b", "set"), ("b", "get"), ("a", "set")]


@pytest.mark.parametrize("start, stop, step, steps", [(0.0, 3.0, 1e-3, 3000), (0.0, 1.0, 1e-4, 10000),
                                                      (0.5, 1.0, 0.1, 5)])
def test_whole_number_of_steps(start, stop, step, steps):
    assert communication_steps(start, stop, step) == steps


def test_time_is_counted_not_accumulated(system):
    result = simulate(system, "passive", stop_time=3.0, step_size=1e-3)
    assert np.array_equal(result["time"], np.arange(3001) * 1e-3)
    assert result.values.dtype.names[:2] == ("time", "road.z")


@pytest.mark.parametrize("coupling", ["taylor2", "jacobi"])
def test_output_interval_records_every_nth_point_of_the_same_run(system, coupling):
    full = simulate(system, "thesis-ch4-optimised", stop_time=0.5, coupling=coupling)
    sparse = simulate(system, "thesis-ch4-optimised", stop_time=0.5, coupling=coupling, output_interval=0.01)
    assert sparse.data.shape == (51, full.data.shape[1])
    np.testing.assert_array_equal(sparse.data[:, 1:], full.data[::10, 1:])
    np.testing.assert_allclose(sparse["time"], full["time"][::10], rtol=0, atol=1e-15)


@pytest.mark.parametrize("interval, expected", [(0.0015, "expected a positive whole number of steps"), (-0.01, "positive"),
                                                (0.3, "expected a whole fraction of the simulated interval")])
def test_bad_output_interval(system, interval, expected):
    with pytest.raises(ConfigurationError, match=expected):
        simulate(system, "passive", stop_time=0.5, output_interval=interval)


def test_two_runs_in_threads_of_one_process_fail_only_the_one_with_an_error(system):
    """Issue 37, finding 2: the logged-error counts and the log were kept by instance name, so a
    "plant" that logged an error in one run failed the other run's "plant" too (or neither). Each
    instance now has its own: run in two threads at once, the run with a negative mass fails with
    its message, the other equals a run alone, bit for bit."""
    import threading

    from cosim.errors import SuspensionError

    alone = simulate(system, "thesis-ch4-initial", stop_time=0.5)
    for _ in range(6):  # which thread's instances were made last was chance: each order, most likely
        outcomes = {}
        started = threading.Barrier(2)

        def run(label, overrides):
            started.wait()
            try:
                outcomes[label] = simulate(system, "thesis-ch4-initial", overrides, stop_time=0.5)
            except SuspensionError as error:
                outcomes[label] = error

        threads = [threading.Thread(target=run, args=("good", {})),
                   threading.Thread(target=run, args=("bad", {"plant.body.mass": -5.0}))]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(timeout=300)
        assert isinstance(outcomes["bad"], SuspensionError) and "plant.body.mass = -5.0" in str(outcomes["bad"])
        assert not isinstance(outcomes["good"], Exception), outcomes["good"]
        assert np.array_equal(outcomes["good"].data, alone.data)
