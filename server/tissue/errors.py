"""Errors the engine raises for bad input.

Every error names the argument and the value it got (docs/style.md: Starlette's "expected ... but
got"),
and is raised before anything is changed, so a caller never sees a half-applied update.
"""

from __future__ import annotations


class TissueError(ValueError):
    """Base class of every error the engine raises on bad input."""


class InvalidArgumentError(TissueError):
    """An argument has a value the engine cannot use.

    Attributes:
        argument: the name of the argument, e.g. ``"node"`` or ``"spring_stiffness[12]"``.
        value: the offending value (as given, or a summary of it for arrays).
        expected: what would have been accepted.
    """

    def __init__(self, argument: str, value: object, expected: str) -> None:
        self.argument = argument
        self.value = value
        self.expected = expected
        super().__init__(f"{argument}: expected {expected}, got {value!r}")


class InvalidMeshError(TissueError):
    """Mesh data (positions, edges, elements) that cannot form a model."""


class SingularProblemError(TissueError):
    """A static problem with no unique answer: some nodes can move with no spring resisting."""


def check_positive(argument: str, value: float) -> float:
    """Return ``value`` as float if it is finite and > 0, else raise InvalidArgumentError."""
    number = float(value)
    if not (number > 0.0 and number < float("inf")):
        raise InvalidArgumentError(argument, value, "a finite number > 0")
    return number


def check_non_negative(argument: str, value: float) -> float:
    """Return ``value`` as float if it is finite and >= 0, else raise InvalidArgumentError."""
    number = float(value)
    if not (number >= 0.0 and number < float("inf")):
        raise InvalidArgumentError(argument, value, "a finite number >= 0")
    return number
