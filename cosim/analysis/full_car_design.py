"""Central laws of the whole car: the full-car LQR and the modal skyhook of the VehicleController.

The design model is the FullCar's own equations (:func:`plant.full_car.matrices`, tires in contact)
in the state that the VehicleController estimates (controller.vehicle_controller.STATE), with the
four actuator forces as inputs and the four road velocities as the disturbance::

    x = [Y (4), T' f (3), z', theta', phi', w' (4)]      u = F (4)      w = x0' (4)

Y the travels p_c - w_c, T' f the dynamic tire forces' total, pitch moment and roll moment. It is
written from the augmented state [q, q', x0] by the change of coordinates x = Phi [q, q', x0]: the
road's elevations drop out of the dynamics but for the road's warp (a raised, pitched or rolled
road moves a car at rest with it), which enters as a further disturbance ``warp``, and the four
road velocities are the white noise of a waviness-2 ISO 8608 road, as the quarter car's design has
it (cosim.analysis.design). The actuators enter through their steady state F = -C1 Y' + G i, the
controller cancelling C1 (their lag of 1.2 ms lies far above the body's and the wheels' modes).

The performance outputs, SI: the body's heave, pitch and roll accelerations, the four dynamic tire
loads and travels (measured from their static values on the road: a warped road's static load
and travel are no state's), the four forces. LQR (python-control's lqr) minimises the integral of
their weighted squares. The law u = -K x is the VehicleController's ``state-feedback``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
from scipy.linalg import matrix_balance

from controller.vehicle_controller import STATE, VehicleController, VehicleControllerParameters, gain_name
from cosim.analysis.defaults import DESIGN_WEIGHTS, FULL_CAR_WEIGHTS
from cosim.analysis.design import (DesignModel, Weights, check_name, check_weights, lqr_gains,
                                   state_feedback_values)
from cosim.analysis.linear import LinearParameters, actuator_loop
from cosim.errors import ConfigurationError, ParameterError
from cosim.runtime.configurations import write_parameter_set
from cosim.runtime.parameters import instance_values, parameter_values
from cosim.runtime.full_car_instances import CENTRAL, PLANT, corner_instances, is_full_car
from fmu_runtime.declarations import from_fmi_values, parameter_set
from plant.full_car import CORNERS, FullCarParameters, matrices

PERFORMANCE = ("heave", "pitch", "roll", "tire_load", "travel", "force")
_Q = 7


@dataclass(frozen=True)
class FullCarWeights:
    """Weights of the performance outputs, SI: s4/m2 on the heave acceleration, s4/rad2 on the pitch
    and roll accelerations, 1/N2 on each tire load, 1/m2 on each travel, 1/N2 on each force (> 0).
    The defaults (cosim.analysis.defaults.FULL_CAR_WEIGHTS, which says why): 1 rad/s2 of pitch or roll
    weighed as 1 m/s2 of heave, and as 1 kN of dynamic tire load; the travel and force weights are
    the quarter car's design weights."""

    heave: float = FULL_CAR_WEIGHTS["heave"]
    pitch: float = FULL_CAR_WEIGHTS["pitch"]
    roll: float = FULL_CAR_WEIGHTS["roll"]
    tire_load: float = FULL_CAR_WEIGHTS["tire_load"]
    travel: float = DESIGN_WEIGHTS["travel"]
    force: float = DESIGN_WEIGHTS["force"]

    def __post_init__(self):
        check_weights(self, PERFORMANCE)

    def diagonal(self) -> np.ndarray:
        """The weight of each performance output (3 body accelerations, 4 tire loads, 4 travels, 4 forces)."""
        return np.array([self.heave, self.pitch, self.roll, *[self.tire_load] * 4, *[self.travel] * 4,
                         *[self.force] * 4])


@dataclass(frozen=True)
class FullCarDesignModel:
    """x' = a x + b_u F + b_w x0' + warp (road), z = c x + d F (see the module's docstring)."""

    car: FullCarParameters
    a: np.ndarray  # (14, 14)
    b_u: np.ndarray  # (14, 4)
    b_w: np.ndarray  # (14, 4)
    road: np.ndarray  # (14, 4): what the road's elevations still do, through its warp only
    c: np.ndarray  # (15, 14)
    d: np.ndarray  # (15, 4)
    phi: np.ndarray  # (18, 18): [x, x0] = phi [q, q', x0]

    @classmethod
    def of(cls, car: FullCarParameters) -> "FullCarDesignModel":
        a_car, b_car = matrices(car)
        n = a_car.shape[0]
        body, tires = car.body_points(), car.per_corner(car.front_tire_stiffness, car.rear_tire_stiffness)
        augmented = np.zeros((n + 4, n + 4))
        augmented[:n, :n], augmented[:n, n:] = a_car, b_car[:, :4]
        forces = np.vstack([b_car[:, 4:8], np.zeros((4, 4))])
        velocities = np.vstack([np.zeros((n, 4)), np.eye(4)])
        phi = np.zeros((n + 4, n + 4))
        phi[0:4, 0:3], phi[0:4, 3:_Q] = body, -np.eye(4)  # Y = p - w
        phi[4:7, 3:_Q], phi[4:7, n:] = -body.T * tires, body.T * tires  # T' K1 (x0 - w)
        phi[7:n, _Q:n] = np.eye(_Q)  # q'
        phi[n:, n:] = np.eye(4)  # x0
        inverse = np.linalg.inv(phi)
        changed = phi @ augmented @ inverse
        # performance outputs on [q, q', x0] and F: body accelerations, tire loads, travels, forces
        c_aug = np.zeros((15, n + 4))
        d = np.zeros((15, 4))
        c_aug[0:3], d[0:3] = augmented[_Q:_Q + 3], forces[_Q:_Q + 3]
        c_aug[3:7, 3:_Q], c_aug[3:7, n:] = -np.diag(tires), np.diag(tires)
        c_aug[7:11] = phi[0:4]
        d[11:15] = np.eye(4)
        c = c_aug @ inverse
        # the static load and travel of a warped road are no state's: left out of what is weighed
        return cls(car, changed[:n, :n], (phi @ forces)[:n], (phi @ velocities)[:n], changed[:n, n:], c[:, :n], d,
                   phi)

    def closed_loop(self, gains: np.ndarray) -> np.ndarray:
        """a - b_u K of u = -K x."""
        return self.a - self.b_u @ np.asarray(gains, dtype=float)


def full_lqr_gains(model: FullCarDesignModel, weights: FullCarWeights) -> np.ndarray:
    """K (4 x 14) [N per state unit] of u = -K x minimising the weighted integral of z' W z.

    The states' units differ by six orders of magnitude (metres of travel, newtons of tire force):
    the Riccati equation is solved for the state balanced by scipy's matrix_balance and the forces
    in units of 1 / sqrt(weight), where slycot's solver needs it, and the gain brought back."""
    import control

    _, (scale, _) = matrix_balance(model.a, permute=False, separate=True)
    force = 1.0 / math.sqrt(weights.force)
    a = model.a * (scale[None, :] / scale[:, None])
    b, c, d = model.b_u * (force / scale[:, None]), model.c * scale[None, :], model.d * force
    w = np.diag(weights.diagonal())
    q, r, n = c.T @ w @ c, d.T @ w @ d, c.T @ w @ d
    gains, _, _ = control.lqr(a, b, 0.5 * (q + q.T), 0.5 * (r + r.T), n)
    return force * np.asarray(gains, dtype=float) / scale[None, :]


def vehicle_controller_values(car: FullCarParameters, actuator_gain: float, cancelled: float, law: str,
                              gains: np.ndarray | None = None, **modal: float) -> dict:
    """The VehicleController's parameter set for ``car`` (its model) and the corners' actuator
    (G, the damping C_c cancelled): ``law`` with the force gains ``gains`` (4 x 14, state feedback)
    or the ``modal`` settings (heave_damping, pitch_damping, roll_damping, ground_damping, blend).

    Raises:
        ParameterError: for a value the controller refuses.
    """
    given = {"law": law, "actuator_gain": float(actuator_gain), "cancelled_damping": float(cancelled),
             **{name: float(getattr(car, name)) for name in ("front_distance", "rear_distance", "front_track",
                                                            "rear_track", "body_mass", "pitch_inertia",
                                                            "roll_inertia", "front_wheel_mass", "rear_wheel_mass")},
             **{name: float(value) for name, value in modal.items()}}
    by_name = {f.metadata["fmi"].name: f.name for f in fields(VehicleControllerParameters)}
    if gains is not None:
        for i, corner in enumerate(CORNERS):
            for j, (state, _) in enumerate(STATE):
                given[by_name[gain_name(corner, state)]] = float(gains[i, j])
    return parameter_set(VehicleControllerParameters(**given))


def central_law(values) -> VehicleController:
    """The VehicleController core of ``controller.*`` FMI values (a configuration's, prefix removed).

    Raises:
        ParameterError: for an unknown name or an invalid value.
    """
    return VehicleController(from_fmi_values(VehicleControllerParameters, values, "controller"))


def car_of(system, configuration: str | None, overrides=None):
    """(the system for ``configuration``, its models, its parameter values with ``overrides``, the
    FullCar's parameters) of a whole car's configuration: what its analyses start from.

    Raises:
        ConfigurationError: for a configuration that is not the whole car, or an invalid car parameter.
    """
    system = system.for_configuration(configuration)
    models = system.models()
    if not is_full_car(models):
        raise ConfigurationError(f"configuration {configuration}: its plant is {models.get(PLANT)}, not the FullCar")
    values = parameter_values(system, configuration, overrides)
    try:
        car = from_fmi_values(FullCarParameters, instance_values(system, values, PLANT), PLANT)
    except ParameterError as error:
        raise ConfigurationError(str(error)) from None
    return system, models, values, car


def design_inputs(system, base: str) -> tuple[FullCarParameters, tuple[float, float, float]]:
    """The car of the full-car configuration ``base`` and its front left actuator's tau [s], C1
    [N s/m] and G [N/A] (a HydraulicActuator's centre linearisation): what a central law is designed on.

    Raises:
        ConfigurationError: for a configuration that is not the whole car, or an invalid parameter.
    """
    system, models, values, car = car_of(system, base)
    actuator = corner_instances(CORNERS[0])[0]
    given = {f"actuator.{k}": v for k, v in instance_values(system, values, actuator).items()}
    return car, actuator_loop(given, {"actuator": models[actuator]})


def modal_dampings(car: FullCarParameters, sky: float) -> dict[str, float]:
    """The modal skyhook's heave, pitch and roll dampers that a sky damper ``sky`` [N s/m] at each
    corner gives the body: 4 c, c sum x_c^2, c sum y_c^2 (the diagonal of c T'T)."""
    x, y = car.positions()
    return {"heave_damping": 4.0 * sky, "pitch_damping": sky * float(np.sum(x ** 2)),
            "roll_damping": sky * float(np.sum(y ** 2))}


def write_central_design(folder: Path, name: str, values: dict, description: str) -> Path:
    """Write the central controller's parameter set ``folder/name/controller.ssv`` (``folder``: by
    default the project's ssp/full-car); the build makes it the full-car configuration ``name``."""
    check_name(name)
    target = folder / name / f"{CENTRAL}.ssv"
    target.parent.mkdir(parents=True, exist_ok=True)
    return write_parameter_set(target, name, description, values)


def station_parameters(car: FullCarParameters, actuator: tuple[float, float, float], corner: str) -> LinearParameters:
    """The quarter car of ``corner``'s wheel station: its share of the body at rest, its axle's wheel,
    spring, damper and tire, the actuator (tau, C1, G); no feedback."""
    i, front = CORNERS.index(corner), corner.startswith("f")
    tau, damping, gain = actuator
    pick = (lambda f, r: f) if front else (lambda f, r: r)
    return LinearParameters(
        wheel_mass=pick(car.front_wheel_mass, car.rear_wheel_mass), body_mass=float(car.body_shares()[i]),
        spring=pick(car.front_spring_stiffness, car.rear_spring_stiffness),
        damper=pick(car.front_damper_damping, car.rear_damper_damping),
        tire=pick(car.front_tire_stiffness, car.rear_tire_stiffness), time_constant=tau, damping=damping,
        gain=gain, c2=0.0, c3=0.0, c4=0.0, c5=0.0, c6=0.0, actuator_gain=gain)


def corner_lqr_values(car: FullCarParameters, actuator: tuple[float, float, float],
                      weights: Weights) -> dict[str, dict]:
    """Per corner, the StateFeedbackController's set of the quarter car's LQR (cosim.analysis.design)
    designed on that corner's wheel station (:func:`station_parameters`)."""
    sets = {}
    for corner in CORNERS:
        model = DesignModel.from_parameters(station_parameters(car, actuator, corner))
        sets[corner] = state_feedback_values(model, lqr_gains(model, weights))
    return sets


def write_corner_designs(folder: Path, name: str, sets: dict[str, dict], description: str) -> list[Path]:
    """Write each corner's controller set ``folder/name/controller_<corner>.ssv`` (``folder``: by
    default the project's ssp/full-car); the build makes them the full-car configuration ``name``."""
    check_name(name)
    (folder / name).mkdir(parents=True, exist_ok=True)
    return [write_parameter_set(folder / name / f"{corner_instances(corner)[1]}.ssv", name,
                                f"{description}; the {corner} corner's", values) for corner, values in sets.items()]
