"""What every FMU of the project carries at run time: the generic FMI layer.

``declarations`` (connectors and parameters, declared once), ``fmi_slave`` (the pythonfmu
slave built on them), ``errors``, and ``front/`` (the C front library that is each FMU's
binary). The build bundles this package into every FMU under a name private to that FMU
and build, so it imports only the standard library, pythonfmu and itself.
"""

# The project's version, stated once: the FMUs' model descriptions, the cross-check
# folders and the installed distribution (pyproject.toml reads it from here) all use it.
__version__ = "0.1.0"
