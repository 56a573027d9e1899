"""Process pools that stop at once when interrupted.

``with ProcessPoolExecutor(...)`` waits, on the way out of an exception, for
every future it was given: after a Ctrl-C the queued runs still start and
finish. :func:`process_pool` cancels the queued work and terminates the workers
(its own children) instead, so an interrupt stops a sweep within a moment.
"""

from __future__ import annotations

import multiprocessing
import threading
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager

__all__ = ["process_pool"]


def _worker_init() -> None:
    # tqdm's default lock is a named multiprocessing semaphore; a terminated worker
    # could not release it (the resource tracker then warns of a leak). Workers
    # draw no progress bars, so a thread lock does.
    from tqdm import tqdm

    tqdm.set_lock(threading.RLock())


@contextmanager
def process_pool(jobs: int) -> Iterator[ProcessPoolExecutor]:
    """A pool of ``jobs`` spawned workers; if the body raises (KeyboardInterrupt,
    SIGTERM turned into one by the CLI, any error), pending futures are cancelled
    and the workers terminated before the exception goes on."""
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_worker_init)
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
        pool.shutdown(wait=True)  # lets the pool's manager thread release its queues
        raise
    pool.shutdown(wait=True)
