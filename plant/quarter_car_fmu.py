"""FMU wrapper of the quarter car: maps connectors to :mod:`plant.quarter_car`."""

from cosim.fmi_slave import DeclaredSlave
from plant.quarter_car import INPUTS, OUTPUTS, QuarterCar, QuarterCarParameters


class QuarterCarFmu(DeclaredSlave):
    """2-DOF quarter car, exact for inputs held over each communication step; with
    ``tire.liftoff`` the wheel leaves the road, the contact changes located inside the step."""

    model_name = "QuarterCar"
    parameters_class = QuarterCarParameters
    inputs = INPUTS
    outputs = OUTPUTS
    description = ("Quarter car of one wheel station: body, wheel, spring, damper and tire, linear or with "
                   "lift-off (SI units)")

    def create_model(self, parameters):
        return QuarterCar(parameters)

    def advance(self, time, step_size):
        self.model.step(self.input_values["road.z"], self.input_values["actuator.force"], step_size)

    def evaluate_outputs(self):
        return self.model.outputs(self.input_values["road.z"], self.input_values["actuator.force"])
