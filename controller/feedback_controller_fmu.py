"""FMU wrapper of the feedback law: maps connectors to :mod:`controller.feedback_controller`."""

from controller.feedback_controller import INPUTS, OUTPUTS, SENSORS, FeedbackController, FeedbackParameters
from cosim.fmi_slave import DeclaredSlave


class FeedbackControllerFmu(DeclaredSlave):
    """Static linear feedback of wheel and body motion to the valve current."""

    model_name = "FeedbackController"
    parameters_class = FeedbackParameters
    inputs = INPUTS
    outputs = OUTPUTS
    description = "Linear feedback G_nom i = C2 x1'' + C3 x1' + C4 x2'' + C5 x2' - C6 (x1 - x2) (SI units)"

    def create_model(self, parameters):
        return FeedbackController(parameters)

    def advance(self, time, step_size):
        pass  # a static law: nothing to integrate

    def evaluate_outputs(self):
        return {"current": self.model.current(*(self.input_values[name] for name in SENSORS))}
