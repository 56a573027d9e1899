"""quadnav: quadrotor navigation in unknown 3D environments with limited perception.

The method of *Application of Q-Learning Neural Network in Quadrotor Path
Planning with Limited Environment Perception* (a Q-learner with a neural
network, in a "standard" and a "persistent searching" variant), beside what it
is compared with: A* and Dijkstra with the full map, D* Lite with the same
limited perception (the paper's 14 rays), Gymnasium environments any RL library
trains on, and RotorPy flights of the planned paths.

Start with the ``quadnav`` command (``quadnav --help``, or ``python -m quadnav``)
or, in Python::

    from quadnav.worlds import paper_world
    from quadnav.grid import VoxelGrid
    from quadnav.planners import astar

    world = paper_world()                          # the paper's 5 x 4 x 2 m map
    grid = VoxelGrid.from_world(world)             # 0.25 m voxels, 0.2 m margin
    plan = astar(grid, (2, 2, 2), (16, 8, 6))      # cost 18.93 voxels

``import quadnav.envs`` registers the Gymnasium ids (``quadnav/PaperMap-v0`` and
the others); ``import quadnav`` itself loads neither Gymnasium nor torch.

The pipeline, one module per stage: :mod:`quadnav.worlds` → :mod:`quadnav.grid` →
:mod:`quadnav.sensing` → :mod:`quadnav.navigation` → :mod:`quadnav.planners` →
:mod:`quadnav.worldgen` → :mod:`quadnav.envs` → :mod:`quadnav.agents` →
:mod:`quadnav.experiments`, with :mod:`quadnav.flight`, :mod:`quadnav.plots` and
:mod:`quadnav.cli` beside them; each imports only stages before it
(``tests/test_import_graph.py``). Errors a user can act on are
:class:`quadnav.errors.QuadnavError` subclasses (also importable from here);
size limits live in :mod:`quadnav.limits`, atomic output in :mod:`quadnav.io`.
"""

from importlib.metadata import PackageNotFoundError, version

from quadnav.errors import (  # noqa: F401 (re-exported for ``from quadnav import ...``)
    InfeasibleWorldError,
    InvalidPointError,
    NoPathError,
    QuadnavError,
    WorldFormatError,
)
from quadnav.kernel_cache import forget_stale_kernels

# Before any kernel module loads its numba caches (quadnav.kernel_cache).
forget_stale_kernels(__path__[0])

try:
    __version__ = version("quadnav")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

# The error classes stay importable from here, but ``help(quadnav)`` documents
# the package, not them: pydoc lists only what ``__all__`` names.
__all__ = ["__version__"]
