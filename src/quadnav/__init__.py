"""quadnav: quadrotor navigation in unknown 3D environments with limited perception.

The pipeline, one module per stage: :mod:`quadnav.worlds` → :mod:`quadnav.grid` →
:mod:`quadnav.sensing` → :mod:`quadnav.planners` → :mod:`quadnav.envs` →
:mod:`quadnav.agents` → :mod:`quadnav.experiments`, with :mod:`quadnav.flight`,
:mod:`quadnav.plots` and :mod:`quadnav.cli` beside them.
"""

from importlib.metadata import PackageNotFoundError, version

import quadnav.envs  # noqa: F401  (registers the Gymnasium ids; the env classes load lazily)
from quadnav.errors import (
    InfeasibleWorldError,
    InvalidPointError,
    NoPathError,
    QuadnavError,
    WorldFormatError,
)

try:
    __version__ = version("quadnav")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = [
    "InfeasibleWorldError",
    "InvalidPointError",
    "NoPathError",
    "QuadnavError",
    "WorldFormatError",
    "__version__",
]
