"""Running many independent calls at once: a process pool that stops at once when
interrupted, or Ray tasks; both yield results as they complete.

``with ProcessPoolExecutor(...)`` waits, on the way out of an exception, for
every future it was given: after a Ctrl-C the queued runs still start and
finish. :func:`process_pool` cancels the queued work and terminates the workers
(its own children) instead, so an interrupt stops a sweep within a moment.
"""

from __future__ import annotations

import multiprocessing
import threading
from collections.abc import Callable, Generator, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from contextlib import AbstractContextManager, contextmanager
from typing import Any, TypeVar

from quadnav.errors import QuadnavError

__all__ = ["one_numba_thread", "one_thread", "pool_tasks", "process_pool", "ray_tasks"]

R = TypeVar("R")


def _worker_init() -> None:
    # tqdm's default lock is a named multiprocessing semaphore; a terminated worker
    # could not release it (the resource tracker then warns of a leak). Workers
    # draw no progress bars, so a thread lock does.
    from tqdm import tqdm

    tqdm.set_lock(threading.RLock())


@contextmanager
def one_thread(get_threads: Callable[[], int], set_threads: Callable[[int], Any]
               ) -> Iterator[None]:
    """Hold a library's thread count (``get_threads`` / ``set_threads``, say torch's) at
    one in the body, and give its count back after."""
    threads = get_threads()
    set_threads(1)
    try:
        yield
    finally:
        set_threads(threads)


def one_numba_thread() -> AbstractContextManager[None]:
    """Hold numba's parallel loops at one thread in the body (the calling thread's
    count, given back after): for work with nothing to share out, which then does not
    wait on threads that other processes' work occupies."""
    import numba

    return one_thread(numba.get_num_threads, numba.set_num_threads)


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
        manager = getattr(pool, "_executor_manager_thread", None)
        workers = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for worker in workers:
            if worker.is_alive():
                worker.terminate()
        for worker in workers:
            worker.join(timeout=10)
            if worker.is_alive():  # SIGTERM ignored (inherited SIG_IGN): SIGKILL
                worker.kill()
                worker.join(timeout=10)
        pool.shutdown(wait=True)  # lets the pool's manager thread release its queues
        _forget_wakeup(manager)
        raise
    pool.shutdown(wait=True)


def _forget_wakeup(manager: threading.Thread | None) -> None:
    """Drop a shut-down pool's manager thread from the exit hook of
    ``concurrent.futures.process``, which writes to every wakeup pipe it still knows.
    After workers were terminated, that write now and then found the pipe's descriptor
    closed, and the interpreter printed ``OSError: [Errno 9] Bad file descriptor``
    after the CLI's last line (Python 3.11; the interrupt tests caught it). The
    manager has been joined: there is nothing left to wake."""
    from concurrent.futures import process

    wakeups = getattr(process, "_threads_wakeups", None)
    if manager is not None and wakeups is not None:
        wakeups.pop(manager, None)


def pool_tasks(function: Callable[..., R], calls: Sequence[tuple[Any, ...]],
               jobs: int) -> Generator[tuple[int, R], None, None]:
    """``(i, function(*calls[i]))`` for every call, in the order they complete, on a
    :func:`process_pool` of ``jobs`` workers (an interrupt stops them all at once)."""
    with process_pool(jobs) as pool:
        pending: dict[Future, int] = {pool.submit(function, *c): i for i, c in enumerate(calls)}
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield pending.pop(future), future.result()
        finally:
            for future in pending:
                future.cancel()


def ray_tasks(function: Callable[..., R], calls: Sequence[tuple[Any, ...]],
              jobs: int) -> Generator[tuple[int, R], None, None]:
    """``(i, function(*calls[i]))`` for every call, in the order they complete, as Ray
    tasks of one CPU each: on the cluster ``ray.init()`` finds (``RAY_ADDRESS``), or
    on a local one of ``jobs`` CPUs that is shut down afterwards."""
    try:
        import ray
    except ImportError:
        raise QuadnavError("engine 'ray' needs Ray: pip install 'quadnav[ray]'") from None
    started = not ray.is_initialized()
    if started:
        ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False,
                 configure_logging=False)
    try:
        remote = ray.remote(num_cpus=1)(function)
        pending = {remote.remote(*c): i for i, c in enumerate(calls)}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                yield pending.pop(ref), ray.get(ref)
    finally:
        if started:
            ray.shutdown()
