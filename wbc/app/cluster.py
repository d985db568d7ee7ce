# SPDX-License-Identifier: Apache-2.0
"""The Dask cluster that campaigns and sweeps run on: a ``distributed.LocalCluster`` of
single-threaded worker processes (one per core by default), or a running scheduler joined by
its address, so that the same sweep grows to many machines unchanged."""

from __future__ import annotations

import contextlib
import os

__all__ = ["dask_client"]


@contextlib.contextmanager
def dask_client(workers: int | None, scheduler: str | None):
    """A ``distributed.Client`` on ``scheduler`` (an address such as ``tcp://10.0.0.2:8786``)
    or, without one, on a LocalCluster of ``workers`` processes (default: one per core)."""
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler, timeout="20s") as client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=40) as cluster, \
            Client(cluster) as client:
        yield client
