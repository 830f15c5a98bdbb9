"""FMU wrapper of the state feedback: maps connectors to :mod:`controller.state_feedback_controller`."""

from controller.controller_fmu import ControllerFmu
from controller.state_feedback_controller import StateFeedbackController, StateFeedbackParameters


class StateFeedbackControllerFmu(ControllerFmu):
    """State feedback i = -K x, the state estimated from the sensors by the model's force balances."""

    model_name = "StateFeedbackController"
    parameters_class = StateFeedbackParameters
    description = ("State feedback i = -K [x1 - x0, x1', x2 - x1, x2', F], tire deflection and force estimated "
                   "from the sensors (SI units)")

    def create_model(self, parameters):
        return StateFeedbackController(parameters)
