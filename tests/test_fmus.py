"""Each built FMU through fmpy: valid, complete model description, agreeing with its core."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import FMUS, MODELS, assert_within_peak
from cosim.runtime.instance import release_library_state

_SENSORS = ("wheel.z", "wheel.v", "wheel.a", "body.z", "body.v", "body.a")
EXPECTED_DEPENDENCIES = {
    "QuarterCar": {"wheel.a": {"road.z", "actuator.force"}, "body.a": {"actuator.force"}, "body.z": set(),
                   "tire.force": {"road.z"}, "suspension.velocity": set()},
    "FullCar": {"fl.wheel.a": {"fl.road.z", "fl.actuator.force"}, "rr.body.a": {f"{c}.actuator.force" for c in
                                                                              ("fl", "fr", "rl", "rr")},
                "fr.body.z": set(), "rl.tire.force": {"rl.road.z"}, "heave.a": {f"{c}.actuator.force" for c in
                                                                              ("fl", "fr", "rl", "rr")},
                "pitch.angle": set()},
    "LinearActuator": {"force": set()},
    "HydraulicActuator": {"force": set(), "pressure": set(), "flow": set(), "supply.flow": set(),
                          "spool.position": set()},
    "FeedbackController": {"current": set(_SENSORS)},
    "SkyhookController": {"current": set(_SENSORS)},
    "StateFeedbackController": {"current": set(_SENSORS)},
    "VehicleController": {f"{c}.current": {f"{k}.{n}" for k in ("fl", "fr", "rl", "rr") for n in _SENSORS}
                          for c in ("fl", "rr")},
    "RoadProfile": {"z": set(), "v": set(), "a": set()},
    "TwoTrackRoad": {f"{w}.{q}": set() for w in ("fl", "fr", "rl", "rr") for q in ("z", "v", "a")},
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
    # the standard derivative interface in place of derivative variables
    assert description.coSimulation.canInterpolateInputs and description.coSimulation.maxOutputDerivativeOrder == 2
    assert not [v.name for v in description.modelVariables if v.name.startswith("der(")]


def test_thesis_display_units(built):
    description = read_model_description(str(built / "QuarterCar.fmu"))
    by_name = {v.name: v for v in description.modelVariables}
    assert by_name["body.z"].displayUnit == "in"
    assert by_name["body.mass"].displayUnit == "slug"
    inch = [d for u in description.unitDefinitions if u.name == "m" for d in u.displayUnits if d.name == "in"][0]
    assert inch.factor == pytest.approx(1 / 0.0254, rel=1e-15)
    actuator = {v.name: v for v in read_model_description(str(built / "LinearActuator.fmu")).modelVariables}
    assert actuator["current"].displayUnit == "mA" and actuator["gain"].displayUnit == "lbf/mA"


def test_road_display_units(built):
    """Speeds shown in km/h (factor 3.6), the roads' lengths in m itself, not in the thesis's inches."""
    for model, lengths in (("RoadProfile", ("length", "iso8608.period")),
                           ("TwoTrackRoad", ("length", "wheelbase", "track.front", "track.rear", "iso8608.period", "height"))):
        description = read_model_description(str(built / f"{model}.fmu"))
        by_name = {v.name: v for v in description.modelVariables}
        assert by_name["speed"].displayUnit == "km/h", model
        km_h = [d for u in description.unitDefinitions if u.name == "m/s" for d in u.displayUnits if d.name == "km/h"]
        assert km_h[0].factor == pytest.approx(3.6, rel=1e-15)
        for name in lengths:
            assert by_name[name].unit == "m" and by_name[name].displayUnit is None, (model, name)


@pytest.mark.parametrize("model", ["RoadProfile", "TwoTrackRoad"])
def test_the_roads_seed_is_an_fmi_integer(built, tmp_path, model):
    """iso8608.seed: an Integer with fmi2Integer's bounds, set by fmi2SetInteger; another seed is
    another road, the same seed the same."""
    description = read_model_description(str(built / f"{model}.fmu"))
    seed = next(v for v in description.modelVariables if v.name == "iso8608.seed")
    assert (seed.type, seed.start, seed.min, seed.max) == ("Integer", "1", "0", "2147483647")
    output = "z" if model == "RoadProfile" else "fl.z"

    def road(value: int) -> list[float]:
        fmu = Driven(model, tmp_path, f"seed{value}_{len(list(tmp_path.iterdir()))}", profile="iso8608",
                     integers={"iso8608.seed": value})
        try:
            assert fmu.fmu.getInteger([fmu.references["iso8608.seed"]]) == [value]
            values = []
            for k in range(20):
                fmu.fmu.doStep(k * 0.05, 0.05)
                values.append(fmu.fmu.getReal([fmu.references[output]])[0])
            return values
        finally:
            fmu.close()
    assert road(7) == road(7)
    assert road(7) != road(8)


class Driven:
    """One FMU alone under fmpy, addressed by name."""

    def __init__(self, model: str, tmp_path, instance: str, parameters: dict | None = None, profile: str = "",
                 booleans: dict | None = None, messages: list | None = None, integers: dict | None = None,
                 strings: dict | None = None):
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
        if strings:
            self.fmu.setString([self.references[k] for k in strings], list(strings.values()))
        if booleans:
            self.fmu.setBoolean([self.references[k] for k in booleans], list(booleans.values()))
        if integers:
            self.fmu.setInteger([self.references[k] for k in integers], list(integers.values()))
        self.fmu.exitInitializationMode()

    def set(self, **values):
        self.fmu.setReal([self.references[k.replace("__", ".")] for k in values], list(values.values()))

    def get(self, *names):
        return self.fmu.getReal([self.references[n] for n in names])

    def set_derivatives(self, values: dict):
        """fmi2SetRealInputDerivatives in one call: {(input, order): value}."""
        self.fmu.setRealInputDerivatives([self.references[n] for n, _ in values], [k for _, k in values],
                                         list(values.values()))

    def get_derivatives(self, *pairs):
        """fmi2GetRealOutputDerivatives in one call of (output, order) pairs."""
        return self.fmu.getRealOutputDerivatives([self.references[n] for n, _ in pairs], [k for _, k in pairs])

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
    visible = [n for n in OUTPUT_NAMES if not n.startswith("der(")]
    # every output's first two derivatives: other outputs, or the core's derivative outputs
    derivatives = {("wheel.z", 1): "wheel.v", ("wheel.z", 2): "wheel.a", ("wheel.v", 1): "wheel.a",
                   ("wheel.v", 2): "der(wheel.a)", ("wheel.a", 1): "der(wheel.a)",
                   ("wheel.a", 2): "der(der(wheel.a))", ("body.z", 1): "body.v", ("body.z", 2): "body.a",
                   ("body.v", 1): "body.a", ("body.v", 2): "der(body.a)", ("body.a", 1): "der(body.a)",
                   ("body.a", 2): "der(der(body.a))", ("suspension.deflection", 1): "suspension.velocity",
                   ("suspension.deflection", 2): "der(suspension.velocity)",
                   ("suspension.velocity", 1): "der(suspension.velocity)",
                   ("suspension.velocity", 2): "der(der(suspension.velocity))"}
    got, expected = [], []
    try:
        rng = np.random.default_rng(7)
        for k in range(300):
            road, force = 0.05 * np.sin(0.03 * k), rng.normal(0, 2000.0)
            road_rates, force_rates = tuple(rng.normal(0, [1.0, 50.0])), tuple(rng.normal(0, [1e5, 1e8]))
            fmu.set(road__z=road, actuator__force=force)
            fmu.set_derivatives({("road.z", 1): road_rates[0], ("road.z", 2): road_rates[1],
                                 ("actuator.force", 1): force_rates[0], ("actuator.force", 2): force_rates[1]})
            outputs = core.outputs(road, force, road_rates, force_rates)
            got.append(fmu.get(*visible) + fmu.get_derivatives(*derivatives))
            expected.append([outputs[n] for n in (*visible, *derivatives.values())])
            fmu.fmu.doStep(k * 1e-3, 1e-3)
            core.step(road, force, 1e-3, road_rates, force_rates)
    finally:
        fmu.close()
    # to 1e-12 of each output's peak: in contact the FMU evaluates and steps its model as affine maps
    # in C (tests/test_output_map.py), whose sums round otherwise than the core's formulas
    assert_within_peak(np.array(got), np.array(expected), 1e-12, "QuarterCar",
                       [*visible, *(f"{n} (order {o})" for n, o in derivatives)])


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
    got, expected = [], []
    try:
        rng = np.random.default_rng(3)
        for k in range(200):
            current, velocity = rng.normal(0, 0.002), rng.normal(0, 0.3)
            current_rates, velocity_rates = tuple(rng.normal(0, [1.0, 1e3])), tuple(rng.normal(0, [300.0, 3e5]))
            actuator_fmu.set(current=current, stroke__velocity=velocity)
            actuator_fmu.set_derivatives({("current", 1): current_rates[0], ("current", 2): current_rates[1],
                                          ("stroke.velocity", 1): velocity_rates[0],
                                          ("stroke.velocity", 2): velocity_rates[1]})
            outputs = actuator.outputs(current, velocity, current_rates, velocity_rates)
            row = actuator_fmu.get_derivatives(("force", 1), ("force", 2))
            reference = [outputs["der(force)"], outputs["der(der(force))"]]
            actuator_fmu.fmu.doStep(k * 1e-3, 1e-3)
            actuator.step(current, velocity, 1e-3, current_rates, velocity_rates)
            row += actuator_fmu.get("force")
            reference.append(actuator.force)
            sensors = rng.normal(0, 1.0, 6)
            controller_fmu.set(**{n.replace(".", "__"): s for n, s in zip(_SENSORS, sensors)})
            rates = rng.normal(0, 1.0, (2, 6))
            controller_fmu.set_derivatives({(n, k + 1): rates[k, i] for k in range(2) for i, n in enumerate(_SENSORS)})
            row += controller_fmu.get("current") + controller_fmu.get_derivatives(("current", 1), ("current", 2))
            reference += [controller.current(*sensors), controller.current(*rates[0]), controller.current(*rates[1])]
            got.append(row)
            expected.append(reference)
    finally:
        actuator_fmu.close()
        controller_fmu.close()
    # to 1e-12 of each output's peak, as the quarter car's
    assert_within_peak(np.array(got), np.array(expected), 1e-12, "LinearActuator and FeedbackController",
                       ["der(force)", "der(der(force))", "force", "current", "der(current)", "der(der(current))"])


def test_a_derivative_the_fmu_does_not_provide_is_an_error_naming_it(built, tmp_path):
    """fmi2GetRealOutputDerivatives of an output without derivatives, or of order 3, and
    fmi2SetRealInputDerivatives of an output: fmi2Error with the culprit logged. The instance is
    then in FMI 2.0's error state: its values still answer, a step is refused, fmi2Reset brings
    it back."""
    from fmpy.fmi1 import FMICallException

    for number, (call, culprit) in enumerate((
            (lambda fmu: fmu.get_derivatives(("tire.force", 1)), "fmi2GetRealOutputDerivatives: value reference {} "
             "is not an output with a derivative of order 1"),
            (lambda fmu: fmu.get_derivatives(("wheel.z", 3)), "fmi2GetRealOutputDerivatives: value reference {} is "
             "not an output with a derivative of order 3"),
            (lambda fmu: fmu.set_derivatives({("wheel.z", 1): 1.0}), "fmi2SetRealInputDerivatives: value reference "
             "{} is not an input with a derivative of order 1"))):
        messages = []
        fmu = Driven("QuarterCar", tmp_path, f"car{number}", messages=messages)
        try:
            with pytest.raises(FMICallException) as caught:
                call(fmu)
            assert caught.value.status == 3  # fmi2Error
            name = "tire.force" if number == 0 else "wheel.z"
            assert [t for s, t in messages if s == 3] == [
                f"car{number}: {culprit.format(fmu.references[name])} (orders 1 to 2 of the variables listed in "
                "resources/derivatives.txt)"]
            assert fmu.get_derivatives(("wheel.z", 1)) == fmu.get("wheel.v")  # allowed in the error state
            with pytest.raises(FMICallException):
                fmu.fmu.doStep(0.0, 1e-3)
            assert "fmi2DoStep: illegal call sequence: the instance is in state error" in messages[-1][1]
            fmu.fmu.reset()
            fmu.fmu.setupExperiment(startTime=0.0)
            fmu.fmu.enterInitializationMode()
            fmu.fmu.exitInitializationMode()
            fmu.fmu.doStep(0.0, 1e-3)
        finally:
            fmu.close()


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
