"""Running chunks: synchronously in this process (``workers=1``) or as Dask futures
(``Client.map`` + ``as_completed``) on a local cluster started and stopped here, or on an
existing scheduler (``scheduler="tcp://host:8786"`` or ``DASK_SCHEDULER_ADDRESS``).

Results are handed to ``on_result`` in the client process as each chunk finishes (the
store writes them there, so workers need no shared file system).  A worker that dies
mid-chunk is handled by the Dask scheduler: the chunk is rerun on another worker.  A chunk
whose task raises yields error rows (the exception's text) and the sweep goes on.
Ctrl-C cancels the outstanding futures and returns; finished chunks are kept.  The local
cluster's worker processes are started with SIGINT ignored (the terminal sends Ctrl-C to the
whole process group): only this process sees it, so an interrupted run prints no worker
tracebacks.
"""
from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable

from .batch import Task, describe, run_chunk

Rows = list[dict[str, Any]]
#: row statuses of scenarios that were simulated (the throughput counts these only)
SIMULATED = ("ok", "faulted")


@dataclass
class Stats:
    """What ran: ``computed`` chunks, ``scenarios`` in them, of which ``simulated`` (rows
    ``ok`` or ``faulted``: the throughput counts these), ``wall_s``, ``interrupted``,
    ``workers`` (0 = in process), ``scheduler`` address, ``skipped`` (chunks already done) and
    ``recomputed`` (damaged chunk files that were run again)."""

    computed: int = 0
    scenarios: int = 0
    wall_s: float = 0.0
    interrupted: bool = False
    workers: int = 0
    scheduler: str = ""
    skipped: int = 0
    simulated: int = 0
    recomputed: list[str] = field(default_factory=list)


class Progress:
    """A one-line progress bar on stderr (``\\r`` redraws): chunks done, scenarios/s, ETA; only
    when the stream is a terminal (a log file or a pipe gets no progress lines)."""

    def __init__(self, total_chunks: int, total_scenarios: int, enabled: bool, stream: Any = None) -> None:
        self.stream = stream or sys.stderr
        tty = getattr(self.stream, "isatty", None)
        self.n, self.total = total_chunks, total_scenarios
        self.enabled = bool(enabled and tty is not None and tty())
        self.t0 = time.perf_counter()
        self.done = self.sc = 0

    def update(self, scenarios: int) -> None:
        """One more chunk of ``scenarios`` finished: redraw the line."""
        self.done += 1
        self.sc += scenarios
        if not self.enabled:
            return
        dt = max(time.perf_counter() - self.t0, 1e-9)
        rate = self.sc / dt
        eta = (self.total - self.sc) / rate if rate > 0 else float("inf")
        self.stream.write(f"\rsweep: chunks {self.done}/{self.n} | {rate:7.1f} scenarios/s | ETA {eta:6.0f} s ")
        self.stream.flush()

    def close(self) -> None:
        """End the line."""
        if self.enabled and self.done:
            self.stream.write("\n")
            self.stream.flush()


def error_rows(task: Task, why: str) -> Rows:
    """One error row per point of a chunk whose task failed as a whole."""
    return [{"point": p.id, "status": "error", "reason": why, "fault_joint": -1, "fault_time": float("nan")}
            for p in task.points]


def _serial(tasks: list[Task], on_result: Callable[[Task, Rows], None], prog: Progress, st: Stats) -> None:
    for task in tasks:
        try:
            rows = run_chunk(task)
        except Exception as exc:  # noqa: BLE001 - recorded as rows, the sweep goes on
            rows = error_rows(task, describe(exc))
        on_result(task, rows)
        st.computed += 1
        st.scenarios += len(task.points)
        prog.update(len(task.points))


def _dask(tasks: list[Task], workers: int | None, scheduler: str | None, on_result: Callable[[Task, Rows], None],
          prog: Progress, st: Stats, client: Any = None) -> None:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:  # pragma: no cover - depends on the extra
        raise RuntimeError("Dask is not installed: pip install 'ijc_rt[sweep]' (or use --workers 1)") from None
    cluster = None
    own = client is None
    if own:
        if scheduler:
            client = Client(scheduler)
        else:
            n = workers or os.cpu_count() or 1
            main = threading.current_thread() is threading.main_thread()
            old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
            try:                   # the workers inherit SIGINT ignored; this process keeps Ctrl-C
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                       silence_logs=logging.ERROR)
            finally:
                if old is not None:
                    signal.signal(signal.SIGINT, old)
            client = Client(cluster)
    st.workers = len(client.scheduler_info()["workers"])
    st.scheduler = str(client.scheduler.address)
    futs: list[Any] = []
    try:
        futs = client.map(run_chunk, tasks, pure=False)
        by_key = {f.key: t for f, t in zip(futs, tasks)}
        for fut in as_completed(futs):
            task = by_key[fut.key]
            try:
                rows = fut.result()
            except Exception as exc:  # noqa: BLE001 - the task raised or its workers kept dying
                rows = error_rows(task, describe(exc) + " on a Dask worker")
            on_result(task, rows)
            st.computed += 1
            st.scenarios += len(task.points)
            prog.update(len(task.points))
            fut.release()
    except KeyboardInterrupt:
        st.interrupted = True
        _quietly(client.cancel, futs)
    finally:
        if own:
            _quietly(client.close)
            if cluster is not None:
                _quietly(cluster.close)


def _quietly(f: Callable[..., Any], *args: Any) -> None:
    """Shut down with Ctrl-C held off and the distributed loggers silent (a second Ctrl-C
    or a worker that went away mid-shutdown must not print tracebacks)."""
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    level = logging.getLogger("distributed").level
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    try:
        f(*args)
    except Exception:  # noqa: BLE001 - shutting down: nothing left to save
        pass
    finally:
        logging.getLogger("distributed").setLevel(level)
        if old is not None:
            signal.signal(signal.SIGINT, old)


def execute(tasks: list[Task], on_result: Callable[[Task, Rows], None], workers: int | None = None,
            scheduler: str | None = None, progress: bool = True, client: Any = None,
            total_scenarios: int | None = None) -> Stats:
    """Run ``tasks``; call ``on_result(task, rows)`` as each finishes.

    Parameters
    ----------
    workers : int, optional
        1: in this process, no Dask.  Else the size of the local cluster (default: the cores).
    scheduler : str, optional
        Address of a running Dask scheduler (default: ``DASK_SCHEDULER_ADDRESS``, else a local cluster).
    client : distributed.Client, optional
        An existing client to submit to (kept open).
    progress : bool
        The progress bar on stderr.
    """
    scheduler = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS") or None
    st = Stats()
    n_sc = total_scenarios if total_scenarios is not None else sum(len(t.points) for t in tasks)
    prog = Progress(len(tasks), n_sc, progress)
    t0 = time.perf_counter()
    try:
        if workers == 1 and scheduler is None and client is None:
            try:
                _serial(tasks, on_result, prog, st)
            except KeyboardInterrupt:
                st.interrupted = True
        else:
            _dask(tasks, workers, scheduler, on_result, prog, st, client)
    finally:
        prog.close()
        st.wall_s = time.perf_counter() - t0
    return st
