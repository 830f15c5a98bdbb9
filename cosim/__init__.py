"""Co-simulation master, build, analysis, report and CLI of the active-suspension FMU set.

The package is layered; each layer imports only from the ones before it:

``cosim.errors``, ``cosim.files``, ``cosim.paths``
    exceptions, result files, where the project's folders are;
``cosim.runtime``
    load an SSP, resolve parameters, run the FMUs (fmpy, numpy; nothing of the analysis stack);
``cosim.export``, ``cosim.analysis``
    build and check the FMUs and SSP; linear model, optimisation, chapter studies, sweeps;
``cosim.report``
    plots and the thesis report;
``cosim.cli``
    the ``suspension`` command, one module per sub-command.

The runtime's entry points are here as well, ``from cosim import load_system, simulate``,
imported on first use (PEP 562): importing ``cosim`` or any light module of it (the CLI's
parsers) loads neither the runtime nor fmpy nor NumPy.
"""

from fmu_runtime import __version__

_RUNTIME = ("load_system", "parameter_values", "resolve_parameters", "simulate")
__all__ = ["__version__", *_RUNTIME]


def __getattr__(name: str):
    """The runtime's entry point ``name`` (cosim.runtime), imported on first use."""
    if name not in _RUNTIME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from cosim import runtime

    value = getattr(runtime, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_RUNTIME})
