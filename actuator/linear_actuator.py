"""Linear electrohydraulic actuator, thesis eq. 4.4, with the ch. V nonlinearities::

    tau F' + F = -C1 Y' + G(i) i          Y' = x2' - x1' (stroke velocity)
    G(i) = G_pos for i >= 0, G_neg for i < 0
    F_min <= F <= F_max                   (saturation of the force state)

For current and stroke velocity held over a step the lag has the exact solution
F(t + h) = u + (F(t) - u) exp(-h / tau), u = -C1 Y' + G(i) i. The solution moves
monotonically towards u, so clipping it to [F_min, F_max] is the exact solution of the
saturated lag: the force stops at the limit and never winds up beyond it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cosim.declarations import INPUT, LBF_PER_FT, LBF_PER_MA, OUTPUT, Variable, parameter, validate_fields

UNLIMITED_FORCE = 1e9  # N, the default limits: far beyond any force of this system

INPUTS = (
    Variable("current", INPUT, "A", "Valve solenoid current (i)"),
    Variable("stroke.velocity", INPUT, "m/s", "Ram stroke velocity Y' = x2' - x1'"),
)
OUTPUTS = (
    Variable("force", OUTPUT, "N", "Actuator force (F), positive pushes the body up and the wheel down"),
)


@dataclass(frozen=True)
class LinearActuatorParameters:
    """Parameters of eq. 4.4 in SI units; the thesis's initial design by default."""

    time_constant: float = parameter("time_constant", 0.005, "s", "Actuator time constant (tau)",
                                     minimum=0.0, maximum=10.0, exclusive=True)
    damping: float = parameter("damping", 50 * LBF_PER_FT, "N.s/m",
                               "Effective damping of the actuator (C1)", minimum=0.0)
    gain: float = parameter("gain", 360 * LBF_PER_MA, "N/A", "Actuator gain (G) for both current signs",
                            minimum=0.0)
    gain_positive: float = parameter("gain_positive", 0.0, "N/A",
                                     "Gain for current >= 0 (G_pos); 0 means use gain", minimum=0.0)
    gain_negative: float = parameter("gain_negative", 0.0, "N/A",
                                     "Gain for current < 0 (G_neg); 0 means use gain", minimum=0.0)
    force_max: float = parameter("force_max", UNLIMITED_FORCE, "N", "Upper force limit (saturation)",
                                 minimum=0.0, maximum=UNLIMITED_FORCE)
    force_min: float = parameter("force_min", -UNLIMITED_FORCE, "N", "Lower force limit (saturation)",
                                 minimum=-UNLIMITED_FORCE, maximum=0.0)

    def __post_init__(self):
        validate_fields(self)

    def gain_for(self, current: float) -> float:
        """G(i): the positive or negative gain, ``gain`` where that one is 0."""
        chosen = self.gain_positive if current >= 0.0 else self.gain_negative
        return chosen if chosen > 0.0 else self.gain


class LinearActuator:
    """The force state of the lag and its exact step for held inputs."""

    def __init__(self, parameters: LinearActuatorParameters):
        self.parameters = parameters
        self.force = 0.0
        self._decay: dict[float, float] = {}

    def target(self, current: float, stroke_velocity: float) -> float:
        """u = -C1 Y' + G(i) i, the force the lag tends to [N]."""
        p = self.parameters
        return -p.damping * stroke_velocity + p.gain_for(current) * current

    def get_state(self) -> dict:
        """The complete internal state as plain floats (the decay factor is a cache)."""
        return {"force": self.force}

    def set_state(self, state: dict) -> None:
        self.force = float(state["force"])

    def step(self, current: float, stroke_velocity: float, step_size: float) -> None:
        """Advance the force over ``step_size`` seconds with both inputs held."""
        decay = self._decay.get(step_size)
        if decay is None:
            decay = math.exp(-step_size / self.parameters.time_constant)
            self._decay = {step_size: decay}
        target = self.target(current, stroke_velocity)
        force = target + (self.force - target) * decay
        self.force = min(max(force, self.parameters.force_min), self.parameters.force_max)

    def outputs(self) -> dict[str, float]:
        """The force [N]: a state, with no direct feed-through from the inputs."""
        return {"force": self.force}
