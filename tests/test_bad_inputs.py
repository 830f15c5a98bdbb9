"""The catalogue of bad inputs (issue 8): each answered by a clear error that names the
culprit and what would be valid, with no traceback, no crash and no result file.

Generated from the components' own declarations: every parameter of every FMU set to a
value out of its physical range, to NaN and to plus and minus infinity; every input of
every FMU turned NaN or infinite during a run. The system-level cases (times, archives,
parameter sets, connections) are in tests/test_errors.py and below.
"""

from __future__ import annotations

import io
import math
import re
import zipfile

import pytest

from actuator.hydraulic_actuator import HydraulicActuatorParameters
from actuator.linear_actuator import LinearActuatorParameters
from conftest import SSP, edited_ssp, run_cli
from controller.feedback_controller import FeedbackParameters
from controller.skyhook_controller import SkyhookParameters
from controller.state_feedback_controller import StateFeedbackParameters
from cosim import load_system, simulate
from fmu_runtime.declarations import FMI_INTEGER_MAX, parameter_declarations
from cosim.errors import ConfigurationError, ParameterError
from plant.full_car import FullCarParameters
from plant.quarter_car import QuarterCarParameters
from plant.road_profile import RoadProfileParameters
from plant.two_track_road import TwoTrackRoadParameters
from test_fmus import Driven

# (instance, configuration that runs it, parameters class)
COMPONENTS = [("plant", "passive", QuarterCarParameters), ("road", "passive", RoadProfileParameters),
              ("actuator", "passive", LinearActuatorParameters),
              ("actuator", "thesis-ch4-optimised-hydraulic", HydraulicActuatorParameters),
              ("controller", "passive", FeedbackParameters), ("controller", "skyhook-comfort", SkyhookParameters),
              ("controller", "lqr-balanced", StateFeedbackParameters),
              ("plant", "full-car-passive", FullCarParameters), ("road", "full-car-passive", TwoTrackRoadParameters)]


def _bad_values(declaration) -> list:
    """Out of the physical range (just beyond each finite bound, or the bound itself when it
    is excluded), NaN and both infinities; for an Integer, the whole numbers just beyond its bounds
    (an FMI Integer holds no NaN); for a String, a value not among its choices."""
    if declaration.kind == "String":
        return ["bumpy"] if declaration.choices else []  # a free text (a file name) is checked where it is used
    if declaration.kind == "Integer":  # beyond fmi2Integer's range, the master refuses it (test_errors)
        return [int(b) + outward for b, outward in ((declaration.minimum, -1), (declaration.maximum, 1))
                if -FMI_INTEGER_MAX <= b + outward <= FMI_INTEGER_MAX]
    if declaration.kind != "Real":
        return []
    values = [math.nan, math.inf, -math.inf]
    for bound, outward in ((declaration.minimum, -1.0), (declaration.maximum, 1.0)):
        if math.isfinite(bound):
            values.append(bound if declaration.exclusive else bound + outward * max(1.0, abs(bound)) * 1e-3)
    return values


CASES = [pytest.param(instance, configuration, declaration.name, value,
                      id=f"{configuration}:{instance}.{declaration.name}={value!r}")
         for instance, configuration, parameters in COMPONENTS for declaration in parameter_declarations(parameters)
         for value in _bad_values(declaration)]


@pytest.mark.parametrize("instance, configuration, name, value", CASES)
def test_every_bad_parameter_is_named_with_its_range(system, instance, configuration, name, value):
    with pytest.raises(ParameterError) as caught:
        simulate(system, configuration, {f"{instance}.{name}": value}, stop_time=0.01)
    message = str(caught.value)
    assert f"{instance}.{name} = {value!r}: expected " in message, message
    assert any(words in message for words in ("one of", "finite number in", "whole number in")), message


def test_the_catalogue_covers_every_parameter_of_every_fmu(system):
    tried = {(c.values[2], c.values[0]) for c in CASES}
    # any text is a file name; a missing one: tests/test_beyond.py and tests/test_errors.py
    free_text = {("file", "road"), ("file.left", "road"), ("file.right", "road")}
    for variant, component in [(system, "plant"), (system, "road"), (system, "controller"),
                               *((system.for_configuration("full-car-passive"), c) for c in ("plant", "road"))]:
        real = [n for n in variant.components[component].names("parameter")
                if variant.components[component].variables[n].type in ("Real", "Integer", "String")
                and (n, component) not in free_text]
        assert {(n, component) for n in real} <= tried, variant.components[component].model
    assert len(CASES) > 100


INPUTS = {"QuarterCar": "road.z", "LinearActuator": "stroke.velocity", "HydraulicActuator": "current",
          "FeedbackController": "body.a", "FullCar": "rl.actuator.force"}


@pytest.mark.parametrize("model", INPUTS)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("which", ["value", "derivative"])
def test_an_input_turning_non_finite_stops_the_fmu_with_the_time(built, tmp_path, model, value, which):
    """As any importer sees it: doStep refuses (fmi2Discard) and the log names the input,
    its value and the time; the FMU stays usable for fmi2FreeInstance."""
    from fmpy.fmi1 import FMICallException

    name = INPUTS[model] if which == "value" else f"der({INPUTS[model]})"
    messages = []
    fmu = Driven(model, tmp_path, "bad", messages=messages)
    try:
        for k in range(3):
            fmu.fmu.doStep(k * 1e-3, 1e-3)
        if which == "value":
            fmu.fmu.setReal([fmu.references[name]], [value])
        else:  # through the standard derivative interface
            fmu.set_derivatives({(INPUTS[model], 1): value})
        with pytest.raises(FMICallException) as caught:
            fmu.fmu.doStep(3e-3, 1e-3)
        assert caught.value.status == 2  # fmi2Discard: the graceful end of a run
        assert any(status == 3 and f"bad: input {name} = {value!r} at t = 0.003 s" in text
                   for status, text in messages), messages
    finally:
        fmu.close()


def test_an_input_turning_non_finite_is_reported_by_the_master(system):
    """Through the master: a controller gain of 1e308 makes the actuator's force overflow
    at the road step; the run stops naming the first non-finite output and the time, and
    the results before it are kept."""
    from cosim.errors import SimulationError

    with pytest.raises(SimulationError) as caught:
        simulate(system, "thesis-ch4-optimised", {"controller.gain.body_velocity": 1e308}, stop_time=0.3)
    message = str(caught.value)
    assert re.search(r"output actuator\.force = (nan|-?inf) at t = 0\.10\d* s", message), message
    assert caught.value.partial["time"][-1] < 0.11


def test_units_that_do_not_match_are_refused(tmp_path):
    broken = edited_ssp(tmp_path / "units.ssp", {"SystemStructure.ssd": lambda ssd: ssd.replace(
        'startElement="plant" startConnector="body.v" endElement="controller" endConnector="body.v"',
        'startElement="plant" startConnector="body.a" endElement="controller" endConnector="body.v"')})
    with pytest.raises(ConfigurationError, match=r"plant\.body\.a -> controller\.body\.v: units differ "
                                                 r"\(m/s2 -> m/s\)"):
        load_system(broken)


def test_every_problem_of_a_system_is_listed_at_once(tmp_path):
    def damage(ssd: str) -> str:
        return (ssd.replace('endElement="controller" endConnector="wheel.z"', 'endElement="controller" endConnector="wheel.zz"')
                .replace('startConnector="body.v" endElement="controller" endConnector="body.v"',
                         'startConnector="body.a" endElement="controller" endConnector="body.v"')
                .replace('startElement="controller" startConnector="current" endElement="actuator" '
                         'endConnector="current"', 'startElement="controller" startConnector="current" '
                         'endElement="actuator" endConnector="force"')
                .replace("resources/RoadProfile.fmu", "resources/Gone.fmu"))
    broken = edited_ssp(tmp_path / "many.ssp", {"SystemStructure.ssd": damage})
    with pytest.raises(ConfigurationError) as caught:
        load_system(broken)
    problems = caught.value.problems
    expected = ["'road': its FMU 'resources/Gone.fmu' is not in the archive", "controller has no variable 'wheel.zz'",
                "units differ (m/s2 -> m/s)", "not an output to an output", "input actuator.current is not connected"]
    for text in expected:
        assert any(text in p for p in problems), (text, problems)
    assert len(problems) >= len(expected)


def _with_ssv(tmp_path, edit) -> str:
    return edited_ssp(tmp_path / "ssv.ssp", {"resources/parameters/passive/plant.ssv": edit})


def test_an_ssv_with_an_unknown_name_is_refused(tmp_path):
    path = _with_ssv(tmp_path, lambda ssv: ssv.replace('name="body.mass"', 'name="body.masss"'))
    with load_system(path) as system:
        with pytest.raises(ConfigurationError, match=r"names unknown parameters plant\.body\.masss; known: "):
            simulate(system, "passive", stop_time=0.01)


@pytest.mark.parametrize("replacement, expected", [
    ('<ssv:Boolean value="true"/>', r"plant\.body\.mass = True: expected a Real"),
    ('<ssv:String value="heavy"/>', r"plant\.body\.mass = 'heavy': expected a Real"),
])
def test_an_ssv_value_of_the_wrong_type_is_refused(tmp_path, replacement, expected):
    path = _with_ssv(tmp_path, lambda ssv: re.sub(r'(name="body\.mass">\s*)<ssv:Real [^>]*/>', r"\g<1>" + replacement,
                                                 ssv))
    with load_system(path) as system:
        with pytest.raises(ConfigurationError, match=expected):
            simulate(system, "passive", stop_time=0.01)


def test_a_boolean_parameter_given_a_number_is_refused(system):
    with pytest.raises(ConfigurationError, match=r"plant\.tire\.liftoff = 1\.0: expected a Boolean"):
        simulate(system, "passive", {"plant.tire.liftoff": 1.0}, stop_time=0.01)


@pytest.mark.parametrize("arguments, culprit", [
    (["--step-size", "0"], "step size = 0.0 s: expected a positive number"),
    (["--step-size", "-0.001"], "step size = -0.001 s: expected a positive number"),
    (["--step-size", "5", "--stop-time", "1"], "step size = 5.0 s: expected at most the simulated interval"),
    (["--start-time", "2", "--stop-time", "1"], "stop time = 1.0 s: expected a time after the start time"),
    (["--set", "plant.tire.liftoff=maybe"], "plant.tire.liftoff = 'maybe': expected a Boolean"),
])
def test_cli_bad_times_and_types(tmp_path, arguments, culprit):
    completed = run_cli("simulate", "--ssp", str(SSP), "--configuration", "passive", *arguments, "--out", "r.csv",
                        cwd=tmp_path)
    assert completed.returncode == 2 and culprit in completed.stderr, completed.stderr
    assert "Traceback" not in completed.stderr and not list(tmp_path.iterdir())


def test_an_fmu_whose_guid_does_not_match_its_model_is_refused(tmp_path):
    """A modelDescription.xml from another build (its value references may differ) would run
    silently in pythonfmu, which never sees the GUID: the build stores the GUID beside the
    model, and load_system compares."""
    with zipfile.ZipFile(SSP) as archive:
        fmu = archive.read("resources/QuarterCar.fmu")
    source, buffer = zipfile.ZipFile(io.BytesIO(fmu)), io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as changed:
        for entry in source.infolist():
            data = source.read(entry)
            if entry.filename == "modelDescription.xml":
                data = re.sub(rb'guid="[^"]*"', b'guid="{00000000-0000-0000-0000-000000000000}"', data)
            changed.writestr(entry, data)
    target = tmp_path / "guid.ssp"
    with zipfile.ZipFile(SSP) as original, zipfile.ZipFile(target, "w") as copy:
        for entry in original.infolist():
            copy.writestr(entry, buffer.getvalue() if entry.filename == "resources/QuarterCar.fmu"
                          else original.read(entry))
    with pytest.raises(ConfigurationError, match=r"component 'plant': resources/QuarterCar\.fmu describes GUID "
                                                 r"\{00000000-0000-0000-0000-000000000000\} but its model was "
                                                 r"built with GUID [0-9a-f-]+"):
        load_system(target)
