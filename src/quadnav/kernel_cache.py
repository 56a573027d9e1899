"""Keep numba's on-disk kernel cache in step with the package's sources.

numba keys a cached kernel (``@njit(cache=True)``) on its own source file only,
but the machine code it stores includes the kernels it calls from other files.
Change :mod:`quadnav.planners._dstar_core` and leave
:mod:`quadnav.agents.generalist.agent` as it is, and the generalist's cached
decision kernel goes on running the old D* Lite, with no sign; a kernel also keeps
the module-level arrays it read (``MOVES``) as they were when it compiled. A wheel
install rewrites every file, so every cache goes stale at once; an editable install
after ``git pull`` or an edit does not.

:func:`forget_stale_kernels` runs when ``quadnav`` is imported, before any kernel
module: it lists the package's ``.py`` files with their size and modification time
(what numba itself compares for one file) and, when the listing differs from the one
recorded beside the caches, deletes the package's numba cache files
(``__pycache__/*.nbi`` and ``*.nbc``) so that every kernel compiles afresh once.
Caches that ``NUMBA_CACHE_DIR`` sends elsewhere, or that numba keeps outside a
read-only install, are not touched. This runs at every ``import quadnav`` (about 1 ms,
with :mod:`quadnav.io`'s atomic write, which every command imports anyway).
"""

from __future__ import annotations

import os

from quadnav.io import atomic_write_text

__all__ = ["STAMP_NAME", "forget_stale_kernels"]

STAMP_NAME = "numba-kernels.stamp"
"""The file in the package's top ``__pycache__`` that records the sources' listing."""


def _walk(root: str, suffixes: tuple[str, ...]) -> list[str]:
    found = []
    for folder, dirs, files in os.walk(root):
        dirs.sort()
        found += [os.path.join(folder, f) for f in sorted(files) if f.endswith(suffixes)]
    return found


def _listing(root: str) -> str:
    lines = []
    for path in _walk(root, (".py",)):
        stat = os.stat(path)
        lines.append(f"{os.path.relpath(path, root)} {stat.st_size} {stat.st_mtime_ns}\n")
    return "".join(lines)


def forget_stale_kernels(root: str | os.PathLike[str]) -> int:
    """Delete the numba cache files under ``root`` (a package directory) if its sources
    changed since the last call recorded them; returns the files deleted. Does nothing
    where ``root`` cannot be written (numba then caches elsewhere)."""
    root = os.fspath(root)
    if not (os.path.isdir(root) and os.access(root, os.W_OK)):
        return 0
    stamp = os.path.join(root, "__pycache__", STAMP_NAME)
    try:
        listing = _listing(root)
        if os.path.isfile(stamp):
            # A damaged record (not UTF-8) reads as different, and is written again.
            with open(stamp, encoding="utf-8", errors="replace") as recorded:
                if recorded.read() == listing:
                    return 0
        caches = [p for p in _walk(root, (".nbi", ".nbc"))
                  if os.path.basename(os.path.dirname(p)) == "__pycache__"]
        for cache in caches:
            try:
                os.remove(cache)
            except FileNotFoundError:
                pass  # another process starting at the same time took it
        atomic_write_text(stamp, listing)  # whole or not at all, for processes starting together
        return len(caches)
    except OSError:
        return 0
