"""Write configurations: SSP parameter sets (.ssv), one per component instance.

A new configuration is written as a copy of an existing one with some values
changed, so that it keeps every parameter, its unit and the SSV layout; an instance
that runs another FMU in the new configuration (another controller) gets a parameter
set of its own, and the choice of FMU is recorded in ``ssp/components.toml``, from which
the build writes the configuration's SSD (cosim.export.fmus.variant_ssds).
"""

from __future__ import annotations

import numbers
import re
import shutil
import tempfile
import tomllib
from pathlib import Path
from typing import Any, Mapping

from lxml import etree

from cosim.errors import ConfigurationError
from cosim.files import atomic_output
from fmu_runtime.declarations import BASE_UNITS

SSV_NAMESPACE = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"


COMPONENT_CHOICES = "components.toml"  # in the SSP sources: configuration -> {instance: model}


def write_configuration(source: Path, target: Path, description: str, values: Mapping[str, float],
                        sets: Mapping[str, Mapping[str, tuple[Any, str]]] | None = None) -> Path:
    """Copy the configuration folder ``source`` to ``target`` with ``values`` changed.

    ``values`` maps ``instance.variable`` to a Real value (SI, a float) or, for an Integer
    parameter, an int, for a Boolean one a bool. ``sets`` gives instances a parameter set of their own instead of the
    source's (``{instance: {variable: (value, unit)}}``, as :func:`write_parameter_set`). The
    folder is replaced whole, never left half-written.

    Raises:
        ConfigurationError: for a name that the source configuration does not set, or
            a value of another type than the parameter's.
    """
    if not any(source.glob("*.ssv")):
        raise ConfigurationError(f"no parameter set (.ssv files) in {source}")
    remaining = dict(values)
    documents = {}
    sets = dict(sets or {})
    for ssv in sorted(source.glob("*.ssv")):
        if ssv.stem in sets:
            continue
        document = etree.parse(str(ssv))
        root = document.getroot()
        root.set("name", target.name)
        root.set("description", description)
        for parameter in root.iter(f"{{{SSV_NAMESPACE}}}Parameter"):
            qualified = f"{ssv.stem}.{parameter.get('name')}"
            if qualified in remaining:
                value = remaining.pop(qualified)
                kind = ssv_kind(value)
                typed = parameter.find(f"{{{SSV_NAMESPACE}}}{kind}")
                if typed is None:
                    raise ConfigurationError(f"{ssv}: {qualified} is not a{'n' * (kind == 'Integer')} {kind} "
                                             "parameter")
                typed.set("value", ssv_text(value))
        documents[ssv.name] = document
    if remaining:
        raise ConfigurationError(f"configuration {source.name} does not set {', '.join(sorted(remaining))}")
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        for name, document in documents.items():
            document.write(str(staging / name), xml_declaration=True, encoding="UTF-8", pretty_print=True)
        for instance, set_values in sets.items():
            write_parameter_set(staging / f"{instance}.ssv", target.name, description, set_values)
        if target.exists():
            shutil.rmtree(target)
        staging.rename(target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return target


def write_parameter_set(path: Path, set_name: str, description: str, values: Mapping[str, tuple[Any, str]]) -> Path:
    """Write one .ssv: ``values`` maps a name to (value, unit), SI; a str value is a String
    parameter, a bool a Boolean one and an int an Integer one (their unit is ignored), a float a
    Real one (as fmu_runtime.declarations.parameter_set types them).

    The units are declared with their SI base units (fmu_runtime.declarations.BASE_UNITS).
    """
    ssc = "http://ssp-standard.org/SSP1/SystemStructureCommon"
    root = etree.Element(f"{{{SSV_NAMESPACE}}}ParameterSet", nsmap={"ssc": ssc, "ssv": SSV_NAMESPACE},
                         version="1.0", name=set_name, description=description)
    parameters = etree.SubElement(root, f"{{{SSV_NAMESPACE}}}Parameters")
    for name, (value, unit) in values.items():
        parameter = etree.SubElement(parameters, f"{{{SSV_NAMESPACE}}}Parameter", name=name)
        kind = ssv_kind(value)
        etree.SubElement(parameter, f"{{{SSV_NAMESPACE}}}{kind}", value=ssv_text(value),
                         **({"unit": unit} if kind == "Real" else {}))
    units = etree.SubElement(root, f"{{{SSV_NAMESPACE}}}Units")
    for unit in sorted({unit for value, unit in values.values() if ssv_kind(value) == "Real"}):
        element = etree.SubElement(units, f"{{{ssc}}}Unit", name=unit)
        etree.SubElement(element, f"{{{ssc}}}BaseUnit", {k: str(v) for k, v in BASE_UNITS[unit].items()})
    with atomic_output(path) as partial:
        etree.ElementTree(root).write(str(partial), xml_declaration=True, encoding="UTF-8", pretty_print=True)
    return path


def ssv_kind(value: Any) -> str:
    """The SSV element of a parameter value: a bool is a Boolean, an int an Integer, a str a
    String and any other number a Real."""
    if isinstance(value, bool) or type(value).__name__ in ("bool", "bool_"):  # numpy's too
        return "Boolean"
    if isinstance(value, numbers.Integral):
        return "Integer"
    return "String" if isinstance(value, str) else "Real"


def ssv_text(value: Any) -> str:
    """A parameter value as an SSV value attribute holds it."""
    kind = ssv_kind(value)
    if kind == "Boolean":
        return "true" if value else "false"
    if kind == "Integer":
        return str(int(value))
    return value if kind == "String" else repr(float(value))


def component_choices(sources: Path) -> dict[str, dict[str, str]]:
    """``{configuration: {instance: model}}`` from ``components.toml`` in the SSP sources
    (empty when there is none): the configurations that run other FMUs than SystemStructure.ssd's."""
    path = sources / COMPONENT_CHOICES
    if not path.is_file():
        return {}
    try:
        choices = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise ConfigurationError(f"{path}: {error}") from None
    for configuration, instances in choices.items():
        if not isinstance(instances, dict) or not all(isinstance(m, str) for m in instances.values()):
            raise ConfigurationError(f"{path}: [{configuration}] must map instance names to model names, "
                                     'e.g. controller = "SkyhookController"')
    return choices


def choose_components(sources: Path, configuration: str, instances: Mapping[str, str]) -> Path:
    """Record in ``components.toml`` that ``configuration`` runs ``instances`` (instance -> model)."""
    choices = component_choices(sources)
    choices[configuration] = dict(instances)
    lines = ["# Configurations that run other FMUs than SystemStructure.ssd's: for each, instance = model.",
             "# The build writes each one's SSD from SystemStructure.ssd with those components swapped.", ""]
    for name in sorted(choices):
        lines.append(f'["{name}"]' if not re.fullmatch(r"[A-Za-z0-9_-]+", name) else f"[{name}]")
        lines += [f'{instance} = "{model}"' for instance, model in sorted(choices[name].items())]
        lines.append("")
    path = sources / COMPONENT_CHOICES
    with atomic_output(path) as partial:
        partial.write_text("\n".join(lines))
    return path
