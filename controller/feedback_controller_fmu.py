"""FMU wrapper of the feedback law: maps connectors to :mod:`controller.feedback_controller`."""

from controller.controller_fmu import ControllerFmu
from controller.feedback_controller import FeedbackController, FeedbackParameters


class FeedbackControllerFmu(ControllerFmu):
    """Static linear feedback of wheel and body motion to the valve current."""

    model_name = "FeedbackController"
    parameters_class = FeedbackParameters
    description = "Linear feedback G_nom i = C2 x1'' + C3 x1' + C4 x2'' + C5 x2' - C6 (x1 - x2) (SI units)"

    def create_model(self, parameters):
        return FeedbackController(parameters)
