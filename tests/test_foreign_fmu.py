"""A controller FMU written in C (tests/hosts/c_controller.c), without the derivative
interface, swapped in for FeedbackController through the SSD: the master runs it like its
own, and holds its inputs under a coupling that exchanges derivatives, saying so once."""

from __future__ import annotations

import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest

from conftest import REPOSITORY, with_controller
from cosim import load_system, simulate
from cosim.runtime.master import HeldInputsWarning
from cosim.runtime.schedule import propagation_schedule
from test_hosts import compile_c

SENSORS = ("wheel.z", "wheel.v", "wheel.a", "body.z", "body.v", "body.a")
UNITS = {"wheel.z": "m", "wheel.v": "m/s", "wheel.a": "m/s2", "body.z": "m", "body.v": "m/s", "body.a": "m/s2"}
GAINS = (("gain.wheel_acceleration", "N.s2/m"), ("gain.wheel_velocity", "N.s/m"), ("gain.body_acceleration", "N.s2/m"),
         ("gain.body_velocity", "N.s/m"), ("gain.deflection", "N/m"), ("actuator_gain", "N/A"))
BASE = {"m": 'm="1"', "m/s": 'm="1" s="-1"', "m/s2": 'm="1" s="-2"', "A": 'A="1"', "N.s2/m": 'kg="1"',
        "N.s/m": 'kg="1" s="-1"', "N/m": 'kg="1" s="-2"', "N/A": 'kg="1" m="1" s="-2" A="-1"'}


def model_description() -> str:
    variables, index = [], 0
    for name in SENSORS:
        variables.append(f'<ScalarVariable name="{name}" valueReference="{index}" causality="input" '
                         f'variability="continuous" description="Sensor {name}"><Real unit="{UNITS[name]}" '
                         'start="0"/></ScalarVariable>')
        index += 1
    variables.append('<ScalarVariable name="current" valueReference="6" causality="output" variability="continuous" '
                     'initial="calculated" description="Valve current"><Real unit="A"/></ScalarVariable>')
    for k, (name, unit) in enumerate(GAINS):
        start = 360 * 4448.22162 if name == "actuator_gain" else 0.0
        variables.append(f'<ScalarVariable name="{name}" valueReference="{7 + k}" causality="parameter" '
                         f'variability="fixed" description="Gain {name}"><Real unit="{unit}" start="{start!r}"/>'
                         '</ScalarVariable>')
    units = "".join(f'<Unit name="{u}"><BaseUnit {b}/></Unit>' for u, b in BASE.items())
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="2.0" modelName="CController" '
            'guid="{6b1e0c2a-9c4f-4f57-8f3e-0c1d2e3f4a5b}" description="FeedbackController in C (tests)" '
            'variableNamingConvention="flat">'
            '<CoSimulation modelIdentifier="CController" canHandleVariableCommunicationStepSize="true"/>'
            f'<UnitDefinitions>{units}</UnitDefinitions><DefaultExperiment startTime="0" stopTime="3" stepSize="0.001"/>'
            f'<ModelVariables>{"".join(variables)}</ModelVariables><ModelStructure><Outputs>'
            '<Unknown index="7" dependencies="1 2 3 4 5 6" dependenciesKind="dependent dependent dependent dependent '
            'dependent dependent"/></Outputs><InitialUnknowns><Unknown index="7" dependencies="1 2 3 4 5 6"/>'
            '</InitialUnknowns></ModelStructure></fmiModelDescription>\n')


@pytest.fixture(scope="module")
def c_ssp(tmp_path_factory) -> Path:
    """The shipped SSP with resources/CController.fmu in place of FeedbackController.fmu."""
    folder = tmp_path_factory.mktemp("c_controller")
    library = compile_c(REPOSITORY / "tests" / "hosts" / "c_controller.c", folder / "CController.so",
                        "-shared", "-fPIC")
    fmu = folder / "CController.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.writestr("modelDescription.xml", model_description())
        archive.write(library, "binaries/linux64/CController.so")
    return with_controller(folder / "c_controller.ssp", fmu)


@pytest.mark.parametrize("configuration", ["thesis-ch4-initial", "thesis-ch5-asymmetric"])
def test_the_c_controller_matches_the_python_one_under_the_same_coupling(system, c_ssp, configuration):
    with load_system(c_ssp) as foreign:
        assert foreign.for_configuration(configuration).components["controller"].fmu_path.name == "CController.fmu"
        got = simulate(foreign, configuration, stop_time=1.0, coupling="gauss-seidel")
    expected = simulate(system, configuration, stop_time=1.0, coupling="gauss-seidel")
    assert got.columns == expected.columns
    for name in expected.columns[1:]:
        scale = max(np.max(np.abs(expected[name])), 1e-12)
        assert np.max(np.abs(got[name] - expected[name])) <= 1e-12 * scale, name
    assert np.ptp(expected["controller.current"]) > 0


def test_under_the_default_coupling_its_inputs_are_held_and_the_master_says_so_once(system, c_ssp):
    with load_system(c_ssp) as foreign:
        with pytest.warns(HeldInputsWarning) as said:
            first = simulate(foreign, "thesis-ch4-initial", stop_time=1.0)
        with warnings.catch_warnings():
            warnings.simplefilter("error", HeldInputsWarning)  # not said again
            second = simulate(foreign, "thesis-ch4-initial", stop_time=1.0)
        columns, operations = propagation_schedule(foreign.for_configuration("thesis-ch4-initial"))
    messages = sorted(str(w.message) for w in said)
    assert messages == [
        "actuator.current: its source controller provides output derivatives up to order 0 only "
        "(maxOutputDerivativeOrder): its inputs are held over each step (first-order coupling for it)",
        "controller cannot interpolate its inputs (canInterpolateInputs is not true): its inputs are held over each "
        "step (first-order coupling for it)"]
    np.testing.assert_array_equal(first.data, second.data)
    assert not [c for c in first.columns if c.startswith("controller.der(")]
    # held: no derivative reaches the controller, nor the actuator's current; the rest still exchanges them
    derivative_sets = {(o.instance, n) for o in operations if o.kind == "set-derivatives" for n in o.names}
    assert not {n for i, n in derivative_sets if i == "controller"}
    assert {n for i, n in derivative_sets if i == "actuator"} == {"der(stroke.velocity)", "der(der(stroke.velocity))"}
    assert {("plant", "der(actuator.force)"), ("plant", "der(der(road.z))")} <= derivative_sets
    assert np.all(np.isfinite(first.data))
