"""Co-simulation master, build, analysis, report and CLI of the active-suspension FMU set.

The package is layered; each layer imports only from the ones before it:

``cosim.errors``, ``cosim.files``, ``cosim.paths``
    exceptions, result files, where the project's folders are;
``cosim.runtime``
    load an SSP, resolve parameters, run the FMUs (fmpy, numpy; nothing of the analysis stack);
``cosim.build``, ``cosim.analysis``
    build and check the FMUs and SSP; linear model, optimisation, chapter studies, sweeps;
``cosim.report``
    plots and the thesis report;
``cosim.cli``
    the ``suspension`` command, one module per sub-command.

The runtime's entry points are here as well: ``from cosim import load_system, simulate``.
"""

from cosim.runtime import load_system, parameter_values, resolve_parameters, simulate
from fmu_runtime import __version__

__all__ = ["__version__", "load_system", "parameter_values", "resolve_parameters", "simulate"]
