"""The linear closed loop derived from the component parameters (thesis ch. IV, eq. 4.21).

The three components are written as the thesis's "system description program" saw
them, and joined the way the SSP joins the FMUs:

* plant, eq. 4.40/4.41 (corrected, SPEC 5.3-5.4): states [x1, x1', x2, x2'], inputs
  [x0, F], outputs [x1, x1', x1'', x2, x2', x2''];
* actuator, eq. 4.4: tau F' + F = -C1 (x2' - x1') + G i;
* controller, eq. 4.20: G_nom i = C2 x1'' + C3 x1' + C4 x2'' + C5 x2' - C6 (x1 - x2).

The closed loop has states [x1, x1', x2, x2', F] and the road x0 as its input. It is
the analytic reference of the co-simulation (same parameters, no coupling error); the
asymmetric gains and force limits of the actuator are nonlinear and not part of it. A
HydraulicActuator enters through its linearisation at the centre (eqs. 4.5-4.7).

Which law the controller runs, and which actuator, is read from the FMUs' model names
(``System.models``), never guessed from parameter names. Typical use::

    model = LinearModel.of(system, "thesis-ch4-initial")
    model.body_response(omega)      # X2/X0, complex
    model.description()             # polynomial, poles, zeros, modes (a dict)
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any, Mapping

import numpy as np

from actuator.hydraulic_actuator import HydraulicActuatorParameters
from controller.feedback_controller import THESIS_GAINS, sensor_gains, thesis_gains
from controller.skyhook_controller import SkyhookController, SkyhookParameters
from controller.state_feedback_controller import StateFeedbackController, StateFeedbackParameters
from cosim.analysis.defaults import SHIPPED_READING
from cosim.errors import ConfigurationError, ParameterError
from cosim.runtime.parameters import parameter_values
from fmu_runtime.declarations import SLUG, from_fmi_values
from plant.quarter_car import contact_matrices

# Closed-loop outputs, in row order of LinearModel.c / .d.
OUTPUTS = ("wheel.z", "wheel.v", "wheel.a", "body.z", "body.v", "body.a", "suspension.deflection", "actuator.force")
STATES = ("wheel.z", "wheel.v", "body.z", "body.v", "actuator.force")
# The model each instance runs in the thesis's loop (SystemStructure.ssd), where none is given.
THESIS_MODELS = {"road": "RoadProfile", "plant": "QuarterCar", "actuator": "LinearActuator",
                 "controller": "FeedbackController"}

@dataclass(frozen=True)
class ReferenceModel:
    """One reading of the ch. IV reference model eq. 4.43, X2/X0 with unit DC gain (SPEC 5.7)."""

    name: str
    numerator: tuple[float, ...]
    denominator: tuple[float, ...]
    summary: str

    def response(self, omega: np.ndarray) -> np.ndarray:
        """X2/X0 at ``omega`` [rad/s]."""
        s = 1j * np.asarray(omega, dtype=float)
        return np.polyval(self.numerator, s) / np.polyval(self.denominator, s)

    def zeros(self) -> list[complex]:
        return _sorted_roots(np.asarray(self.numerator))

    def transfer_function(self):
        """As a python-control TransferFunction."""
        import control

        return control.tf(list(self.numerator), list(self.denominator))


_EQ_4_43_DENOMINATOR = (1.0, 130.5, 7784.0, 147000.0, 1051000.0, 2400000.0)
# eq. 4.43 prints (s^2 + 1205 s + 3200) / (s^5 + ... + 2400000): DC gain 1/750. Its two readings:
REFERENCE_MODELS = {
    "constant": ReferenceModel("constant", (1.0, 1205.0, 2400000.0), _EQ_4_43_DENOMINATOR,
                               "the numerator's constant 3200 read as 2400000"),
    "scaled": ReferenceModel("scaled", (750.0, 750.0 * 1205.0, 750.0 * 3200.0), _EQ_4_43_DENOMINATOR,
                             "the printed model scaled by 750"),
}


@dataclass(frozen=True)
class LinearParameters:
    """The parameters of the linear loop, SI, with their ``instance.variable`` names."""

    wheel_mass: float  # plant.wheel.mass, M1 [kg]
    body_mass: float  # plant.body.mass, M2 [kg]
    spring: float  # plant.spring.stiffness, K2 [N/m]
    damper: float  # plant.damper.damping, B [N s/m]
    tire: float  # plant.tire.stiffness, K1 [N/m]
    time_constant: float  # actuator.time_constant, tau [s]
    damping: float  # actuator.damping, C1 [N s/m]
    gain: float  # actuator.gain, G [N/A]
    c2: float  # controller.gain.wheel_acceleration [N s2/m]
    c3: float  # controller.gain.wheel_velocity [N s/m]
    c4: float  # controller.gain.body_acceleration [N s2/m]
    c5: float  # controller.gain.body_velocity [N s/m]
    c6: float  # controller.gain.deflection [N/m]
    actuator_gain: float  # controller.actuator_gain, G_nom [N/A]


NAMES = {
    "wheel_mass": "plant.wheel.mass", "body_mass": "plant.body.mass", "spring": "plant.spring.stiffness",
    "damper": "plant.damper.damping", "tire": "plant.tire.stiffness", "time_constant": "actuator.time_constant",
    "damping": "actuator.damping", "gain": "actuator.gain", "c2": "controller.gain.wheel_acceleration",
    "c3": "controller.gain.wheel_velocity", "c4": "controller.gain.body_acceleration",
    "c5": "controller.gain.body_velocity", "c6": "controller.gain.deflection",
    "actuator_gain": "controller.actuator_gain",
}

# The thesis's symbols and the factor from SI to thesis units (lb, ft, slug, s).
THESIS_SYMBOLS = {"time_constant": ("tau", "s", 1.0), "damping": ("C1", "lb s/ft", SLUG),
                  "c2": ("C2", "lb s2/ft", SLUG), "c3": ("C3", "lb s/ft", SLUG), "c4": ("C4", "lb s2/ft", SLUG),
                  "c5": ("C5", "lb s/ft", SLUG), "c6": ("C6", "lb/ft", SLUG)}
# thesis symbol -> (LinearParameters field, factor to SI)
SYMBOL_FIELDS = {symbol: (field, factor) for field, (symbol, _, factor) in THESIS_SYMBOLS.items()}


@dataclass(frozen=True)
class LinearModel:
    """x' = a x + b x0, y = c x + d x0 with the states STATES and outputs OUTPUTS."""

    parameters: LinearParameters
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray

    @classmethod
    def of(cls, system, configuration: str | None = None, overrides: Mapping[str, Any] | None = None) -> "LinearModel":
        """The loop of ``configuration`` (with ``overrides``) of the loaded ``system``, its laws read
        from the FMUs it runs."""
        return cls.from_values(parameter_values(system, configuration, overrides),
                               system.for_configuration(configuration).models())

    @classmethod
    def from_values(cls, values: Mapping[str, Any], models: Mapping[str, str] = THESIS_MODELS) -> "LinearModel":
        """Build the loop from ``instance.variable`` values (as in the SSP's parameter sets) of the
        FMUs ``models`` ({instance: model name}, as System.models gives them).

        Raises:
            ConfigurationError: for a controller or actuator the linear analysis does not know, a
                law that is not linear, or a parameter that is missing or not a positive mass,
                stiffness or time constant.
        """
        if models.get("plant", "QuarterCar") != "QuarterCar":
            raise ConfigurationError(f"the linear analysis is of the quarter car; this configuration's plant is "
                                     f"{models['plant']} (the whole car's loop: cosim.analysis.full_car_linear, as describe shows it)")
        law = models.get("controller", "")
        if law == "FeedbackController":
            values = _with_hydraulic_linearisation(values, models)
            missing = [qualified for qualified in NAMES.values() if qualified not in values]
            if missing:
                raise ConfigurationError("the linear analysis needs the parameters of QuarterCar, the actuator and "
                                         f"FeedbackController; missing: {', '.join(missing)}")
            return cls.from_parameters(LinearParameters(**{field: float(values[qualified])
                                                           for field, qualified in NAMES.items()}))
        plant = cls.plant_parameters(values, models)  # another linear law: its C2..C6 on G_nom = G
        try:
            gains = thesis_gains(_law_gains(law, values), plant.gain)
        except ValueError as error:
            raise ConfigurationError(f"controller ({law}): {error}") from None
        return cls.from_parameters(replace(plant, **gains))

    @staticmethod
    def plant_parameters(values: Mapping[str, Any], models: Mapping[str, str] = THESIS_MODELS) -> LinearParameters:
        """The plant's and actuator's parameters of ``values``, with no feedback (C2..C6 = 0,
        G_nom = G): what a design starts from.

        Raises:
            ConfigurationError: when a parameter of the plant or the actuator is missing.
        """
        values = _with_hydraulic_linearisation(values, models)
        names = {field: qualified for field, qualified in NAMES.items() if not qualified.startswith("controller.")}
        missing = [qualified for qualified in names.values() if qualified not in values]
        if missing:
            raise ConfigurationError(f"the linear analysis needs the parameters of QuarterCar and LinearActuator; "
                                     f"missing: {', '.join(missing)}")
        given = {field: float(values[qualified]) for field, qualified in names.items()}
        return LinearParameters(**given, **dict.fromkeys(THESIS_GAINS, 0.0), actuator_gain=given["gain"])

    @classmethod
    def from_parameters(cls, p: LinearParameters) -> "LinearModel":
        """Build the loop from checked parameters (positive masses, tire, tau and G_nom)."""
        for field in ("wheel_mass", "body_mass", "tire", "time_constant", "actuator_gain"):
            if not getattr(p, field) > 0:
                raise ConfigurationError(f"{NAMES[field]} = {getattr(p, field)!r}: expected a positive number")
        return cls(p, *_closed_loop(p))

    def with_thesis_values(self, **thesis_values: float) -> "LinearModel":
        """The same loop with some of tau, C1..C6 replaced, given in thesis units (the
        optimiser's inner loop: the parameters are replaced, not rebuilt from names)."""
        changes = {}
        for symbol, value in thesis_values.items():
            field, factor = SYMBOL_FIELDS[symbol]
            changes[field] = value * factor
        return LinearModel.from_parameters(replace(self.parameters, **changes))

    def thesis_values(self) -> dict[str, float]:
        """tau, C1..C6 in the thesis's units."""
        return {symbol: getattr(self.parameters, field) / factor
                for field, (symbol, _, factor) in THESIS_SYMBOLS.items()}

    def response(self, output: str, omega: np.ndarray) -> np.ndarray:
        """The complex frequency response output/X0 at ``omega`` [rad/s]."""
        row = OUTPUTS.index(output)
        s = 1j * np.asarray(omega, dtype=float)
        identity = np.eye(len(STATES))
        columns = np.broadcast_to(self.b[:, None], (s.size, len(STATES), 1))
        solved = np.linalg.solve(s[:, None, None] * identity - self.a, columns)[..., 0]
        return solved @ self.c[row] + self.d[row]

    def body_response(self, omega: np.ndarray) -> np.ndarray:
        """X2/X0 at ``omega`` [rad/s]."""
        return self.response("body.z", omega)

    def wheel_response(self, omega: np.ndarray) -> np.ndarray:
        """X1/X0 at ``omega`` [rad/s]."""
        return self.response("wheel.z", omega)

    def state_space(self):
        """The loop as a python-control StateSpace (input road_z, outputs as OUTPUTS with '_')."""
        import control

        return control.ss(self.a, self.b[:, None], self.c, self.d[:, None], inputs=["road_z"],
                          outputs=[name.replace(".", "_") for name in OUTPUTS],
                          states=[name.replace(".", "_") for name in STATES])

    def body_transfer_function(self):
        """X2/X0 as a python-control TransferFunction, with cancelling pole-zero pairs removed.

        The passive car's actuator carries no force, so its lag pole cancels and the
        fourth-order eq. 2.4 remains; any active loop keeps the fifth order of eq. 4.21.
        """
        import control

        row = OUTPUTS.index("body.z")
        system = control.ss(self.a, self.b[:, None], self.c[row:row + 1], self.d[row:row + 1, None])
        transfer = control.tf(system).minreal(tol=1e-7)
        # The conversion leaves rounding residue (~1e-12 relative) in place of absent leading terms
        # of the numerator; left there, SciPy's tf2zpk (python-control's poles) warns that the
        # numerator is "badly conditioned" and trims it itself.
        numerator = np.atleast_1d(np.squeeze(transfer.num[0][0]))
        numerator = numerator[np.argmax(np.abs(numerator) > 1e-9 * np.max(np.abs(numerator))):]
        return control.tf(list(numerator), list(np.atleast_1d(np.squeeze(transfer.den[0][0]))))

    def description(self) -> dict[str, Any]:
        """The thesis's "system description": polynomials, poles, zeros, modes, static gain
        (computed once per model; do not change the returned dict)."""
        return self._description

    @cached_property
    def _description(self) -> dict[str, Any]:
        transfer = self.body_transfer_function()
        numerator = np.atleast_1d(np.squeeze(transfer.num[0][0]))
        denominator = np.atleast_1d(np.squeeze(transfer.den[0][0]))
        numerator = numerator / denominator[0]
        denominator = denominator / denominator[0]
        # Scale to the thesis's form: the leading coefficient is M1 M2 (tau for the active loop).
        p = self.parameters
        leading = p.wheel_mass * p.body_mass * (p.time_constant if denominator.size == 6 else 1.0)
        modes = _modes(transfer)
        poles = [complex(mode["real"], mode["imag"]) for mode in modes]
        zeros = _sorted_roots(numerator)
        return {
            "order": int(denominator.size - 1),
            "characteristic_polynomial_si": list(leading * denominator),
            "characteristic_polynomial_thesis": list(leading * denominator / SLUG ** 2),
            "numerator_si": list(leading * numerator),
            "numerator_thesis": list(leading * numerator / SLUG ** 2),
            "poles": poles,
            "zeros": zeros,
            "modes": modes,
            "static_gain": float(np.real(self.body_response(np.array([0.0]))[0])),
            "wheel_static_gain": float(np.real(self.wheel_response(np.array([0.0]))[0])),
        }

    def low_frequency_mode(self) -> dict[str, float]:
        """The body mode: the quadratic factor of the two poles nearest the origin.

        For a complex pair these are its natural frequency and damping ratio; for two
        real poles p1, p2 the equivalent wn = sqrt(p1 p2), zeta = -(p1 + p2) / (2 wn)
        (overdamped when above 1), as the thesis's eq. 4.42 approximates the loop.
        """
        first, second = self.description()["poles"][:2]
        natural = float(np.sqrt(abs(first * second)))
        return {"natural_frequency": natural, "damping_ratio": float(-(first + second).real / (2.0 * natural))}

    def peaks(self, high_band: float = 30.0) -> dict[str, tuple[float, float] | None]:
        """(dB, rad/s) of: the largest |X2/X0| over 0.1-1000 rad/s; the largest local maximum of
        |X2/X0| from ``high_band`` to 300 rad/s (the wheel-hop resonance; None when |X2/X0|
        only falls there); the largest |X1/X0|."""
        omega = np.logspace(-1, 3, 8001)
        body, wheel = decibels(self.body_response(omega)), decibels(self.wheel_response(omega))
        inside = (omega >= high_band) & (omega <= 300.0)
        local = np.flatnonzero(inside[1:-1] & (body[1:-1] > body[:-2]) & (body[1:-1] > body[2:])) + 1
        hop = max(local, key=lambda i: body[i]) if local.size else None
        at = lambda values, i: (float(values[i]), float(omega[i]))  # noqa: E731
        return {"body": at(body, int(np.argmax(body))), "hop": None if hop is None else at(body, hop),
                "wheel": at(wheel, int(np.argmax(wheel)))}

    def slowest_decay_rate(self) -> float:
        """The smallest -Re(pole) of the loop [1/s]: how fast transients die out."""
        return float(-np.max(np.linalg.eigvals(self.a).real))


# The controller laws other than FeedbackController that the linear loop takes, by model name:
# their parameters and core (each core gives its gains on the sensors, or None if not linear).
_LAWS = {"SkyhookController": (SkyhookParameters, SkyhookController),
         "StateFeedbackController": (StateFeedbackParameters, StateFeedbackController)}


def actuator_loop(values: Mapping[str, Any], models: Mapping[str, str]) -> tuple[float, float, float]:
    """The actuator's tau [s], C1 [N s/m] and G [N/A] (a HydraulicActuator's centre linearisation)
    from the ``actuator.*`` values of one wheel station.

    Raises:
        ConfigurationError: an actuator the linear analysis does not know, a missing parameter, tau <= 0.
    """
    values = _with_hydraulic_linearisation(values, models)
    missing = [q for f, q in NAMES.items() if q.startswith("actuator.") and q not in values]
    if missing:
        raise ConfigurationError(f"the linear analysis needs the parameters of the actuator; missing: "
                                 f"{', '.join(missing)}")
    tau, damping, gain = (float(values[f"actuator.{name}"]) for name in ("time_constant", "damping", "gain"))
    if not tau > 0:
        raise ConfigurationError(f"actuator.time_constant = {tau!r}: expected a positive number")
    return tau, damping, gain


def corner_loop(values: Mapping[str, Any], models: Mapping[str, str]) -> tuple[float, float, float, tuple[float, ...]]:
    """The actuator's tau [s], C1 [N s/m] and G [N/A] (:func:`actuator_loop`) and the controller
    law's gains on the sensors [A per unit, SENSORS order], from the ``actuator.*`` and
    ``controller.*`` values of one wheel station: what the whole car's linear loop takes at each
    corner that has its own controller.

    Raises:
        ConfigurationError: as :meth:`LinearModel.from_values`.
    """
    tau, damping, gain = actuator_loop(values, models)
    law = models.get("controller", "")
    if law == "FeedbackController":
        missing = [q for f, q in NAMES.items() if q.startswith("controller.") and q not in values]
        if missing:
            raise ConfigurationError(f"the linear analysis needs the parameters of the controller; missing: "
                                     f"{', '.join(missing)}")
        nominal = float(values["controller.actuator_gain"])
        if not nominal > 0:
            raise ConfigurationError(f"controller.actuator_gain = {nominal!r}: expected a positive number")
        gains = sensor_gains(*(float(values[NAMES[c]]) for c in THESIS_GAINS), nominal)
    else:
        gains = _law_gains(law, values)
    return tau, damping, gain, tuple(gains)


def _law_gains(law: str, values: Mapping[str, Any]) -> tuple[float, ...]:
    """The sensor gains (A per unit, SENSORS order) of the controller ``law`` with the
    ``controller.*`` parameters of ``values``.

    Raises:
        ConfigurationError: a law the linear analysis does not know, an invalid parameter, or a law
            that is not linear (semi-active skyhook).
    """
    if law not in _LAWS:
        raise ConfigurationError(f"controller {law or '(none)'}: the linear analysis knows FeedbackController, "
                                 f"{', '.join(_LAWS)}")
    parameters_class, core = _LAWS[law]
    given = {key[len("controller."):]: value for key, value in values.items() if key.startswith("controller.")}
    try:
        gains = core(from_fmi_values(parameters_class, given, "controller")).sensor_gains()
    except ParameterError as error:
        raise ConfigurationError(str(error)) from None
    if gains is None:
        settings = ", ".join(f"{k} = {v!r}" for k, v in given.items() if isinstance(v, str))
        raise ConfigurationError(f"controller: the {core.__name__} with these parameters is not linear "
                                 f"({settings}); the linear analysis needs a linear law")
    return gains


def _with_hydraulic_linearisation(values: Mapping[str, Any], models: Mapping[str, str]) -> Mapping[str, Any]:
    """For a HydraulicActuator, add the tau, C1 and G of its centre linearisation.

    Raises:
        ConfigurationError: for an actuator the linear analysis does not know, or invalid parameters.
    """
    actuator = models.get("actuator", "")
    if actuator == "LinearActuator":
        return values
    if actuator != "HydraulicActuator":
        raise ConfigurationError(f"actuator {actuator or '(none)'}: the linear analysis knows LinearActuator and "
                                 "HydraulicActuator")
    given = {key[len("actuator."):]: value for key, value in values.items() if key.startswith("actuator.")}
    try:
        linear = from_fmi_values(HydraulicActuatorParameters, given, "actuator").linearised()
    except ParameterError as error:
        raise ConfigurationError(str(error)) from None
    return {**values, "actuator.time_constant": linear["time_constant"], "actuator.damping": linear["damping"],
            "actuator.gain": linear["gain"]}


def _closed_loop(p: LinearParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Join plant, actuator and controller: (a, b, c, d) of the closed loop."""
    # Plant, eq. 4.40 and 4.41, as the QuarterCar FMU steps it: states [x1, v1, x2, v2], inputs [x0, F].
    a_plant, b_plant = contact_matrices(p.wheel_mass, p.body_mass, p.tire, p.spring, p.damper)
    c_plant = np.vstack([np.eye(4)[:2], a_plant[1], np.eye(4)[2:], a_plant[3]])  # x1 v1 a1 x2 v2 a2
    d_plant = np.vstack([np.zeros((2, 2)), b_plant[1], np.zeros((2, 2)), b_plant[3]])
    # Controller, eq. 4.20, on the plant outputs [x1, v1, a1, x2, v2, a2].
    k = np.array(sensor_gains(p.c2, p.c3, p.c4, p.c5, p.c6, p.actuator_gain))
    # Actuator, eq. 4.4: tau F' = -F - C1 (v2 - v1) + G i, with i = k (c x + d [x0, F]).
    stroke_velocity = np.array([0.0, -1.0, 0.0, 1.0])
    tau = p.time_constant
    a = np.zeros((5, 5))
    a[:4, :4], a[:4, 4] = a_plant, b_plant[:, 1]
    a[4, :4] = (-p.damping * stroke_velocity + p.gain * k @ c_plant) / tau
    a[4, 4] = (-1.0 + p.gain * k @ d_plant[:, 1]) / tau
    b = np.concatenate([b_plant[:, 0], [p.gain * k @ d_plant[:, 0] / tau]])
    c = np.zeros((len(OUTPUTS), 5))
    c[:6, :4], c[:6, 4] = c_plant, d_plant[:, 1]
    c[6, :4] = [-1.0, 0.0, 1.0, 0.0]  # Y = x2 - x1
    c[7, 4] = 1.0
    d = np.concatenate([d_plant[:, 0], [0.0, 0.0]])
    return a, b, c, d


def reference_model(reading: str = SHIPPED_READING) -> ReferenceModel:
    """The reference model eq. 4.43 in ``reading`` (a key of REFERENCE_MODELS)."""
    try:
        return REFERENCE_MODELS[reading]
    except KeyError:
        raise ConfigurationError(f"unknown reading {reading!r} of eq. 4.43: expected one of "
                                 f"{', '.join(REFERENCE_MODELS)}") from None


def reference_response(omega: np.ndarray, reading: str = SHIPPED_READING) -> np.ndarray:
    """The reference model's X2/X0 at ``omega`` [rad/s]."""
    return reference_model(reading).response(omega)


def _sorted_roots(coefficients: np.ndarray) -> list[complex]:
    roots = np.roots(coefficients) if coefficients.size > 1 else np.array([])
    roots = [complex(r.real, 0.0 if abs(r.imag) < 1e-9 * max(1.0, abs(r)) else r.imag) for r in roots]
    return sorted(roots, key=lambda r: (abs(r), -r.imag))


def _modes(transfer) -> list[dict[str, float]]:
    """Each pole of ``transfer`` with its natural frequency and damping ratio (python-control's
    damp), in the order of _sorted_roots, a pole's imaginary part of rounding residue set to 0."""
    import control

    natural, damping, poles = control.damp(transfer, doprint=False)
    modes = []
    for wn, zeta, pole in zip(natural, damping, poles):
        pole = complex(pole)
        imag = 0.0 if abs(pole.imag) < 1e-9 * max(1.0, abs(pole)) else pole.imag
        modes.append({"real": pole.real, "imag": imag, "natural_frequency": float(wn),
                      "damping_ratio": float(zeta) if wn > 0 else 1.0})
    return sorted(modes, key=lambda mode: (mode["natural_frequency"], -mode["imag"]))


def decibels(value: np.ndarray) -> np.ndarray:
    """20 log10 |value|."""
    return 20.0 * np.log10(np.abs(value))
