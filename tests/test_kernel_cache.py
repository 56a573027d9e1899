"""numba's kernel caches are forgotten when the package's sources change (quadnav.kernel_cache)."""

from __future__ import annotations

import os
from pathlib import Path

import quadnav
from quadnav.kernel_cache import STAMP_NAME, _listing, forget_stale_kernels


def _package(root: Path) -> dict[str, Path]:
    files = {"top": root / "a.py", "sub": root / "sub" / "b.py",
             "index": root / "__pycache__" / "a.f-3.py311.nbi",
             "code": root / "sub" / "__pycache__" / "b.g-9.py311.1.nbc",
             "bytecode": root / "__pycache__" / "a.cpython-311.pyc",
             "elsewhere": root / "data" / "kept.nbi"}
    for path in files.values():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("x")
    return files


def test_caches_go_when_a_source_changes_and_stay_while_none_does(tmp_path):
    files = _package(tmp_path)
    assert forget_stale_kernels(tmp_path) == 2  # nothing recorded yet: both caches go
    assert not files["index"].exists() and not files["code"].exists()
    assert files["bytecode"].exists() and files["elsewhere"].exists()  # not numba caches
    assert (tmp_path / "__pycache__" / STAMP_NAME).read_text() == _listing(str(tmp_path))
    files["index"].write_text("compiled since")
    assert forget_stale_kernels(tmp_path) == 0 and files["index"].exists()
    # An edit of another file (b.py) makes a's cache stale too: its kernels may call b's.
    files["sub"].write_text("changed")
    assert forget_stale_kernels(tmp_path) == 1 and not files["index"].exists()
    files["code"].write_text("compiled since")
    os.utime(files["top"], ns=(0, 0))  # same size, another time: a checkout's touch
    assert forget_stale_kernels(tmp_path) == 1 and not files["code"].exists()
    assert not list(tmp_path.rglob("*.tmp"))


def test_a_damaged_record_counts_as_changed_sources(tmp_path):
    files = _package(tmp_path)
    forget_stale_kernels(tmp_path)
    files["index"].write_text("compiled since")
    (tmp_path / "__pycache__" / STAMP_NAME).write_bytes(bytes(range(128, 256)))
    assert forget_stale_kernels(tmp_path) == 1 and not files["index"].exists()
    assert (tmp_path / "__pycache__" / STAMP_NAME).read_text() == _listing(str(tmp_path))


def test_a_package_it_cannot_write_is_left_alone(tmp_path, monkeypatch):
    assert forget_stale_kernels(tmp_path / "missing") == 0
    assert not (tmp_path / "missing").exists()
    files = _package(tmp_path)
    monkeypatch.setattr(os, "access", lambda path, mode: False)  # a read-only install
    assert forget_stale_kernels(tmp_path) == 0
    assert files["index"].exists() and not (tmp_path / "__pycache__" / STAMP_NAME).exists()


def test_importing_quadnav_records_its_sources():
    root = Path(quadnav.__file__).parent
    stamp = root / "__pycache__" / STAMP_NAME
    if os.access(root, os.W_OK):
        assert stamp.read_text() == _listing(str(root))
