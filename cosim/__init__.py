"""Co-simulation master, CLI and analysis for the active-suspension FMU set.

The public API is imported on first use, so that ``import cosim`` stays light.
"""

__version__ = "0.1.0"


def __getattr__(name):
    """The public API, imported on first use."""
    import importlib

    exports = {"load_system": "cosim.system", "simulate": "cosim.master", "resolve_parameters": "cosim.master",
               "parameter_values": "cosim.master", "LinearModel": "cosim.linear"}
    if name in exports:
        return getattr(importlib.import_module(exports[name]), name)
    raise AttributeError(f"module 'cosim' has no attribute {name!r}")
