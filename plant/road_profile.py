"""Road profile: the road elevation under the tire as a function of time.

Profiles (``profile`` parameter):

* ``flat``: z = 0.
* ``step``: z = height for t >= time, else 0 (a road step or kerb).
* ``sine``: z = height sin(frequency (t - time)) for t >= time, else 0.

The velocity v = dz/dt and the acceleration a = d2z/dt2 are exact for the sine; a step
has no finite velocity and reports 0 for both, so that a master extrapolating z from
them keeps the step a jump at the communication point where it occurs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cosim.declarations import OUTPUT, Variable, parameter, validate_fields

PROFILES = ("flat", "step", "sine")

OUTPUTS = (
    Variable("z", OUTPUT, "m", "Road elevation (x0), positive up"),
    Variable("v", OUTPUT, "m/s", "Road elevation rate dz/dt"),
    Variable("a", OUTPUT, "m/s2", "Second derivative of the road elevation d2z/dt2"),
)

# A switching time that a communication point reaches up to rounding counts as reached,
# so a step at 0.1 s is seen at the communication point t = 100 * 1 ms.
_TIME_TOLERANCE = 1e-9


@dataclass(frozen=True)
class RoadProfileParameters:
    """Road profile parameters (SI)."""

    profile: str = parameter("profile", "flat", "", "Road profile: flat, step or sine", choices=PROFILES)
    height: float = parameter("height", 0.0, "m", "Step height or sine amplitude", minimum=-1.0, maximum=1.0)
    time: float = parameter("time", 0.0, "s", "Step time or sine start time", minimum=0.0)
    frequency: float = parameter("frequency", 1.0, "rad/s", "Sine angular frequency", minimum=0.0)

    def __post_init__(self):
        validate_fields(self)


class RoadProfile:
    """Evaluates the road elevation and its rate at any time."""

    def __init__(self, parameters: RoadProfileParameters):
        self.parameters = parameters

    def outputs(self, time: float) -> dict[str, float]:
        """Road elevation ``z`` [m], its rate ``v`` [m/s] and its second derivative ``a``
        [m/s2] at ``time`` [s]."""
        p = self.parameters
        started = time >= p.time - _TIME_TOLERANCE * max(1.0, abs(p.time))
        if p.profile == "flat" or not started:
            return {"z": 0.0, "v": 0.0, "a": 0.0}
        if p.profile == "step":
            return {"z": p.height, "v": 0.0, "a": 0.0}
        phase = p.frequency * (time - p.time)
        return {"z": p.height * math.sin(phase), "v": p.height * p.frequency * math.cos(phase),
                "a": -p.height * p.frequency ** 2 * math.sin(phase)}
