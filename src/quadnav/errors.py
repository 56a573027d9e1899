"""The exceptions quadnav raises for problems a user can act on.

Every message names the bad value and what was expected; the CLI prints it as one
line and exits with code 2.
"""

__all__ = [
    "InfeasibleWorldError",
    "InvalidPointError",
    "MissingEndpointError",
    "NoPathError",
    "QuadnavError",
    "QuadnavWarning",
    "SizeLimitError",
    "WorldFormatError",
]


class QuadnavError(Exception):
    """Base class of every error quadnav raises on bad input or impossible requests."""


class WorldFormatError(QuadnavError, ValueError):
    """A world document is malformed: missing keys, wrong shapes, NaN, blocks outside bounds."""


class InfeasibleWorldError(QuadnavError, ValueError):
    """The random world generator cannot satisfy its arguments within its budget of tries."""


class InvalidPointError(QuadnavError, ValueError):
    """A start or goal lies outside the grid or inside an (inflated) obstacle."""


class NoPathError(QuadnavError):
    """No collision-free path connects the start to the goal."""


class MissingEndpointError(QuadnavError, ValueError):
    """A world without a start or goal (RotorPy's worlds have none) met a task that needs it."""


class SizeLimitError(QuadnavError, ValueError):
    """A command would build more than its size limits allow (:mod:`quadnav.limits`);
    the message names the flag that raises the limit."""


class QuadnavWarning(UserWarning):
    """Input quadnav repaired on its own (a block clipped to the bounds); printed as one line."""
