"""Each built FMU through fmpy: valid, complete model description, agreeing with its core."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import FMUS, MODELS
from cosim.instance import release_library_state

_VALUES, _RATES = {"road.z", "actuator.force"}, {"der(road.z)", "der(actuator.force)"}
_SENSORS = ("wheel.z", "wheel.v", "wheel.a", "body.z", "body.v", "body.a")
EXPECTED_DEPENDENCIES = {
    "QuarterCar": {"wheel.a": {"road.z", "actuator.force"}, "body.a": {"actuator.force"}, "body.z": set(),
                   "tire.force": {"road.z"}, "suspension.velocity": set(),
                   "der(suspension.velocity)": _VALUES, "der(body.a)": _VALUES | _RATES,
                   "der(der(wheel.a))": _VALUES | _RATES | {"der(der(road.z))", "der(der(actuator.force))"}},
    "LinearActuator": {"force": set(), "der(force)": {"current", "stroke.velocity"},
                       "der(der(force))": {"current", "stroke.velocity", "der(current)", "der(stroke.velocity)"}},
    "HydraulicActuator": {"force": set(), "pressure": set(), "flow": set(), "supply.flow": set(),
                          "spool.position": set(), "der(force)": {"current", "stroke.velocity"}},
    "FeedbackController": {"current": set(_SENSORS), "der(current)": {f"der({n})" for n in _SENSORS},
                           "der(der(current))": {f"der(der({n}))" for n in _SENSORS}},
    "RoadProfile": {"z": set(), "v": set(), "a": set()},
}


@pytest.mark.parametrize("model", MODELS)
def test_fmu_passes_fmpy_validation(built, model):
    assert validate_fmu(str(built / f"{model}.fmu")) == []


@pytest.mark.parametrize("model", MODELS)
def test_model_description_is_complete(built, model):
    description = read_model_description(str(built / f"{model}.fmu"))
    units = {u.name: u for u in description.unitDefinitions}
    for variable in description.modelVariables:
        assert variable.description, variable.name
        if variable.type == "Real":
            assert variable.unit in units, variable.name
    assert description.defaultExperiment.stepSize == "0.001" or float(description.defaultExperiment.stepSize) == 1e-3
    dependencies = {o.variable.name: {d.name for d in o.dependencies} for o in description.outputs}
    for output, inputs in EXPECTED_DEPENDENCIES[model].items():
        assert dependencies[output] == inputs, output


def test_thesis_display_units(built):
    description = read_model_description(str(built / "QuarterCar.fmu"))
    by_name = {v.name: v for v in description.modelVariables}
    assert by_name["body.z"].displayUnit == "in"
    assert by_name["body.mass"].displayUnit == "slug"
    inch = [d for u in description.unitDefinitions if u.name == "m" for d in u.displayUnits if d.name == "in"][0]
    assert inch.factor == pytest.approx(1 / 0.0254, rel=1e-15)
    actuator = {v.name: v for v in read_model_description(str(built / "LinearActuator.fmu")).modelVariables}
    assert actuator["current"].displayUnit == "mA" and actuator["gain"].displayUnit == "lbf/mA"


class Driven:
    """One FMU alone under fmpy, addressed by name."""

    def __init__(self, model: str, tmp_path, instance: str, parameters: dict | None = None, profile: str = "",
                 booleans: dict | None = None, messages: list | None = None):
        """``messages``, if given, receives the FMU's log as (status, text) pairs."""
        path = FMUS / f"{model}.fmu"
        self.description = read_model_description(str(path))
        self.references = {v.name: v.valueReference for v in self.description.modelVariables}
        self.fmu = FMU2Slave(guid=self.description.guid, unzipDirectory=extract(str(path), str(tmp_path / instance)),
                             modelIdentifier=self.description.coSimulation.modelIdentifier, instanceName=instance)
        if messages is None:
            self.fmu.instantiate()
        else:
            from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

            self.callbacks = fmi2CallbackFunctions()  # kept: the FMU calls it for as long as it lives
            self.callbacks.logger = fmi2CallbackLoggerTYPE(
                lambda env, name, status, category, text: messages.append((status, text.decode())))
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if parameters:
            self.fmu.setReal([self.references[k] for k in parameters], list(parameters.values()))
        if profile:
            self.fmu.setString([self.references["profile"]], [profile])
        if booleans:
            self.fmu.setBoolean([self.references[k] for k in booleans], list(booleans.values()))
        self.fmu.exitInitializationMode()

    def set(self, **values):
        self.fmu.setReal([self.references[k.replace("__", ".")] for k in values], list(values.values()))

    def get(self, *names):
        return self.fmu.getReal([self.references[n] for n in names])

    def close(self):
        self.fmu.terminate()
        release_library_state(self.fmu)
        self.fmu.freeInstance()


def test_all_four_fmus_load_in_one_process(built, tmp_path):
    driven = [Driven(model, tmp_path, f"i{n}") for n, model in enumerate(MODELS)]
    try:
        for d in driven:
            d.fmu.doStep(0.0, 1e-3)
            outputs = [v.name for v in d.description.modelVariables if v.causality == "output"]
            assert np.all(np.isfinite(d.get(*outputs))), d.description.modelName
    finally:
        for d in driven:
            d.close()


def test_road_fmu_agrees_with_its_core(built, tmp_path):
    from plant.road_profile import RoadProfile, RoadProfileParameters

    core = RoadProfile(RoadProfileParameters(profile="sine", height=0.02, time=0.05, frequency=8.0))
    road = Driven("RoadProfile", tmp_path, "road", {"height": 0.02, "time": 0.05, "frequency": 8.0}, "sine")
    try:
        for k in range(1, 200):
            road.fmu.doStep((k - 1) * 1e-3, 1e-3)
            expected = core.outputs(k * 1e-3)
            assert road.get("z", "v") == pytest.approx([expected["z"], expected["v"]], rel=1e-12, abs=1e-15)
    finally:
        road.close()


def test_quarter_car_fmu_agrees_with_its_core(built, tmp_path):
    from plant.quarter_car import OUTPUT_NAMES, QuarterCar, QuarterCarParameters

    core = QuarterCar(QuarterCarParameters())
    fmu = Driven("QuarterCar", tmp_path, "plant")
    try:
        rng = np.random.default_rng(7)
        for k in range(300):
            road, force = 0.05 * np.sin(0.03 * k), rng.normal(0, 2000.0)
            road_rates, force_rates = tuple(rng.normal(0, [1.0, 50.0])), tuple(rng.normal(0, [1e5, 1e8]))
            fmu.set(road__z=road, actuator__force=force)
            fmu.fmu.setReal([fmu.references[n] for n in ("der(road.z)", "der(der(road.z))", "der(actuator.force)",
                                                         "der(der(actuator.force))")], [*road_rates, *force_rates])
            expected = core.outputs(road, force, road_rates, force_rates)
            assert np.allclose(fmu.get(*OUTPUT_NAMES), [expected[n] for n in OUTPUT_NAMES], rtol=1e-12, atol=1e-15)
            fmu.fmu.doStep(k * 1e-3, 1e-3)
            core.step(road, force, 1e-3, road_rates, force_rates)
    finally:
        fmu.close()


def test_actuator_and_controller_fmus_agree_with_their_cores(built, tmp_path):
    from actuator.linear_actuator import LinearActuator, LinearActuatorParameters
    from controller.feedback_controller import FeedbackController, FeedbackParameters

    gains = {"gain.wheel_acceleration": -7.3, "gain.wheel_velocity": -2700.0, "gain.body_acceleration": 2.0,
             "gain.body_velocity": -1167.5, "gain.deflection": 14156.0}
    actuator, controller = LinearActuator(LinearActuatorParameters()), FeedbackController(FeedbackParameters(
        wheel_acceleration=-7.3, wheel_velocity=-2700.0, body_acceleration=2.0, body_velocity=-1167.5,
        deflection=14156.0))
    actuator_fmu = Driven("LinearActuator", tmp_path, "act")
    controller_fmu = Driven("FeedbackController", tmp_path, "ctl", gains)
    try:
        rng = np.random.default_rng(3)
        for k in range(200):
            current, velocity = rng.normal(0, 0.002), rng.normal(0, 0.3)
            current_rates, velocity_rates = tuple(rng.normal(0, [1.0, 1e3])), tuple(rng.normal(0, [300.0, 3e5]))
            actuator_fmu.set(current=current, stroke__velocity=velocity)
            actuator_fmu.fmu.setReal([actuator_fmu.references[n] for n in (
                "der(current)", "der(der(current))", "der(stroke.velocity)", "der(der(stroke.velocity))")],
                [*current_rates, *velocity_rates])
            expected = actuator.outputs(current, velocity, current_rates, velocity_rates)
            assert actuator_fmu.get("der(force)", "der(der(force))") == pytest.approx(
                [expected["der(force)"], expected["der(der(force))"]], rel=1e-12)
            actuator_fmu.fmu.doStep(k * 1e-3, 1e-3)
            actuator.step(current, velocity, 1e-3, current_rates, velocity_rates)
            assert actuator_fmu.get("force")[0] == pytest.approx(actuator.force, rel=1e-12, abs=1e-12)
            sensors = rng.normal(0, 1.0, 6)
            controller_fmu.set(**{n.replace(".", "__"): s for n, s in zip(
                ("wheel.z", "wheel.v", "wheel.a", "body.z", "body.v", "body.a"), sensors)})
            assert controller_fmu.get("current")[0] == pytest.approx(controller.current(*sensors), rel=1e-12, abs=1e-18)
    finally:
        actuator_fmu.close()
        controller_fmu.close()


def test_invalid_parameter_is_logged_and_the_fmu_refuses_to_step(built, tmp_path):
    """As any importer sees it: an fmi2Error log message naming instance.variable, value and
    range when the FMU leaves initialization mode, then doStep ends the run (fmi2Discard)."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    messages = []
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, category, text: messages.append((status, text)))
    path = FMUS / "QuarterCar.fmu"
    description = read_model_description(str(path))
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(path), str(tmp_path / "plant")),
                    modelIdentifier="QuarterCar", instanceName="car")
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        mass = [v.valueReference for v in description.modelVariables if v.name == "body.mass"]
        fmu.setReal(mass, [-3.0])
        fmu.exitInitializationMode()
        assert (3, b"car.body.mass = -3.0: expected a finite number in (0, inf) kg") in messages
        with pytest.raises(FMICallException) as error:
            fmu.doStep(0.0, 1e-3)
        assert error.value.status == 2  # fmi2Discard: the graceful end of a run
    finally:
        fmu.terminate()
        release_library_state(fmu)
        fmu.freeInstance()
