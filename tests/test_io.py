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


def test_background_writer_writes_the_newest_job_and_replaces_waiting_ones():
    import threading

    from quadnav.io import BackgroundWriter

    gate, started = threading.Event(), threading.Event()
    written = []
    writer = BackgroundWriter("test")
    writer.submit(lambda: (started.set(), gate.wait(5), written.append(0)))  # holds the thread
    assert started.wait(5)
    for k in range(1, 5):  # while it is busy, each job replaces the waiting one
        writer.submit(lambda k=k: written.append(k))
    gate.set()
    writer.flush()
    assert written == [0, 4]
    writer.submit(lambda: written.append(5))
    writer.close()
    assert written == [0, 4, 5]


def test_background_writer_raises_a_job_error_in_the_caller_and_discards_on_request():
    from quadnav.io import BackgroundWriter

    def fail():
        raise OSError(28, "No space left on device", "state.pt")

    writer = BackgroundWriter("test")
    writer.submit(fail)
    with pytest.raises(OSError, match="No space left"):
        writer.flush()
    writer.submit(fail)
    writer.close(discard=True)  # dropped or its error ignored: no raise
    with pytest.raises(RuntimeError, match="after close"):
        writer.submit(lambda: None)


def test_atomic_path_gives_the_mode_of_a_plain_open(tmp_path):
    mask = os.umask(0o027)
    try:
        write_json(tmp_path / "a.json", {"a": 1})
        plain = tmp_path / "b.json"
        plain.write_text("{}")
    finally:
        os.umask(mask)
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == plain.stat().st_mode & 0o777 == 0o640
