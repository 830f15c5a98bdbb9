"""The road, the quarter car and the linear actuator with a fault to inject, for the reliability
tests only (not shipped); the controller's is faulty_controller_fmu.py.

Each has its FMU's connectors and parameters, plus ``fault.kind`` and ``fault.time``: from the
first step that reaches ``fault.time`` it

* ``discard``: logs an error and refuses the step (doStep returns fmi2Discard);
* ``logged``: logs an error and takes the step (doStep returns fmi2OK).

One script, one class per model (the build takes the class whose ``model_name`` it is asked for).
"""

from dataclasses import dataclass

from pythonfmu.enums import Fmi2Status

from actuator.linear_actuator import LinearActuatorParameters
from actuator.linear_actuator_fmu import LinearActuatorFmu
from fmu_runtime.declarations import parameter
from plant.quarter_car import QuarterCarParameters
from plant.quarter_car_fmu import QuarterCarFmu
from plant.road_profile import RoadProfileParameters
from plant.road_profile_fmu import RoadProfileFmu

KINDS = ("none", "discard", "logged")


def _fault_kind() -> str:
    return parameter("fault.kind", "none", "", "Fault to inject", choices=KINDS)


def _fault_time() -> float:
    return parameter("fault.time", 1e9, "s", "Time from which the fault acts", minimum=0.0)


def _faulty(fmu: type, parameters: type, model: str) -> type:
    """``fmu``'s class with the fault of its ``fault.kind`` from ``fault.time`` on in its step."""

    @dataclass(frozen=True)
    class Parameters(parameters):
        fault_kind: str = _fault_kind()
        fault_time: float = _fault_time()

    def do_step(self, current_time, step_size):
        values = self.parameter_values
        if values["fault.kind"] != "none" and current_time + step_size >= values["fault.time"] - 1e-12:
            self.log(f"{self.instance_name}: injected {values['fault.kind']} fault at t = {current_time:.6g} s",
                     Fmi2Status.error)
            if values["fault.kind"] == "discard":
                return False
        return fmu.do_step(self, current_time, step_size)

    return type(f"{model}Fmu", (fmu,), {"__module__": __name__, "model_name": model, "parameters_class": Parameters,
                                         "do_step": do_step,
                                         "description": f"{fmu.model_name} with an injected fault (reliability tests)"})


FaultyQuarterCarFmu = _faulty(QuarterCarFmu, QuarterCarParameters, "FaultyQuarterCar")
FaultyRoadFmu = _faulty(RoadProfileFmu, RoadProfileParameters, "FaultyRoad")
FaultyActuatorFmu = _faulty(LinearActuatorFmu, LinearActuatorParameters, "FaultyActuator")
