"""Linear electrohydraulic actuator, thesis eq. 4.4, with the ch. V nonlinearities::

    tau F' + F = -C1 Y' + G(i) i          Y' = x2' - x1' (stroke velocity)
    G(i) = G_pos for i >= 0, G_neg for i < 0
    F_min <= F <= F_max                   (saturation of the force state)

For current and stroke velocity held over a step the lag has the exact solution
F(t + h) = u + (F(t) - u) exp(-h / tau), u = -C1 Y' + G(i) i. The solution moves
monotonically towards u, so clipping it to [F_min, F_max] is the exact solution of the
saturated lag: the force stops at the limit and never winds up beyond it.

With input derivatives set the inputs are quadratics in the time s since the step
began, and so is the target u(s) between the sign changes of i(s). The lag's exact
solution for a quadratic target is P(s) + (F(0) - P(0)) exp(-s / tau) with
P = u - tau u' + tau^2 u''. The step is taken piece by piece: the current's zero
crossings switch G(i); the force's arrival at a limit is located by Brent's method; and
it leaves the limit where the target comes back inside, a root of the quadratic.

The actuator also reports der(force) and der(der(force)), exact for the current inputs and
their derivatives (0 while the force rests on a limit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fmu_runtime.declarations import LBF_PER_FT, LBF_PER_MA, parameter, validate_fields
from fmu_runtime.roots import brentq
from fmu_runtime.taylor import shifted, taylor_value

UNLIMITED_FORCE = 1e9  # N, the default limits: far beyond any force of this system

_SAMPLES = 8  # points of a free piece checked for a limit crossing
_MAX_PIECES = 64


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
    """The force state of the lag and its exact step for held or quadratic inputs."""

    def __init__(self, parameters: LinearActuatorParameters):
        self.parameters = parameters
        self.force = 0.0
        self._decay: dict[float, float] = {}
        p = parameters
        self._asymmetric = p.gain_for(1.0) != p.gain_for(-1.0)

    def target(self, current: float, stroke_velocity: float) -> float:
        """u = -C1 Y' + G(i) i, the force the lag tends to [N]."""
        p = self.parameters
        return -p.damping * stroke_velocity + p.gain_for(current) * current

    def get_state(self) -> dict:
        """The complete internal state as plain floats (the decay factor is a cache)."""
        return {"force": self.force}

    def set_state(self, state: dict) -> None:
        self.force = float(state["force"])

    def step(self, current: float, stroke_velocity: float, step_size: float,
             current_rates: tuple[float, float] = (0.0, 0.0), velocity_rates: tuple[float, float] = (0.0, 0.0)) -> None:
        """Advance the force over ``step_size`` seconds for the inputs u + r s + q s^2 / 2 with
        ``*_rates`` = (r, q); held inputs by default."""
        if current_rates == (0.0, 0.0) and velocity_rates == (0.0, 0.0):
            decay = self._decay.get(step_size)
            if decay is None:
                decay = math.exp(-step_size / self.parameters.time_constant)
                self._decay = {step_size: decay}
            target = self.target(current, stroke_velocity)
            force = target + (self.force - target) * decay
            self.force = min(max(force, self.parameters.force_min), self.parameters.force_max)
            return
        p, tau = self.parameters, self.parameters.time_constant
        if not self._asymmetric:  # one quadratic target: the closed form unless a limit is within reach
            start, p0, p1, u2 = self._particular(self.force, current, stroke_velocity, current_rates, velocity_rates)
            h = step_size
            if abs(start) + abs(p0) + h * (abs(p1) + 0.5 * h * abs(u2)) < min(p.force_max, -p.force_min):
                self.force = self._closed_form(start, p0, p1, u2, h)
                return
        i, y = (current, *current_rates), (stroke_velocity, *velocity_rates)
        cuts = sorted(_roots(i, step_size)) if self._asymmetric else []
        begin = 0.0
        for end in (*cuts, step_size):
            if end > begin:
                ii, yy = shifted(*i, begin), shifted(*y, begin)
                middle = taylor_value(*ii, 0.5 * (end - begin))
                gain = self.parameters.gain_for(middle)
                damping = self.parameters.damping
                self._lag(tuple(gain * a - damping * b for a, b in zip(ii, yy)), end - begin)
            begin = end

    def _particular(self, force: float, current: float, stroke_velocity: float, current_rates: tuple[float, float],
                    velocity_rates: tuple[float, float]) -> tuple[float, float, float, float]:
        """(F(0) - P(0), P(0), P'(0), u'') of the one gain's quadratic target u: P = u - tau u' + tau^2 u''."""
        p, tau = self.parameters, self.parameters.time_constant
        gain, damping = p.gain_for(1.0), p.damping
        u0, u1, u2 = (gain * current - damping * stroke_velocity, gain * current_rates[0] - damping * velocity_rates[0],
                      gain * current_rates[1] - damping * velocity_rates[1])
        p0, p1 = u0 - tau * u1 + tau * tau * u2, u1 - tau * u2
        return force - p0, p0, p1, u2

    def free_step(self, force: float, current: float, stroke_velocity: float, current_rates: tuple[float, float],
                  velocity_rates: tuple[float, float], step_size: float) -> float:
        """The force after ``step_size`` from ``force`` with the one gain and no limit reached: the lag's
        closed form for the quadratic target, P(h) + (F(0) - P(0)) exp(-h / tau)."""
        return self._closed_form(*self._particular(force, current, stroke_velocity, current_rates, velocity_rates),
                                 step_size)

    def _closed_form(self, start: float, p0: float, p1: float, u2: float, h: float) -> float:
        """P(h) + (F(0) - P(0)) exp(-h / tau) from :meth:`_particular`'s terms."""
        decay = self._decay.get(h)
        if decay is None:
            decay = math.exp(-h / self.parameters.time_constant)
            self._decay = {h: decay}
        return p0 + h * (p1 + 0.5 * h * u2) + start * decay

    def free_step_terms(self, force: float, current: float, stroke_velocity: float, current_rates: tuple[float, float],
                        velocity_rates: tuple[float, float], step_size: float) -> tuple[float, float, float, float]:
        """The terms whose absolute values bound the force over a free step (:meth:`step`'s test that no
        limit is within reach: their sum below the nearer limit's magnitude)."""
        start, p0, p1, u2 = self._particular(force, current, stroke_velocity, current_rates, velocity_rates)
        h = step_size
        return start, p0, h * p1, 0.5 * h * h * u2

    def _lag(self, target: tuple[float, float, float], duration: float) -> None:
        """The saturated lag over ``duration`` for the quadratic ``target`` (coefficients)."""
        p, tau = self.parameters, self.parameters.time_constant
        force, elapsed = self.force, 0.0
        for _ in range(_MAX_PIECES):
            remaining = duration - elapsed
            if remaining <= 0.0:
                break
            u = shifted(*target, elapsed)
            limit = _resting_limit(force, u, p.force_min, p.force_max)
            if limit is not None:  # resting on a limit until the target comes back inside
                leave = [r for r in _roots((u[0] - limit, u[1], u[2]), remaining) if r > 0.0]
                force = limit
                if not leave:
                    break
                elapsed += min(leave)
                continue
            particular = (u[0] - tau * u[1] + tau * tau * u[2], u[1] - tau * u[2], u[2])
            start = force - particular[0]

            def free(s, particular=particular, start=start):
                return taylor_value(*particular, s) + start * math.exp(-s / tau)

            bound = abs(particular[0]) + remaining * (abs(particular[1]) + 0.5 * remaining * abs(particular[2]))
            if abs(start) + bound < min(p.force_max, -p.force_min):  # no limit within reach: the closed form
                force = free(remaining)
                break
            previous, hit = 0.0, None
            for n in range(1, _SAMPLES + 1):
                s = remaining * n / _SAMPLES
                value = free(s)
                if value > p.force_max or value < p.force_min:
                    hit = (previous, s, p.force_max if value > p.force_max else p.force_min)
                    break
                previous = s
            if hit is None:
                force = free(remaining)
                break
            low, high, limit = hit
            sign = 1.0 if limit == p.force_max else -1.0

            def beyond(s, limit=limit, sign=sign):
                return sign * (free(s) - limit)

            if beyond(low) >= 0.0:  # started on the limit: find where the force is inside before it leaves
                inside = [low + (high - low) * j / 64 for j in range(1, 64)]
                inside = [s for s in inside if beyond(s) < 0.0]
                low = inside[-1] if inside else None
            if low is None:  # beyond the limit from its start to rounding: it rests there until high
                force, elapsed = limit, elapsed + high
                continue
            crossing = brentq(beyond, low, high, xtol=1e-15, rtol=8.9e-16)
            force, elapsed = limit, elapsed + max(crossing, 1e-15)
        self.force = min(max(force, p.force_min), p.force_max)

    def affine_mode(self) -> int | None:
        """0 while the outputs are affine in the force and the inputs (one gain for both current
        signs, the force strictly inside its limits, so resting on none), else None."""
        p = self.parameters
        return 0 if not self._asymmetric and p.force_min < self.force < p.force_max else None

    def free_outputs(self, force: float, current: float, stroke_velocity: float, current_rates: tuple[float, float],
                     velocity_rates: tuple[float, float]) -> dict[str, float]:
        """:meth:`outputs` of a force that rests on no limit, with the one gain (``affine_mode`` 0), for ``force``."""
        p = self.parameters
        gain = p.gain_for(1.0)
        return self._free(force, -p.damping * stroke_velocity + gain * current,
                          -p.damping * velocity_rates[0] + gain * current_rates[0])

    def values(self) -> dict[str, float]:
        """The force alone, for a master that reads no derivative outputs."""
        return {"force": self.force}

    def outputs(self, current: float = 0.0, stroke_velocity: float = 0.0,
                current_rates: tuple[float, float] = (0.0, 0.0),
                velocity_rates: tuple[float, float] = (0.0, 0.0)) -> dict[str, float]:
        """The force [N], a state with no direct feed-through, and its first two derivatives
        for the given inputs."""
        p = self.parameters
        gain = p.gain_for(current if current != 0.0 else current_rates[0])
        target = -p.damping * stroke_velocity + gain * current
        target_rate = -p.damping * velocity_rates[0] + gain * current_rates[0]
        if _resting_limit(self.force, (target, target_rate, 0.0), p.force_min, p.force_max) is not None:
            return {"force": self.force, "der(force)": 0.0, "der(der(force))": 0.0}
        return self._free(self.force, target, target_rate)

    def _free(self, force: float, target: float, target_rate: float) -> dict[str, float]:
        """The outputs of ``force`` resting on no limit, for the target u and its rate."""
        tau = self.parameters.time_constant
        rate = (target - force) / tau
        return {"force": force, "der(force)": rate, "der(der(force))": (target_rate - rate) / tau}


def _resting_limit(force: float, target: tuple, force_min: float, force_max: float) -> float | None:
    """The limit the force rests on (it is there and the target pushes beyond), or None."""
    if force >= force_max and (target[0] > force_max or (target[0] == force_max and target[1] >= 0.0)):
        return force_max
    if force <= force_min and (target[0] < force_min or (target[0] == force_min and target[1] <= 0.0)):
        return force_min
    return None


def _roots(c: tuple, length: float) -> list[float]:
    """The zeros of c0 + c1 s + c2 s^2 / 2 inside (0, length)."""
    a, b, k = 0.5 * c[2], c[1], c[0]
    if a == 0.0:
        roots = [-k / b] if b != 0.0 else []
    else:
        discriminant = b * b - 4.0 * a * k
        if discriminant < 0.0:
            return []
        root = math.sqrt(discriminant)
        q = -0.5 * (b + math.copysign(root, b))  # the stable form of the quadratic formula
        roots = [q / a] + ([k / q] if q != 0.0 else [])
    return [r for r in roots if 0.0 < r < length]
