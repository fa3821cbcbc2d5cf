"""Independent jobs in this process, on a local process pool, or on a Dask cluster.

Trials of an evaluation (and runs of a workspace map) share nothing, so they can run
anywhere; every job carries its own seed, so where it runs does not change its result.

* ``workers <= 1``: one after the other, here;
* ``workers > 1``: a ``multiprocessing`` pool whose workers are *spawned* fresh
  interpreters (never forked: JAX and the GL context are multithreaded and must not be
  forked, and a forked worker would print ``os.fork()`` warnings);
* ``dask="tcp://HOST:PORT"`` (or a ``distributed.Client``): the jobs go to that Dask
  cluster (``dask.distributed``), whose workers must have aicon-lite installed.

The results come back in the order of the jobs, whichever finishes first.
"""
from __future__ import annotations

import multiprocessing as mp
from typing import Any, Callable, Iterable

#: the start method of local pool workers (see the module docstring)
START_METHOD = "spawn"


def run_parallel(fn: Callable[[Any], Any], jobs: Iterable, workers: int = 1, *, dask=None,
                 progress: Callable[[int], None] | None = None, maxtasksperchild: int = 50) -> list:
    """``[fn(job) for job in jobs]``, run as the module docstring says; ``progress(n_done)``
    is called after every finished job."""
    jobs = list(jobs)
    out: list = [None] * len(jobs)
    if dask is not None:
        return _run_dask(fn, jobs, dask, progress)
    if workers <= 1 or len(jobs) <= 1:
        for i, j in enumerate(jobs):
            out[i] = fn(j)
            if progress:
                progress(i + 1)
        return out
    ctx = mp.get_context(START_METHOD)
    with ctx.Pool(min(workers, len(jobs)), maxtasksperchild=maxtasksperchild) as pool:
        for n, (i, r) in enumerate(pool.imap_unordered(_Indexed(fn), enumerate(jobs)), 1):
            out[i] = r
            if progress:
                progress(n)
    return out


class _Indexed:
    """``(i, job) -> (i, fn(job))``: a picklable wrapper that keeps each result's place."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, item):
        i, job = item
        return i, self.fn(job)


def _run_dask(fn, jobs: list, dask, progress) -> list:
    """The jobs on a Dask cluster (an address, or a ``distributed.Client``)."""
    try:  # imported here, only when a cluster is asked for: it takes a second to import
        from distributed import Client, as_completed
    except ImportError as e:
        raise RuntimeError("running on a Dask cluster needs the 'distributed' package "
                           "(pip install distributed, see environment.txt)") from e
    own = not isinstance(dask, Client)
    client = Client(dask) if own else dask
    try:
        futures = client.map(_Indexed(fn), list(enumerate(jobs)), pure=False)
        out: list = [None] * len(jobs)
        for n, fut in enumerate(as_completed(futures), 1):
            i, r = fut.result()
            out[i] = r
            if progress:
                progress(n)
        return out
    finally:
        if own:
            client.close()
