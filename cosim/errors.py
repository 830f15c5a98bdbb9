"""The project's exceptions: a small hierarchy derived from built-ins; its base and
ParameterError come from the FMU runtime (``fmu_runtime.errors``).

Every message names the culprit (``instance.variable``, a file, an option),
the offending value and what would have been valid.
"""

from fmu_runtime.errors import ParameterError, SuspensionError

__all__ = ["SuspensionError", "ParameterError", "ConfigurationError", "SimulationError"]


class ConfigurationError(SuspensionError, ValueError):
    """A system description, configuration or option is inconsistent.

    ``problems`` lists each problem found, when several were found at once.
    """

    def __init__(self, message: str, problems: tuple = ()):
        super().__init__(message)
        self.problems = tuple(problems) or (message,)


class SimulationError(SuspensionError, RuntimeError):
    """A component failed while the system was being simulated.

    ``partial`` holds the results up to the last communication point that was complete
    (a :class:`cosim.runtime.results.Result`), or None when the run failed before the first one.
    """

    def __init__(self, message: str, partial=None):
        super().__init__(message)
        self.partial = partial
