"""``suspension validate``: every problem of the FMUs and the SSP, as a list.

Checks: each FMU with fmpy's validator; the SSD and each variant SSD against the SSP 1.0 schema and for
consistent connections (known variables, output to input, equal units, every input
connected); each SSD connector against its FMU's variable (kind and unit); each
configuration's parameter sets against the schema, the FMUs' parameter names and
their declared min/max; and that every SSD keeps to the portable SSP subset
(:func:`portable_subset_problems`).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

from fmpy.ssp.ssd import find_components
from fmpy.validation import validate_fmu
from lxml import etree

from cosim.errors import ConfigurationError
from cosim.runtime.parameters import resolve_parameters
from cosim.runtime.system import PARAMETERS_FOLDER, System, load_system


def validate(ssp: Path, extra_fmus: list[Path] = ()) -> list[str]:
    """All problems found, each naming its file and variable; empty if none."""
    problems = [f"{fmu.name}: {p}" for fmu in extra_fmus for p in _fmu_problems(fmu)]
    try:
        system = load_system(ssp)
    except ConfigurationError as error:
        return problems + list(error.problems)
    with system:
        systems = [system, *system.variants.values()]
        fmus = dict.fromkeys(c.fmu_path for variant in systems for c in variant.components.values())
        for fmu in fmus:
            problems += [f"{fmu.name}: {p}" for p in _fmu_problems(fmu)]
        for variant in systems:
            problems += _connector_problems(variant)
            problems += portable_subset_problems(variant.directory, variant.ssd_name)
        for configuration in system.configurations:
            problems += _configuration_problems(system, configuration)
    return problems


def _fmu_problems(fmu: Path) -> list[str]:
    if not fmu.is_file():
        return [f"no FMU at {fmu}"]
    if not zipfile.is_zipfile(fmu):
        return ["not an FMU: not a zip archive"]
    return validate_fmu(str(fmu))


def _connector_problems(system: System) -> list[str]:
    problems = []
    # fmpy's reader keeps no connector units: read them from the unpacked SSD
    units = _ssd_connector_units(etree.parse(str(system.directory / system.ssd_name)))
    for element in find_components(system.description.system):
        component = system.components[element.name]
        for connector in element.connectors:
            where = f"{system.ssd_name}: connector {element.name}.{connector.name}"
            variable = component.variables.get(connector.name)
            if variable is None:
                problems.append(f"{where}: {component.fmu_path.name} has no such variable")
                continue
            if variable.causality != connector.kind:
                problems.append(f"{where}: kind {connector.kind!r}, but the FMU variable is {variable.causality!r}")
            unit = units.get((element.name, connector.name))
            if unit is not None and unit != (variable.unit or ""):
                problems.append(f"{where}: unit {unit!r}, but the FMU variable has {variable.unit!r}")
    return problems


SSD_NAMESPACES = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
                  "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
                  "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}


def portable_subset_problems(directory: Path, ssd_name: str) -> list[str]:
    """Where the SSD leaves the subset that fmpy, libcosim and ecos all read the same way.

    The subset: SSP version 1.0 with the SSP1 namespaces under their literal prefixes
    ``ssd``, ``ssc``, ``ssv`` (libcosim matches them as text); one flat ssd:System;
    connections between components only; component-level parameter bindings to .ssv files
    under resources/ with bare FMU variable names; FMUs under resources/.
    """
    where = f"{ssd_name}: portable SSP subset:"
    root = etree.parse(str(directory / ssd_name)).getroot()
    problems = []
    if root.get("version") != "1.0":
        problems.append(f"{where} version is {root.get('version')!r}, expected '1.0'")
    for prefix, namespace in SSD_NAMESPACES.items():
        if root.nsmap.get(prefix, namespace) != namespace:
            problems.append(f"{where} prefix {prefix!r} is bound to {root.nsmap[prefix]!r}, expected {namespace!r}")
    for element in root.iter():
        if isinstance(element.tag, str) and element.prefix not in (None, *SSD_NAMESPACES):
            problems.append(f"{where} element {element.tag} uses prefix {element.prefix!r}; use ssd, ssc or ssv")
            break
    ns = SSD_NAMESPACES
    systems = root.findall("ssd:System", ns)
    if len(systems) != 1 or root.findall(".//ssd:Elements/ssd:System", ns):
        problems.append(f"{where} expected one flat ssd:System, without nested systems")
    for connection in root.iterfind(".//ssd:Connection", ns):
        if not connection.get("startElement") or not connection.get("endElement"):
            problems.append(f"{where} connection {connection.get('startConnector')} -> "
                            f"{connection.get('endConnector')} must join two components (startElement, endElement)")
    for component in root.iterfind(".//ssd:Component", ns):
        source = component.get("source", "")
        if not source.startswith("resources/") or not source.endswith(".fmu"):
            problems.append(f"{where} component {component.get('name')!r}: FMU {source!r} must be under resources/")
        for binding in component.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", ns):
            problems += _binding_problems(directory, where, component.get("name"), binding)
    return problems


def _binding_problems(directory: Path, where: str, component: str, binding) -> list[str]:
    source = binding.get("source")
    if source is None:
        return [f"{where} component {component!r}: inline parameter values; bind an .ssv under resources/"]
    if not source.startswith("resources/") or not source.endswith(".ssv"):
        return [f"{where} component {component!r}: parameter binding {source!r} must be an .ssv under resources/"]
    if binding.get("prefix"):
        return [f"{where} component {component!r}: parameter binding prefix {binding.get('prefix')!r}; "
                "use bare FMU variable names"]
    path = directory / source
    if not path.is_file():
        return [f"{where} component {component!r}: {source} is not in the archive"]
    names = [p.get("name") for p in etree.parse(str(path)).getroot().iterfind(".//ssv:Parameter", SSD_NAMESPACES)]
    return [f"{where} {source}: parameter {name!r} carries the component name; use the bare FMU variable name"
            for name in names if name.startswith(f"{component}.")]


def _ssd_connector_units(tree) -> dict[tuple[str, str], str]:
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"}
    units = {}
    for component in tree.getroot().iterfind(".//ssd:Component", ns):
        for connector in component.iterfind("ssd:Connectors/ssd:Connector", ns):
            real = connector.find("ssc:Real", ns)
            if real is not None and real.get("unit") is not None:
                units[(component.get("name"), connector.get("name"))] = real.get("unit")
    return units


def _configuration_problems(system: System, configuration: str) -> list[str]:
    where = f"{PARAMETERS_FOLDER}/{configuration}"
    try:
        values = resolve_parameters(system, configuration)
    except ConfigurationError as error:
        return [f"{where}: {error}"]
    problems = []
    components = system.for_configuration(configuration).components
    for instance, parameters in values.items():
        variables = components[instance].variables
        for name, value in parameters.items():
            variable = variables[name]
            if not isinstance(value, float):
                continue
            if variable.min is not None and value < float(variable.min):
                problems.append(f"{where}/{instance}.ssv: {instance}.{name} = {value!r} is below its minimum "
                                f"{variable.min} {variable.unit or ''}".rstrip())
            if variable.max is not None and value > float(variable.max):
                problems.append(f"{where}/{instance}.ssv: {instance}.{name} = {value!r} is above its maximum "
                                f"{variable.max} {variable.unit or ''}".rstrip())
    return problems
