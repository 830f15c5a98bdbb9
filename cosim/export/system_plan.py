"""What the system FMU runs, prepared by the build from the same schedule as the master.

``ActiveSuspensionSystem.fmu`` (cosim.export.system_fmu) carries the component FMUs and, for
every configuration of the SSP and every coupling scheme, a plan: a small text file its C code
reads (``system_plan.c``, which checks every record), so that it never parses XML and runs
exactly the master's calls (cosim.runtime.schedule).
A plan, ``resources/plans/<configuration>/<coupling>.txt``, one record a line::

    fmu INSTANCE FOLDER MODEL_IDENTIFIER GUID      the FMUs, in the master's order
    param INSTANCE R|I|B|S VR VALUE                every parameter's value in the configuration (its
                                                   SSV's, else the FMU's start)
    bind SYSTEM_VR INSTANCE R|I|B|S VR             a system parameter that sets an FMU's
    follow SYSTEM_VR SOURCE_VR...                  a Real parameter that is the sum of others in
                                                   effect unless the host sets it (the whole car's
                                                   road geometry, cosim.runtime.parameters)
    width N                                        the row: time, then the columns
    column SLOT SYSTEM_VR INSTANCE VR              a system output: its row slot and its FMU variable
    jacobi 0|1
    call KIND INSTANCE N VR... ORDER... SLOT...    one call of a communication point (0 get,
                                                   1 set, 2 get derivatives, 3 set derivatives)
    road INPUT_VR Z DZ DDZ V A                     a road output's slots, filled from the
                                                   system's input INPUT_VR when the road is
                                                   external (-1: none); one for each input

There are two system FMUs (:data:`SYSTEMS`): the quarter car's, ``ActiveSuspensionSystem.fmu``,
with the configurations of ``SystemStructure.ssd``'s instances and one road input
(``road.input``), and the whole car's, ``ActiveSuspensionFullCar.fmu``, with every configuration
whose plant is the FullCar (four corner controllers or a central one) and four road inputs
(``road.fl.input``, ...). Each FMU's variables (:func:`system_variables`) are the same for each of
its configurations: its own parameters, the external road's inputs, every output and every
parameter of every component FMU any of its configurations runs, as ``instance.variable``, each
with a value reference of its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim.paths import FULL_CAR_SYSTEM_MODEL, SYSTEM_MODEL
from cosim.runtime.full_car_instances import PLANT
from cosim.runtime.parameters import resolve_parameters, road_follows_the_car
from cosim.runtime.schedule import (EXCHANGED_ORDER, GET, GET_DERIVATIVES, SET, SET_DERIVATIVES, base_name,
                                    derivative_order, per_instance, propagation_schedule)
from cosim.runtime.system import System
from cosim.runtime.couplings import COUPLINGS
from fmu_runtime.declarations import derivative_name

INNER_STEP = 1e-3  # s: the default inner step
ROAD_SOURCES = ("internal", "external")
_KIND = {GET: 0, SET: 1, GET_DERIVATIVES: 2, SET_DERIVATIVES: 3}  # as engine.c numbers them
TYPE_CODES = {"Real": "R", "Integer": "I", "Boolean": "B", "String": "S"}  # as system_fmu.c reads them


@dataclass(frozen=True)
class SystemKind:
    """One system FMU: which configurations it carries and what it says of itself."""

    model: str  # its model identifier, and its file's name
    default: str  # its default configuration
    road_wheels: tuple[str, ...]  # the road's outputs per wheel: "" for RoadProfile's z, "fl." for TwoTrackRoad's fl.z
    summary: str  # what it is, for its model description
    full_car: bool  # carries the configurations whose plant is the FullCar (else SystemStructure.ssd's)

    def road_inputs(self) -> list[tuple[str, str]]:
        """(the system's input, the road's prefix of its wheel: "" or "fl.") for each wheel; the input
        stands for the road's ``<prefix>z``, with ``<prefix>v`` and ``<prefix>a``."""
        return [(f"road.{wheel}input", wheel) for wheel in self.road_wheels]


QUARTER_CAR = SystemKind(SYSTEM_MODEL, "thesis-ch4-optimised", ("",),
                         "The active suspension's road, quarter car, actuator and controller as one FMU", False)
FULL_CAR = SystemKind(FULL_CAR_SYSTEM_MODEL, "full-car-thesis-ch4-optimised", ("fl.", "fr.", "rl.", "rr."),
                      "The whole car as one FMU: its two-track road, the FullCar, and an actuator and a controller "
                      "at each corner (or a central VehicleController)", True)
SYSTEMS = (QUARTER_CAR, FULL_CAR)
DEFAULT_CONFIGURATION = QUARTER_CAR.default


@dataclass(frozen=True)
class SystemVariable:
    """One variable of the system FMU."""

    name: str
    causality: str  # parameter, input or output
    kind: str  # Real, Integer, Boolean or String
    start: Any
    unit: str = ""
    description: str = ""
    instance: str = ""  # the component it stands for ("" for the system's own)
    variable: str = ""  # the component's variable


def system_variables(system: System, kind: SystemKind = QUARTER_CAR) -> list[SystemVariable]:
    """The system FMU's variables, value reference = position: its own parameters, the road's
    inputs, then every component output and parameter of any configuration it carries (start values
    those of its default configuration where it has the variable, else the FMU's own)."""
    configurations = carried(system, kind)
    road = system.for_configuration(kind.default).components["road"]
    inputs = [SystemVariable(name, "input", "Real", 0.0, "m",
                             f"Road elevation under the {wheel[:-1] or 'wheel'} wheel (road.{wheel}z) when road.source "
                             "= external, with its first two derivatives through fmi2SetRealInputDerivatives (held "
                             "where none are set)")
              for name, wheel in kind.road_inputs() if f"{wheel}z" in road.variables]
    own = [
        SystemVariable("configuration", "parameter", "String", kind.default,
                       description="Configuration of the SSP to run: " + ", ".join(configurations)),
        SystemVariable("coupling", "parameter", "String", "taylor2",
                       description="Coupling of the inner FMUs: " + ", ".join(COUPLINGS)),
        SystemVariable("innerStepSize", "parameter", "Real", INNER_STEP, "s",
                       "Inner communication step; a communication step must be a whole number of them"),
        SystemVariable("road.source", "parameter", "String", "internal",
                       description=f"internal: the {road.model} FMU and its road.* parameters; external: the "
                                   f"input{'s' if len(inputs) > 1 else ''} {', '.join(v.name for v in inputs)}, with "
                                   "derivatives where the host sets them"),
        *inputs,
    ]
    defaults = resolve_parameters(system.for_configuration(kind.default), kind.default)
    outputs, parameters = {}, {}
    for variant in (system.for_configuration(c) for c in configurations):
        for component in variant.components.values():
            for name, variable in component.variables.items():
                qualified = f"{component.name}.{name}"
                if variable.causality == "output" and variable.type == "Real":
                    outputs.setdefault(qualified, SystemVariable(
                        qualified, "output", "Real", 0.0, variable.unit or "", variable.description or "",
                        component.name, name))
                elif variable.causality == "parameter":
                    start = defaults.get(component.name, {}).get(name, _start(variable))
                    parameters.setdefault(qualified, SystemVariable(
                        qualified, "parameter", variable.type, start, variable.unit or "",
                        variable.description or "", component.name, name))
    return [*own, *outputs.values(), *parameters.values()]


def _start(variable) -> Any:
    if variable.type == "Boolean":
        return str(variable.start).lower() in ("true", "1")
    if variable.type == "Real":
        return float(variable.start)
    if variable.type == "Integer":
        return int(variable.start)
    return variable.start


def plan_text(system: System, configuration: str, coupling: str, variables: list[SystemVariable],
              folders: dict[str, str], kind: SystemKind = QUARTER_CAR) -> str:
    """The plan of ``configuration`` under ``coupling`` (see the module's description); ``folders``:
    the folder of each model's unpacked FMU, relative to the system FMU's resources."""
    variant = system.for_configuration(configuration)
    parameters = resolve_parameters(variant, configuration)
    jacobi = coupling == "jacobi"
    columns, operations = propagation_schedule(variant, EXCHANGED_ORDER[coupling])
    if jacobi:
        operations = per_instance(operations, SET) + per_instance(operations, GET)
    order = list(variant.components)
    lines = []
    for name, component in variant.components.items():
        description = component.model_description
        lines.append(f"fmu {name} {folders[component.model]} {description.coSimulation.modelIdentifier} "
                     f"{description.guid}")
    for name, component in variant.components.items():  # every parameter: the values in effect, to set and to read
        configured = parameters.get(name, {})
        for variable in component.names("parameter"):
            declared = component.variables[variable]
            value = configured.get(variable, _start(declared))
            lines.append(f"param {name} {TYPE_CODES[declared.type]} {declared.valueReference} "
                         f"{value_text(declared.type, value)}")
    for reference, declared in enumerate(variables):
        component = variant.components.get(declared.instance)
        if declared.causality == "parameter" and component and declared.variable in component.variables:
            variable = component.variables[declared.variable]
            lines.append(f"bind {reference} {declared.instance} {TYPE_CODES[variable.type]} {variable.valueReference}")
    reference_of = {v.name: reference for reference, v in enumerate(variables)}
    for name, sources in road_follows_the_car(system, configuration).items():
        lines.append(f"follow {reference_of['road.' + name]} "
                     + " ".join(str(reference_of[f"{PLANT}.{source}"]) for source in sources))
    lines.append(f"width {len(columns) + 1}")
    slot = {name: i + 1 for i, name in enumerate(columns)}
    for reference, declared in enumerate(variables):
        if declared.causality == "output" and f"{declared.instance}.{declared.variable}" in slot:
            vr = variant.components[declared.instance].variables[declared.variable].valueReference
            lines.append(f"column {slot[declared.instance + '.' + declared.variable]} {reference} "
                         f"{declared.instance} {vr}")
    lines.append(f"jacobi {int(jacobi)}")
    for operation in operations:
        component = variant.components[operation.instance]
        names = [base_name(n) for n in operation.names]
        vrs = [str(component.variables[n].valueReference) for n in names]
        orders = [str(derivative_order(n)) for n in operation.names]
        slots = [str(int(s)) for s in operation.slots]
        lines.append(f"call {_KIND[operation.kind]} {order.index(operation.instance)} {len(names)} "
                     f"{' '.join(vrs)} {' '.join(orders)} {' '.join(slots)}")
    for name, wheel in kind.road_inputs():
        if name in reference_of:
            z = f"{wheel}z"
            road = [slot.get(f"road.{n}", -1) for n in (z, derivative_name(z), derivative_name(z, 2), f"{wheel}v",
                                                        f"{wheel}a")]
            lines.append(f"road {reference_of[name]} " + " ".join(str(s) for s in road))
    return "\n".join(lines) + "\n"


def value_text(kind: str, value: Any) -> str:
    """A value of FMI type ``kind`` as system_fmu.c reads it (a Boolean as 1 or 0)."""
    if kind == "Boolean":
        return "1" if value else "0"
    if kind == "Real":
        return repr(float(value))
    if kind == "Integer":
        return str(int(value))
    return str(value)


def plans(system: System, variables: list[SystemVariable], folders: dict[str, str],
          kind: SystemKind = QUARTER_CAR) -> dict[str, str]:
    """Every plan, by its name in the FMU (``resources/plans/<configuration>/<coupling>.txt``)."""
    return {f"resources/plans/{configuration}/{coupling}.txt": plan_text(system, configuration, coupling, variables,
                                                                        folders, kind)
            for configuration in carried(system, kind) for coupling in COUPLINGS}


def carried(system: System, kind: SystemKind = QUARTER_CAR) -> list[str]:
    """The configurations a system FMU carries: the quarter car's, those with the instances of
    SystemStructure.ssd; the whole car's, those whose plant is the FullCar (cosim.export.full_car)."""
    if kind.full_car:
        return [c for c in system.configurations
                if getattr(system.for_configuration(c).components.get(PLANT), "model", None) == "FullCar"]
    instances = set(system.for_configuration(None).components)
    return [c for c in system.configurations if set(system.for_configuration(c).components) == instances]


def models_of(system: System, kind: SystemKind = QUARTER_CAR) -> dict[str, Path]:
    """Every model a configuration of ``kind`` runs, with its FMU file."""
    found = {}
    for variant in (system.for_configuration(c) for c in carried(system, kind)):
        for component in variant.components.values():
            found.setdefault(component.model, component.fmu_path)
    return found
