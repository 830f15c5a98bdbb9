"""The whole car's central controller: the sensors of all four corners in, four valve currents out.

A corner controller sees its own wheel station; this one sees the whole body. Its inputs are
the six sensors of every corner under the corner's prefix (``fl.wheel.z`` ... ``rr.body.a``, the
same names as the FullCar's corner outputs), its outputs the four currents ``fl.current`` ...
``rr.current`` with their derivatives. Both laws ask for a force F_c at each corner, linear in the
24 sensors, and turn it into current through the actuator's model F = -C1 Y' + G i (eq. 4.4,
steady state) as the SkyhookController does, i_c = (F_c + C_c Y_c') / G_nom, with Y_c' the corner's
stroke velocity and C_c the relative damping the law cancels.

The body's motion from the four body points: p = T [z, theta, phi] with T's rows (1, -x_c, y_c)
(:func:`fmu_runtime.vehicle.body_point_rows`); the body is rigid, so that the least-squares
estimate P p with P = (T'T)^-1 T' is exact, and so are its rates and accelerations.

``law = modal-skyhook``: sky dampers on the body's heave, pitch and roll velocities and a
groundhook on each wheel, blended by alpha (Karnopp's skyhook, Valasek's hybrid, per mode)::

    [F_z, M_theta, M_phi] = -diag(c_heave, c_pitch, c_roll) P p'      asked of the body
    F = alpha T (T'T)^-1 [F_z, M_theta, M_phi] + (1 - alpha) c_ground w'

The heave force and the pitch and roll moments (generalised forces on z, theta, phi: T' F) are
distributed to the four actuators by the input decoupling transformation of Ikenaga, Lewis, Campos
and Davis (2000), whose attitude controller puts skyhook dampers on the heave, pitch and roll
velocities and blends them into the four actuator forces through it. With four actuators and three
body motions the distribution here is the least-squares one, T (T'T)^-1: it gives T' F exactly the
demand and puts no force into the warp pattern (the one that moves no body mode), so that a pure
heave demand is four equal forces when the centre of gravity is midway, a pure pitch demand no net
force, a pure roll demand neither net force nor pitch moment.

``law = state-feedback``: F = -K x on the whole car's state, as ``suspension design full-lqr``
designs it (cosim.analysis.full_car_design), estimated from the sensors by the car's force balances
(exact when the ``model.*`` parameters are the car's)::

    x = [Y_fl, Y_fr, Y_rl, Y_rr,           the four suspension travels p_c - w_c
         T' f,                             the tire forces' total, pitch moment and roll moment
         z', theta', phi',                 the body's velocities
         w_fl', w_fr', w_rl', w_rr']       the wheels' velocities
    T' f = M_b P p'' + T' (m_1 w'')         the whole car's momentum balance, M_b = diag(m, Iy, Ix)

(f_c the dynamic tire forces K1 (x0_c - w_c): the wheel's balance m1 w'' = f - S and the body's
M_b q_b'' = T' S give T' f from the accelerations alone, without the actuators' forces). These 14
are a state of the car: the road's elevations enter its equations only through them and through
the road's warp, which no body mode and no sensor can tell from the wheels' warp.

Both laws are static and linear in the sensors (``sensor_gains``, a 4 x 24 matrix), so that the
currents' derivatives are the law applied to the sensors' derivatives.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from controller.sensors import SENSORS, STROKE_VELOCITY
from fmu_runtime.declarations import LBF_PER_FT, LBF_PER_MA, parameter, validate_fields
from fmu_runtime.vehicle import (BODY_MASS, CORNERS, FRONT_DISTANCE, FRONT_TRACK, PITCH_INERTIA, REAR_DISTANCE,
                                 REAR_TRACK, ROLL_INERTIA, WHEEL_MASS, body_point_rows, corner_positions)

LAWS = ("modal-skyhook", "state-feedback")
# the 24 sensors, corner after corner (CORNERS order), each corner's in controller.sensors.SENSORS order
VEHICLE_SENSORS = tuple(f"{corner}.{sensor}" for corner in CORNERS for sensor in SENSORS)
# the state of the state feedback, its name in the gains' parameter names and the unit of a force gain on it
STATE = (*((f"{c}.travel", "N/m") for c in CORNERS), ("tire.force", "1"), ("tire.pitch_moment", "1/m"),
         ("tire.roll_moment", "1/m"), ("heave.v", "N.s/m"), ("pitch.rate", "N.s/rad"), ("roll.rate", "N.s/rad"),
         *((f"{c}.wheel.v", "N.s/m") for c in CORNERS))
STATE_NAMES = tuple(name for name, _ in STATE)
_STATE_MEANING = {"tire.force": "the tire forces' total T'f", "tire.pitch_moment": "the tire forces' pitch moment",
                  "tire.roll_moment": "the tire forces' roll moment", "heave.v": "the heave velocity z'",
                  "pitch.rate": "the pitch rate theta'", "roll.rate": "the roll rate phi'",
                  **{f"{c}.travel": f"the {c} travel Y" for c in CORNERS},
                  **{f"{c}.wheel.v": f"the {c} wheel velocity" for c in CORNERS}}
# the corner skyhook of 3000 N s/m at each corner of the default car, per body mode, rounded: 4 c,
# c sum x^2, c sum y^2
_HEAVE, _PITCH, _ROLL = 12000.0, 25000.0, 7000.0


def _sensor(corner: int, name: str) -> int:
    """The index of a corner's sensor in VEHICLE_SENSORS."""
    return corner * len(SENSORS) + SENSORS.index(name)


_BASE_FIELDS = [
    ("law", str, parameter("law", "modal-skyhook", "", "modal-skyhook: sky dampers on heave, pitch and roll, "
                           "groundhook per wheel; state-feedback: F = -K x on the whole car's state", choices=LAWS)),
    ("heave_damping", float, parameter("damping.heave", _HEAVE, "N.s/m", "Sky damper on the heave velocity "
                                       "(c_heave)", minimum=0.0, maximum=1e7)),
    ("pitch_damping", float, parameter("damping.pitch", _PITCH, "N.m.s/rad", "Sky damper on the pitch rate "
                                       "(c_pitch)", minimum=0.0, maximum=1e7)),
    ("roll_damping", float, parameter("damping.roll", _ROLL, "N.m.s/rad", "Sky damper on the roll rate (c_roll)",
                                      minimum=0.0, maximum=1e7)),
    ("ground_damping", float, parameter("damping.ground", 0.0, "N.s/m", "Groundhook damping on each wheel's "
                                        "velocity (c_ground)", minimum=0.0, maximum=1e6)),
    ("blend", float, parameter("blend", 1.0, "1", "Hybrid blend alpha: 1 sky dampers only, 0 groundhook only",
                               minimum=0.0, maximum=1.0)),
    ("actuator_gain", float, parameter("actuator_gain", 360 * LBF_PER_MA, "N/A", "Actuator gain the law assumes "
                                       "(G_nom), every corner's", minimum=0.0, exclusive=True)),
    ("cancelled_damping", float, parameter("damping.cancelled", 84 * LBF_PER_FT, "N.s/m", "Relative damping the "
                                           "law cancels at each corner (C_c): the actuator's C1, plus any part of "
                                           "the shock absorber B it replaces", minimum=0.0, maximum=1e6)),
    ("front_distance", float, parameter("model.cg.front", FRONT_DISTANCE, "m", "Centre of gravity to the front "
                                        "axle the law assumes (a)", minimum=0.0, exclusive=True, maximum=100.0)),
    ("rear_distance", float, parameter("model.cg.rear", REAR_DISTANCE, "m", "Centre of gravity to the rear axle "
                                       "the law assumes (b)", minimum=0.0, exclusive=True, maximum=100.0)),
    ("front_track", float, parameter("model.track.front", FRONT_TRACK, "m", "Front track width the law assumes",
                                     minimum=0.0, exclusive=True, maximum=100.0)),
    ("rear_track", float, parameter("model.track.rear", REAR_TRACK, "m", "Rear track width the law assumes",
                                    minimum=0.0, exclusive=True, maximum=100.0)),
    ("body_mass", float, parameter("model.body.mass", BODY_MASS, "kg", "Body mass the estimate assumes (m)",
                                   minimum=0.0, exclusive=True, maximum=1e6)),
    ("pitch_inertia", float, parameter("model.body.pitch_inertia", PITCH_INERTIA, "kg.m2", "Body pitch inertia "
                                       "the estimate assumes (Iy)", minimum=0.0, exclusive=True, maximum=1e7)),
    ("roll_inertia", float, parameter("model.body.roll_inertia", ROLL_INERTIA, "kg.m2", "Body roll inertia the "
                                      "estimate assumes (Ix)", minimum=0.0, exclusive=True, maximum=1e7)),
    ("front_wheel_mass", float, parameter("model.front.wheel.mass", WHEEL_MASS, "kg", "Front wheel mass the "
                                          "estimate assumes (M1)", minimum=0.0, exclusive=True, maximum=1e5)),
    ("rear_wheel_mass", float, parameter("model.rear.wheel.mass", WHEEL_MASS, "kg", "Rear wheel mass the "
                                         "estimate assumes (M1)", minimum=0.0, exclusive=True, maximum=1e5)),
]


def gain_name(corner: str, state: str) -> str:
    """The FMI name of the force gain of ``corner``'s actuator on the state ``state``."""
    return f"state_gain.{corner}.{state}"


def _gain_field(corner: str, state: str) -> str:
    return f"k_{corner}_{state.replace('.', '_')}"


_GAIN_FIELDS = [(_gain_field(corner, state), float,
                 parameter(gain_name(corner, state), 0.0, unit, f"Force gain of the {corner} actuator on "
                           f"{_STATE_MEANING[state]} (u = -K x)", minimum=-1e9, maximum=1e9))
                for corner in CORNERS for state, unit in STATE]


def _post_init(self):
    validate_fields(self)


def _gains(self) -> np.ndarray:
    """K (4 x 14) [N per state unit], rows CORNERS, columns STATE."""
    return np.array([[getattr(self, _gain_field(corner, state)) for state in STATE_NAMES] for corner in CORNERS])


VehicleControllerParameters = dataclasses.make_dataclass(
    "VehicleControllerParameters", _BASE_FIELDS + _GAIN_FIELDS, frozen=True,
    namespace={"__post_init__": _post_init, "gains": property(_gains), "__module__": __name__,
               "__doc__": "The VehicleController's parameters (SI): by default the modal skyhook of the corner "
                          "skyhook of 3000 N s/m on the default car and the thesis's optimised actuator (G = 360 "
                          "lb/mA, C1 = 84 lb s/ft cancelled), so that the FMU opened on its own controls; the "
                          "state gains 0 until a design sets them."})


def body_geometry(p) -> tuple[np.ndarray, np.ndarray]:
    """(T, P) of the law's car: T (4 x 3) the body points on [z, theta, phi], P = (T'T)^-1 T' (3 x 4)."""
    x, y = corner_positions(p.front_distance, p.rear_distance, p.front_track, p.rear_track)
    t = np.array(body_point_rows(x, y))
    return t, np.linalg.solve(t.T @ t, t.T)


def corner_blocks(laws) -> np.ndarray:
    """(4 x 24): per corner (CORNERS order) a law of its own six sensors (SENSORS order), on the 24
    sensors: corner c's row is its law on its own corner's sensors and 0 on the others'."""
    rows = np.zeros((len(CORNERS), len(VEHICLE_SENSORS)))
    for i, law in enumerate(laws):
        rows[i, i * len(SENSORS):(i + 1) * len(SENSORS)] = law
    return rows


def stroke_velocities() -> np.ndarray:
    """(4 x 24): each corner's stroke velocity Y' = p' - w' (controller.sensors.STROKE_VELOCITY) on the sensors."""
    return corner_blocks([STROKE_VELOCITY] * len(CORNERS))


def modal_skyhook_gains(p) -> np.ndarray:
    """The modal skyhook's forces (4 x 24) [N per sensor unit]."""
    t, pinv = body_geometry(p)
    gains = np.zeros((len(CORNERS), len(VEHICLE_SENSORS)))
    body_v = [_sensor(i, "body.v") for i in range(len(CORNERS))]
    damping = np.diag([p.heave_damping, p.pitch_damping, p.roll_damping])
    gains[:, body_v] = -p.blend * pinv.T @ damping @ pinv
    for i in range(len(CORNERS)):
        gains[i, _sensor(i, "wheel.v")] += (1.0 - p.blend) * p.ground_damping
    return gains


def state_from_sensors(p) -> np.ndarray:
    """The estimate (14 x 24): row j gives STATE[j] as gains on the sensors."""
    t, pinv = body_geometry(p)
    rows = np.zeros((len(STATE), len(VEHICLE_SENSORS)))
    corners = range(len(CORNERS))
    for i in corners:
        rows[i, _sensor(i, "body.z")], rows[i, _sensor(i, "wheel.z")] = 1.0, -1.0  # Y = p - w
        rows[10 + i, _sensor(i, "wheel.v")] = 1.0
    inertia = np.diag([p.body_mass, p.pitch_inertia, p.roll_inertia])
    wheels = np.array([p.front_wheel_mass if corner.startswith("f") else p.rear_wheel_mass for corner in CORNERS])
    rows[4:7, [_sensor(i, "body.a") for i in corners]] = inertia @ pinv  # M_b q_b''
    rows[4:7, [_sensor(i, "wheel.a") for i in corners]] = t.T * wheels  # T' (m1 w'')
    rows[7:10, [_sensor(i, "body.v") for i in corners]] = pinv
    return rows


class VehicleController:
    """Evaluates the central law; it has no state."""

    def __init__(self, parameters):
        self.parameters = p = parameters
        self._force = (modal_skyhook_gains(p) if p.law == "modal-skyhook"
                       else -p.gains @ state_from_sensors(p))
        self._gains = (self._force + p.cancelled_damping * stroke_velocities()) / p.actuator_gain

    def force_gains(self) -> np.ndarray:
        """(4 x 24): the forces the law asks for [N per sensor unit]."""
        return self._force

    def sensor_gains(self) -> np.ndarray:
        """(4 x 24): the currents [A per sensor unit], rows CORNERS, columns VEHICLE_SENSORS."""
        return self._gains

    def currents(self, sensors) -> list[float]:
        """The four currents [A] from the 24 sensor values (or their derivatives), in VEHICLE_SENSORS order."""
        return (self._gains @ np.asarray(sensors, dtype=float)).tolist()
