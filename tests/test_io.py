"""Atomic output: whole files or none, with ordinary permissions."""

from __future__ import annotations

import os
import stat

import pytest

from quadnav.errors import QuadnavError
from quadnav.io import atomic_path, read_json, write_json


def test_write_json_round_trip_and_mode(tmp_path):
    path = tmp_path / "sub" / "a.json"
    write_json(path, {"x": [1, 2]})
    assert read_json(path) == {"x": [1, 2]}
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "a.txt"
    path.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(path) as tmp:
        tmp.write_text("half")
        raise RuntimeError("disk full")
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_read_json_errors(tmp_path):
    with pytest.raises(QuadnavError, match="file not found"):
        read_json(tmp_path / "none.json")
    bad = tmp_path / "b.json"
    bad.write_bytes(b"\xff\xfe")
    with pytest.raises(QuadnavError, match="not a UTF-8 text file"):
        read_json(bad)
