"""Parameter values of a run: a configuration's, then the caller's overrides, checked against
the FMUs' declarations before anything runs."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from cosim.errors import ConfigurationError
from cosim.runtime.full_car_instances import PLANT, ROAD
from cosim.runtime.system import System, expected_type, typed_value
from fmu_runtime.declarations import FMI_INTEGER_MAX, FMI_INTEGER_MIN


def resolve_parameters(system: System, configuration: str | None = None,
                       overrides: Mapping[str, Any] | None = None) -> dict[str, dict[str, Any]]:
    """Parameter values per instance: the configuration, then ``overrides``.

    ``overrides`` maps ``instance.variable`` to a value or to its text (as given on the
    command line); text is converted to the variable's FMI type.

    Raises:
        ConfigurationError: for a name that is not a parameter of the system (listing
            the known ones) or a value that does not convert.
    """
    system = system.for_configuration(configuration)
    values = system.configuration_values(configuration)
    unknown, mistyped = [], []
    for instance, parameters in values.items():
        variables = system.components[instance].variables
        for name, value in parameters.items():
            variable = variables.get(name)
            if variable is None or variable.causality != "parameter":
                unknown.append(f"{instance}.{name}")
            elif _type_problem(variable.type, value):
                mistyped.append(f"{instance}.{name} = {value!r}: expected {expected_type(variable.type)}")
    label = f"configuration {configuration or '(SSD bindings)'}"
    problems = ([f"{label} names unknown parameters {', '.join(unknown)}; known: "
                 f"{', '.join(system.parameter_names())}"] if unknown else []) + [f"{label}: {m}" for m in mistyped]
    if problems:
        raise ConfigurationError("\n".join(problems), tuple(problems))
    for qualified, value in (overrides or {}).items():
        instance, _, name = qualified.partition(".")
        component = system.components.get(instance)
        variable = component.variables.get(name) if component else None
        if variable is None or variable.causality != "parameter":
            raise ConfigurationError(f"unknown parameter {qualified!r}; known: {', '.join(system.parameter_names())}")
        value = typed_value(variable.type, value, qualified)
        if variable.type == "Integer" and isinstance(value, (float, np.floating)) and float(value).is_integer():
            value = int(value)  # 2.0 for an Integer: the number meant
        if _type_problem(variable.type, value):
            raise ConfigurationError(f"{qualified} = {value!r}: expected {expected_type(variable.type)}")
        values[instance][name] = value
    _road_follows_the_car(system, values)
    return values


# the two-track road's parameters that are the car's geometry: each the sum of these of the FullCar's
ROAD_FOLLOWS = {"wheelbase": ("cg.front", "cg.rear"), "track.front": ("track.front",), "track.rear": ("track.rear",)}
ROAD_GEOMETRY = tuple(ROAD_FOLLOWS)


def _is_the_whole_car(system: System) -> bool:
    """Whether ``system`` (one configuration's) is the FullCar on the TwoTrackRoad."""
    road, plant = system.components.get(ROAD), system.components.get(PLANT)
    return road is not None and plant is not None and plant.model == "FullCar" and road.model == "TwoTrackRoad"


def road_follows_the_car(system: System, configuration: str | None) -> dict[str, tuple[str, ...]]:
    """The road's geometry parameters that follow the car in ``configuration`` (its parameter set
    does not give them), each with the car's parameters whose sum it is: {} but for the whole car."""
    system = system.for_configuration(configuration)
    if not _is_the_whole_car(system):
        return {}
    given = system.configuration_values(configuration).get(ROAD, {})
    return {name: sources for name, sources in ROAD_FOLLOWS.items() if name not in given}


def _road_follows_the_car(system: System, values: dict[str, dict[str, Any]]) -> None:
    """The whole car's two-track road takes its wheelbase (cg.front + cg.rear) and its tracks
    (track.front, track.rear) from the car's parameters in effect, unless its parameter set or an
    override gives them: a car whose centre of gravity moves keeps its rear wheels on the front
    wheels' road, and each axle's wheels run where its track puts them."""
    if not _is_the_whole_car(system):
        return
    car = instance_values(system, qualified({PLANT: values.get(PLANT, {})}), PLANT)
    derived = {name: sum(float(car[source]) for source in sources) for name, sources in ROAD_FOLLOWS.items()}
    given = values.setdefault(ROAD, {})
    for name, value in derived.items():
        given.setdefault(name, value)


def _type_problem(kind: str, value: Any) -> bool:
    """True if ``value`` is not of FMI type ``kind`` (an integer is a Real too)."""
    if kind == "Boolean":
        return not isinstance(value, (bool, np.bool_))
    if kind == "String":
        return not isinstance(value, str)
    numeric = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
    return not numeric or (kind == "Integer" and not (isinstance(value, (int, np.integer))
                                                      and FMI_INTEGER_MIN <= value <= FMI_INTEGER_MAX))


def parameter_values(system: System, configuration: str | None = None,
                     overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The resolved parameters as one mapping ``instance.variable`` -> value."""
    return qualified(resolve_parameters(system, configuration, overrides))


def qualified(parameters: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """Parameters per instance (as resolve_parameters gives them) as one mapping ``instance.variable`` -> value."""
    return {f"{instance}.{name}": value for instance, values in parameters.items() for name, value in values.items()}


def instance_values(system, values: Mapping[str, Any], instance: str) -> dict[str, Any]:
    """Every parameter of ``instance`` without its prefix: the configuration's ``values`` where it
    binds one, its FMU's start value where it does not."""
    component = system.components[instance]
    given = {name: typed_value(v.type, v.start, f"{instance}.{name}") for name, v in component.variables.items()
             if v.causality == "parameter" and v.start is not None}
    prefix = f"{instance}."
    given.update({k[len(prefix):]: v for k, v in values.items() if k.startswith(prefix)})
    return given
