"""Benchmark 9: the kinematic squirrel's bootstrap, serially and on a 2-worker local Dask cluster, in one run.

Reports the time per resample (the whole pipeline after the per-trial derivatives, and the bifurcation
structure), the speed-up of the cluster (its start-up included and apart) and the parallel efficiency;
the two runs must agree bit for bit.
"""

from __future__ import annotations

import json
import time


def bench_uncertainty(n: int = 1000, workers: int = 2) -> dict:
    from dask.distributed import Client, LocalCluster

    from glidecore.analysis.uncertainty import bootstrap_kinematic

    serial = bootstrap_kinematic(n, seed=0)
    t0 = time.perf_counter()
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        startup = time.perf_counter() - t0
        with Client(cluster):
            pass
        parallel = bootstrap_kinematic(n, seed=0, executor="dask", scheduler=cluster.scheduler_address)
        # scheduling overhead: the same 200 resamples as 200 one-resample tasks and as 8 tasks of 25
        m = min(n, 200)
        one = bootstrap_kinematic(m, seed=1, executor="dask", scheduler=cluster.scheduler_address, chunk=1)
        chunked = bootstrap_kinematic(m, seed=1, executor="dask", scheduler=cluster.scheduler_address, chunk=25)
    a, b = serial.as_dict(), parallel.as_dict()
    for d in (a, b):
        d.pop("seconds")
        d.pop("executor")
    same = json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    out = {"resamples": n, "workers": workers, "serial_s": serial.seconds, "dask_s": parallel.seconds,
           "cluster_startup_s": startup, "ms_per_resample_serial": 1e3 * serial.seconds / n,
           "speedup": serial.seconds / parallel.seconds,
           "efficiency": serial.seconds / parallel.seconds / workers, "identical": same,
           "overhead_ms_per_task": 1e3 * (one.seconds - chunked.seconds) / (m - m // 25)}
    print(f"   {n} resamples: serial {serial.seconds:.1f} s ({out['ms_per_resample_serial']:.1f} ms per resample, aim "
          f"20 ms); {workers}-worker cluster {parallel.seconds:.1f} s (+ {startup:.1f} s start-up): "
          f"{out['speedup']:.2f}x (aim 1.7x), efficiency {100 * out['efficiency']:.0f} %; identical: {same}; "
          f"scheduling overhead {out['overhead_ms_per_task']:.1f} ms per task (tasks of 25 resamples: "
          f"{out['overhead_ms_per_task'] / 25 / out['ms_per_resample_serial'] * 100:.1f} % of their work)",
          flush=True)
    return out
