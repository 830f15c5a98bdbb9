"""Write configurations: SSP parameter sets (.ssv), one per component instance.

A new configuration is written as a copy of an existing one with some values
changed, so that it keeps every parameter, its unit and the SSV layout.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Mapping

from lxml import etree

from cosim.errors import ConfigurationError
from cosim.files import atomic_output
from fmu_runtime.declarations import BASE_UNITS

SSV_NAMESPACE = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"


def write_configuration(source: Path, target: Path, description: str, values: Mapping[str, float]) -> Path:
    """Copy the configuration folder ``source`` to ``target`` with ``values`` changed.

    ``values`` maps ``instance.variable`` to a Real value (SI) or, for a Boolean
    parameter, a bool. The folder is replaced whole, never left half-written.

    Raises:
        ConfigurationError: for a name that the source configuration does not set, or
            a value of another type than the parameter's.
    """
    if not any(source.glob("*.ssv")):
        raise ConfigurationError(f"no parameter set (.ssv files) in {source}")
    remaining = dict(values)
    documents = {}
    for ssv in sorted(source.glob("*.ssv")):
        document = etree.parse(str(ssv))
        root = document.getroot()
        root.set("name", target.name)
        root.set("description", description)
        for parameter in root.iter(f"{{{SSV_NAMESPACE}}}Parameter"):
            qualified = f"{ssv.stem}.{parameter.get('name')}"
            if qualified in remaining:
                value = remaining.pop(qualified)
                kind = "Boolean" if isinstance(value, bool) else "Real"
                typed = parameter.find(f"{{{SSV_NAMESPACE}}}{kind}")
                if typed is None:
                    raise ConfigurationError(f"{ssv}: {qualified} is not a {kind} parameter")
                typed.set("value", ("true" if value else "false") if kind == "Boolean" else repr(float(value)))
        documents[ssv.name] = document
    if remaining:
        raise ConfigurationError(f"configuration {source.name} does not set {', '.join(sorted(remaining))}")
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        for name, document in documents.items():
            document.write(str(staging / name), xml_declaration=True, encoding="UTF-8", pretty_print=True)
        if target.exists():
            shutil.rmtree(target)
        staging.rename(target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return target


def write_parameter_set(path: Path, set_name: str, description: str, values: Mapping[str, tuple[float, str]]) -> Path:
    """Write one .ssv of Real parameters: ``values`` maps a name to (value, unit), SI.

    The units are declared with their SI base units (fmu_runtime.declarations.BASE_UNITS).
    """
    ssc = "http://ssp-standard.org/SSP1/SystemStructureCommon"
    root = etree.Element(f"{{{SSV_NAMESPACE}}}ParameterSet", nsmap={"ssc": ssc, "ssv": SSV_NAMESPACE},
                         version="1.0", name=set_name, description=description)
    parameters = etree.SubElement(root, f"{{{SSV_NAMESPACE}}}Parameters")
    for name, (value, unit) in values.items():
        parameter = etree.SubElement(parameters, f"{{{SSV_NAMESPACE}}}Parameter", name=name)
        etree.SubElement(parameter, f"{{{SSV_NAMESPACE}}}Real", value=repr(float(value)), unit=unit)
    units = etree.SubElement(root, f"{{{SSV_NAMESPACE}}}Units")
    for unit in sorted({unit for _, unit in values.values()}):
        element = etree.SubElement(units, f"{{{ssc}}}Unit", name=unit)
        etree.SubElement(element, f"{{{ssc}}}BaseUnit", {k: str(v) for k, v in BASE_UNITS[unit].items()})
    with atomic_output(path) as partial:
        etree.ElementTree(root).write(str(partial), xml_declaration=True, encoding="UTF-8", pretty_print=True)
    return path
