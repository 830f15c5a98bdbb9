"""The project's exceptions: a small hierarchy derived from built-ins.

Every message names the culprit (``instance.variable``, a file, an option),
the offending value and what would have been valid.
"""


class SuspensionError(Exception):
    """Base class of every error this project raises on purpose."""


class ParameterError(SuspensionError, ValueError):
    """A parameter value is outside its physical range, or not a number.

    ``problems`` holds ``(name, value, expected)`` for each invalid parameter, so
    that a caller that knows the instance can name it (``plant.body.mass``).
    """

    def __init__(self, message: str, problems: tuple = ()):
        super().__init__(message)
        self.problems = tuple(problems)


class ConfigurationError(SuspensionError, ValueError):
    """A system description, parameter set or option is inconsistent.

    ``problems`` lists each problem found, when several were found at once.
    """

    def __init__(self, message: str, problems: tuple = ()):
        super().__init__(message)
        self.problems = tuple(problems) or (message,)


class SimulationError(SuspensionError, RuntimeError):
    """A component failed while the system was being simulated.

    ``partial`` holds the results up to the last communication point that was complete
    (a :class:`cosim.results.Result`), or None when the run failed before the first one.
    """

    def __init__(self, message: str, partial=None):
        super().__init__(message)
        self.partial = partial
