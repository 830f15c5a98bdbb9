"""The whole car's linear loop: the FullCar with each corner's linear actuator and law, and its modes.

The plant is :func:`plant.full_car.matrices` (the FMU's own equations, tires in contact): states
q = [z, theta, phi, w_fl, w_fr, w_rl, w_rr] and q', inputs the four road elevations and the four
actuator forces. At each corner c the actuator (eq. 4.4, a HydraulicActuator through its centre
linearisation) and the controller's law (its gains on the corner's six sensors, as the quarter
car's loop takes them, :func:`cosim.analysis.linear.corner_loop`; or a central VehicleController's
gains of the four currents on all 24 sensors) close the loop, so that the closed loop has 18 states
[x (14), F_fl, F_fr, F_rl, F_rr] and the four road elevations as inputs.

Its modes are labelled by where their energy is: each eigenvector's kinetic energy per
coordinate, M_jj |q_j'|^2, shared among heave, pitch, roll and the four wheels. Typical use::

    model = FullCarLinearModel.of(system, "full-car-thesis-ch4-optimised")
    model.modes()          # [{"mode": "heave", "natural_frequency": ..., "damping_ratio": ..., ...}]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from controller.sensors import STROKE_VELOCITY
from controller.vehicle_controller import corner_blocks
from cosim.analysis.full_car_design import car_of, central_law
from cosim.analysis.linear import actuator_loop, corner_loop
from cosim.errors import ConfigurationError, ParameterError
from cosim.runtime.parameters import instance_values
from cosim.runtime.full_car_instances import CENTRAL, corner_instances, is_central
from plant.full_car import CORNERS, FRONT, FullCarParameters, matrices

COORDINATES = ("heave", "pitch", "roll", *(f"{c} wheel" for c in CORNERS))
_BODY = 3


@dataclass(frozen=True)
class FullCarLinearModel:
    """x' = a x + b x0 of the closed loop; x = [q, q', F (4)], x0 the four road elevations."""

    car: FullCarParameters
    a: np.ndarray
    b: np.ndarray
    time_constants: tuple[float, ...] = ()  # each corner's actuator tau [s]

    @classmethod
    def of(cls, system, configuration: str | None = None,
           overrides: Mapping[str, Any] | None = None) -> "FullCarLinearModel":
        """The loop of a full-car ``configuration`` of the loaded ``system``.

        Raises:
            ConfigurationError: for a plant that is not the FullCar, an invalid car parameter, or a
                corner whose actuator or law the linear analysis does not take (as the quarter car's).
        """
        system, models, values, car = car_of(system, configuration, overrides)
        central = is_central(models)
        actuators, laws = [], []
        for corner in CORNERS:
            actuator, controller = corner_instances(corner)
            given = {f"actuator.{k}": v for k, v in instance_values(system, values, actuator).items()}
            try:
                if central:
                    actuators.append(actuator_loop(given, {"actuator": models[actuator]}))
                    continue
                given.update({f"controller.{k}": v for k, v in instance_values(system, values, controller).items()})
                *loop, law = corner_loop(given, {"actuator": models[actuator], "controller": models[controller]})
            except ConfigurationError as error:
                raise ConfigurationError(f"corner {corner}: {error}") from None
            actuators.append(tuple(loop))
            laws.append(law)
        if central:
            try:
                gains = central_law(instance_values(system, values, CENTRAL)).sensor_gains()
            except ParameterError as error:
                raise ConfigurationError(str(error)) from None
        else:
            gains = corner_blocks(laws)
        return cls.central(car, actuators, gains)

    @classmethod
    def closed(cls, car: FullCarParameters, corners) -> "FullCarLinearModel":
        """The loop of ``car`` with, per corner (CORNERS order), (tau, C1, G, sensor gains of its own law)."""
        return cls.central(car, [corner[:3] for corner in corners], corner_blocks([corner[3] for corner in corners]))

    @classmethod
    def central(cls, car: FullCarParameters, actuators, gains: np.ndarray) -> "FullCarLinearModel":
        """The loop of ``car`` with, per corner (CORNERS order), an actuator (tau, C1, G), and the four
        currents ``gains`` (4 x 24) [A per unit] on the 24 sensors (corner after corner, each in
        controller.sensors.SENSORS order)."""
        a_plant, b_plant = matrices(car)
        n = a_plant.shape[0]
        q = n // 2
        points = car.body_points()  # body point of each corner = points @ [z, theta, phi]
        # the accelerations q'' = acc_x x + acc_r x0 + acc_f F
        acc_x, acc_r, acc_f = a_plant[q:], b_plant[q:, :4], b_plant[q:, 4:8]
        size = n + 4
        a = np.zeros((size, size))
        b = np.zeros((size, 4))
        a[:n, :n], a[:n, n:] = a_plant, b_plant[:, 4:8]
        b[:n] = b_plant[:, :4]
        # sensors = sx X + sr x0, X = [x, F]: each corner's [w, w', w'', p, p', p'']
        sx, sr = np.zeros((24, size)), np.zeros((24, 4))
        for i in range(4):
            wheel, rows = _BODY + i, slice(6 * i, 6 * i + 6)
            cx, cr = sx[rows], sr[rows]
            cx[0, wheel], cx[1, q + wheel] = 1.0, 1.0
            cx[2, :n], cx[2, n:], cr[2] = acc_x[wheel], acc_f[wheel], acc_r[wheel]
            cx[3, :_BODY], cx[4, q:q + _BODY] = points[i], points[i]
            cx[5, :n], cx[5, n:], cr[5] = points[i] @ acc_x[:_BODY], points[i] @ acc_f[:_BODY], points[i] @ acc_r[:_BODY]
        gains = np.asarray(gains, dtype=float)
        for i, (tau, damping, gain) in enumerate(actuators):
            stroke_velocity = np.asarray(STROKE_VELOCITY) @ sx[6 * i:6 * i + 6]
            # tau F' = -F - C1 (p' - w') + G i, i = gains . sensors
            row = (-damping * stroke_velocity + gain * gains[i] @ sx) / tau
            row[n + i] -= 1.0 / tau
            a[n + i] = row
            b[n + i] = gain * gains[i] @ sr / tau
        return cls(car, a, b, tuple(float(tau) for tau, *_ in actuators))

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.a)

    def modes(self) -> list[dict[str, Any]]:
        """Each pole (one of a complex pair) with its natural frequency [rad/s and Hz], damping ratio
        and the shares of its kinetic energy per coordinate; ``mode`` names the largest group
        (:func:`_label`), or ``actuator lag`` for a real pole at -1/tau of an actuator that the car does
        not feed back into; ``oscillates`` whether the pole is complex. Sorted by natural frequency."""
        values, vectors = np.linalg.eig(self.a)
        q = (self.a.shape[0] - 4) // 2
        car = self.car
        inertia = np.array([car.body_mass, car.pitch_inertia, car.roll_inertia,
                            *car.per_corner(car.front_wheel_mass, car.rear_wheel_mass)])
        modes = []
        for value, vector in zip(values, vectors.T):
            natural = abs(value)
            if value.imag < -1e-9 * max(1.0, natural):
                continue  # the pair's other half
            kinetic = inertia * np.abs(vector[q:2 * q]) ** 2
            shares = kinetic / kinetic.sum() if kinetic.sum() > 0 else np.zeros_like(kinetic)
            oscillates = bool(abs(value.imag) > 1e-9 * max(1.0, natural))
            # an actuator that does not feel the car (no law, no C1: the passive car's) keeps its own pole
            lag = not oscillates and any(abs(value.real * tau + 1.0) < 1e-9 for tau in self.time_constants)
            modes.append({
                "mode": "actuator lag" if lag else _label(shares), "oscillates": oscillates,
                "real": float(value.real), "imag": float(abs(value.imag)) if oscillates else 0.0,
                "natural_frequency": float(natural), "frequency_hz": float(natural / (2 * np.pi)),
                "damping_ratio": float(-value.real / natural) if natural > 0 else 1.0,
                "shares": {name: float(s) for name, s in zip(COORDINATES, shares)},
            })
        return sorted(modes, key=lambda m: m["natural_frequency"])


def _label(shares: np.ndarray) -> str:
    """The coordinate that holds most of a mode's kinetic energy: ``heave``, ``pitch``, ``roll``, or
    the wheels together, ``front wheel hop`` or ``rear wheel hop`` where one axle holds two thirds
    of the wheels' share, else ``wheel hop``."""
    front = sum(s for s, f in zip(shares[_BODY:], FRONT) if f)
    rear = sum(s for s, f in zip(shares[_BODY:], FRONT) if not f)
    groups = {"heave": shares[0], "pitch": shares[1], "roll": shares[2], "wheels": front + rear}
    label = max(groups, key=groups.get)
    if label != "wheels":
        return label
    return "front wheel hop" if front > 2 * rear else "rear wheel hop" if rear > 2 * front else "wheel hop"


def energy_shares(mode: dict[str, Any], least: float) -> str:
    """A mode's kinetic-energy shares of ``least`` and more, largest first: ``heave 51 %, pitch 49 %``."""
    return ", ".join(f"{name} {100 * s:.0f} %" for name, s in sorted(mode["shares"].items(), key=lambda item: -item[1])
                     if s >= least)


def format_modes(modes: list[dict[str, Any]]) -> list[str]:
    """The modes as text lines: label, frequency, damping ratio, energy shares above 5 %."""
    lines = ["mode               f [Hz]   omega [rad/s]   damping ratio   kinetic energy (shares of 5 % and more)"]
    for m in modes:
        shares = energy_shares(m, 0.05)
        lines.append(f"{m['mode']:17s}  {m['frequency_hz']:7.3f}   {m['natural_frequency']:13.4g}   "
                     f"{m['damping_ratio']:13.3f}   {shares}")
    return lines
