"""FMU wrapper of the quarter car: maps connectors to :mod:`plant.quarter_car`."""

from fmu_runtime.fmi_slave import DeclaredSlave
from plant.quarter_car import INPUTS, OUTPUTS, QuarterCar, QuarterCarParameters


class QuarterCarFmu(DeclaredSlave):
    """2-DOF quarter car, exact for inputs held (or polynomial, from their derivative
    connectors) over each communication step; with ``tire.liftoff`` the wheel leaves the
    road, the contact changes located inside the step."""

    model_name = "QuarterCar"
    parameters_class = QuarterCarParameters
    inputs = INPUTS
    outputs = OUTPUTS
    description = ("Quarter car of one wheel station: body, wheel, spring, damper and tire, linear or with "
                   "lift-off (SI units)")

    def create_model(self, parameters):
        return QuarterCar(parameters)

    def advance(self, time, step_size):
        v = self.input_values  # named one by one: this runs at every step
        self.model.step(v["road.z"], v["actuator.force"], step_size, (v["der(road.z)"], v["der(der(road.z))"]),
                        (v["der(actuator.force)"], v["der(der(actuator.force))"]))

    def evaluate_outputs(self):
        v = self.input_values
        return self.model.values(v["road.z"], v["actuator.force"])

    def evaluate_all(self):
        return self.outputs_at(None, self.input_values)

    def output_mode(self):  # linear with the tire always on the road
        return None if self.model.liftoff else 0

    def output_state(self):
        return self.model.coordinates

    def set_output_state(self, state):
        self.model.state = state

    def step_at(self, state, inputs, step_size):
        model, kept, v = self.model, self.model.coordinates, inputs
        model.state = state
        try:
            model.step(v["road.z"], v["actuator.force"], step_size, (v["der(road.z)"], v["der(der(road.z))"]),
                       (v["der(actuator.force)"], v["der(der(actuator.force))"]))
            return model.coordinates
        finally:
            model.state = kept

    def outputs_at(self, state, inputs):
        v = inputs
        return self.model.outputs(v["road.z"], v["actuator.force"], (v["der(road.z)"], v["der(der(road.z))"]),
                                  (v["der(actuator.force)"], v["der(der(actuator.force))"]), state)
