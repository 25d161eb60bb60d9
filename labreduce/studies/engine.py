"""Run independent tasks (one PBM run each) on ``dask.distributed``: a local cluster by default (one
single-threaded worker process per core), or an existing cluster by scheduler address.

A task that raises is retried once; a second failure is reported with both error messages, never dropped: the
caller gets one slot per task (its result or ``None``) and the list of failures.
"""
from __future__ import annotations

import logging
import os
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Callable, Sequence

from labreduce.core.errors import InputError


@dataclass
class EngineRun:
    """Outcome of :func:`run_tasks`: ``results[i]`` (None where task ``i`` failed twice), the failures, the tasks
    that needed their retry, and where they ran."""

    results: list
    failures: list = field(default_factory=list)  # {"index", "errors": [first, second]}
    retried: list = field(default_factory=list)  # {"index", "error"} of tasks that succeeded on the retry
    engine: dict = field(default_factory=dict)

    @property
    def n_ok(self) -> int:
        return sum(r is not None for r in self.results)


def default_workers() -> int:
    """One worker per core."""
    return max(1, os.cpu_count() or 1)


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None, processes: bool = True):
    """A ``dask.distributed.Client``: connected to ``scheduler`` when given, else to a new local cluster of
    ``workers`` single-threaded workers (``processes=False``: threads of this process, for tests)."""
    # dask is heavy (tornado, msgpack, ...): loaded only when a study runs
    from dask.distributed import Client, LocalCluster

    if workers is not None and workers < 1:
        raise InputError("need at least one worker", field="--workers", got=workers, expected="an integer >= 1")
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as e:
            raise InputError(f"cannot connect to the Dask scheduler at '{scheduler}': {e}", field="--scheduler",
                             expected="a running dask scheduler address such as tcp://host:8786") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or default_workers()
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=processes, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def _describe(client, scheduler) -> dict:
    info = client.scheduler_info()
    ws = info.get("workers", {})
    return {"engine": "dask.distributed", "scheduler": scheduler or "local cluster", "workers": len(ws),
            "threads": int(sum(w.get("nthreads", 1) for w in ws.values()))}


def run_tasks(fn: Callable, payloads: Sequence, *, workers: int | None = None, scheduler: str | None = None,
              processes: bool = True, progress=None, desc: str = "tasks", client=None) -> EngineRun:
    """Run ``fn(payload)`` for every payload on Dask; results in payload order, one retry per task.

    ``client``: an existing ``dask.distributed.Client`` to use (otherwise one is made from ``workers``,
    ``scheduler``, ``processes``); ``workers=0``: in this process, one task after the other, without Dask (a
    campaign hook's single run). ``progress``: a tqdm-like factory (``progress(total=..., desc=...)``)."""
    if workers == 0 and not scheduler and client is None:
        return _run_serial(fn, payloads, progress, desc)
    if client is not None:
        return _run(client, fn, payloads, progress, desc, {"engine": "dask.distributed", "scheduler": "given client"})
    with dask_client(workers, scheduler, processes) as c:
        return _run(c, fn, payloads, progress, desc, _describe(c, scheduler))


def _run(client, fn, payloads, progress, desc, engine) -> EngineRun:
    from dask.distributed import as_completed  # heavy: see dask_client

    n = len(payloads)
    results: list = [None] * n
    first_error: dict = {}
    out = EngineRun(results, engine=engine)
    index = {}
    futures = []
    run_id = uuid.uuid4().hex[:12]  # unique keys: a shared scheduler never hands back another run's result
    for i, p in enumerate(payloads):
        f = client.submit(fn, p, pure=False, key=f"{desc}-{run_id}-{i}-a")
        index[f.key] = i
        futures.append(f)
    bar = progress(total=n, desc=desc, unit="run") if progress else None
    pending = as_completed(futures)
    for f in pending:
        i = index[f.key]
        if f.status == "finished":
            results[i] = f.result()
            if i in first_error:
                out.retried.append({"index": i, "error": first_error[i]})
            if bar is not None:
                bar.update(1)
        else:
            err = _error_text(f)
            if i not in first_error:  # retry once
                first_error[i] = err
                g = client.submit(fn, payloads[i], pure=False, key=f"{desc}-{run_id}-{i}-b")
                index[g.key] = i
                pending.add(g)
            else:
                out.failures.append({"index": i, "errors": [first_error[i], err]})
                if bar is not None:
                    bar.update(1)
        f.release()
    if bar is not None:
        bar.close()
    out.failures.sort(key=lambda d: d["index"])
    out.retried.sort(key=lambda d: d["index"])
    return out


def _run_serial(fn, payloads, progress, desc) -> EngineRun:
    out = EngineRun([None] * len(payloads), engine={"engine": "serial (no Dask)", "workers": 0})
    bar = progress(total=len(payloads), desc=desc, unit="run") if progress else None
    for i, p in enumerate(payloads):
        errs = []
        for _ in range(2):
            try:
                out.results[i] = fn(p)
                break
            except Exception as e:  # noqa: BLE001 - a task's failure is reported, as on Dask
                errs.append(f"{type(e).__name__}: {e}")
        if out.results[i] is None:
            out.failures.append({"index": i, "errors": errs})
        elif errs:
            out.retried.append({"index": i, "error": errs[0]})
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return out


def _error_text(f) -> str:
    try:
        e = f.exception()
    except Exception as exc:  # a cancelled or lost future has no exception object to give
        return f"{type(exc).__name__}: {exc}"
    return f"{type(e).__name__}: {e}"
