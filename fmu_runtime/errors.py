"""The errors an FMU's own code raises: the base of the project's exception hierarchy.

Every message names the culprit (``instance.variable``), the offending value and what
would have been valid. The host side adds its own (``cosim.errors``) on this base.
"""

from __future__ import annotations

from typing import Any, Iterable, NamedTuple


class SuspensionError(Exception):
    """Base class of every error this project raises on purpose."""


class Problem(NamedTuple):
    """One invalid parameter: its name, the value given and what would have been valid."""

    name: str
    value: Any
    expected: str

    def __str__(self) -> str:
        return f"{self.name} = {self.value!r}: expected {self.expected}"


class ParameterError(SuspensionError, ValueError):
    """A parameter value is outside its physical range, or not a number.

    It is built from its problems, never from a free message, and writes its message from
    them, so that every raise site reads the same and nothing that catches it has to rebuild
    the text::

        ParameterError([("body.mass", -5.0, "a finite number in (0, inf) kg")])
        # body.mass = -5.0: expected a finite number in (0, inf) kg

    A problem is a :class:`Problem` (or a ``(name, value, expected)`` triple); a host that
    relays what a component logged, and so knows only that text, gives the text. ``problems``
    keeps them; :meth:`within` names them ``instance.name``.

    Raises:
        TypeError: for no problems, or one that is neither a triple nor a text.
    """

    def __init__(self, problems: Iterable[Problem | tuple[str, Any, str] | str]):
        if isinstance(problems, (str, bytes)):
            raise TypeError("ParameterError takes its problems, (name, value, expected) triples or texts, not a "
                            f"message: got {problems!r}")
        checked = tuple(_problem(problem) for problem in problems)
        if not checked:
            raise TypeError("ParameterError needs at least one problem")
        super().__init__("; ".join(str(problem) for problem in checked))
        self.problems: tuple[Problem | str, ...] = checked

    def within(self, instance: str) -> "ParameterError":
        """The same problems with their names qualified by ``instance`` (``plant.body.mass``); a
        relayed text is prefixed by ``instance:`` unless it already names it."""
        if not instance:
            return self
        return ParameterError(
            Problem(f"{instance}.{p.name}", p.value, p.expected) if isinstance(p, Problem)
            else p if p.startswith(f"{instance}.") or p.startswith(f"{instance}:") else f"{instance}: {p}"
            for p in self.problems)


def _problem(problem) -> Problem | str:
    if isinstance(problem, str) and problem:
        return problem
    if isinstance(problem, tuple) and len(problem) == 3 and isinstance(problem[0], str) and problem[0] \
            and isinstance(problem[2], str) and problem[2]:
        return Problem(*problem)
    raise TypeError(f"a problem of a ParameterError is a (name, value, expected) triple or a text, not {problem!r}")
