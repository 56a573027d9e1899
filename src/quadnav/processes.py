"""Process pools that stop at once when interrupted.

``with ProcessPoolExecutor(...)`` waits, on the way out of an exception, for
every future it was given: after a Ctrl-C the queued runs still start and
finish. :func:`process_pool` cancels the queued work and terminates the workers
(its own children) instead, so an interrupt stops a sweep within a moment.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager

__all__ = ["process_pool"]


@contextmanager
def process_pool(jobs: int) -> Iterator[ProcessPoolExecutor]:
    """A pool of ``jobs`` spawned workers; if the body raises (KeyboardInterrupt,
    SIGTERM turned into one by the CLI, any error), pending futures are cancelled
    and the workers terminated before the exception goes on."""
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"))
    try:
        yield pool
    except BaseException:
        workers = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for worker in workers:
            if worker.is_alive():
                worker.terminate()
        for worker in workers:
            worker.join(timeout=10)
        raise
    pool.shutdown(wait=True)
