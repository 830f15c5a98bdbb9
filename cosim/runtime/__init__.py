"""The co-simulation runtime: load an SSP, resolve its parameters and run its FMUs.

Nothing here needs the analysis stack (python-control, Dask, pyarrow, matplotlib)::

    from cosim.runtime import load_system, simulate
    with load_system("fmus/ActiveSuspension.ssp") as system:
        result = simulate(system, "thesis-ch4-initial", {"road.height": 0.05}, stop_time=3.0)

The names below are imported on first use (PEP 562), so that importing a light module of the
runtime (``cosim.runtime.couplings``) loads neither fmpy nor NumPy.
"""

from importlib import import_module

# name -> the module of this package that defines it
_EXPORTS = {"HeldInputsWarning": "master", "communication_steps": "master", "simulate": "master",
            "parameter_values": "parameters", "resolve_parameters": "parameters", "Result": "results",
            "COUPLINGS": "couplings", "DEFAULT_COUPLING": "couplings", "System": "system", "load_system": "system"}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    """The runtime's entry point ``name``, imported from its module on first use."""
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
