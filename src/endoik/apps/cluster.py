"""The embedded Dask cluster of the sweeps (``endoik atlas``, ``endoik plan DIR``): one
single-threaded worker process per core, or a running cluster by its address.

The workers ignore Ctrl-C: only the client handles it (it keeps what is finished and
ends the workers), and each keeps compiled programs in the on-disk cache.
"""

from __future__ import annotations

import contextlib
import logging
import os

from ..common.errors import InputError


@contextlib.contextmanager
def connect(client, scheduler, workers):
    """A Dask client: ``client`` as it is, one of the cluster at ``scheduler``, or one of an
    embedded ``LocalCluster`` of ``workers`` processes (default: the CPU count)."""
    if client is not None:
        yield client
        return
    from distributed import Client, LocalCluster

    from .atlas.plugin import CompilationCache

    if scheduler is not None:
        try:
            c = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise InputError("scheduler", "the address of a running Dask scheduler", exc) from None
        with c:
            c.register_plugin(CompilationCache())
            yield c
        return
    n = workers or os.cpu_count() or 1
    with (
        LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            scheduler_kwargs={"dashboard_address": ":0"},  # no dashboard; any free port
            # a worker's heartbeat racing the cluster's close logs a traceback at ERROR;
            # the sweep reports failures itself (a task's error, a lost worker's retry)
            silence_logs=logging.CRITICAL,
            preload=[__name__],  # runs dask_setup in each worker process
        ) as cluster,
        Client(cluster) as c,
    ):
        c.register_plugin(CompilationCache())
        try:
            yield c
        except KeyboardInterrupt:
            end_workers(cluster)  # now, rather than once their tasks finish
            raise


def end_workers(cluster) -> None:
    """SIGKILL the worker processes of a LocalCluster (nothing of theirs is on disk)."""
    import signal

    for nanny in list(getattr(cluster, "workers", {}).values()):
        process = getattr(getattr(nanny, "process", None), "process", None)
        pid = getattr(process, "pid", None)
        if pid:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


def dask_setup(worker) -> None:
    """Start-up of a worker process of the embedded cluster: it ignores Ctrl-C, and its
    solves run on one thread.

    Ctrl-C sends SIGINT to the whole process group, the workers included.
    Only the client handles it: it stops the sweep, keeps the finished tiles
    and closes the cluster, which ends the workers.  (A worker that took the
    signal itself would die with a traceback of its own.)  The cluster has a
    worker process per core already, so a worker that split its batches over
    every core too would only make the workers take turns
    (``ENDOIK_NUM_THREADS`` set beforehand wins).
    """
    import signal
    import threading

    os.environ.setdefault("ENDOIK_NUM_THREADS", "1")

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def progress_bar(enabled: bool, total: int, label: str, unit: str):
    """A rich progress bar on stderr (``label``, done of ``total`` ``unit``, time left);
    yields ``advance(n)``."""
    if not enabled:
        yield lambda n: None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (
        TextColumn(label),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn(unit),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=Console(stderr=True)) as bar:
        job = bar.add_task(label, total=total)
        yield lambda n: bar.advance(job, n)
