"""The ``quadnav`` command line.

Each command lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``handler`` to a function
``(args) -> int`` returning the exit code. The contract of every command:

- exit code 0 on success, 1 for a reported failure (a flight that collides, a
  training that diverges), 2 for bad input, 130 when interrupted (Ctrl-C or
  SIGTERM, which is treated as Ctrl-C);
- errors a user can act on (:class:`~quadnav.errors.QuadnavError`, unreadable
  files) are one line on stderr naming the problem, never a traceback;
- sizes are checked before anything is built (:mod:`quadnav.limits`);
- outputs are published together or not at all (:mod:`quadnav.io`);
- ``--quiet`` silences progress bars and information lines (errors and
  warnings still print).
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import importlib
import io
import os
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TextIO

from quadnav import __version__
from quadnav.errors import QuadnavError, QuadnavWarning

__all__ = ["COMMAND_MODULES", "build_parser", "main", "run"]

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


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The top-level parser with every command registered, or only the command
    ``only`` (what :func:`main` builds to run one: the other commands' modules, and
    what they import, are not loaded)."""
    parser = _Parser(
        prog="quadnav",
        description="Quadrotor navigation in unknown 3D worlds with limited perception.",
    )
    parser.add_argument("--version", action="version", version=f"quadnav {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subparsers.required = True
    for name in COMMAND_MODULES if only not in COMMAND_MODULES else (only,):
        importlib.import_module(f"quadnav.cli.{name}").register(subparsers)
    for command in _leaf_parsers(parser):
        command.add_argument("-q", "--quiet", action="store_true",
                             help="no progress bars and no information lines on stdout "
                                  "(errors and warnings still print)")
    return parser


def _leaf_parsers(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    """The parsers of runnable commands (``world new``, ``plan``, ...)."""
    actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not actions and parser.prog != "quadnav":
        yield parser
    for action in actions:
        for sub in dict.fromkeys(action.choices.values()):
            yield from _leaf_parsers(sub)


def _command_name(args: argparse.Namespace) -> str:
    """``world show``, ``plan``, ``generalist train``: what error lines start with."""
    sub = getattr(args, f"{args.command}_command", None)
    return args.command if sub is None else f"{args.command} {sub}"


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt in the main thread, so ``kill`` stops a
    command the way Ctrl-C does: queued work cancelled, the same message, exit 130."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _quiet(args: argparse.Namespace) -> contextlib.AbstractContextManager[Any]:
    """Switch off the progress options of a ``--quiet`` command and swallow its stdout."""
    if not getattr(args, "quiet", False):
        return contextlib.nullcontext()
    if hasattr(args, "no_progress"):
        args.no_progress = True
    if hasattr(args, "progress"):
        args.progress = False
    return contextlib.redirect_stdout(io.StringIO())


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 a reported failure, 2 bad input,
    130 interrupted)."""
    words = list(sys.argv[1:] if argv is None else argv)
    first = next((w for w in words if not w.startswith("-")), None)
    parser = build_parser(only=first)
    args = parser.parse_args(words)
    command = _command_name(args)
    try:
        with _sigterm_as_interrupt(), warnings.catch_warnings(), _quiet(args):
            warnings.showwarning = _one_line_warning(command)
            code: int = args.handler(args)
    except QuadnavError as exc:
        print(f"quadnav {command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        name = exc.filename if exc.filename is not None else ""
        print(f"quadnav {command}: error: {exc.strerror or exc}: {name!r}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"quadnav {command}: error: out of memory; lower --max-memory-gb or "
              "--max-voxels, or ask for less", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"quadnav {command}: interrupted", file=sys.stderr)
        return 130
    return code


def run() -> None:
    """The ``quadnav`` console command: :func:`main`, then a fast exit.

    When a command has returned, its outputs are written and closed; what is left is
    the interpreter's teardown of torch, numba and matplotlib, ~0.4 s of every
    command that imported them. So the exit handlers run (Ray's shutdown,
    multiprocessing's), stdout and stderr are flushed, and the process ends with
    ``os._exit`` (when no other non-daemon thread is still running). (``main`` itself returns, for
    callers in Python; argparse's own exits, ``--help`` and usage errors, are plain
    ``SystemExit``; under a profiler or tracer, such as ``python -m cProfile``, which
    writes its report after the program, the exit is the ordinary one.)
    """
    code = main()
    others = [t for t in threading.enumerate()
              if t is not threading.current_thread() and not t.daemon and t.is_alive()]
    if others or sys.getprofile() is not None or sys.gettrace() is not None:
        # A thread still running (a pool's manager) is joined by the interpreter's own
        # shutdown, which also runs the hooks it registered; so is a profiler's report.
        sys.exit(code)
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing more can be said
            code = code or 1
    os._exit(code)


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
    run()
