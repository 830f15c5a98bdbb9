"""The errors an FMU's own code raises: the base of the project's exception hierarchy.

Every message names the culprit (``instance.variable``), the offending value and what
would have been valid. The host side adds its own (``cosim.errors``) on this base.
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
