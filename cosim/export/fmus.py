"""Build the FMUs and pack them with the SSDs and the configurations into the SSP archive.

``suspension build`` writes ``fmus/<Model>.fmu`` for each component,
``fmus/ActiveSuspension.ssp``: SystemStructure.ssd (bound to ``passive``) and one variant
SSD per configuration at the root, FMUs and .ssv files under ``resources/``,
``fmus/ActiveSuspensionSystem.fmu``, the quarter car's system as one FMU, and
``fmus/ActiveSuspensionFullCar.fmu``, the whole car as one FMU (cosim.export.system_fmu). Every
file is written to a temporary name and renamed when complete, so an interrupted build never
leaves a half-written archive.

An FMU is exchanged on its own, so each one carries everything of the project it runs,
under names of its own (:func:`bundle`):

``modelDescription.xml``
    from the wrapper class (``to_xml`` of :class:`fmu_runtime.fmi_slave.DeclaredSlave`),
    with ``canInterpolateInputs`` and ``maxOutputDerivativeOrder="2"``.
``binaries/linux64/<Model>.so``
    the front library (``fmu_runtime/front/``, compiled here with the system's C
    compiler): it loads Python into a host that has none and implements the standard
    derivative functions; beside it ``pythonfmu-export.so``, pythonfmu's library.
``resources/_<model>_<guid>/``
    the model's Python code: the packages ``fmu_runtime``, the component's own
    (``plant``, ...) and pythonfmu's slave classes, their imports rewritten to this private
    package, so that any number of FMUs, of one build or of several, share a process, each
    on its own code, and nothing of the host's packages stands in for it.
``resources/`` files
    ``slavemodule.txt`` and the entry module it names (pythonfmu's loader),
    ``derivatives.txt`` (the value references the front library maps the derivative
    functions to), ``interpreter.txt`` (the Python the front library loads),
    ``interpreter_query.py``, ``requirements.txt`` and ``guid.txt``.
"""

from __future__ import annotations

import ast
import re
import sys
import tempfile
import zipfile
from copy import deepcopy
from pathlib import Path, PurePosixPath
from xml.dom.minidom import parseString
from xml.etree.ElementTree import tostring

import pythonfmu
from lxml import etree

from cosim.export.components import COMPONENTS, MODELS, ComponentBuild, PROJECT_PACKAGES, package_folder, slave_class
from cosim.export.cross_check import write as write_cross_check, write_system as write_system_cross_check
from cosim.export.dependencies import build_inputs, write_rule
from cosim.export.full_car import full_car_configurations, full_car_parameter_sets, full_car_ssd
from cosim.export.front import (EXPORT_LIBRARY, EXPORT_SOURCE, FRONT_HEADERS, FRONT_SOURCES, INTERPRETER_QUERY,
                                compile_front, interpreter_record)
from cosim.export.standalone import Runtime, carried_runtime, python_runtime
from cosim.export.system_fmu import SOURCES as SYSTEM_SOURCES, build_system_fmu
from cosim.export.system_plan import SYSTEMS
from cosim.errors import ConfigurationError
from cosim.files import atomic_output
from cosim.paths import SSP_NAME, built_folder, ssp_sources
from cosim.runtime.configurations import COMPONENT_CHOICES, component_choices
from cosim.runtime.engine import HEADER, LOGGER_SOURCE, SOURCE as ENGINE_SOURCE, compiled as compiled_engine
from cosim.runtime.system import BUILT_GUID
from fmu_runtime import __version__
from fmu_runtime.declarations import DERIVATIVE_ORDER, INPUT, derivative_name

# pythonfmu's modules that run inside an FMU.
PYTHONFMU_RUNTIME = ("_version", "default_experiment", "enums", "fmi2slave", "logmsg", "osutil", "variables")
FIXED_INPUTS = (*FRONT_SOURCES, *FRONT_HEADERS, INTERPRETER_QUERY, EXPORT_SOURCE, *SYSTEM_SOURCES, ENGINE_SOURCE,
                HEADER, LOGGER_SOURCE)  # read by every build, besides the sources
MODEL_OPTIONS = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True, "canInterpolateInputs": True}


# -- one FMU -------------------------------------------------------------------------------------

def package_name(model: str, guid: str) -> str:
    """The private package of one FMU of one build: ``_quartercar_<guid as hex>``."""
    return f"_{model.lower()}_{guid.replace('-', '')}"


_IMPORT = re.compile(r"^(\s*)from\s+(" + "|".join((*PROJECT_PACKAGES, "pythonfmu")) + r")(?=[\s.])", re.MULTILINE)


def private_source(text: str, package: str, path: str) -> str:
    """``text`` with its imports of the project's packages and of pythonfmu moved under ``package``.

    Raises:
        ConfigurationError: for a plain ``import plant...`` (write ``from plant... import``),
            which cannot be moved without renaming what it binds.
    """
    moved = _IMPORT.sub(lambda m: f"{m[1]}from {package}.{m[2]}", text)
    for node in ast.walk(ast.parse(moved, path)):
        names = [alias.name for alias in node.names] if isinstance(node, ast.Import) else \
            [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else []
        for name in names:
            if name.split(".")[0] in (*PROJECT_PACKAGES, "pythonfmu"):
                raise ConfigurationError(f"{path}: 'import {name}' cannot be bundled into a private package; "
                                         f"write 'from {name} import ...'")
    return moved


def _bundled_packages(script: Path) -> list[str]:
    """The project's packages the script needs, following its imports (fmu_runtime always)."""
    needed, seen, queue = {"fmu_runtime"}, set(), [script]
    while queue:
        path = queue.pop()
        if path in seen or not path.is_file():
            continue
        seen.add(path)
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom) and not node.level and node.module:
                parts = node.module.split(".")
                if parts[0] in PROJECT_PACKAGES:
                    needed.add(parts[0])
                    folder = package_folder(parts[0]).joinpath(*parts[1:])
                    queue += [folder.with_suffix(".py"), folder / "__init__.py"]
    return sorted(needed)


def bundled_sources(component: ComponentBuild) -> list[tuple[Path, str]]:
    """(source file, its name in the FMU's private package) of the Python code the FMU carries:
    pythonfmu's slave modules, the project's packages the wrapper imports and the wrapper itself."""
    sources = [(Path(pythonfmu.__file__).parent / f"{name}.py", f"pythonfmu/{name}.py") for name in PYTHONFMU_RUNTIME]
    for top in _bundled_packages(component.path):
        sources += [(source, f"{top}/{source.name}") for source in sorted(package_folder(top).glob("*.py"))]
    if component.module.split(".")[0] not in PROJECT_PACKAGES:  # a script outside the packages (a test's FMU)
        sources.append((component.path, component.path.name))
    return sources


def bundle(component: ComponentBuild, guid: str, class_name: str) -> dict[str, str]:
    """The FMU's Python files (archive name -> text): the private package and its entry module,
    which imports the wrapper class ``class_name``."""
    package = package_name(component.model, guid)
    files = {f"resources/{package}/__init__.py":
             f'"""The Python code of the {component.model} FMU, build {guid}."""\n',
             f"resources/{package}/pythonfmu/__init__.py":
             f'"""pythonfmu {pythonfmu.__version__}: the slave classes, private to this FMU."""\n'}
    for source, name in bundled_sources(component):  # pythonfmu's own imports are relative: left as they are
        files[f"resources/{package}/{name}"] = private_source(source.read_text(), package, str(source))
    entry = f"{package}_slave"
    files["resources/slavemodule.txt"] = entry
    files[f"resources/{entry}.py"] = ENTRY_MODULE.format(model=component.model, guid=guid, package=package,
                                                         module=f"{package}.{component.module}", cls=class_name,
                                                         entry=entry)
    return files


# pythonfmu's loader imports resources/<slavemodule>.py, then runs its text again in the
# module's namespace at every instantiation, takes the Fmi2Slave subclass it finds from the
# module, and releases one reference to the namespace too many (pythonfmu 0.7): each run
# keeps one more, so that the namespace outlives any number of instantiations. The package
# stays in sys.modules; one left by an earlier copy of the same build whose folder is gone
# (fmpy deletes an FMU's folder after simulate_fmu) is dropped first, so that the package is
# imported from this copy. No comprehensions: they would not see names bound by the rerun.
ENTRY_MODULE = '''"""Entry module of the {model} FMU, build {guid}: its code is the package {package}."""

import os as _os
import sys as _sys

globals().setdefault("_namespaces", []).append(globals())
_loaded = _sys.modules.get("{package}")
if _loaded is not None and not _os.path.isfile(_os.path.join(list(_loaded.__path__)[0], "__init__.py")):
    for _name in list(_sys.modules):
        if _name == "{package}" or _name.startswith("{package}."):
            del _sys.modules[_name]

from {module} import {cls}  # noqa: E402

globals()["{cls}"] = {cls}
# pythonfmu put the resources folder on sys.path to find this module; the package is imported now
for _path in list(_sys.path):
    if _path and _os.path.isfile(_os.path.join(_path, "{entry}.py")):
        _sys.path.remove(_path)
'''


def derivative_table(slave) -> str:
    """``resources/derivatives.txt``: for each input and output with derivatives, its value
    reference and those of the internal variables holding its derivatives of order 1 and 2."""
    reference = {variable.name: vr for vr, variable in slave.vars.items()}
    lines = ["# kind value-reference order-1 order-2 (internal variables; '-': not provided)"]
    for declaration in (*slave.inputs, *slave.outputs):
        if declaration.internal:
            continue
        if declaration.causality == INPUT:
            names = [derivative_name(declaration.name, k) for k in range(1, DERIVATIVE_ORDER + 1)]
        else:
            names = list(declaration.derivatives) or [derivative_name(declaration.name, k)
                                                      for k in range(1, DERIVATIVE_ORDER + 1)]
        names = [*names, *[""] * DERIVATIVE_ORDER][:DERIVATIVE_ORDER]  # a line always has both orders
        orders = [str(reference[n]) if n in reference else "-" for n in names]
        if any(o != "-" for o in orders):
            lines.append(f"{declaration.causality} {reference[declaration.name]} {' '.join(orders)}")
    return "\n".join(lines) + "\n"


def model_description(slave, standalone: str = "") -> str:
    """modelDescription.xml of the wrapper instance ``slave``, with the capabilities of the
    front library (input interpolation, output derivatives up to DERIVATIVE_ORDER). A standalone
    FMU (``standalone``: what it carries, appended to its description) needs no execution tool."""
    options = {**MODEL_OPTIONS, "needsExecutionTool": not standalone}
    root = slave.to_xml(options)  # pythonfmu writes these options on CoSimulation
    root.find("CoSimulation").set("maxOutputDerivativeOrder", str(DERIVATIVE_ORDER))
    if standalone:
        root.set("description", f"{root.get('description')}. {standalone}")
    return parseString(tostring(root, "UTF-8")).toprettyxml(encoding="UTF-8").decode()


def build_fmu(component: ComponentBuild, destination: Path, front: Path | None = None,
              interpreter: str | None = None, progress=print, runtime: Runtime | None = None) -> Path:
    """Build one FMU into ``destination`` and return its path.

    ``front`` is the compiled front library (compiled here if None); ``interpreter`` the
    text of ``resources/interpreter.txt`` (if None, this interpreter's, as build_all records
    it: without a shared libpython, a warning through ``progress``). With ``runtime`` (cosim.export.
    standalone) the FMU is standalone: it carries that Python and the packages it needs.
    """
    with tempfile.TemporaryDirectory(prefix="suspension_build_") as staging:
        staging = Path(staging)
        front = front or compile_front(staging)
        carried, texts, standalone = {}, {}, ""
        if runtime is not None:
            carried, texts, standalone = carried_runtime(component.requirements, runtime, [front, EXPORT_SOURCE])
            interpreter = STANDALONE_INTERPRETER
        interpreter = interpreter or interpreter_record(sys.executable, component.requirements, warn=progress)
        wrapper = slave_class(component)
        slave = wrapper(instance_name="build", resources=str(staging))
        description = model_description(slave, standalone)
        guid = re.search(r'guid="([^"]+)"', description)[1]
        target = destination / f"{component.model}.fmu"
        with atomic_output(target) as partial:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as fmu:
                fmu.writestr("modelDescription.xml", description)
                fmu.write(front, f"binaries/linux64/{component.model}.so")
                fmu.write(EXPORT_SOURCE, f"binaries/linux64/{EXPORT_LIBRARY}")
                for name, text in bundle(component, guid, wrapper.__name__).items():
                    fmu.writestr(name, text)
                for path, name in component.data_files():
                    fmu.write(path, name)
                fmu.writestr("resources/derivatives.txt", derivative_table(slave))
                fmu.writestr("resources/interpreter.txt", interpreter)
                fmu.write(INTERPRETER_QUERY, f"resources/{INTERPRETER_QUERY.name}")
                fmu.writestr("resources/requirements.txt", "".join(f"{name}\n" for name in component.requirements))
                fmu.writestr(BUILT_GUID, guid)
                for name, path in carried.items():
                    fmu.write(path, name)
                for name, text in texts.items():
                    fmu.writestr(name, text)
    return target


# A standalone FMU's interpreter.txt: no interpreter of the build machine, the runtime it carries
STANDALONE_INTERPRETER = "bundled=resources/python\n"


def pack_ssp(fmu_paths: list[Path], destination: Path, source: Path | None = None) -> Path:
    """Zip the SSDs, the configurations (.ssv files) and the FMUs into ``destination/ActiveSuspension.ssp``
    (``source``: the SSP sources, by default ``ssp/`` of the project folder, see cosim.paths), with
    the whole car's configurations written from them (cosim.export.full_car)."""
    source = source or ssp_sources()
    target = destination / SSP_NAME
    with atomic_output(target) as partial:
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.write(source / "SystemStructure.ssd", "SystemStructure.ssd")
            for name, text in variant_ssds(source).items():
                archive.writestr(f"{name}.ssd", text)
            for ssv in sorted((source / "parameters").glob("*/*.ssv")):
                archive.write(ssv, f"resources/parameters/{ssv.parent.name}/{ssv.name}")
            with tempfile.TemporaryDirectory(prefix="suspension_full_car_") as staging:
                for name, (_, actuator, controller) in full_car_configurations(source).items():
                    archive.writestr(f"{name}.ssd", full_car_ssd(name, actuator, controller))
                for name, files in full_car_parameter_sets(source, Path(staging)).items():
                    for ssv in files:
                        archive.write(ssv, f"resources/parameters/{name}/{ssv.name}")
            for fmu in fmu_paths:
                archive.write(fmu, f"resources/{fmu.name}")
    return target


def variant_ssds(source: Path) -> dict[str, str]:
    """One SSD per configuration, named after it, so that any SSP tool can run any configuration.

    A configuration with its own ``ssp/<name>.ssd`` (another component with other connectors,
    as the hydraulic variant) ships that file; every other one gets SystemStructure.ssd with its
    parameter bindings pointed at ``resources/parameters/<name>/`` and, where
    ``ssp/components.toml`` says so, other FMUs with the same connectors (another controller).
    """
    template = etree.parse(str(source / "SystemStructure.ssd"))
    choices = component_choices(source)
    folders = sorted(p for p in (source / "parameters").iterdir() if p.is_dir())
    unknown = sorted(set(choices) - {folder.name for folder in folders})
    if unknown:
        raise ConfigurationError(f"{source / COMPONENT_CHOICES} names configurations without a folder under "
                                 f"{source / 'parameters'}: {', '.join(unknown)}")
    variants = {}
    for folder in folders:
        own = source / f"{folder.name}.ssd"
        if own.is_file():
            variants[folder.name] = own.read_text()
            continue
        variants[folder.name] = _variant(template, folder.name, choices.get(folder.name, {}), source)
    return variants


_SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"


def _variant(template, configuration: str, models: dict[str, str], source: Path) -> str:
    """SystemStructure.ssd (parsed: ``template``) with its parameter bindings pointed at
    ``configuration``'s parameter sets and the instances ``models`` ({instance: model}) running
    those FMUs, as text."""
    root = deepcopy(template.getroot())
    for binding in root.iter(f"{_SSD}ParameterBinding"):
        binding.set("source", f"resources/parameters/{configuration}/{PurePosixPath(binding.get('source')).name}")
    components = {element.get("name"): element for element in root.iter(f"{_SSD}Component")}
    for instance, model in models.items():
        if model not in MODELS:
            raise ConfigurationError(f"{source / COMPONENT_CHOICES}: [{configuration}] {instance} = {model!r}: "
                                     f"expected one of {', '.join(MODELS)}")
        if instance not in components:
            raise ConfigurationError(f"{source / COMPONENT_CHOICES}: [{configuration}] names instance {instance!r}, "
                                     "which SystemStructure.ssd does not have")
        components[instance].set("source", f"resources/{model}.fmu")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + etree.tostring(root, encoding="unicode") + "\n"


def build_all(destination: Path | None = None, progress=print, python: str | None = None,
              dependencies: str | None = None, standalone: bool = False) -> list[Path]:
    """Build every FMU and the SSP into ``destination`` (default: ``fmus/`` of the project
    folder, see cosim.paths); return the written paths.

    ``python``: the interpreter a host without Python loads (default: this one).
    ``dependencies``: a make target (``fmus/.built``) whose rule over every file the build read
    is written to ``<dependencies>.d`` (cosim.export.dependencies).
    ``standalone``: build the standalone flavour into ``destination/standalone`` instead, FMUs
    that carry this interpreter's Python (cosim.export.standalone).
    """
    destination = destination or built_folder()
    source = ssp_sources()  # before anything is built: a missing project folder fails at once
    if standalone:
        return _build_standalone(destination / STANDALONE_FOLDER, source, progress, dependencies)
    destination.mkdir(parents=True, exist_ok=True)
    requirements = tuple(sorted({name for c in COMPONENTS for name in c.requirements}))
    # this build's own interpreter may lack a shared libpython (a warning); one asked for must have it
    interpreter = interpreter_record(python or sys.executable, requirements, warn=None if python else progress)
    library = dict(line.split("=", 1) for line in interpreter.splitlines())["library"]
    if library:
        progress(f"FMUs for a host without Python load {library}")
    fmus = []
    with tempfile.TemporaryDirectory(prefix="suspension_front_") as staging:
        front = compile_front(Path(staging))
        for component in COMPONENTS:
            progress(f"building {destination / component.model}.fmu")
            fmus.append(build_fmu(component, destination, front, interpreter, progress))
    progress(f"packing {destination / SSP_NAME}")
    ssp = pack_ssp(fmus, destination, source)
    systems = _build_systems(ssp, destination, progress)
    progress(f"writing the FMI cross-check files under {destination / 'cross-check'}")
    for fmu in fmus:
        write_cross_check(fmu, destination / "cross-check", __version__)
    for kind, fmu in zip(SYSTEMS, systems):
        write_system_cross_check(fmu, ssp, destination / "cross-check", __version__, kind.default)
    progress(f"the master's step engine: {compiled_engine()}")  # compiled once here: a run needs no compiler
    _write_dependencies(dependencies, source, progress)
    return [*fmus, ssp, *systems]


def _build_systems(ssp: Path, destination: Path, progress, runtime: Runtime | None = None,
                   front: Path | None = None) -> list[Path]:
    """Both system FMUs (cosim.export.system_plan's SYSTEMS) of the SSP ``ssp`` into ``destination``;
    standalone ones, each carrying ``runtime`` once, with ``runtime``."""
    systems = []
    for kind in SYSTEMS:
        carrying = " that carries one Python" if runtime is not None else ""
        progress(f"building {destination / kind.model}.fmu, {'the whole car' if kind.full_car else 'the system'} "
                 f"as one FMU{carrying}")
        systems.append(build_system_fmu(ssp, destination, kind, runtime, front))
        progress(f"  {systems[-1].stat().st_size / 1e6:.1f} MB")
    return systems


STANDALONE_FOLDER = "standalone"


def _build_standalone(destination: Path, source: Path, progress, dependencies: str | None) -> list[Path]:
    """Every FMU in its standalone flavour, the SSP of them and the two system FMUs, each carrying
    one Python, into ``destination``."""
    destination.mkdir(parents=True, exist_ok=True)
    fmus = []
    with tempfile.TemporaryDirectory(prefix="suspension_standalone_") as staging:
        staging = Path(staging)
        front = compile_front(staging)
        runtime = python_runtime(staging)
        progress(f"standalone FMUs carry CPython {runtime.release} ({sys.executable})")
        for component in COMPONENTS:
            progress(f"building {destination / component.model}.fmu")
            fmus.append(build_fmu(component, destination, front, progress=progress, runtime=runtime))
            progress(f"  {fmus[-1].stat().st_size / 1e6:.1f} MB")
        progress(f"packing {destination / SSP_NAME}")
        ssp = pack_ssp(fmus, destination, source)
        systems = _build_systems(ssp, destination, progress, runtime, front)
    _write_dependencies(dependencies, source, progress)
    return [*fmus, ssp, *systems]


def _write_dependencies(target: str | None, source: Path, progress) -> None:
    if target:
        carried = [path for component in COMPONENTS for path, _ in bundled_sources(component)]
        progress(f"writing {write_rule(target, build_inputs(source, [*FIXED_INPUTS, *carried]))}")
