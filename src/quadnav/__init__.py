"""quadnav: quadrotor navigation in unknown 3D environments with limited perception.

``import quadnav.envs`` registers the Gymnasium ids (``quadnav/PaperMap-v0`` and
the others); ``import quadnav`` itself loads neither Gymnasium nor torch.

The pipeline, one module per stage: :mod:`quadnav.worlds` → :mod:`quadnav.grid` →
:mod:`quadnav.sensing` → :mod:`quadnav.navigation` → :mod:`quadnav.planners` →
:mod:`quadnav.worldgen` → :mod:`quadnav.envs` → :mod:`quadnav.agents` →
:mod:`quadnav.experiments`, with :mod:`quadnav.flight`, :mod:`quadnav.plots` and
:mod:`quadnav.cli` beside them; each imports only stages before it
(``tests/test_import_graph.py``).
"""

from importlib.metadata import PackageNotFoundError, version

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
