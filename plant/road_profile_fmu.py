"""FMU wrapper of the road profile: maps connectors to :mod:`plant.road_profile`."""

from fmu_runtime.fmi_slave import DeclaredSlave
from plant.road_profile import OUTPUTS, RoadProfile, RoadProfileParameters


class RoadProfileFmu(DeclaredSlave):
    """Road elevation under the tire: flat, step, sine, ISO 8608 random, bump, pothole or a CSV road."""

    model_name = "RoadProfile"
    parameters_class = RoadProfileParameters
    outputs = OUTPUTS
    outputs_of_time = True  # its outputs go to the front with each step, as the state of their map
    description = ("Road profile (flat, step, sine, ISO 8608 random road, bump, pothole or CSV file) under one "
                   "wheel station (SI units)")

    def create_model(self, parameters):
        return RoadProfile(parameters, self.resources)

    def advance(self, time, step_size):
        pass  # the road is a function of time alone

    def evaluate_outputs(self):
        return self.model.outputs(self.time)
