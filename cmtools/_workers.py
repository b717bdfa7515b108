"""Independent pieces of one command on the machine's cores (private): forked workers.

A report's channels and figures are independent; ``fork_map`` computes them in forked
processes, which inherit the record and the report from this one (nothing large is sent
to them; each result comes back pickled). Forking is safe only where no other thread can
hold a lock the child inherits: with other Python threads running (a test runner's, a
Dask worker's) or without the ``fork`` start method, everything runs in this process.
The results are the same either way (each piece is a pure function of its index).
"""

from __future__ import annotations

from cmtools.errors import field_error

__all__ = ["worker_count", "fork_map", "MAX_AUTO_WORKERS"]

#: workers of ``jobs="auto"`` at most (one per core up to this)
MAX_AUTO_WORKERS = 4

#: the function being mapped: a forked worker inherits it and is sent only an index
_FUNC: list = []


def worker_count(jobs, option: str = "jobs") -> int:
    """Processes for ``jobs`` (an int >= 1, or ``"auto"``: one per core, at most
    :data:`MAX_AUTO_WORKERS`), and 1 wherever forking is not safe (see the module)."""
    import multiprocessing
    import os
    import threading

    if jobs == "auto":
        jobs = min(MAX_AUTO_WORKERS, os.cpu_count() or 1)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise field_error(option, "must be a positive integer or 'auto'", jobs)
    if jobs > 1 and ("fork" not in multiprocessing.get_all_start_methods()
                     or threading.active_count() > 1):
        return 1
    return jobs


def _call(i: int):
    return _FUNC[0](i)


def fork_map(func, n: int, jobs, on_done=None, before=None, *, order=None,
             meanwhile=None) -> list:
    """``[func(0), ..., func(n - 1)]``, computed by up to ``worker_count(jobs)`` forked
    processes (in this one when that is 1 or ``n`` < 2).

    ``before(i)`` is called before ``func(i)`` runs in this process, ``on_done(i)`` as each
    result arrives from a worker (progress lines). ``order``: the indices in the order they
    are started (longest first balances the workers); the result list is in index order
    either way. ``meanwhile()``: work of this process done while the workers compute (after
    the last piece in this process when there are no workers); its result is returned as
    the second element, ``(results, meanwhile())``. An exception in ``func`` is raised here;
    Ctrl-C or SIGTERM stop the workers at once.
    """
    order = list(range(n)) if order is None else [int(i) for i in order]
    if sorted(order) != list(range(n)):
        raise ValueError("order: must be a permutation of range(n)")
    workers = min(worker_count(jobs), n)
    if workers <= 1:
        out: list = [None] * n
        for i in order:
            if before is not None:
                before(i)
            out[i] = func(i)
        return out if meanwhile is None else (out, meanwhile())
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    _FUNC[:] = [func]
    results: list = [None] * n
    ex = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork"))
    try:
        futures = {ex.submit(_call, i): i for i in order}
        extra = meanwhile() if meanwhile is not None else None
        for fut in as_completed(futures):
            i = futures[fut]
            results[i] = fut.result()
            if on_done is not None:
                on_done(i)
    except BaseException:
        ex.shutdown(wait=False, cancel_futures=True)
        for p in list((getattr(ex, "_processes", None) or {}).values()):
            p.terminate()
        raise
    finally:
        _FUNC.clear()
    ex.shutdown(wait=True)
    return results if meanwhile is None else (results, extra)
