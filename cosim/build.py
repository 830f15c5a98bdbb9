"""Build the FMUs with pythonfmu and pack them with the SSD and parameter sets.

``suspension build`` writes ``fmus/<Model>.fmu`` for each component and
``fmus/ActiveSuspension.ssp``: SystemStructure.ssd (bound to ``passive``) and one variant
SSD per configuration at the root, FMUs and .ssv files under ``resources/``. Every file is written to a temporary name and renamed when
complete, so an interrupted build never leaves a half-written archive.
"""

from __future__ import annotations

import re
import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

from cosim.results import atomic_output

REPOSITORY = Path(__file__).resolve().parent.parent
SSP_SOURCE = REPOSITORY / "ssp"
SSP_NAME = "ActiveSuspension.ssp"
# The modules of ``cosim`` that every FMU needs at run time (the generic FMI layer).
FMU_RUNTIME_MODULES = ("__init__.py", "errors.py", "declarations.py", "fmi_slave.py")
# The GUID of the model description an FMU was built with, kept beside its Python model: a
# modelDescription.xml from another build (other value references) is refused, not run.
BUILT_GUID = "resources/guid.txt"


@dataclass(frozen=True)
class ComponentBuild:
    """How to build one FMU: its wrapper script and the packages it needs at run time."""

    model: str
    script: str
    requirements: tuple[str, ...]


COMPONENTS = (
    ComponentBuild("QuarterCar", "plant/quarter_car_fmu.py", ("numpy", "scipy")),
    ComponentBuild("RoadProfile", "plant/road_profile_fmu.py", ()),
    ComponentBuild("LinearActuator", "actuator/linear_actuator_fmu.py", ()),
    ComponentBuild("HydraulicActuator", "actuator/hydraulic_actuator_fmu.py", ()),
    ComponentBuild("FeedbackController", "controller/feedback_controller_fmu.py", ()),
)


def build_fmu(component: ComponentBuild, destination: Path) -> Path:
    """Build one FMU into ``destination`` and return its path."""
    from pythonfmu import FmuBuilder

    script = REPOSITORY / component.script
    with tempfile.TemporaryDirectory(prefix="suspension_build_") as staging:
        staging = Path(staging)
        runtime = staging / "cosim"
        runtime.mkdir()
        for module in FMU_RUNTIME_MODULES:
            shutil.copy2(REPOSITORY / "cosim" / module, runtime / module)
        requirements = staging / "requirements.txt"
        requirements.write_text("".join(f"{name}\n" for name in ("pythonfmu", *component.requirements)))
        partial = staging / f"{component.model}.fmu"
        FmuBuilder.build_FMU(script, dest=partial, project_files=[script.parent, runtime, requirements],
                             canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        with zipfile.ZipFile(partial, "a") as fmu:  # the model remembers the description it was built with
            guid = re.search(r'guid="([^"]+)"', fmu.read("modelDescription.xml").decode())[1]
            fmu.writestr(BUILT_GUID, guid)
        target = destination / f"{component.model}.fmu"
        shutil.move(str(partial), target)
    return target


def pack_ssp(fmu_paths: list[Path], destination: Path, source: Path = SSP_SOURCE) -> Path:
    """Zip the SSD, the parameter sets and the FMUs into ``destination/ActiveSuspension.ssp``."""
    target = destination / SSP_NAME
    with atomic_output(target) as partial:
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.write(source / "SystemStructure.ssd", "SystemStructure.ssd")
            for name, text in variant_ssds(source).items():
                archive.writestr(f"{name}.ssd", text)
            for ssv in sorted((source / "parameters").glob("*/*.ssv")):
                archive.write(ssv, f"resources/parameters/{ssv.parent.name}/{ssv.name}")
            for fmu in fmu_paths:
                archive.write(fmu, f"resources/{fmu.name}")
    return target


def variant_ssds(source: Path = SSP_SOURCE) -> dict[str, str]:
    """One SSD per configuration, named after it, so that any SSP tool can run any configuration.

    A configuration with its own ``ssp/<name>.ssd`` (another component, as the hydraulic
    variant) ships that file; every other one gets SystemStructure.ssd with its parameter
    bindings pointed at ``resources/parameters/<name>/``.
    """
    template = (source / "SystemStructure.ssd").read_text()
    variants = {}
    for folder in sorted(p for p in (source / "parameters").iterdir() if p.is_dir()):
        own = source / f"{folder.name}.ssd"
        variants[folder.name] = own.read_text() if own.is_file() else re.sub(
            r'source="resources/parameters/[^/"]+/', f'source="resources/parameters/{folder.name}/', template)
    return variants


def build_all(destination: Path = REPOSITORY / "fmus", progress=print) -> list[Path]:
    """Build every FMU and the SSP into ``destination``; return the written paths."""
    destination.mkdir(parents=True, exist_ok=True)
    fmus = []
    for component in COMPONENTS:
        progress(f"building {destination / component.model}.fmu")
        fmus.append(build_fmu(component, destination))
    progress(f"packing {destination / SSP_NAME}")
    ssp = pack_ssp(fmus, destination)
    from cosim import __version__
    from cosim.cross_check import write as write_cross_check

    progress(f"writing the FMI cross-check files under {destination / 'cross-check'}")
    for fmu in fmus:
        write_cross_check(fmu, destination / "cross-check", __version__)
    return [*fmus, ssp]
