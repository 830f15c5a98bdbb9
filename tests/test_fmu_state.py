"""FMI 2.0 behaviour the importing tools rely on: FMU state, reset, several instances."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description

from conftest import FMUS, MODELS
from cosim.export.cross_check import input_names
from test_fmus import Driven

# Every input of each model (cosim.export.cross_check.input_names), driven by a deterministic signal
# so that every state variable moves.
SCALE = {"road.z": 0.05, "actuator.force": 2000.0, "current": 0.004, "stroke.velocity": 0.2}


def _outputs(driven: Driven) -> list[str]:
    return [v.name for v in driven.description.modelVariables if v.causality == "output"]


def _run(driven: Driven, model: str, start: int, stop: int) -> np.ndarray:
    """Step from communication point ``start`` to ``stop`` (1 ms) with inputs that depend on k."""
    rows = []
    for k in range(start, stop):
        if input_names(model):
            driven.set(**{n.replace(".", "__"): SCALE.get(n, 1.0) * np.sin(0.37 * k + i)
                          for i, n in enumerate(input_names(model))})
        driven.fmu.doStep(k * 1e-3, 1e-3)
        rows.append(driven.get(*_outputs(driven)))
    return np.array(rows)


@pytest.mark.parametrize("model", MODELS)
def test_fmus_declare_state_handling(built, model):
    co_simulation = read_model_description(str(FMUS / f"{model}.fmu")).coSimulation
    assert co_simulation.canGetAndSetFMUstate and co_simulation.canSerializeFMUstate


@pytest.mark.parametrize("model", MODELS)
def test_saved_state_replays_bit_for_bit(built, tmp_path, model):
    """Save at t1, run to t2, restore, run to t2 again: equal to the bit; the same after a
    serialise-deserialise round trip."""
    profile = "sine" if model == "RoadProfile" else ""
    parameters = {"height": 0.02, "frequency": 9.0} if model == "RoadProfile" else None
    driven = Driven(model, tmp_path, "state", parameters, profile)
    try:
        _run(driven, model, 0, 50)
        saved = driven.fmu.getFMUstate()
        first = _run(driven, model, 50, 120)
        driven.fmu.setFMUstate(saved)
        again = _run(driven, model, 50, 120)
        assert np.array_equal(first, again)
        serialized = driven.fmu.serializeFMUstate(saved)
        assert isinstance(serialized, bytes) and serialized
        driven.fmu.setFMUstate(driven.fmu.deSerializeFMUstate(serialized))
        assert np.array_equal(first, _run(driven, model, 50, 120))
        driven.fmu.freeFMUstate(saved)
    finally:
        driven.close()


def test_two_instances_of_one_fmu_do_not_interfere(built, tmp_path):
    one = Driven("QuarterCar", tmp_path, "one")
    two = Driven("QuarterCar", tmp_path, "two", {"body.mass": 400.0})
    alone = Driven("LinearActuator", tmp_path, "alone")
    try:
        first = _run(one, "QuarterCar", 0, 100)
        other = _run(two, "QuarterCar", 0, 100)
        fresh = Driven("QuarterCar", tmp_path, "three")
        try:
            assert np.array_equal(first, _run(fresh, "QuarterCar", 0, 100))
        finally:
            fresh.close()
        assert not np.allclose(first, other)
        assert alone.get("force") == [0.0]
    finally:
        for driven in (one, two, alone):
            driven.close()


@pytest.mark.parametrize("model", ["QuarterCar", "HydraulicActuator"])
def test_reset_returns_to_the_initial_state(built, tmp_path, model):
    """After fmi2Reset the FMU is as instantiated: default parameters, and the same run again."""
    driven = Driven(model, tmp_path, "reset")
    try:
        first = _run(driven, model, 0, 60)
        parameter = "body.mass" if model == "QuarterCar" else "ram.area"
        default = driven.get(parameter)
        driven.fmu.reset()
        driven.fmu.setupExperiment(startTime=0.0)
        driven.fmu.enterInitializationMode()
        driven.fmu.setReal([driven.references[parameter]], [2.0 * default[0]])
        driven.fmu.exitInitializationMode()
        changed = _run(driven, model, 0, 60)
        driven.fmu.reset()
        driven.fmu.setupExperiment(startTime=0.0)
        driven.fmu.enterInitializationMode()
        assert driven.get(parameter) == default  # read in initialization mode: FMI 2.0 allows no get before it
        driven.fmu.exitInitializationMode()
        assert np.array_equal(first, _run(driven, model, 0, 60))
        assert not np.array_equal(first, changed)
    finally:
        driven.close()


def test_outputs_follow_a_parameter_set_after_a_read(built, tmp_path):
    """A host may read outputs in initialization mode, then set a parameter: no stale value."""
    from fmpy import read_model_description as describe
    from fmpy.fmi2 import FMU2Slave
    from fmpy import extract

    from cosim.runtime.instance import release_library_state

    path = FMUS / "RoadProfile.fmu"
    description = describe(str(path))
    references = {v.name: v.valueReference for v in description.modelVariables}
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(path), str(tmp_path / "road")),
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName="road")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setString([references["profile"]], ["step"])
        fmu.setReal([references["time"]], [0.0])
        assert fmu.getReal([references["z"]]) == [0.1016]  # the default height
        fmu.setReal([references["height"]], [0.05])
        assert fmu.getReal([references["z"]]) == [0.05]
        fmu.exitInitializationMode()
    finally:
        fmu.terminate()
        release_library_state(fmu)
        fmu.freeInstance()
