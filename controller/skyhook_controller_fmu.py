"""FMU wrapper of the skyhook law: maps connectors to :mod:`controller.skyhook_controller`."""

from controller.controller_fmu import ControllerFmu
from controller.skyhook_controller import SkyhookController, SkyhookParameters


class SkyhookControllerFmu(ControllerFmu):
    """Skyhook / groundhook / hybrid damping demand, active or semi-active, turned into valve current."""

    model_name = "SkyhookController"
    parameters_class = SkyhookParameters
    description = ("Hybrid skyhook-groundhook law F = -alpha c_sky x2' + (1 - alpha) c_ground x1', active or "
                   "semi-active, i = (F + C1_c Y') / G_nom (SI units)")

    def create_model(self, parameters):
        return SkyhookController(parameters)
