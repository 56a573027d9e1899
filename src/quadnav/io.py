"""Atomic file output: a file is either written whole or left as it was, and a
command's several outputs are published together or not at all.

:func:`atomic_path` writes one file through a temporary beside it;
:func:`staged_files` and :func:`staged_directory` stage several outputs in a
hidden folder beside their targets and move them into place only when every one
was written. Errors name the target, never the hidden temporary.
"""

from __future__ import annotations

import csv
import errno
import io
import json
import os
import shutil
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from quadnav.errors import QuadnavError

__all__ = [
    "BackgroundWriter",
    "OutputError",
    "atomic_path",
    "atomic_write_text",
    "check_output_dir",
    "check_output_file",
    "csv_text",
    "read_json",
    "staged_directory",
    "staged_files",
    "write_json",
]


class OutputError(QuadnavError, ValueError):
    """An output path that cannot be written: empty, a folder, the wrong format."""


def check_output_file(path: str | os.PathLike[str], option: str = "-o/--output",
                      suffixes: Sequence[str] | None = None) -> Path:
    """``path`` as a :class:`~pathlib.Path`, refused before any work if it cannot be
    the file a command writes: empty, an existing folder, under a file, or (with
    ``suffixes``, e.g. ``(".png", ".pdf")``) of another format.

    >>> check_output_file("a.xyz", suffixes=(".png",))
    Traceback (most recent call last):
    ...
    quadnav.io.OutputError: -o/--output 'a.xyz': expected a file ending in .png
    """
    text = os.fspath(path)
    if not text.strip():
        raise OutputError(f"{option} {text!r}: expected a file name")
    target = Path(text)
    if target.is_dir():
        raise OutputError(f"{option} {text!r} is a folder; expected a file name")
    if suffixes is not None and target.suffix.lower() not in suffixes:
        raise OutputError(f"{option} {text!r}: expected a file ending in "
                          f"{', '.join(suffixes)}")
    for parent in target.parents:
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(f"{option} {text!r}: {str(parent)!r} is not a folder")
            break
    return target


def check_output_dir(path: str | os.PathLike[str], option: str = "--output-dir") -> Path:
    """``path`` as a :class:`~pathlib.Path`, refused if it cannot be a folder."""
    text = os.fspath(path)
    if not text.strip():
        raise OutputError(f"{option} {text!r}: expected a folder name")
    target = Path(text)
    for parent in (target, *target.parents):
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(f"{option} {text!r}: {str(parent)!r} is not a folder")
            break
    return target


@contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    If the body raises, the temporary file is removed and ``path`` is untouched.
    ``suffix`` defaults to the target's suffix so that writers which infer the
    format from the name (matplotlib, imageio) still work.
    """
    target = Path(path)
    if not os.fspath(path).strip():
        raise OutputError(f"output file name {os.fspath(path)!r} is empty")
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd, tmp_name = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=target.suffix if suffix is None else suffix,
            dir=target.parent,
        )
    except OSError as exc:
        raise type(exc)(exc.errno, exc.strerror, str(target)) from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        # mkstemp makes the file private (0600); give it the mode a plain open() would.
        os.chmod(tmp, 0o666 & ~_current_umask())
        os.replace(tmp, target)
    except OSError as exc:
        # The user asked for ``target``; the hidden temporary means nothing to them.
        if exc.filename is not None and str(exc.filename) == str(tmp):
            raise type(exc)(exc.errno, exc.strerror, str(target)) from None
        if exc.filename2 is not None and str(exc.filename2) == str(target):
            raise type(exc)(exc.errno, exc.strerror, str(target)) from None
        raise
    finally:
        if tmp.exists():
            tmp.unlink()


def _hidden_folder(parent: Path, prefix: str, target: Path) -> Path:
    """A new hidden folder in ``parent``; an error names ``target``, not the folder."""
    try:
        return Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
    except OSError as exc:
        raise type(exc)(exc.errno, exc.strerror, str(target)) from None


@contextmanager
def staged_files(
    *targets: str | os.PathLike[str] | None,
) -> Iterator[tuple[Path | None, ...]]:
    """Yield one staging path per target (``None`` stays ``None``); when the body
    succeeds, move them all into place, otherwise leave every target as it was.

    The staging paths live in a hidden folder beside each target, with the
    target's own name (writers that infer the format from the suffix still
    work). An ``OSError`` of the body names the target, not the staging path.

    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp())
    >>> with staged_files(out / "a.json", None, out / "a.png") as (j, none, png):
    ...     _ = j.write_text("{}"); _ = png.write_bytes(b"")
    >>> sorted(p.name for p in out.iterdir())
    ['a.json', 'a.png']
    """
    paths = [None if t is None else Path(t) for t in targets]
    for path in paths:
        if path is not None:
            check_output_file(path, "output")
    stages: dict[Path, Path] = {}
    staged: list[Path | None] = []
    try:
        for path in paths:
            if path is None:
                staged.append(None)
                continue
            parent = path.parent
            if parent not in stages:
                parent.mkdir(parents=True, exist_ok=True)
                stages[parent] = _hidden_folder(parent, ".quadnav-", path)
            staged.append(stages[parent] / path.name)
        try:
            yield tuple(staged)
        except OSError as exc:
            for path, stage in zip(paths, staged, strict=True):
                if stage is not None and path is not None and exc.filename is not None \
                        and str(exc.filename).startswith(str(stage)):
                    raise type(exc)(exc.errno or errno.EIO, exc.strerror, str(path)) from None
            raise
        missing = [str(p) for p, st in zip(paths, staged, strict=True)
                   if st is not None and not st.exists()]
        if missing:
            raise OutputError(f"nothing was written to {', '.join(missing)}")
        for path, stage in zip(paths, staged, strict=True):
            if path is not None and stage is not None:
                os.replace(stage, path)
    finally:
        for stage_dir in stages.values():
            shutil.rmtree(stage_dir, ignore_errors=True)


@contextmanager
def staged_directory(target: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a hidden staging folder beside folder ``target``; when the body
    succeeds, move every file written there into ``target`` (created if need be),
    otherwise leave ``target`` as it was. ``OSError`` names ``target``'s files."""
    out = check_output_dir(target, "output folder")
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = _hidden_folder(out.parent, f".{out.name}.", out)
    try:
        try:
            yield stage
        except OSError as exc:
            name = exc.filename
            if name is not None and str(name).startswith(str(stage)):
                shown = str(out) + str(name)[len(str(stage)):]
                raise type(exc)(exc.errno or errno.EIO, exc.strerror, shown) from None
            raise
        if not out.exists():
            os.rename(stage, out)
            return
        for item in sorted(stage.iterdir()):
            os.replace(item, out / item.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


_UMASK_LOCK = threading.Lock()


def _current_umask() -> int:
    # Linux reports it without changing it: os.umask is process-wide, so setting it
    # to read it would race with files other threads create meanwhile.
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    with _UMASK_LOCK:
        mask = os.umask(0)
        os.umask(mask)
    return mask


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def csv_text(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A CSV document (``\n`` line ends) of a header and rows of cells."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buffer.getvalue()


def write_json(path: str | os.PathLike[str], data: Any) -> None:
    """Write ``data`` as indented JSON to ``path`` atomically."""
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")


def read_json(path: str | os.PathLike[str]) -> Any:
    """Read a JSON document, raising :class:`~quadnav.errors.QuadnavError` subclasses
    with a one-line message for a missing file or malformed JSON."""
    source = Path(path)
    if not source.is_file():
        raise QuadnavError(f"file not found: {str(source)!r}")
    try:
        return json.loads(source.read_text())
    except json.JSONDecodeError as exc:
        raise QuadnavError(
            f"{str(source)!r} is not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
        ) from None
    except UnicodeDecodeError:
        raise QuadnavError(f"{str(source)!r} is not a UTF-8 text file") from None
    except RecursionError:
        raise QuadnavError(f"{str(source)!r} is nested too deeply to be a quadnav "
                           "document") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise QuadnavError(f"{str(source)!r} is not a usable JSON document: {exc}") from None


class BackgroundWriter:
    """Runs write jobs in one background thread, so that a loop which saves its state
    after every step does not wait for the disk (or the serialiser).

    Each job must write a whole, consistent state (atomically): a job submitted while
    an earlier one still waits replaces it, so only the newest state is written when
    the loop outruns the disk. An error raised by a job is raised again by the next
    :meth:`submit`, :meth:`flush` or :meth:`close`.

    >>> out = []
    >>> writer = BackgroundWriter("example")
    >>> writer.submit(lambda: out.append(1))
    >>> writer.close()
    >>> out
    [1]
    """

    def __init__(self, name: str) -> None:
        self._ready = threading.Condition()
        self._job: Callable[[], None] | None = None
        self._busy = False
        self._closed = False
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name=f"quadnav-writer-{name}",
                                        daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            with self._ready:
                while self._job is None and not self._closed:
                    self._ready.wait()
                if self._job is None:
                    return
                job, self._job, self._busy = self._job, None, True
            try:
                job()
            except BaseException as error:  # handed to the submitting thread
                with self._ready:
                    self._error = self._error or error
            finally:
                with self._ready:
                    self._busy = False
                    self._ready.notify_all()

    def _raise_error(self) -> None:
        if self._error is not None:
            error, self._error = self._error, None
            raise error

    def submit(self, job: Callable[[], None]) -> None:
        """Queue ``job``, replacing a job that has not started yet."""
        with self._ready:
            self._raise_error()
            if self._closed:
                raise RuntimeError("BackgroundWriter.submit after close")
            self._job = job
            self._ready.notify_all()

    def flush(self) -> None:
        """Wait until every submitted job has been written (or replaced)."""
        with self._ready:
            while self._job is not None or self._busy:
                self._ready.wait()
            self._raise_error()

    def close(self, *, discard: bool = False) -> None:
        """Write the last job (or, with ``discard``, drop it and ignore errors) and stop
        the thread."""
        with self._ready:
            if discard:
                self._job = None
            self._closed = True
            self._ready.notify_all()
        self._thread.join()
        with self._ready:
            if discard:
                self._error = None
            self._raise_error()
