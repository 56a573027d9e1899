"""The worlds of a benchmark: a directory of world JSON files, or named generated suites.

``--worlds`` takes either a directory or one or more suite names joined by commas,
each ``FAMILY:SIZE:N`` or ``FAMILY:SIZE:N:SEED`` (``N`` worlds of one family and
size generated from base seed ``SEED``, default 0), e.g. ``random:paper:200``.

Every world is a :class:`BenchWorld`: a name unique in the benchmark (the file
name, or ``FAMILY-SIZE-SEED-I``), a family, and a :class:`~quadnav.worlds.World`
with a start and a goal. ``family`` is the JSON document's ``"family"`` key when
it has one, else the file name without a trailing ``_NN`` or ``-NN``
(``maze_03.json`` and ``maze-3.json`` are of family ``maze``).

A world file without ``start`` / ``goal`` (RotorPy's own worlds leave them out)
gets seeded endpoints (:func:`draw_endpoints`): two free voxel centres of the
inflated grid, joined by a path, at least half the bounds' diagonal apart when
possible (else the farthest pair of the tries), drawn from a generator seeded
by the file name, so that every run and every method sees the same ones.
``start`` / ``goal`` arguments override the file's endpoints.

>>> [w.name for w in parse_worlds("random:paper:2")]
['random-paper-0-0', 'random-paper-0-1']
>>> parse_worlds("random:paper:x")
Traceback (most recent call last):
...
quadnav.bench.suites.BenchError: --worlds suite 'random:paper:x': N must be an integer >= 1, got 'x'
"""

from __future__ import annotations

import os
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from quadnav.errors import QuadnavError, QuadnavWarning, SizeLimitError
from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M, VoxelGrid, with_free_endpoints
from quadnav.io import read_json
from quadnav.limits import DSTAR_BYTES_PER_VOXEL, GENERALIST_BYTES_PER_VOXEL, Limits, check_grid
from quadnav.worldgen.endpoints import ENDPOINT_TRIES, draw_endpoints, name_seed
from quadnav.worlds import World

__all__ = [
    "ENDPOINT_TRIES",
    "BenchError",
    "BenchWorld",
    "draw_endpoints",
    "families",
    "generate_suite",
    "load_world_dir",
    "parse_worlds",
]

_TRAILING_NUMBER = re.compile(r"[_-]\d+$")


class BenchError(QuadnavError, ValueError):
    """A benchmark argument that cannot be used: a bad suite, directory, method or agent."""


@dataclass(frozen=True)
class BenchWorld:
    """One world of a benchmark: its unique name, its family and the world itself."""

    name: str
    family: str
    world: World
    source: str = ""
    """The file it came from, or the suite name."""


# ------------------------------------------------------------------ generated suites
def families() -> list[str]:
    """Names accepted as ``FAMILY`` in a suite (:data:`quadnav.worldgen.FAMILIES`)."""
    from quadnav.worldgen import FAMILIES

    return sorted(FAMILIES)


def generate_suite(family: str, size: str, count: int, seed: int = 0) -> list[World]:
    """``count`` worlds of ``family`` and ``size`` from base seed ``seed``."""
    from quadnav.worldgen import world_suite

    return world_suite(count, family=family, size=size, seed=seed)


def _parse_suite(spec: str) -> list[BenchWorld]:
    parts = spec.split(":")
    where = f"--worlds suite {spec!r}"
    if len(parts) not in (3, 4):
        raise BenchError(f"{where}: expected FAMILY:SIZE:N or FAMILY:SIZE:N:SEED "
                         "(e.g. random:paper:200), or a directory of world JSON files")
    family, size, count_text = parts[:3]
    if family not in families():
        raise BenchError(f"{where}: unknown family {family!r}; expected one of {families()}")
    try:
        from quadnav.worldgen import resolve_size

        resolve_size(size)
    except QuadnavError as exc:
        raise BenchError(f"{where}: {exc}") from None
    count = _int(count_text, 1, f"{where}: N")
    seed = _int(parts[3], 0, f"{where}: SEED") if len(parts) == 4 else 0
    worlds = generate_suite(family, size, count, seed)
    return [BenchWorld(f"{family}-{size}-{seed}-{i}", world.family or family, world, spec)
            for i, world in enumerate(worlds)]


def _int(text: str, minimum: int, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise BenchError(f"{what} must be an integer >= {minimum}, got {text!r}") from None
    if value < minimum:
        raise BenchError(f"{what} must be an integer >= {minimum}, got {value}")
    return value


# ------------------------------------------------------------------ directories
def _world_from_document(path: Path, name: str, data: Any, resolution: float, margin: float,
                         start: Sequence[float] | None,
                         goal: Sequence[float] | None, limits: Limits) -> BenchWorld:
    # ``data``: the file's JSON, read once by load_world_dir; ``name``: the world's name
    # there (its path under the directory, without ``.json``).
    if not isinstance(data, dict):
        raise BenchError(f"{str(path)!r}: a world must be a JSON object")
    missing = [k for k in ("start", "goal") if data.get(k) is None]
    document = dict(data)
    bounds = data.get("bounds", {})
    extents = bounds.get("extents") if isinstance(bounds, dict) else None
    if missing and isinstance(extents, list) and len(extents) == 6:
        # A placeholder inside the bounds so that the world loads; replaced below.
        corner = [extents[0], extents[2], extents[4]]
        document.update({k: corner for k in missing})
    world = _from_dict(document, path, name)
    _check_size(world, name, resolution, limits)
    if missing and (start is None or goal is None):
        drawn = dict(zip(("start", "goal"),
                         draw_endpoints(world, name_seed(name), resolution, margin),
                         strict=True))
        # Only the missing endpoints are drawn; one the file gives is kept.
        start = start if start is not None else (drawn["start"] if "start" in missing
                                                 else world.start)
        goal = goal if goal is not None else (drawn["goal"] if "goal" in missing
                                              else world.goal)
    if start is not None or goal is not None:
        world = world.with_endpoints(world.start if start is None else start,
                                     world.goal if goal is None else goal)
    family = data.get("family")
    if not isinstance(family, str) or not family:
        # A subfolder names its worlds' family; at the top, the name does.
        folder, _, stem = name.rpartition("/")
        family = folder.rpartition("/")[2] if folder else _TRAILING_NUMBER.sub("", stem)
    return BenchWorld(name, family, world, str(path))


def _from_dict(document: dict[str, Any], path: Path, name: str) -> World:
    from quadnav.errors import WorldFormatError

    try:
        return World.from_dict(document, name=name)
    except WorldFormatError as exc:
        raise WorldFormatError(f"{str(path)!r}: {exc}") from None


def load_world_dir(directory: str | Path, *, resolution: float = PAPER_RESOLUTION_M,
                   margin: float = PAPER_MARGIN_M, start: Sequence[float] | None = None,
                   goal: Sequence[float] | None = None,
                   limits: Limits | None = None) -> list[BenchWorld]:
    """Every ``*.json`` world of ``directory`` and of its subfolders (sorted by path),
    with endpoints drawn for those that have none and ``start`` / ``goal`` overriding
    the files'. A world in a subfolder is named by its path under ``directory``
    (``city/03``) and, without a ``family`` key, is of its folder's family (``city``).
    Hidden folders and a bench's own output folders (holding ``results.csv``) are left
    out; the path and flight documents quadnav writes are skipped with one warning."""
    folder = Path(directory)
    files = _world_files(folder)
    worlds: list[tuple[Path, Any]] = []
    skipped: list[str] = []
    for f in files:
        data = read_json(f)
        if _is_quadnav_output(data):
            skipped.append(str(f))
        else:
            worlds.append((f, data))
    if skipped:
        more = f" and {len(skipped) - 3} more" if len(skipped) > 3 else ""
        warnings.warn(f"skipped {', '.join(repr(s) for s in skipped[:3])}{more}: each a "
                      "document quadnav wrote (a path or flight), not a world",
                      QuadnavWarning, stacklevel=3)
    if not worlds:
        skipped_text = f" (only quadnav's own outputs: {len(files)})" if files else ""
        raise BenchError(f"--worlds directory {str(folder)!r} holds no *.json world "
                         f"files{skipped_text}")
    return [_world_from_document(f, f.relative_to(folder).with_suffix("").as_posix(), data,
                                 resolution, margin, start, goal, limits or Limits())
            for f, data in worlds]


def _load_world_file(path: Path, resolution: float, margin: float,
                     start: Sequence[float] | None, goal: Sequence[float] | None,
                     limits: Limits) -> BenchWorld:
    """One world file named in ``--worlds``, read as a directory's are."""
    if not _is_file(str(path)):
        raise BenchError(f"--worlds {str(path)!r}: no such world file")
    data = read_json(path)
    if _is_quadnav_output(data):
        raise BenchError(f"--worlds {str(path)!r} is a document quadnav wrote (a path or "
                         "flight), not a world")
    return _world_from_document(path, path.stem, data, resolution, margin, start, goal,
                                limits)


def _world_files(folder: Path) -> list[Path]:
    """The ``*.json`` files under ``folder``, sorted by path, but for those in hidden
    folders and in the output folders of a bench (which hold ``results.csv``): the walk
    does not go into those."""
    found = []
    for root, dirs, names in os.walk(folder):
        dirs[:] = [d for d in dirs
                   if not d.startswith(".") and not (Path(root, d) / "results.csv").is_file()]
        found += [Path(root, name) for name in names if name.endswith(".json")]
    return sorted(found)


def _is_quadnav_output(data: Any) -> bool:
    """Whether ``data`` is a document quadnav wrote (a path or flight document: its
    ``quadnav_version``, no ``bounds``), which ``quadnav plan`` and ``navigate`` put
    beside their world."""
    return isinstance(data, dict) and "quadnav_version" in data and "bounds" not in data


def _check_size(world: World, name: str, resolution: float, limits: Limits) -> None:
    """Refuse a world whose grid and planner arrays pass the limits, before building them
    (the largest per-voxel arrays of a method: the generalist's, D* Lite's)."""
    try:
        check_grid(world.lower, world.upper, resolution, limits,
                   bytes_per_voxel=max(DSTAR_BYTES_PER_VOXEL, GENERALIST_BYTES_PER_VOXEL))
    except SizeLimitError as exc:
        raise SizeLimitError(f"world {name!r}: {exc}") from None


def _is_dir(text: str) -> bool:
    try:
        return Path(text).is_dir()
    except OSError:  # e.g. a long suite list is no valid file name ("File name too long")
        return False


def _is_file(text: str) -> bool:
    try:
        return Path(text).is_file()
    except OSError:  # as in _is_dir
        return False


def parse_worlds(spec: str, *, resolution: float = PAPER_RESOLUTION_M,
                 margin: float = PAPER_MARGIN_M, start: Sequence[float] | None = None,
                 goal: Sequence[float] | None = None,
                 limits: Limits | None = None) -> list[BenchWorld]:
    """The worlds ``--worlds`` names: directories (:func:`load_world_dir`), world files
    and suites ``FAMILY:SIZE:N[:SEED]``, joined by commas.

    Each world's grid is checked against ``limits`` (:mod:`quadnav.limits`) before
    it is built.

    Raises :class:`BenchError` (one line) on an unknown family or size, a bad
    count or seed, a missing or empty directory, a missing world file, or two worlds
    of one name.
    """
    text = spec.strip()
    if not text:
        raise BenchError("--worlds is empty; expected a directory, a world file or "
                         "FAMILY:SIZE:N")
    # A directory or file whose name holds a comma is one part.
    parts = ([text] if _is_dir(text) or _is_file(text)
             else [part.strip() for part in text.split(",") if part.strip()])
    worlds: list[BenchWorld] = []
    for part in parts:
        if _is_dir(part):
            worlds += load_world_dir(part, resolution=resolution, margin=margin,
                                     start=start, goal=goal, limits=limits)
        elif part.lower().endswith(".json"):
            worlds.append(_load_world_file(Path(part), resolution, margin, start, goal,
                                           limits or Limits()))
        elif ":" in part:
            suite = _parse_suite(part)
            if start is not None or goal is not None:
                suite = [BenchWorld(w.name, w.family, w.world.with_endpoints(
                    w.world.start if start is None else start,
                    w.world.goal if goal is None else goal), w.source) for w in suite]
            worlds += suite
        else:
            raise BenchError(f"--worlds {part!r} is neither a directory, a world file nor a "
                             "suite FAMILY:SIZE:N (e.g. random:paper:200)")
    names = [w.name for w in worlds]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise BenchError(f"--worlds {text!r} names these worlds more than once: {repeated}")
    checked: list[BenchWorld] = []
    refused: list[tuple[str, str]] = []
    for w in worlds:  # a start or goal in an obstacle fails here, not rows later in a worker
        _check_size(w.world, w.name, resolution, limits or Limits())
        grid = VoxelGrid.from_world(w.world, resolution, margin)
        try:
            # One within the margin of an obstacle moves to the nearest free voxel.
            world = with_free_endpoints(w.world, grid)
        except QuadnavError as exc:
            refused.append((w.name, f"world {w.name!r} ({w.source}): {exc}"))
            continue
        checked.append(w if world is w.world else BenchWorld(w.name, w.family, world, w.source))
    if refused:  # every such world at once, so that one run tells them all
        others = [repr(name) for name, _ in refused[1:]]
        more = (f" (and {len(others)} more: worlds {', '.join(others)})" if others else "")
        raise BenchError(refused[0][1] + more)
    return checked

