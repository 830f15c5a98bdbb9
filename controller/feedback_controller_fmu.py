"""FMU wrapper of the feedback law: maps connectors to :mod:`controller.feedback_controller`."""

from controller.feedback_controller import FeedbackController, FeedbackParameters
from controller.sensors import INPUTS, OUTPUTS
from fmu_runtime.fmi_slave import DeclaredSlave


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
        v = self.input_values  # named one by one: this runs at every communication point
        return {"current": self.model.current(v["wheel.z"], v["wheel.v"], v["wheel.a"], v["body.z"], v["body.v"],
                                              v["body.a"])}

    def evaluate_all(self):
        v, law = self.input_values, self.model.current  # named one by one: this runs three times a point
        return {"current": law(v["wheel.z"], v["wheel.v"], v["wheel.a"], v["body.z"], v["body.v"], v["body.a"]),
                "der(current)": law(v["der(wheel.z)"], v["der(wheel.v)"], v["der(wheel.a)"], v["der(body.z)"],
                                    v["der(body.v)"], v["der(body.a)"]),
                "der(der(current))": law(v["der(der(wheel.z))"], v["der(der(wheel.v))"], v["der(der(wheel.a))"],
                                         v["der(der(body.z))"], v["der(der(body.v))"], v["der(der(body.a))"])}
