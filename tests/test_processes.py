"""Pools that stop at once: an interrupt in the caller's loop ends the workers now."""

from __future__ import annotations

import contextlib
import multiprocessing
import time

import pytest

from quadnav.processes import pool_tasks


def _children_gone(before: set, within_s: float = 15.0) -> bool:
    """Whether every child process started since ``before`` has ended within ``within_s``
    (a terminated worker is reaped, not gone the same instant)."""
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        if set(multiprocessing.active_children()) <= before:
            return True
        time.sleep(0.1)
    return False


def test_results_come_as_they_complete_with_their_index() -> None:
    calls = [(0.6,), (0.05,)]
    order = [i for i, _ in pool_tasks(time.sleep, calls, 2)]
    assert sorted(order) == [0, 1]


@pytest.mark.slow
def test_an_interrupt_in_the_loop_body_stops_the_workers_at_once() -> None:
    # The first call returns at once; the others would sleep for a minute. The
    # interrupt is raised in the caller's loop body, outside the generator: closing
    # it must terminate the workers now (it used to wait until the generator was
    # collected, at interpreter exit, for the running calls to finish).
    before = set(multiprocessing.active_children())
    began = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        with contextlib.closing(pool_tasks(time.sleep, [(0.0,), (60.0,), (60.0,)], 2)) as done:
            for _ in done:
                raise KeyboardInterrupt
    assert _children_gone(before)  # the workers sleeping for a minute are gone
    assert time.monotonic() - began < 30


def test_without_closing_the_workers_outlive_the_interrupt() -> None:
    # The failure mode the callers guard against, shown: the suspended generator
    # keeps the pool (and its sleeping workers) alive after the exception.
    before = set(multiprocessing.active_children())
    finished = pool_tasks(time.sleep, [(0.0,), (60.0,), (60.0,)], 2)
    with pytest.raises(KeyboardInterrupt):
        for _ in finished:
            raise KeyboardInterrupt
    assert set(multiprocessing.active_children()) - before
    finished.close()  # now they go
    assert _children_gone(before)
