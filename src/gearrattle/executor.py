"""One executor for every sweep: in-process, local processes, or a Dask cluster.

:func:`run_tasks` calls ``fn(*args)`` for each task not already done and hands each
result to ``on_result(key, result)`` as it completes (in completion order; the caller
writes it to the store there, so a killed sweep keeps every finished chunk). Back ends:

* in-process (default): one task after the other;
* ``workers=N`` (N ≥ 2): N local processes (``concurrent.futures``, forkserver start
  method: a process that already ran the compiled kernel on numba's OpenMP threads
  cannot fork safely, and the fork server is started clean);
* ``scheduler="tcp://HOST:PORT"``: an existing Dask distributed scheduler;
  ``scheduler="local"``: a Dask ``LocalCluster`` of ``workers`` workers (default 2;
  with ``dask_processes=False`` one worker thread in this process: threads would share
  mpmath's global precision).

Dask and distributed are imported only when a scheduler is asked for. A progress bar
(tqdm, on stderr) shows the chunks done and the time left.
"""

from __future__ import annotations

import sys

from .errors import GearRattleError

__all__ = ["run_tasks", "describe"]


def describe(workers: int = 1, scheduler: str | None = None) -> str:
    if scheduler:
        return f"dask {scheduler}" + (f" ({workers} workers)" if scheduler == "local" else "")
    return "in-process" if workers <= 1 else f"{workers} local processes"


def progress_bar(total, done, progress, desc, unit="chunk"):
    """A tqdm bar on stderr (with the time left) for ``total`` units, ``done`` of them
    finished earlier; None without ``progress``."""
    if not progress:
        return None
    from tqdm import tqdm
    return tqdm(total=total, initial=done, desc=desc, unit=unit, file=sys.stderr, leave=False,
                dynamic_ncols=True, smoothing=0.1)


def local_cluster(workers, processes=True):
    """A Dask LocalCluster of ``workers`` single-threaded workers, and its address.

    Threads of one process share mpmath's global precision (workdps saves and restores
    it), so concurrent threads would corrupt each other's digits: more than one worker
    means processes."""
    try:
        from distributed import LocalCluster
    except ImportError:
        raise GearRattleError("--scheduler needs dask and distributed: pip install 'gearrattle[sweep]'") from None
    n = max(int(workers), 1) if processes else 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes, dashboard_address=None)
    return cluster, cluster.scheduler_address


def run_tasks(fn, tasks, on_result, *, workers: int = 1, scheduler: str | None = None,
              dask_processes: bool = True, progress: bool = False, desc: str = "sweep", done: int = 0):
    """Run ``fn(*args)`` for each ``(key, args)`` in ``tasks``; ``on_result(key, result)``
    on this process as each completes. ``done``: chunks finished earlier (for the bar).
    An exception in ``on_result`` stops the sweep (what remains is not started)."""
    tasks = list(tasks)
    bar = progress_bar(len(tasks) + done, done, progress, desc)
    try:
        if scheduler:
            _run_dask(fn, tasks, on_result, workers, scheduler, dask_processes, bar)
        elif workers <= 1 or len(tasks) <= 1:
            for key, args in tasks:
                on_result(key, fn(*args))
                if bar is not None:
                    bar.update()
        else:
            _run_pool(fn, tasks, on_result, workers, bar)
    finally:
        if bar is not None:
            bar.close()


def _run_pool(fn, tasks, on_result, workers, bar):
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("forkserver")) as ex:
        # Keep only a few tasks queued beyond the workers, so that a stop loses little.
        pending, queue = {}, list(tasks)
        try:
            while queue or pending:
                while queue and len(pending) < 2 * workers:
                    key, args = queue.pop(0)
                    pending[ex.submit(fn, *args)] = key
                fin, _ = wait(pending, return_when=FIRST_COMPLETED)
                for f in sorted(fin, key=lambda f: str(pending[f])):
                    key = pending.pop(f)
                    on_result(key, f.result())
                    if bar is not None:
                        bar.update()
        except BaseException:
            for f in pending:
                f.cancel()
            raise


def _run_dask(fn, tasks, on_result, workers, scheduler, processes, bar):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise GearRattleError("--scheduler needs dask and distributed: pip install 'gearrattle[sweep]'") from None
    cluster = None
    try:
        if scheduler == "local":
            cluster, _ = local_cluster(workers, processes)
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout=10)
            except (OSError, TimeoutError) as exc:
                raise GearRattleError(f"--scheduler {scheduler!r}: no Dask scheduler answers there ({exc})") from None
        import uuid
        run = uuid.uuid4().hex[:8]  # a shared scheduler must not mix up two sweeps' chunks
        with client:
            futs = {client.submit(fn, *args, key=f"gearrattle-{run}-{key}", pure=False): key for key, args in tasks}
            try:
                for f in as_completed(list(futs)):
                    on_result(futs[f], f.result())
                    if bar is not None:
                        bar.update()
            except BaseException:
                client.cancel(list(futs))
                raise
    finally:
        if cluster is not None:
            cluster.close()
