"""Independent units of work (hand-overs, splits, training seeds) on local processes or on Ray.

``ordered_map(fn, jobs, workers=N, executor="local" | "ray")`` yields ``fn(job)`` in the order of ``jobs``,
with at most ``N`` running at once, whichever executor runs them: results that finish early are held until
their turn, so what a caller writes does not depend on the executor. Ray (``pip install 'nico-shake[scale]'``)
is imported only when asked for; without ``address`` it starts locally with ``workers`` CPUs, with it it joins
a running cluster (``ray start --head``). Workers return their results to the caller, which writes them: no
shared folder is needed.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor

__all__ = ["EXECUTORS", "init_ray", "one_blas_thread", "ordered_map"]

EXECUTORS = ("local", "ray")


def init_ray(address: str | None = None, num_cpus: int | None = None):
    """Connect to Ray at ``address`` or start it here with ``num_cpus``: no dashboard, no usage statistics."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    try:
        import ray
    except ImportError as exc:
        raise ImportError("--executor ray needs Ray: pip install 'nico-shake[scale]'") from exc
    if not ray.is_initialized():
        kwargs = {"address": address} if address else {"num_cpus": num_cpus, "include_dashboard": False}
        ray.init(**kwargs, configure_logging=False, log_to_driver=False)
    return ray


def ordered_map(fn: Callable, jobs: Iterable, *, workers: int = 1, executor: str = "local",
                address: str | None = None, retries: int = 3) -> Iterator:
    """``fn(job)`` for every job, in order; ``fn`` must be importable (a module-level function).

    ``workers``: at most this many at once (1: in this process, unless Ray is asked for). ``retries``: how often
    Ray runs a job again whose worker died.
    """
    jobs = list(jobs)
    if executor not in EXECUTORS:
        raise ValueError(f"unknown executor {executor!r}; valid: {', '.join(EXECUTORS)}")
    if executor == "ray":
        yield from _ray_map(fn, jobs, max(workers, 1), address, retries)
    elif workers <= 1:
        yield from map(fn, jobs)
    else:
        with ProcessPoolExecutor(workers, initializer=_start_worker, initargs=(os.getpid(),)) as pool:
            yield from pool.map(fn, jobs)


def _start_worker(parent: int) -> None:
    """A local worker's initialiser: BLAS on one thread, and an end when its parent ends. A pool's worker waits on
    its queue forever once the parent is killed (kill -9 leaves no one to tell it), so a daemon thread watches the
    parent and ends the worker within a second of it."""
    one_blas_thread()
    threading.Thread(target=_exit_with, args=(parent,), daemon=True, name="parent-watch").start()


def _exit_with(parent: int, period_s: float = 0.5) -> None:
    while os.getppid() == parent:
        time.sleep(period_s)
    os._exit(1)


def one_blas_thread() -> None:
    """A local worker's initialiser: BLAS on one thread. Each worker is one of the cores; OpenBLAS would run a long
    dot on threads of its own that fight the other workers for them (a recording of the paper protocol on 2
    workers took 116-137 s so, 81 s without)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")


def _ray_map(fn: Callable, jobs: list, workers: int, address: str | None, retries: int) -> Iterator:
    ray = init_ray(address, None if address else workers)
    task = ray.remote(num_cpus=1, max_retries=retries)(fn)
    pending: dict = {}  # ref -> job index
    done: dict[int, object] = {}
    submitted = turn = 0
    while turn < len(jobs):
        # at most `workers` running, and at most 2 x workers results held for their turn
        while submitted < len(jobs) and len(pending) < workers and len(pending) + len(done) < 2 * workers:
            pending[task.remote(jobs[submitted])] = submitted
            submitted += 1
        if pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            done[pending.pop(ready[0])] = ray.get(ready[0])
        while turn in done:
            yield done.pop(turn)
            turn += 1
