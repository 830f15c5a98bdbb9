"""Declarations of connectors and parameters, shared by model cores and FMU wrappers.

A component declares each of its variables once, as a :class:`Variable`: FMI name,
SI unit, description, physical bounds and (for outputs) which inputs it depends on
directly. The core validates its parameters from these declarations, the FMU wrapper
registers its FMI variables from them and the model description is generated from
them, so code, checks and modelDescription.xml cannot disagree.

Names: the suspension travel Y = x2 - x1 is *travel* in every new name (metrics, gains, reports);
the connectors keep the names of the interface contract, the plant's ``suspension.deflection`` and
``suspension.velocity`` and the actuator's ``stroke.velocity`` (the thesis's "stroke" is the same Y).

This module is bundled into every FMU: it imports nothing but the standard library.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
from dataclasses import dataclass
from typing import Any, Iterable, Mapping

from fmu_runtime.errors import ParameterError

INPUT, OUTPUT, PARAMETER = "input", "output", "parameter"
FMI_INTEGER_MIN, FMI_INTEGER_MAX = -2 ** 31, 2 ** 31 - 1  # fmi2Integer is a 32-bit int

# SI base-unit exponents of every unit used in the project (FMI 2.0 BaseUnit).
BASE_UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "m/s3": {"m": 1, "s": -3},
    "m/s4": {"m": 1, "s": -4},
    "s": {"s": 1},
    "kg": {"kg": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/s": {"kg": 1, "m": 1, "s": -3},
    "N/s2": {"kg": 1, "m": 1, "s": -4},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N.s2/m": {"kg": 1},
    "A": {"A": 1},
    "A/s": {"A": 1, "s": -1},
    "A/s2": {"A": 1, "s": -2},
    "N/A": {"kg": 1, "m": 1, "s": -2, "A": -1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "kg.m2": {"kg": 1, "m": 2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "m2": {"m": 2},
    "m3": {"m": 3},
    "m3/s": {"m": 3, "s": -1},
    "kg/m3": {"kg": 1, "m": -3},
    "m/A": {"m": 1, "A": -1},
    "m3/(s.Pa)": {"kg": -1, "m": 4, "s": 1},
    "A/m": {"A": 1, "m": -1},
    "A.s/m": {"A": 1, "s": 1, "m": -1},
    "A/N": {"A": 1, "kg": -1, "m": -1, "s": 2},
    "1/m": {"m": -1},
    "N.s/rad": {"kg": 1, "m": 1, "s": -1, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
}

# One of each of the thesis's units, in SI (SPEC section 2): ``20 * SLUG`` is in kg.
SLUG = 14.5939029  # kg
LBF = 4.44822162  # N
INCH = 0.0254  # m
LBF_PER_FT = 14.5939029  # N/m; also lb s/ft in N s/m and lb s^2/ft in N s^2/m
LBF_PER_MA = 4448.22162  # N/A

# The thesis's units, offered as display units: display value = factor * SI value.
DISPLAY_UNITS: dict[str, tuple[tuple[str, float], ...]] = {
    "m": (("in", 1 / INCH), ("mm", 1000.0)),
    "m/s": (("in/s", 1 / INCH), ("km/h", 3.6)),
    "m/s2": (("in/s2", 1 / INCH),),
    "kg": (("slug", 1 / SLUG),),
    "N": (("lbf", 1 / LBF),),
    "N/m": (("lbf/ft", 1 / LBF_PER_FT),),
    "N.s/m": (("lbf.s/ft", 1 / LBF_PER_FT),),
    "N.s2/m": (("lbf.s2/ft", 1 / LBF_PER_FT),),
    "A": (("mA", 1000.0),),
    "N/A": (("lbf/mA", 1 / LBF_PER_MA),),
    "s": (("ms", 1000.0),),
    "Pa": (("MPa", 1e-6), ("psi", 1 / 6894.757293168)),
    "m2": (("in2", 1 / INCH ** 2),),
    "m3": (("in3", 1 / INCH ** 3), ("l", 1000.0)),
    "m3/s": (("l/min", 60000.0), ("in3/s", 1 / INCH ** 3)),
    "m/A": (("in/mA", 1 / (INCH * 1000.0)),),
}


@dataclass(frozen=True)
class Variable:
    """One FMI variable of a component.

    Attributes:
        name: FMI name, the connector contract (``body.a``, ``gain.deflection``).
        causality: ``input``, ``output`` or ``parameter``.
        unit: SI unit, a key of :data:`BASE_UNITS` (``""`` for String/Boolean; ``"1"`` for an
            Integer, whose model description carries no unit).
        description: what the variable is, with the thesis symbol where there is one.
        start: start value (parameters: the default; inputs: the value until set); its Python
            type is the FMI type: float Real, int Integer, bool Boolean, str String.
        minimum, maximum: physical bounds of a parameter.
        exclusive: the bounds themselves are not allowed (a mass must be > 0).
        depends_on: for an output, the inputs it depends on directly (feed-through).
        choices: for a String parameter, the allowed values.
        derivatives: for an output, the outputs that are its first and second time
            derivatives (``wheel.z``: ``wheel.v``, ``wheel.a``); by default ``der(name)``
            and ``der(der(name))`` where the component declares them.
        display: the display unit, one of :data:`DISPLAY_UNITS` of ``unit``; None (the default)
            for the thesis's unit where it has one, ``""`` for the SI unit itself (a road's
            length in m, not in inches).
    """

    name: str
    causality: str
    unit: str = "1"
    description: str = ""
    start: Any = 0.0
    minimum: float = -math.inf
    maximum: float = math.inf
    exclusive: bool = False
    depends_on: tuple[str, ...] = ()
    choices: tuple[str, ...] = ()
    derivatives: tuple[str, ...] = ()
    display: str | None = None

    def __post_init__(self):
        if self.display and self.display not in dict(DISPLAY_UNITS.get(self.unit, ())):
            raise ValueError(f"{self.name}: no display unit {self.display!r} for {self.unit}")

    @property
    def internal(self) -> bool:
        """A derivative variable ``der(x)``: reached through FMI's derivative functions, not
        listed in the model description."""
        return self.name.startswith("der(")

    @property
    def kind(self) -> str:
        """FMI type name: ``Real``, ``Integer``, ``Boolean`` or ``String``."""
        if isinstance(self.start, bool):
            return "Boolean"
        if isinstance(self.start, int):
            return "Integer"
        if isinstance(self.start, str):
            return "String"
        return "Real"

    @property
    def display_unit(self) -> str | None:
        """The unit a tool shows this quantity in: the declared one, else the thesis's, if any."""
        if self.display is not None:
            return self.display or None
        units = DISPLAY_UNITS.get(self.unit)
        return units[0][0] if units else None

    def allowed(self) -> str:
        """The allowed range or set of values, as written in error messages."""
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "Integer":
            return f"a whole number in [{_fmt(self.minimum, '')}, {_fmt(self.maximum, '')}]"
        if self.kind != "Real":
            return f"a {self.kind}"
        low, high = ("(", ")") if self.exclusive else ("[", "]")
        return f"a finite number in {low}{_fmt(self.minimum)}, {_fmt(self.maximum)}{high} {self.unit}"

    def problem(self, value: Any) -> str | None:
        """Why ``value`` is not valid for this variable, or None if it is."""
        if self.choices:
            return None if value in self.choices else self.allowed()
        if self.kind not in ("Real", "Integer"):
            return None
        if not _is_number(value) or not math.isfinite(value):
            return self.allowed()
        if self.kind == "Integer" and value != int(value):
            return self.allowed()
        if self.exclusive:
            inside = self.minimum < value < self.maximum
        else:
            inside = self.minimum <= value <= self.maximum
        return None if inside else self.allowed()


# -- derivative variables ---------------------------------------------------------------------
#
# Next to each input x a component declares ``der(x)`` and ``der(der(x))``, and next to some
# outputs y their derivatives ``der(y)``, ``der(der(y))`` (the nested form of FMI's derivative
# notation). They are internal variables: the model description does not list them, and a
# host reaches them through FMI 2.0's fmi2SetRealInputDerivatives and
# fmi2GetRealOutputDerivatives, which the FMU's front library maps to them
# (``resources/derivatives.txt``). Over a communication step the component takes the input as
# the Taylor polynomial x + der(x) s + der(der(x)) s^2 / 2 of the time s since the step began;
# derivatives never set stay 0: the input is held.

DERIVATIVE_ORDER = 2  # the highest derivative a component accepts next to an input
_DERIVATIVE = re.compile(r"^der\((?P<inner>.+)\)$")


def derivative_name(name: str, order: int = 1) -> str:
    """``der(name)``, ``der(der(name))``, ... for ``order`` 1, 2, ..."""
    for _ in range(order):
        name = f"der({name})"
    return name


def parse_derivative(name: str) -> tuple[str, int] | None:
    """(base name, order) of a derivative variable's name, None for any other name."""
    order = 0
    while match := _DERIVATIVE.match(name):
        name, order = match["inner"], order + 1
    return (name, order) if order else None


def rate_unit(unit: str, order: int = 1) -> str:
    """The unit of the ``order``-th time derivative of a quantity in ``unit``."""
    exponents = dict(BASE_UNITS[unit])
    exponents["s"] = exponents.get("s", 0) - order
    exponents = {k: v for k, v in exponents.items() if v}
    for name, base in BASE_UNITS.items():
        if base == exponents:
            return name
    raise KeyError(f"no unit for the derivative {order} of {unit}")


def with_derivatives(inputs: Iterable[Variable], order: int = DERIVATIVE_ORDER) -> tuple[Variable, ...]:
    """The inputs, each followed by its derivative inputs ``der(x)``, ``der(der(x))``, ... up to ``order``."""
    declared = []
    for variable in inputs:
        declared.append(variable)
        for n in range(1, order + 1):
            which = "Rate" if n == 1 else f"Derivative {n}"
            declared.append(Variable(derivative_name(variable.name, n), INPUT, rate_unit(variable.unit, n),
                                     f"{which} of {variable.name} at the start of each step (0 when unconnected: "
                                     f"{variable.name} is held)"))
    return tuple(declared)


def _is_number(value: Any) -> bool:
    """A real number, of Python or numpy: not a bool, not text."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _fmt(bound: float, spec: str = "g") -> str:
    if math.isinf(bound):
        return "inf" if bound > 0 else "-inf"
    return format(bound, spec)


def parameter(name: str, default: Any, unit: str = "1", description: str = "", **bounds: Any):
    """A dataclass field that carries its FMI parameter declaration."""
    declaration = Variable(name, PARAMETER, unit, description, default, **bounds)
    return dataclasses.field(default=default, metadata={"fmi": declaration})


def parameter_declarations(parameters_class: type) -> tuple[Variable, ...]:
    """The FMI declarations of a parameters dataclass, in field order."""
    return tuple(f.metadata["fmi"] for f in dataclasses.fields(parameters_class))


def validate_fields(parameters: Any) -> None:
    """Check every field of a parameters dataclass against its declaration.

    Raises:
        ParameterError: listing every invalid parameter at once.
    """
    problems = []
    for field in dataclasses.fields(parameters):
        declaration: Variable = field.metadata["fmi"]
        value = getattr(parameters, field.name)
        expected = declaration.problem(value)
        if expected is not None:
            problems.append((declaration.name, value, expected))
    if problems:
        raise ParameterError(problems)


def from_fmi_values(parameters_class: type, values: Mapping[str, Any], instance: str = ""):
    """Build a parameters dataclass from FMI-named values (``body.mass`` -> ``body_mass``).

    Raises:
        ParameterError: for an unknown name or an invalid value, naming ``instance.name``.
    """
    by_fmi_name = {f.metadata["fmi"].name: f.name for f in dataclasses.fields(parameters_class)}
    unknown = sorted(set(values) - set(by_fmi_name))
    if unknown:
        raise ParameterError([(name, values[name], "a known parameter: " + ", ".join(by_fmi_name))
                              for name in unknown]).within(instance)
    try:
        return parameters_class(**{by_fmi_name[k]: v for k, v in values.items()})
    except ParameterError as error:
        raise error.within(instance) from None


def parameter_set(parameters: Any) -> dict[str, tuple[Any, str]]:
    """FMI name -> (value, unit) of every parameter of a parameters dataclass, in field order: the
    inverse of :func:`from_fmi_values`, as an SSP parameter set is written from it. Each value has
    the Python type of its FMI type (an Integer an int, a Real a float)."""
    typed = {"Real": float, "Integer": int}
    return {f.metadata["fmi"].name: (typed.get(f.metadata["fmi"].kind, _same)(getattr(parameters, f.name)),
                                     f.metadata["fmi"].unit)
            for f in dataclasses.fields(parameters)}


def _same(value: Any) -> Any:
    return value

