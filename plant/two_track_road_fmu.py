"""FMU wrapper of the two-track road: maps connectors to :mod:`plant.two_track_road`."""

from fmu_runtime.fmi_slave import DeclaredSlave
from plant.two_track_road import OUTPUTS, TwoTrackRoad, TwoTrackRoadParameters


class TwoTrackRoadFmu(DeclaredSlave):
    """The road under a car's four wheels, left and right tracks, the rear wheels a wheelbase
    behind the front ones: flat, bump or pothole on one track, hump, step, ISO 8608 random
    tracks coherent as an isotropic surface's, or a CSV road per track."""

    model_name = "TwoTrackRoad"
    parameters_class = TwoTrackRoadParameters
    outputs = OUTPUTS
    outputs_of_time = True  # its outputs go to the front with each step, as the state of their map
    description = ("Two-track road under a car's four wheels (fl, fr, rl, rr): bump, pothole, hump, step, ISO "
                   "8608 random tracks with the isotropic surface's left/right coherence, or CSV tracks (SI units)")

    def create_model(self, parameters):
        return TwoTrackRoad(parameters, self.resources)

    def advance(self, time, step_size):
        pass  # the road is a function of time alone

    def evaluate_outputs(self):
        return self.model.outputs(self.time)
