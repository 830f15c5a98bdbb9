"""Road profile: the road elevation under the tire as a function of time.

Profiles (``profile`` parameter):

* ``flat``: z = 0.
* ``step``: z = height for t >= time, else 0 (a road step or kerb).
* ``sine``: z = height sin(frequency (t - time)) for t >= time, else 0.

The velocity v = dz/dt, the acceleration a = d2z/dt2 and the next two derivatives (the
internal ``der(a)``, ``der(der(a))``, for fmi2GetRealOutputDerivatives of ``v`` and ``a``)
are exact for the sine; a step has no finite velocity and reports 0 for all of them, so
that a master extrapolating z from them keeps the step a jump at the communication point
where it occurs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fmu_runtime.declarations import INCH, OUTPUT, Variable, parameter, validate_fields

PROFILES = ("flat", "step", "sine")

OUTPUTS = (
    Variable("z", OUTPUT, "m", "Road elevation (x0), positive up", derivatives=("v", "a")),
    Variable("v", OUTPUT, "m/s", "Road elevation rate dz/dt", derivatives=("a", "der(a)")),
    Variable("a", OUTPUT, "m/s2", "Second derivative of the road elevation d2z/dt2"),
    Variable("der(a)", OUTPUT, "m/s3", "Third derivative of the road elevation"),
    Variable("der(der(a))", OUTPUT, "m/s4", "Fourth derivative of the road elevation"),
)

# A switching time that a communication point reaches up to rounding counts as reached,
# so a step at 0.1 s is seen at the communication point t = 100 * 1 ms.
_TIME_TOLERANCE = 1e-9


@dataclass(frozen=True)
class RoadProfileParameters:
    """Road profile parameters (SI); by default the thesis's test road, a +4 in step at 0.1 s."""

    profile: str = parameter("profile", "step", "", "Road profile: flat, step or sine", choices=PROFILES)
    height: float = parameter("height", 4 * INCH, "m", "Step height or sine amplitude", minimum=-1.0, maximum=1.0)
    time: float = parameter("time", 0.1, "s", "Step time or sine start time", minimum=0.0)
    frequency: float = parameter("frequency", 1.0, "rad/s", "Sine angular frequency", minimum=0.0)

    def __post_init__(self):
        validate_fields(self)


class RoadProfile:
    """Evaluates the road elevation and its rate at any time."""

    def __init__(self, parameters: RoadProfileParameters):
        self.parameters = parameters

    def outputs(self, time: float) -> dict[str, float]:
        """Road elevation ``z`` [m], its rate ``v`` [m/s], its second derivative ``a``
        [m/s2] and the next two (``der(a)``, ``der(der(a))``) at ``time`` [s]."""
        p = self.parameters
        started = time >= p.time - _TIME_TOLERANCE * max(1.0, abs(p.time))
        if p.profile == "flat" or not started:
            return {"z": 0.0, "v": 0.0, "a": 0.0, "der(a)": 0.0, "der(der(a))": 0.0}
        if p.profile == "step":
            return {"z": p.height, "v": 0.0, "a": 0.0, "der(a)": 0.0, "der(der(a))": 0.0}
        phase, w = p.frequency * (time - p.time), p.frequency
        sine, cosine = p.height * math.sin(phase), p.height * math.cos(phase)
        return {"z": sine, "v": w * cosine, "a": -w ** 2 * sine, "der(a)": -w ** 3 * cosine, "der(der(a))": w ** 4 * sine}
