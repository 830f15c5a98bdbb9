"""The co-simulation runtime: load an SSP, resolve its parameters and run its FMUs.

Nothing here needs the analysis stack (python-control, Dask, pyarrow, matplotlib)::

    from cosim.runtime import load_system, simulate
    with load_system("fmus/ActiveSuspension.ssp") as system:
        result = simulate(system, "thesis-ch4-initial", {"road.height": 0.05}, stop_time=3.0)
"""

from cosim.runtime.master import HeldInputsWarning, communication_steps, simulate
from cosim.runtime.parameters import parameter_values, resolve_parameters
from cosim.runtime.results import Result
from cosim.runtime.schedule import COUPLINGS, DEFAULT_COUPLING
from cosim.runtime.system import System, load_system

__all__ = ["COUPLINGS", "DEFAULT_COUPLING", "HeldInputsWarning", "Result", "System", "communication_steps",
           "load_system", "parameter_values", "resolve_parameters", "simulate"]
