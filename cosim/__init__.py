"""Co-simulation master, CLI and analysis for the active-suspension FMU set.

This package is kept import-light on purpose: its modules ``errors``,
``declarations`` and ``fmi_slave`` are bundled into every FMU, and the FMU's
copy of ``cosim`` may be imported before (or instead of) the installed one.
``extend_path`` lets both copies serve the same package.
"""

__path__ = __import__("pkgutil").extend_path(__path__, __name__)

__version__ = "0.1.0"


def __getattr__(name):
    """The public API, imported on first use so that FMUs importing ``cosim`` stay light."""
    import importlib

    exports = {"load_system": "cosim.system", "simulate": "cosim.master", "resolve_parameters": "cosim.master",
               "parameter_values": "cosim.master", "LinearModel": "cosim.linear"}
    if name in exports:
        return getattr(importlib.import_module(exports[name]), name)
    raise AttributeError(f"module 'cosim' has no attribute {name!r}")
