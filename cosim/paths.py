"""Where the project's files are.

The commands that read the sources (``suspension build``) or write configurations into
them (``optimise --write`` and the like) work on a *project folder*: one that holds
``ssp/SystemStructure.ssd``, the SSP sources. It is, in this order:

1. the folder named by the environment variable ``SUSPENSION_PROJECT``;
2. the working directory or the nearest folder above it that holds ``ssp/SystemStructure.ssd``;
3. the checkout this package is imported from, when it is run from one (``pip install -e``).

Commands that only run built files take them relative to the working directory
(``fmus/ActiveSuspension.ssp`` by default) or as given.
"""

from __future__ import annotations

import os
from pathlib import Path

from cosim.errors import ConfigurationError

SSP_NAME = "ActiveSuspension.ssp"
SYSTEM_MODEL = "ActiveSuspensionSystem"  # fmus/ActiveSuspensionSystem.fmu, the whole system as one FMU, beside the SSP
FULL_CAR_SYSTEM_MODEL = "ActiveSuspensionFullCar"  # fmus/ActiveSuspensionFullCar.fmu, the whole car as one FMU
DEFAULT_SSP = Path("fmus") / SSP_NAME  # relative to the working directory
PROJECT_VARIABLE = "SUSPENSION_PROJECT"
_MARKER = Path("ssp") / "SystemStructure.ssd"
PROJECT_RULE = (f"${PROJECT_VARIABLE}, else the nearest folder at or above the working directory holding "
                f"{_MARKER}, else the checkout this package runs from")


def project_root() -> Path:
    """The project folder (see the module's rule).

    Raises:
        ConfigurationError: when ``SUSPENSION_PROJECT`` names a folder without the SSP
            sources, or no project folder is found.
    """
    given = os.environ.get(PROJECT_VARIABLE)
    if given:
        root = Path(given).expanduser().resolve()
        if not (root / _MARKER).is_file():
            raise ConfigurationError(f"{PROJECT_VARIABLE}={given}: no {_MARKER} there; it must name the project "
                                     "folder (a checkout of the sources)")
        return root
    here = Path.cwd().resolve()
    for folder in (here, *here.parents):
        if (folder / _MARKER).is_file():
            return folder
    checkout = Path(__file__).resolve().parent.parent
    if (checkout / _MARKER).is_file():
        return checkout
    raise ConfigurationError(f"no project folder: none at or above {here} holds {_MARKER}, and this package is "
                             f"not run from a checkout; run in a checkout of the sources or set {PROJECT_VARIABLE}")


def ssp_sources() -> Path:
    """The SSP sources: the SSDs and ``parameters/<configuration>/`` folders."""
    return project_root() / "ssp"


def configurations_folder() -> Path:
    """Where configurations are written from: ``ssp/parameters`` of the project folder."""
    return ssp_sources() / "parameters"


# ssp/full-car/<configuration>/controller.ssv: the whole car's central controllers' parameter sets
CENTRAL_FOLDER = "full-car"


def central_designs_folder() -> Path:
    """Where the whole car's central laws are written: ``ssp/full-car`` of the project folder."""
    return ssp_sources() / CENTRAL_FOLDER


def built_folder() -> Path:
    """Where ``suspension build`` writes the FMUs and the SSP: ``fmus/`` of the project folder."""
    return project_root() / "fmus"
