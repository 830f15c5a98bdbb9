"""The outputs' affine map (fmu_runtime/front/direct.c, DeclaredSlave.output_map) against the models'
own evaluation in Python.

A linear component hands its FMU's front library the rows of its outputs on [state, inputs, 1] once
per mode, and the front answers a get of them in C. The reference is the same FMUs with every call
through pythonfmu's export library (SUSPENSION_FMU_DIRECT=0: the front makes no direct call and
keeps no map), in a process of its own, which evaluates every output with the model's own Python
formulas. The two differ by the rounding of another order of the same sums, so the results agree to
1e-12 of each column's peak (issue 39), over configurations that stay in one mode and some that
change it: the lag resting on its limits and leaving them (cancellation with saturation), a
current that changes sign under asymmetric gains and the semi-active law (no map for them), the
tire leaving the road (no map in the air).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import assert_within_peak
from cosim import simulate

CONFIGURATIONS = ("thesis-ch4-optimised", "lqr-balanced", "skyhook-semi-active", "thesis-ch5-asymmetric",
                  "thesis-ch5-cancellation-bump", "full-car-thesis-ch4-optimised", "full-car-modal-skyhook",
                  "full-car-lqr")
STOP = 1.5  # s
TOLERANCE = 1e-12  # of each column's peak

PYTHON_EVALUATION = """
import json, sys
import numpy as np
from cosim import load_system, simulate
ssp, stop, folder = sys.argv[1], float(sys.argv[2]), sys.argv[3]
with load_system(ssp) as system:
    for configuration in json.loads(sys.argv[4]):
        np.save(f"{folder}/{configuration}.npy", simulate(system, configuration, stop_time=stop).data)
"""


@pytest.fixture(scope="module")
def python_evaluation(system, tmp_path_factory):
    """Each configuration's results with every output evaluated by the model's Python."""
    folder = tmp_path_factory.mktemp("python_evaluation")
    environment = {**os.environ, "SUSPENSION_FMU_DIRECT": "0"}
    subprocess.run([sys.executable, "-c", PYTHON_EVALUATION, str(system.path), str(STOP), str(folder),
                    json.dumps(CONFIGURATIONS)], check=True, env=environment, timeout=900)
    return {configuration: np.load(folder / f"{configuration}.npy") for configuration in CONFIGURATIONS}


@pytest.mark.parametrize("configuration", CONFIGURATIONS)
def test_outputs_of_the_map_are_the_models_to_1e_12(system, python_evaluation, configuration):
    got = simulate(system, configuration, stop_time=STOP)
    assert_within_peak(got.data, python_evaluation[configuration], TOLERANCE, configuration, got.columns)


def test_the_model_catches_up_with_what_the_front_did_in_c(built, tmp_path):
    """The quarter car under fmpy, its outputs read and its steps taken in C (the map holds), against
    its Python core stepped alongside: the outputs agree to 1e-12 of their peak; an input set in C
    alone reads back through the model's Python; a NaN input set in C alone is refused by the model's
    step, naming the input."""
    from plant.quarter_car import QuarterCar, QuarterCarParameters
    from test_fmus import Driven

    messages = []
    driven = Driven("QuarterCar", tmp_path, "plant", messages=messages)
    core = QuarterCar(QuarterCarParameters())
    names = ("body.a", "wheel.a", "body.z", "tire.force")
    body_a = driven.references["body.a"]
    derivative = [driven.references["road.z"], driven.references["actuator.force"]]
    got, expected = [], []
    try:
        for k in range(300):
            road, force = 0.05 * np.sin(0.05 * k), 800.0 * np.cos(0.11 * k)
            rates = (0.05 * 0.05e3 * np.cos(0.05 * k), -800.0 * 0.11e3 * np.sin(0.11 * k))
            driven.set(road__z=road, actuator__force=force)
            driven.fmu.setRealInputDerivatives(derivative, [1, 1], list(rates))
            got.append(driven.get(*names) + driven.fmu.getRealOutputDerivatives([body_a] * 2, [1, 2]))
            outputs = core.outputs(road, force, (rates[0], 0.0), (rates[1], 0.0))
            expected.append([outputs[n] for n in (*names, "der(body.a)", "der(der(body.a))")])
            driven.fmu.doStep(k * 1e-3, 1e-3)
            core.step(road, force, 1e-3, (rates[0], 0.0), (rates[1], 0.0))
        assert_within_peak(np.array(got), np.array(expected), TOLERANCE, "QuarterCar",
                           [*names, "der(body.a)", "der(der(body.a))"])
        driven.set(actuator__force=123.5)
        assert driven.get("actuator.force") == [123.5]
        driven.set(road__z=float("nan"))
        with pytest.raises(FMICallException) as refused:
            driven.fmu.doStep(0.3, 1e-3)
        assert refused.value.status == 2  # fmi2Discard
        assert any("road.z = nan" in text for _, text in messages), messages
    finally:
        driven.fmu.terminate()
        driven.fmu.freeInstance()
