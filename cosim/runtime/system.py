"""Load an SSP archive: components, connections and configurations, checked up front.

:func:`load_system` unpacks the archive into a temporary folder, parses the
SystemStructure.ssd with fmpy's SSD reader (which validates it against the SSP 1.0
schema), reads each FMU's model description and checks the whole system before
anything runs: every connection joins an existing output to an existing input of the
same unit, and every FMU input is connected. All problems are reported at once.

A configuration is a folder ``resources/parameters/<name>/`` of the archive holding one
SSP parameter set (``<instance>.ssv``) per component; without a configuration the SSD's
own parameter bindings apply. A :class:`System` is a description only: what runs it
keeps its own state (the FMU instances, cosim.runtime.pool) and is told when it closes.
"""

from __future__ import annotations

import functools
import io
import shutil
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

from fmpy import read_model_description
from fmpy.ssp.ssd import find_components, read_ssd, read_ssv
from lxml import etree

from cosim.errors import ConfigurationError
from cosim.runtime.archive import safe_extract
from fmu_runtime.declarations import FMI_INTEGER_MAX, FMI_INTEGER_MIN

SSD_NAME = "SystemStructure.ssd"
PARAMETERS_FOLDER = "resources/parameters"
# The GUID of the model description an FMU was built with, kept beside its Python model by
# our build: a modelDescription.xml from another build (other value references) is refused.
BUILT_GUID = "resources/guid.txt"


@dataclass
class Component:
    """One FMU instance of the system."""

    name: str
    fmu_path: Path
    model_description: Any
    variables: dict[str, Any]
    ssd_parameters: dict[str, Any] = field(default_factory=dict)

    def names(self, causality: str) -> list[str]:
        """The names of this FMU's variables of ``causality``, in declaration order."""
        return [name for name, v in self.variables.items() if v.causality == causality]

    @property
    def model(self) -> str:
        """The FMU's model name (``modelName``): which component this instance runs."""
        return self.model_description.modelName


@dataclass(frozen=True)
class Connection:
    """``source`` output feeds ``target`` input; both as (instance, variable)."""

    source: tuple[str, str]
    target: tuple[str, str]


@dataclass(eq=False)
class System:
    """A loaded SSP: components by instance name, connections and configurations."""

    path: Path
    components: dict[str, Component]
    connections: list[Connection]
    configurations: dict[str, str]
    directory: Path
    description: Any = None  # fmpy's parsed SystemStructureDescription
    variants: dict[str, "System"] = field(default_factory=dict)  # configuration -> its variant SSD's system
    ssd_name: str = SSD_NAME  # the SSD file of this system in the archive
    closers: list = field(default_factory=list, repr=False)  # called by close(), see on_close
    # what follows from the unpacked archive alone, computed once (a sweep runs one system thousands
    # of times): the configurations' parameter sets, the master's schedules (see remembered)
    memo: dict = field(default_factory=dict, repr=False)

    def for_configuration(self, configuration: str | None) -> "System":
        """The system that runs ``configuration``: its variant, or this one."""
        return self.variants.get(configuration, self) if configuration else self

    def models(self) -> dict[str, str]:
        """The model each instance runs (``{"controller": "SkyhookController", ...}``)."""
        return {name: component.model for name, component in self.components.items()}

    def parameter_names(self) -> list[str]:
        """Every parameter as ``instance.variable``."""
        return [f"{c.name}.{n}" for c in self.components.values() for n in c.names("parameter")]

    def output_names(self) -> list[str]:
        """Every Real output as ``instance.variable``, the result columns after ``time``."""
        return [f"{c.name}.{n}" for c in self.components.values() for n in c.names("output")
                if c.variables[n].type == "Real"]

    def configuration_values(self, configuration: str | None) -> dict[str, dict[str, Any]]:
        """Parameter values per instance: the SSD's bindings, or those of ``configuration``."""
        if configuration is None:
            return {name: dict(c.ssd_parameters) for name, c in self.components.items()}
        if configuration not in self.configurations:
            known = ", ".join(self.configurations) or "none"
            raise ConfigurationError(f"unknown configuration {configuration!r} in {self.path}; known: {known}")
        folder = self.directory / PARAMETERS_FOLDER / configuration
        values = self.remembered(("parameters", configuration), lambda: {
            name: _read_parameter_set(folder / f"{name}.ssv") if (folder / f"{name}.ssv").exists() else {}
            for name in self.components})
        return {name: dict(set_values) for name, set_values in values.items()}  # the caller's to change

    def remembered(self, key, compute):
        """``compute()``, once per ``key`` for this system: for what depends on its archive alone,
        which does not change while it is loaded."""
        if key not in self.memo:
            self.memo[key] = compute()
        return self.memo[key]

    def on_close(self, callback) -> None:
        """Call ``callback()`` when this system (or the system it is a variant of) is closed,
        before the unpacked archive is deleted: how the runtime frees what it keeps for a
        system (see cosim.runtime.pool)."""
        self.closers.append(callback)

    def close(self) -> None:
        """Run the close callbacks (of the variants too), then delete the unpacked archive."""
        for system in (self, *self.variants.values()):
            while system.closers:
                system.closers.pop()()
        shutil.rmtree(self.directory, ignore_errors=True)

    def __enter__(self) -> "System":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def load_system(path: str | Path) -> System:
    """Unpack, parse and check the SSP at ``path``, with every variant SSD it holds.

    A variant is an SSD at the archive root beside SystemStructure.ssd, named after the
    configuration it runs (``thesis-ch4-optimised-hydraulic.ssd``): that configuration
    then uses the variant's components, for example another actuator FMU.

    Raises:
        ConfigurationError: listing every problem found (missing or corrupt archive,
            schema violations, unknown FMUs or variables, unconnected inputs).
    """
    path = Path(path)
    _check_archive(path)
    directory = Path(tempfile.mkdtemp(prefix="suspension_ssp_"))
    try:
        safe_extract(path, directory)
        configurations = _configurations(directory)
        system, problems = _system(path, directory, SSD_NAME, configurations)
        for name in _variant_names(path):
            variant, found = _system(path, directory, f"{name}.ssd", configurations)
            problems += [f"{name}.ssd: {problem}" for problem in found]
            if name not in configurations:
                problems.append(f"{name}.ssd: no configuration folder resources/parameters/{name}/ for this variant")
            system.variants[name] = variant
        if problems:
            raise ConfigurationError(f"{path}: {len(problems)} problem(s):\n  " + "\n  ".join(problems), problems)
        return system
    except BaseException:
        shutil.rmtree(directory, ignore_errors=True)
        raise


def _system(path: Path, directory: Path, ssd_name: str, configurations: dict[str, str]) -> tuple[System, list[str]]:
    ssd = _read_ssd(path, ssd_name)
    components, problems = _load_components(ssd, directory, path)
    connections = _connections(ssd, components, problems)
    problems += _unconnected_inputs(components, connections)
    return System(path, components, connections, configurations, directory, ssd, ssd_name=ssd_name), problems


def _variant_names(path: Path) -> list[str]:
    with zipfile.ZipFile(path) as archive:
        return sorted(PurePosixPath(n).stem for n in archive.namelist()
                      if n.endswith(".ssd") and "/" not in n and n != SSD_NAME)


def _check_archive(path: Path) -> None:
    if not path.is_file():
        raise ConfigurationError(f"no SSP file at {path} (build it with 'suspension build')")
    if not zipfile.is_zipfile(path):
        raise ConfigurationError(f"{path} is not an SSP archive: not a zip file")
    with zipfile.ZipFile(path) as archive:
        if SSD_NAME not in archive.namelist():
            raise ConfigurationError(f"{path} has no {SSD_NAME} at its root")


def _read_ssd(path: Path, name: str = SSD_NAME):
    """Parse and schema-check the SSD ``name`` of the archive (fmpy reads SystemStructure.ssd only,
    so a variant is handed to it as the SystemStructure.ssd of an archive in memory that holds
    the parameter sets too)."""
    source = str(path)
    if name != SSD_NAME:
        source = io.BytesIO()
        with zipfile.ZipFile(path) as archive, zipfile.ZipFile(source, "w") as copy:
            copy.writestr(SSD_NAME, archive.read(name))
            for entry in archive.namelist():
                if entry.endswith(".ssv"):
                    copy.writestr(entry, archive.read(entry))
    try:
        return read_ssd(source, validate=True)
    except Exception as error:  # fmpy raises bare Exception for schema and parse errors
        raise ConfigurationError(f"{path}: invalid {name}: {error}") from None


def _model_description(fmu: Path):
    """fmpy's model description of ``fmu``, read once per file and change (the variants of one
    archive share their FMU files)."""
    return _read_model_description(fmu, fmu.stat().st_mtime)


@functools.lru_cache(maxsize=64)  # unpacked archives come and go: keep the cache small
def _read_model_description(fmu: Path, mtime: float):
    return read_model_description(str(fmu), validate=False)


def _built_guid(fmu: Path) -> str | None:
    """The GUID our build stored beside the model (``resources/guid.txt``); None for other FMUs."""
    with zipfile.ZipFile(fmu) as archive:
        return archive.read(BUILT_GUID).decode().strip() if BUILT_GUID in archive.namelist() else None


def _load_components(ssd, directory: Path, path: Path) -> tuple[dict[str, Component], list[str]]:
    components, problems = {}, []
    for element in find_components(ssd.system):
        fmu = directory / (element.source or "")
        if not element.source or not fmu.is_file():
            problems.append(f"component {element.name!r}: its FMU {element.source!r} is not in the archive")
            continue
        try:
            description = _model_description(fmu)
            built = _built_guid(fmu)
        except Exception as error:  # a corrupt FMU: zip or XML errors of any kind
            problems.append(f"component {element.name!r}: cannot read {element.source}: {error}")
            continue
        if built is not None and built != description.guid:
            problems.append(f"component {element.name!r}: {element.source} describes GUID {description.guid} but its "
                            f"model was built with GUID {built}: the model description is from another build; "
                            "rebuild the FMU ('suspension build')")
            continue
        variables = {v.name: v for v in description.modelVariables}
        ssd_parameters = {}
        for binding in element.parameterBindings:
            for parameter_set in binding.parameterValues:
                ssd_parameters.update(_parameter_values(parameter_set))
        components[element.name] = Component(element.name, fmu, description, variables, ssd_parameters)
    return components, problems


def _connections(ssd, components: dict[str, Component], problems: list[str]) -> list[Connection]:
    connections = []
    for c in ssd.system.connections:
        source, target = (c.startElement, c.startConnector), (c.endElement, c.endConnector)
        label = f"connection {'.'.join(source)} -> {'.'.join(target)}"
        found = [_variable(components, *end) for end in (source, target)]
        if None in found:
            problems.append(f"{label}: {_missing(components, source if found[0] is None else target)}")
            continue
        start, end = found
        if start.causality != "output" or end.causality != "input":
            problems.append(f"{label}: must join an output to an input, "
                            f"not {_with_article(start.causality)} to {_with_article(end.causality)}")
            continue
        if (start.unit or "") != (end.unit or ""):
            problems.append(f"{label}: units differ ({start.unit} -> {end.unit})")
            continue
        connections.append(Connection(source, target))
    return connections


def _with_article(word: str) -> str:
    return f"an {word}" if word[0] in "aeiou" else f"a {word}"


def _variable(components: dict[str, Component], instance: str | None, name: str):
    component = components.get(instance)
    return None if component is None else component.variables.get(name)


def _missing(components: dict[str, Component], end: tuple[str, str]) -> str:
    instance, name = end
    if instance not in components:
        return f"no component {instance!r}"
    return f"{instance} has no variable {name!r}"


def _unconnected_inputs(components: dict[str, Component], connections: list[Connection]) -> list[str]:
    """Every input must be connected."""
    fed = {c.target for c in connections}
    return [f"input {c.name}.{n} is not connected" for c in components.values() for n in c.names("input")
            if (c.name, n) not in fed]


def _configurations(directory: Path) -> dict[str, str]:
    """Configuration name -> description, from ``resources/parameters/*/``."""
    configurations = {}
    root = directory / PARAMETERS_FOLDER
    for folder in sorted(p for p in root.glob("*") if p.is_dir()) if root.is_dir() else ():
        descriptions = sorted({_ssv_description(ssv) for ssv in folder.glob("*.ssv")} - {""})
        configurations[folder.name] = descriptions[0] if descriptions else ""
    return configurations


def _ssv_description(ssv: Path) -> str:
    return etree.parse(str(ssv)).getroot().get("description", "")


def _read_parameter_set(ssv: Path) -> dict[str, Any]:
    try:
        return _parameter_values(read_ssv(str(ssv), validate=True))
    except Exception as error:  # schema or XML errors from fmpy/lxml
        raise ConfigurationError(f"{ssv.parent.name}/{ssv.name}: invalid parameter set: {error}") from None


def _parameter_values(parameter_set) -> dict[str, Any]:
    return {p.name: typed_value(p.type, p.value, p.name) for p in parameter_set.parameters}


def typed_value(kind: str, value: Any, name: str) -> Any:
    """``value`` as FMI type ``kind`` (``Real``, ``Integer``, ``Boolean``, ``String``); text is
    converted, anything else is returned as it is.

    Raises:
        ConfigurationError: for text that is not a valid ``kind``, naming ``name``.
    """
    if not isinstance(value, str):
        return value
    try:
        if kind == "Real":
            return float(value)
        if kind == "Integer":
            return int(value)
        if kind == "Boolean":
            return {"true": True, "false": False, "1": True, "0": False}[value.strip().lower()]
        return value
    except (KeyError, ValueError):
        raise ConfigurationError(f"{name} = {value!r}: expected {expected_type(kind)}") from None


def expected_type(kind: str) -> str:
    """What a value of FMI type ``kind`` must be, as error messages say it."""
    if kind == "Integer":
        return f"an Integer (a whole number in [{FMI_INTEGER_MIN}, {FMI_INTEGER_MAX}])"
    return f"a {kind}"
