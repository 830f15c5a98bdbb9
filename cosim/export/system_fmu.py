"""``fmus/ActiveSuspensionSystem.fmu`` and ``fmus/ActiveSuspensionFullCar.fmu``: the quarter car's
system and the whole car, each as one FMI 2.0 co-simulation FMU.

Most FMI tools import FMUs, not SSPs, and couple FMUs with held inputs. Each FMU carries the
coupling of the master inside: its binary is ``system_fmu.c`` (the FMI layer) and ``system_plan.c``
(the plan reader) with the compiled step engine
(``cosim/runtime/engine.c``), and its resources hold the component FMUs, unpacked
(``resources/fmus/<Model>/``), the system's variables (``resources/variables.txt``) and a plan
for every configuration and coupling (cosim.export.system_plan). Its parameters choose the
configuration, the coupling, the inner step and the road (internal or external), and override any
component parameter as ``instance.variable``; its outputs are every component output.

The whole car is a second FMU, not more configurations of the first (cosim.export.system_plan's
SYSTEMS): its variables are other ones (four corners, four road inputs, ten FMUs' parameters), so
that one FMU for both would show a quarter-car user hundreds of variables that are not theirs and
carry ten FMUs where four do.
"""

from __future__ import annotations

import tempfile
import uuid
import zipfile
from datetime import datetime, timezone
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree.ElementTree import Element, SubElement, tostring

from cosim.export.system_plan import (INNER_STEP, QUARTER_CAR, TYPE_CODES, SystemKind, SystemVariable, carried,
                                      models_of, plans, system_variables, value_text)
from cosim.files import atomic_output
from cosim.paths import SYSTEM_MODEL
from cosim.export.components import component_of
from cosim.export.front import EXPORT_SOURCE, FRONT_FOLDER, RUNTIME_SOURCES
from cosim.export.standalone import ROOT, Runtime, carried_runtime
from cosim.runtime.compiler import compile_library
from cosim.runtime.engine import HEADER, SOURCE as ENGINE_SOURCE
from cosim.runtime.system import load_system
from fmu_runtime import __version__
from fmu_runtime.declarations import BASE_UNITS

MODEL = SYSTEM_MODEL
# The FMI layer, the plan reader and its header; the state machine is the front library's (fmi2_states.h).
SOURCES = tuple(Path(__file__).with_name(name) for name in ("system_fmu.c", "system_plan.c", "system_plan.h"))


def compile_system(destination: Path, flags: tuple[str, ...] = (), model: str = MODEL) -> Path:
    """A system FMU's binary, ``model``.so: its FMI layer, its plan reader and the step engine
    (``flags``: more of the compiler's, such as the tests' sanitizers). Both system FMUs run the
    same binary: what they run is in their resources."""
    return compile_library([*(path for path in SOURCES if path.suffix == ".c"), ENGINE_SOURCE, *RUNTIME_SOURCES],
                           destination / f"{model}.so", "the system FMU", includes=[HEADER.parent, FRONT_FOLDER],
                           flags=flags, libraries=["dl", "m"])


def _start_text(variable: SystemVariable) -> str:
    """The start attribute of the model description: a Boolean as true or false."""
    if variable.kind == "Boolean":
        return "true" if variable.start else "false"
    return value_text(variable.kind, variable.start)


def model_description(variables: list[SystemVariable], configurations: list[str],
                      kind: SystemKind = QUARTER_CAR, standalone: str = "") -> str:
    """modelDescription.xml of a system FMU; a standalone one (``standalone``: what it carries)
    needs no execution tool."""
    needs = (f"{standalone}, one Python for all its component FMUs" if standalone else
             "Its component FMUs need a Python on the target, as the default FMUs do")
    root = Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": kind.model, "guid": f"{{{uuid.uuid4()}}}",
        "description": f"{kind.summary}, coupled inside as the project's master couples them (default taylor2); the "
                       "configuration, the coupling, the inner step and the road are parameters, and so is every "
                       f"component parameter as instance.variable. {needs} (configurations: "
                       f"{', '.join(configurations)})",
        "author": "active-suspension", "license": "MIT", "version": __version__,
        "generationTool": f"active-suspension {__version__}",
        "generationDateAndTime": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "variableNamingConvention": "flat", "numberOfEventIndicators": "0"})
    SubElement(root, "CoSimulation", {
        "modelIdentifier": kind.model, "needsExecutionTool": "false" if standalone else "true",
        "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "true", "maxOutputDerivativeOrder": "2", "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "false", "canSerializeFMUstate": "false"})
    units = sorted({v.unit for v in variables if v.kind == "Real" and v.unit in BASE_UNITS})
    definitions = SubElement(root, "UnitDefinitions")
    for unit in units:
        SubElement(SubElement(definitions, "Unit", {"name": unit}), "BaseUnit",
                   {k: str(e) for k, e in BASE_UNITS[unit].items()})
    SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stopTime": "3.0", "stepSize": repr(INNER_STEP)})
    model_variables = SubElement(root, "ModelVariables")
    for reference, variable in enumerate(variables):
        attributes = {"name": variable.name, "valueReference": str(reference), "causality": variable.causality,
                      "variability": "fixed" if variable.causality == "parameter" else "continuous"}
        if variable.description:
            attributes["description"] = variable.description
        element = SubElement(model_variables, "ScalarVariable", attributes)
        typed = {}
        if variable.kind == "Real" and variable.unit in BASE_UNITS:
            typed["unit"] = variable.unit
        if variable.causality != "output":
            typed["start"] = _start_text(variable)
        SubElement(element, variable.kind, typed)
    structure = SubElement(root, "ModelStructure")
    outputs, initial = SubElement(structure, "Outputs"), SubElement(structure, "InitialUnknowns")
    for reference, variable in enumerate(variables):
        if variable.causality == "output":
            SubElement(outputs, "Unknown", {"index": str(reference + 1)})
            SubElement(initial, "Unknown", {"index": str(reference + 1)})
    return parseString(tostring(root, "UTF-8")).toprettyxml(encoding="UTF-8").decode()


def variables_text(variables: list[SystemVariable]) -> str:
    """``resources/variables.txt``: ``VR KIND CAUSALITY NAME START`` a line, for the C side."""
    return "".join(f"{reference} {TYPE_CODES[v.kind]} {v.causality[0]} {v.name} {value_text(v.kind, v.start)}\n"
                   for reference, v in enumerate(variables))


def build_system_fmu(ssp: Path, destination: Path, kind: SystemKind = QUARTER_CAR, runtime: Runtime | None = None,
                     front: Path | None = None) -> Path:
    """Write ``destination/<kind.model>.fmu`` from the built SSP ``ssp`` and its FMUs. With
    ``runtime`` (cosim.export.standalone; ``ssp`` then the standalone SSP, its FMUs' front library
    ``front``) the FMU is standalone: it carries that Python once, with the packages every
    component needs, and its component FMUs without theirs."""
    target = destination / f"{kind.model}.fmu"
    with load_system(ssp) as system, tempfile.TemporaryDirectory(prefix="suspension_system_") as staging:
        variables = system_variables(system, kind)
        models = models_of(system, kind)
        folders = {model: f"fmus/{model}" for model in models}
        binary = compile_system(Path(staging), model=kind.model)
        files, texts, standalone = {}, {}, ""
        if runtime is not None:
            requirements = tuple(sorted({name for model in models for name in component_of(model).requirements}))
            files, texts, standalone = carried_runtime(requirements, runtime,
                                                       [binary, *([front] if front else []), EXPORT_SOURCE])
        with atomic_output(target) as partial, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as fmu:
            fmu.writestr("modelDescription.xml", model_description(variables, carried(system, kind), kind, standalone))
            fmu.write(binary, f"binaries/linux64/{kind.model}.so")
            for name, path in files.items():
                fmu.write(path, name)
            for name, text in texts.items():
                fmu.writestr(name, text)
            fmu.writestr("resources/variables.txt", variables_text(variables))
            for name, text in plans(system, variables, folders, kind).items():
                fmu.writestr(name, text)
            for model, path in models.items():
                with zipfile.ZipFile(path) as inner:
                    for entry in inner.infolist():  # a standalone component's own Python stays out: one is carried
                        if not entry.is_dir() and not entry.filename.startswith(f"{ROOT}/"):
                            fmu.writestr(f"resources/{folders[model]}/{entry.filename}", inner.read(entry))
    return target
