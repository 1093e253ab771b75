"""Running many independent analysis tasks: serially, or as Dask tasks (:mod:`dask.distributed`).

:func:`run_tasks` splits ``items`` into chunks and calls ``func(chunk, shared)`` for each, in order,
serially or on Dask: a :class:`~dask.distributed.LocalCluster` of worker processes started and closed
here (one per core by default), or an existing scheduler given by its address. ``shared`` (tables, fitted
data) is scattered to the workers once, not sent with every task. Results come back in the order of
``items`` whatever the order of completion, so a computation that draws its random numbers before the
call gives bit-identical results with either executor. ``on_result(index, result)`` is called as each
chunk completes (e.g. to write it at once, so that an interrupted run keeps what it finished).
"""

from __future__ import annotations

import os
import time

from ..errors import ParameterError

EXECUTORS = ("serial", "dask")


def run_tasks(func, items, shared, executor: str = "serial", workers: int | None = None,
              scheduler: str | None = None, progress: bool = False, chunk: int = 25, on_result=None,
              desc: str = "tasks") -> list:
    """``func(items[i:i + chunk], shared)`` for every chunk; returns the concatenated results in order."""
    if executor not in EXECUTORS:
        raise ParameterError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if not (isinstance(chunk, int) and chunk >= 1):
        raise ParameterError(f"chunk must be a whole number >= 1, got {chunk!r}")
    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise ParameterError(f"workers must be a whole number >= 1, got {workers!r}")
    chunks = [items[i:i + chunk] for i in range(0, len(items), chunk)]
    from tqdm import tqdm

    bar = tqdm(total=len(chunks), desc=desc, unit="task", disable=not progress, leave=False)
    results = [None] * len(chunks)
    try:
        if executor == "serial":
            for k, c in enumerate(chunks):
                results[k] = func(c, shared)
                if on_result is not None:
                    on_result(k, results[k])
                bar.update(1)
        else:
            _on_dask(func, chunks, shared, workers, scheduler, results, on_result, bar)
    finally:
        bar.close()
    return [r for part in results for r in part]


def _on_dask(func, chunks, shared, workers, scheduler, results, on_result, bar):
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ParameterError("Dask is not installed: pip install 'dask[distributed]' (or run serially)") from None
    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except OSError as exc:
            raise ParameterError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc}") from None
    else:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        data = client.scatter(shared, broadcast=True)
        tag = f"{getattr(func, '__name__', 'task')}-{time.time_ns()}"
        futures = [client.submit(func, c, data, key=f"glide-{tag}-{k}") for k, c in enumerate(chunks)]
        index = {f.key: k for k, f in enumerate(futures)}
        for f in as_completed(futures):
            k = index[f.key]
            results[k] = f.result()
            if on_result is not None:
                on_result(k, results[k])
            bar.update(1)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
