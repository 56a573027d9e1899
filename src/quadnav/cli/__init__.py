"""The ``quadnav`` command line.

Each command lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``handler`` to a function
``(args) -> int`` returning the exit code. Errors a user can act on
(:class:`~quadnav.errors.QuadnavError`, unreadable files) become one line on
stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import TextIO

from quadnav import __version__
from quadnav.errors import QuadnavError, QuadnavWarning

__all__ = ["COMMAND_MODULES", "build_parser", "main"]

COMMAND_MODULES: tuple[str, ...] = (
    "world",
    "plan",
    "train",
    "reproduce",
    "fly",
    "bench",
    "generalist",
    "navigate",
)
"""Modules of :mod:`quadnav.cli` that register a command, in ``--help`` order."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        # One line and exit code 2, like every other bad input.
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every command registered."""
    parser = _Parser(
        prog="quadnav",
        description="Quadrotor navigation in unknown 3D worlds with limited perception.",
    )
    parser.add_argument("--version", action="version", version=f"quadnav {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subparsers.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(f"quadnav.cli.{name}").register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 a reported failure, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _one_line_warning(args.command)
            code: int = args.handler(args)
    except QuadnavError as exc:
        print(f"quadnav {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        name = exc.filename if exc.filename is not None else ""
        print(f"quadnav {args.command}: error: {exc.strerror or exc}: {name!r}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"quadnav {args.command}: interrupted", file=sys.stderr)
        return 130
    return code


def _one_line_warning(command: str) -> Callable[..., None]:
    """A ``warnings.showwarning`` that prints a :class:`QuadnavWarning` as one line."""
    default = warnings.showwarning

    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int,
             file: TextIO | None = None, line: str | None = None) -> None:
        if issubclass(category, QuadnavWarning):
            print(f"quadnav {command}: warning: {message}", file=sys.stderr)
        else:
            default(message, category, filename, lineno, file, line)

    return show


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
