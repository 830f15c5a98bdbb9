"""FeedbackController with a fault to inject, for the reliability tests only (not shipped).

Same connectors and gains as FeedbackController, plus ``fault.kind`` and ``fault.time``:
from the first step that reaches ``fault.time`` it

* ``discard``: logs an error and refuses the step (doStep returns fmi2Discard);
* ``logged``: logs an error and takes the step (doStep returns fmi2OK), as an FMU that reports a
  problem only in its log;
* ``chatty``: logs a warning and an error at every step and takes it (for the log's filters);
* ``exception``: raises in its Python code (pythonfmu returns fmi2Fatal);
* ``nan``: reports a NaN current, which the actuator refuses as its input;
* ``interrupt``, ``interrupt-read``: raises KeyboardInterrupt in its step or in reading its
  outputs, as the host's Ctrl-C does when it lands in the model's Python (which runs in the host's
  main thread); ``interrupt-init`` in building its model as it leaves initialization mode (a call
  pythonfmu's export library makes).
"""

from dataclasses import dataclass

from pythonfmu.enums import Fmi2Status

from controller.feedback_controller import FeedbackParameters
from controller.feedback_controller_fmu import FeedbackControllerFmu
from fmu_runtime.declarations import parameter

KINDS = ("none", "discard", "logged", "chatty", "exception", "nan", "interrupt", "interrupt-read", "interrupt-init")


@dataclass(frozen=True)
class FaultyParameters(FeedbackParameters):
    fault_kind: str = parameter("fault.kind", "none", "", "Fault to inject", choices=KINDS)
    fault_time: float = parameter("fault.time", 1e9, "s", "Time from which the fault acts", minimum=0.0)


class FaultyControllerFmu(FeedbackControllerFmu):
    """FeedbackController that fails on purpose at fault.time."""

    model_name = "FaultyController"
    parameters_class = FaultyParameters
    description = "FeedbackController with an injected fault (reliability tests)"

    def create_model(self, parameters):
        if parameters.fault_kind == "interrupt-init":
            raise KeyboardInterrupt
        return super().create_model(parameters)

    def _faulty(self, time: float) -> str:
        p = self.model.parameters if self.model is not None else None
        return p.fault_kind if p is not None and time >= p.fault_time - 1e-12 else "none"

    def do_step(self, current_time, step_size):
        kind = self._faulty(current_time + step_size)
        if kind == "discard":
            self.log(f"{self.instance_name}: injected fault at t = {current_time:.6g} s", Fmi2Status.error)
            return False
        if kind == "chatty":
            self.log(f"{self.instance_name}: a warning at t = {current_time:.6g} s", Fmi2Status.warning)
            self.log(f"{self.instance_name}: an error at t = {current_time:.6g} s", Fmi2Status.error)
        if kind == "logged":
            self.log(f"{self.instance_name}: injected error logged with fmi2OK at t = {current_time:.6g} s",
                     Fmi2Status.error)
        return super().do_step(current_time, step_size)

    def advance(self, time, step_size):
        if self._faulty(time + step_size) == "exception":
            raise ZeroDivisionError("injected fault: division by zero in the controller's Python code")
        if self._faulty(time + step_size) == "interrupt":
            raise KeyboardInterrupt
        super().advance(time, step_size)

    def evaluate_outputs(self):
        if self._faulty(self.time) == "interrupt-read":
            raise KeyboardInterrupt
        outputs = super().evaluate_outputs()
        if self._faulty(self.time) == "nan":
            outputs = {name: float("nan") for name in outputs}
        return outputs
