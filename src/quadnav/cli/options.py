"""Command-line options generated from a settings dataclass.

Every field of a settings ``@dataclass`` becomes ``--field-name`` with the field's
default and its ``metadata={"help": ...}`` as help, so that the CLI and the Python
API cannot drift apart.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import types
import typing
from typing import TYPE_CHECKING, Any, TypeVar, Union, get_args, get_origin

from quadnav.errors import QuadnavError
from quadnav.limits import (
    DEFAULT_MAX_DRAWN_BLOCKS,
    DEFAULT_MAX_MEMORY_GB,
    DEFAULT_MAX_SIM_STEPS,
    DEFAULT_MAX_VOXELS,
    Limits,
)

if TYPE_CHECKING:
    from quadnav.agents import LearnerSettings
    from quadnav.worlds import World

__all__ = [
    "add_dataclass_arguments",
    "add_endpoint_options",
    "add_limit_options",
    "add_rerun_options",
    "apply_endpoints",
    "check_learner_size",
    "dataclass_from_args",
    "finite_float",
    "limits_from_args",
    "nonnegative_int",
    "positive_float",
    "positive_int",
]

T = TypeVar("T")


def finite_float(text: str) -> float:
    """argparse type: a finite float."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite float > 0."""
    value = finite_float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def add_limit_options(parser: argparse.ArgumentParser, *, blocks: bool = False,
                      sim_steps: bool = False) -> None:
    """Add ``--max-voxels`` and ``--max-memory-gb`` (and with ``blocks``,
    ``--max-blocks``, with ``sim_steps``, ``--max-sim-steps``): the size limits of
    :mod:`quadnav.limits` that every command checks its arguments against before it
    builds anything."""
    group = parser.add_argument_group(
        "size limits", "checked before anything is built; the defaults keep a command "
                       "under about 4 GB of memory")
    group.add_argument("--max-voxels", type=positive_int, default=DEFAULT_MAX_VOXELS,
                       metavar="N", help=f"refuse a grid of more voxels "
                                         f"(default: {DEFAULT_MAX_VOXELS:,})")
    group.add_argument("--max-memory-gb", type=positive_float, default=DEFAULT_MAX_MEMORY_GB,
                       metavar="GB", help="refuse what would need more memory for its "
                                          f"arrays, GB (default: {DEFAULT_MAX_MEMORY_GB:g})")
    if blocks:
        group.add_argument("--max-blocks", type=positive_int, default=DEFAULT_MAX_DRAWN_BLOCKS,
                           metavar="N", help="refuse to draw more blocks, ~4 s per 20,000 "
                                             f"(default: {DEFAULT_MAX_DRAWN_BLOCKS:,})")
    if sim_steps:
        group.add_argument("--max-sim-steps", type=positive_int, default=DEFAULT_MAX_SIM_STEPS,
                           metavar="N", help="refuse a flight of more simulation steps "
                                             f"(default: {DEFAULT_MAX_SIM_STEPS:,})")


def limits_from_args(args: argparse.Namespace) -> Limits:
    """The :class:`~quadnav.limits.Limits` of the options :func:`add_limit_options` added."""
    return Limits(max_voxels=getattr(args, "max_voxels", DEFAULT_MAX_VOXELS),
                  max_memory_gb=getattr(args, "max_memory_gb", DEFAULT_MAX_MEMORY_GB),
                  max_blocks=getattr(args, "max_blocks", DEFAULT_MAX_DRAWN_BLOCKS),
                  max_sim_steps=getattr(args, "max_sim_steps", DEFAULT_MAX_SIM_STEPS))


def check_learner_size(world: World, settings: LearnerSettings, limits: Limits,
                       runs: int = 1) -> None:
    """Refuse (one line, exit 2) a learner past the size limits, before building it;
    ``runs`` learners train at once (``reproduce --jobs``)."""
    from quadnav.limits import check_learner

    check_learner(world.lower, world.upper, settings.navigation.resolution, limits,
                  hidden_units=settings.hidden_units, batch_size=settings.batch_size,
                  max_epochs=settings.max_epochs, runs=runs)


def _int_at_least(text: str, minimum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {value}")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    return _int_at_least(text, 1)


def nonnegative_int(text: str) -> int:
    """argparse type: an integer >= 0."""
    return _int_at_least(text, 0)


def add_grid_options(parser: argparse.ArgumentParser, *, from_file: bool = False) -> None:
    """``--resolution`` and ``--margin`` (m), the paper's 0.25 and 0.2 by default; with
    ``from_file`` they default to None (the input file's, else the paper's)."""
    from quadnav.grid import PAPER_MARGIN_M, PAPER_RESOLUTION_M

    where = "the path file's, else " if from_file else ""
    parser.add_argument("--resolution", type=finite_float,
                        default=None if from_file else PAPER_RESOLUTION_M,
                        help=f"voxel size, m (default: {where}{PAPER_RESOLUTION_M})")
    parser.add_argument("--margin", type=finite_float,
                        default=None if from_file else PAPER_MARGIN_M,
                        help=f"obstacle inflation, m (default: {where}{PAPER_MARGIN_M})")


def add_rerun_options(parser: argparse.ArgumentParser, what: str) -> None:
    """``--resume`` and ``--overwrite`` (exclusive): what to do with ``what`` (the runs
    already in the output folder); without either, a rerun is refused."""
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true",
                       help=f"keep {what} when complete and continue it from its last "
                            "completed episode when interrupted (the result equals an "
                            "unbroken run's)")
    again.add_argument("--overwrite", action="store_true", help=f"replace {what}")


def add_endpoint_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--start X Y Z`` and ``--goal X Y Z`` (metres), which override the world's."""
    group = parser.add_argument_group(
        "endpoints", "start and goal in m; they override the world file's, and are needed "
                     "for worlds without them (RotorPy's)")
    for name in ("start", "goal"):
        group.add_argument(f"--{name}", nargs=3, type=finite_float, default=None,
                           metavar=("X", "Y", "Z"),
                           help=f"{name} point, m (default: the world's {name})")


def apply_endpoints(world: World, args: argparse.Namespace, *, required: bool = True) -> World:
    """``world`` with the ``--start`` / ``--goal`` the user gave.

    With ``required`` (the default) a world left without a start or goal raises
    :class:`~quadnav.errors.MissingEndpointError` ("world 'pillar' has no start;
    give --start X Y Z"), which the CLI prints as one line with exit code 2.
    """
    world = world.with_endpoints(getattr(args, "start", None), getattr(args, "goal", None))
    if required:
        world.endpoints()
    return world


def _bool(text: str) -> bool:
    lowered = text.lower()
    if lowered in ("1", "true", "yes", "on"):
        return True
    if lowered in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")


def _unwrap_optional(tp: Any) -> tuple[Any, bool]:
    if get_origin(tp) in (Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return tp, False


def add_dataclass_arguments(
    parser: argparse.ArgumentParser, cls: type, *, exclude: tuple[str, ...] = ()
) -> None:
    """Add ``--name`` options for each field of dataclass ``cls`` (defaults: None = keep).

    Options default to ``None`` so that :func:`dataclass_from_args` can tell which
    ones the user set and apply them over a preset. A field that is itself a
    dataclass (the embedded :class:`~quadnav.navigation.NavigationSettings`) adds
    its own fields' options, under their own names.
    """
    hints = typing.get_type_hints(cls)
    group = parser.add_argument_group(f"{cls.__name__} fields")
    for field in dataclasses.fields(cls):
        if field.name in exclude or not field.init:
            continue
        tp, _ = _unwrap_optional(hints[field.name])
        if dataclasses.is_dataclass(tp):
            add_dataclass_arguments(parser, tp, exclude=exclude)  # type: ignore[arg-type]
            continue
        default = field.default if field.default is not dataclasses.MISSING else None
        help_text = field.metadata.get("help", "")
        kwargs: dict[str, Any] = {"default": None, "dest": f"opt_{field.name}"}
        literal = get_origin(tp) is typing.Literal
        if literal:
            kwargs["choices"] = list(get_args(tp))
            kwargs["type"] = type(get_args(tp)[0])
        elif tp is bool:
            kwargs["type"] = _bool
            kwargs["metavar"] = "BOOL"
        elif tp is float:
            kwargs["type"] = finite_float
        elif tp is int:
            kwargs["type"] = int
        elif tp is str:
            kwargs["type"] = str
        else:
            continue  # composite fields are not exposed on the command line
        kwargs.setdefault("metavar", None if literal else field.name.upper())
        kwargs["help"] = f"{help_text} (default: {default})".strip()
        group.add_argument(f"--{field.name.replace('_', '-')}", **kwargs)


def dataclass_from_args(base: T, args: argparse.Namespace) -> T:
    """``base`` (a dataclass instance, e.g. a preset) with the options the user set,
    embedded dataclass fields included."""
    changes: dict[str, Any] = {}
    for f in dataclasses.fields(base):  # type: ignore[arg-type]
        value = getattr(base, f.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            nested = dataclass_from_args(value, args)
            if nested != value:
                changes[f.name] = nested
        elif getattr(args, f"opt_{f.name}", None) is not None:
            changes[f.name] = getattr(args, f"opt_{f.name}")
    try:
        return dataclasses.replace(base, **changes)  # type: ignore[type-var]
    except (TypeError, ValueError) as exc:
        raise QuadnavError(str(exc)) from None
