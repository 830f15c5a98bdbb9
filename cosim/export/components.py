"""The one registry of the shipped components, and where their sources are.

Everything that needs the list of FMUs (the build, the cross-check files, the tests)
takes it from :data:`COMPONENTS`.
"""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import dataclass
from importlib import import_module
from pathlib import Path

from cosim.errors import ConfigurationError
from cosim.paths import project_root

# The project's packages an FMU may bundle.
PROJECT_PACKAGES = ("fmu_runtime", "plant", "actuator", "controller")


@dataclass(frozen=True)
class ComponentBuild:
    """How to build one FMU: its wrapper script (the class in it whose ``model_name`` is
    ``model``) and the packages it needs at run time besides the standard library.

    ``script`` is ``<package>/<module>.py`` for a wrapper in one of the project's packages
    (found where Python imports that package from), or a path of its own (relative to the
    project folder) for a wrapper outside them, as a test's FMU. ``data`` names folders
    ``<package>/<folder>`` whose files the FMU carries in ``resources/<folder>/``.
    """

    model: str
    script: str
    requirements: tuple[str, ...]
    data: tuple[str, ...] = ()

    def data_files(self) -> list[tuple[Path, str]]:
        """(file, name in the FMU) of every data file the FMU carries."""
        files = []
        for folder in self.data:
            top, *rest = Path(folder).parts
            source = package_folder(top).joinpath(*rest)
            files += [(path, f"resources/{Path(*rest)}/{path.name}") for path in sorted(source.iterdir())
                      if path.is_file()]
        return files

    @property
    def module(self) -> str:
        """The wrapper's module name, as the analysis side imports it (``plant.quarter_car_fmu``)."""
        path = Path(self.script)
        return ".".join((*path.parent.parts, path.stem)) if path.parts[0] in PROJECT_PACKAGES else path.stem

    @property
    def path(self) -> Path:
        """The wrapper script's file."""
        parts = Path(self.script).parts
        if parts[0] in PROJECT_PACKAGES:
            return package_folder(parts[0]).joinpath(*parts[1:])
        script = Path(self.script)
        return (script if script.is_absolute() else project_root() / script).resolve()


COMPONENTS = (
    ComponentBuild("QuarterCar", "plant/quarter_car_fmu.py", ("numpy",)),
    ComponentBuild("FullCar", "plant/full_car_fmu.py", ("numpy",)),
    ComponentBuild("RoadProfile", "plant/road_profile_fmu.py", ("numpy",), data=("plant/roads",)),
    ComponentBuild("TwoTrackRoad", "plant/two_track_road_fmu.py", ("numpy",), data=("plant/roads",)),
    ComponentBuild("LinearActuator", "actuator/linear_actuator_fmu.py", ()),
    ComponentBuild("HydraulicActuator", "actuator/hydraulic_actuator_fmu.py", ()),
    ComponentBuild("FeedbackController", "controller/feedback_controller_fmu.py", ()),
    ComponentBuild("SkyhookController", "controller/skyhook_controller_fmu.py", ()),
    ComponentBuild("StateFeedbackController", "controller/state_feedback_controller_fmu.py", ()),
    ComponentBuild("VehicleController", "controller/vehicle_controller_fmu.py", ("numpy",)),
)
MODELS = tuple(component.model for component in COMPONENTS)


def package_folder(package: str) -> Path:
    """The folder Python imports the project package ``package`` from."""
    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        raise ConfigurationError(f"package {package!r} is not importable: install the project (pip install -e .)")
    return Path(next(iter(spec.submodule_search_locations))).resolve()


def component_of(model: str) -> ComponentBuild:
    """The registry's entry of ``model``."""
    for entry in COMPONENTS:
        if entry.model == model:
            return entry
    raise ConfigurationError(f"no component {model!r}; known: {', '.join(MODELS)}")


def slave_class(component: ComponentBuild):
    """The wrapper class of ``component``, imported as the analysis side sees it."""
    script = component.path
    if str(script.parent) not in sys.path and component.module == script.stem:
        sys.path.insert(0, str(script.parent))
    module = import_module(component.module)
    for value in vars(module).values():
        if isinstance(value, type) and getattr(value, "model_name", None) == component.model \
                and value.__module__ == module.__name__:
            return value
    raise ConfigurationError(f"{component.script} defines no FMU wrapper with model_name = {component.model!r}")
