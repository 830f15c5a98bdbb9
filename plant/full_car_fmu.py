"""FMU wrapper of the full car: maps connectors to :mod:`plant.full_car`."""

import operator

import numpy as np

from fmu_runtime.fmi_slave import DeclaredSlave
from plant.full_car import INPUT_ORDER, INPUTS, OUTPUTS, FullCar, FullCarParameters

# the 24 inputs read at once (one C call per evaluation), in the order FullCar takes them
_READ = operator.itemgetter(*INPUT_ORDER)


class FullCarFmu(DeclaredSlave):
    """7-DOF full car of four wheel stations (heave, pitch, roll, four wheels), exact for inputs
    held (or polynomial, from their derivative connectors) over each communication step; with
    ``tire.liftoff`` each wheel leaves the road, the contact changes located inside the step."""

    model_name = "FullCar"
    parameters_class = FullCarParameters
    inputs = INPUTS
    outputs = OUTPUTS
    description = ("Full car of four wheel stations (fl, fr, rl, rr): body heave, pitch and roll, four wheels, "
                   "springs, dampers, anti-roll bars and tires, linear or with lift-off (SI units); each corner "
                   "has the quarter car's connectors under its prefix")

    def create_model(self, parameters):
        return FullCar(parameters)

    def _inputs(self) -> np.ndarray:
        return np.array(_READ(self.input_values), dtype=float)

    def advance(self, time, step_size):
        self.model.step_with(self._inputs(), step_size)

    def evaluate_outputs(self):
        return self.model.outputs_with(self._inputs())

    def output_mode(self):  # linear with the four tires always on the road
        return None if self.model.liftoff else 0

    def output_state(self):
        return tuple(self.model.x.tolist())

    def set_output_state(self, state):
        self.model.set_state({"state": list(state), "contact": list(self.model.contact)})

    def step_at(self, state, inputs, step_size):
        inputs = np.array(_READ(inputs), dtype=float)
        return tuple(self.model.stepped(np.array(state, dtype=float), inputs, step_size).tolist())

    def outputs_at(self, state, inputs):
        return self.model.outputs_with(np.array(_READ(inputs), dtype=float), np.array(state, dtype=float))
