"""Sweeps: many scenarios from one file, chunked through the batched rig, on Dask.

The file format is documented in ``docs/sweeps.md`` (its key tables generated from :mod:`.spec`).

One module per job: :mod:`.spec` (parse the sweep file), :mod:`.plan` (points, the
up-front check against the scenario schema, chunks and the plan hash), :mod:`.batch` (one
chunk = batched runs on a worker), :mod:`.execute` (Dask futures or in process),
:mod:`.store` (atomic per-chunk Parquet, resume), :mod:`.report` (report.md and plots).

>>> from ijc_rt.sweep import load_spec, run_sweep, load_results   # doctest: +SKIP
>>> st = run_sweep(load_spec("payload_robustness"), "out/sweeps/payload_robustness")
>>> load_results("out/sweeps/payload_robustness").to_pylist()[0]
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

from .batch import Task
from .execute import SIMULATED, Stats, execute
from .plan import Chunk, check, chunks, points
from .spec import SWEEP_DIR, SweepError, SweepSpec, load_spec, parse
from .store import load_results

__all__ = ["SWEEP_DIR", "Stats", "SweepError", "SweepSpec", "load_results", "load_spec", "parse", "prepare",
           "run_sweep"]


def prepare(spec: SweepSpec) -> tuple[str, list[Chunk]]:
    """Points, the up-front check of every axis value (raises :class:`SweepError`) and the chunks."""
    pts = points(spec)
    check(spec, pts)
    return chunks(spec, pts)


def run_sweep(spec: SweepSpec, out: str | Path, workers: int | None = None, scheduler: str | None = None,
              progress: bool = True, client: Any = None,
              on_chunk: Callable[[int, Path], None] | None = None, replace: bool = False,
              notes: Callable[[str], None] | None = None) -> Stats:
    """Run (or resume) ``spec`` into directory ``out``; chunks already finished for the same
    plan (and verified against their checksums) are skipped.  ``on_chunk(index, path)`` is
    called after each chunk file is written; ``notes(line)`` receives what the run wants the
    user to know (a damaged chunk recomputed, a stale lock taken over, another chunk size).
    Writes ``results.parquet`` unless interrupted.  See :func:`ijc_rt.sweep.execute.execute`
    for ``workers``, ``scheduler`` and ``client``.

    Raises
    ------
    SweepError
        A bad value (before anything runs), or ``out`` held by another plan or another run
        (:class:`ijc_rt.sweep.store.lock`; ``replace`` discards another plan's finished results).
    """
    from . import store

    out = Path(out)
    plan, chs = prepare(spec)
    say = notes if notes is not None else (lambda line: None)
    with store.lock(out, plan, spec.name) as lk:
        if lk.stale:
            say(f"{out}: took over the stale lock of {lk.stale}, which is no longer running")
        res = store.prepare(out, plan, chs, spec, replace=replace)
        for f, why in res.damaged:
            say(f"{f}: {why}: recomputed")
        if res.rechunked:
            say(f"{out}: {res.rechunked}")
        todo = res.todo
        by_index = {c.index: c for c in chs}
        tasks = [Task(c.index, c.points, spec.bases, spec.metrics, spec.metrics_from) for c in todo]
        done_rows = [0]
        written: dict[str, Any] = {}

        def on_result(task: Task, rows: list[dict[str, Any]]) -> None:
            ch = by_index[task.index]
            path = store.chunk_path(out, ch.index)
            written[path.name] = tab = store.to_table(spec, ch, rows, plan)
            store.write_atomic(tab, path)
            done_rows[0] += sum(r["status"] in SIMULATED for r in rows)
            if on_chunk is not None:
                on_chunk(ch.index, path)

        st = execute(tasks, on_result, workers=workers, scheduler=scheduler, progress=progress, client=client,
                     total_scenarios=sum(len(c.points) for c in todo)) if tasks else Stats()
        st.skipped = len(chs) - len(todo)
        st.simulated = done_rows[0]
        st.recomputed = [f for f, _ in res.damaged]
        if not st.interrupted:
            store.combine(out, written)
    return st
