"""Results that are never lost: one Parquet file per chunk, written atomically (a temporary
file, then :func:`os.replace`), tagged with the plan hash and the chunk hash so a re-run
skips exactly the chunks already finished for the same plan.

Layout of a sweep's output directory::

    chunks/chunk-00000.parquet ...   the dataset (one row per scenario), written as chunks finish
    results.parquet                  all rows ordered by point, written at the end
    plan.json                        the plan hash and the number of chunks
    report.md, *.png                 :mod:`ijc_rt.sweep.report`
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from .plan import Chunk, Point
from .spec import LIST_METRICS, Axis, SweepSpec

FIXED = [("point", pa.int64()), ("chunk", pa.int64()), ("seed", pa.int64()), ("sample", pa.int64()),
         ("status", pa.string()), ("reason", pa.string()), ("fault_joint", pa.int64()),
         ("fault_time", pa.float64())]


def _axis_type(a: Axis) -> pa.DataType:
    if a.kind == "variant":
        return pa.string()
    if a.kind == "dist":
        return pa.int64() if a.dist.get("integer") else pa.float64()
    vals = a.values
    if all(isinstance(v, bool) for v in vals):
        return pa.bool_()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
        return pa.int64()
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
        return pa.float64()
    return pa.string()


def schema(spec: SweepSpec) -> pa.Schema:
    """Columns: point, chunk, one per axis (variant axes: the variant's name; list values as
    JSON text), seed, sample, status, reason, fault_joint, fault_time, then the metrics."""
    f = FIXED[:2] + [(a.name, _axis_type(a)) for a in spec.axes] + FIXED[2:]
    f += [(m, pa.list_(pa.float64()) if m.rsplit("_j", 1)[0] in LIST_METRICS else pa.float64())
          for m in spec.columns]
    return pa.schema(f)


def to_table(spec: SweepSpec, ch: Chunk, rows: list[dict[str, Any]], plan: str) -> pa.Table:
    """The chunk's rows (from :func:`ijc_rt.sweep.batch.run_chunk`) joined with the points'
    axis values, as an Arrow table carrying the plan and chunk hashes in its metadata."""
    sch = schema(spec)
    by_id: dict[int, Point] = {p.id: p for p in ch.points}
    types = {a.name: _axis_type(a) for a in spec.axes}
    recs = []
    for r in rows:
        p = by_id[r["point"]]
        rec = {"chunk": ch.index, "seed": p.seed, "sample": p.sample, **r}
        for n, v in p.axes.items():
            rec[n] = json.dumps(v) if (types[n] == pa.string() and not isinstance(v, (str, type(None)))) else v
        recs.append(rec)
    tab = pa.Table.from_pylist(recs, schema=sch)
    meta = {b"plan_hash": plan.encode(), b"chunk_hash": ch.hash.encode(), b"chunk": str(ch.index).encode()}
    return tab.replace_schema_metadata(meta)


def chunk_path(out: Path, index: int) -> Path:
    """The Parquet file of chunk ``index`` under the output directory ``out``."""
    return out / "chunks" / f"chunk-{index:05d}.parquet"


def write_atomic(tab: pa.Table, path: Path) -> None:
    """Write ``tab`` to ``path`` through a temporary file in the same directory and
    :func:`os.replace` (readers never see half a file)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    pq.write_table(tab, tmp)
    os.replace(tmp, path)


def finished(out: Path, ch: Chunk) -> bool:
    """Whether chunk ``ch``'s file exists and was written for this very chunk of this plan."""
    p = chunk_path(out, ch.index)
    if not p.is_file():
        return False
    try:
        meta = pq.read_schema(p).metadata or {}
    except (pa.ArrowInvalid, OSError):
        return False
    return meta.get(b"chunk_hash") == ch.hash.encode()


def prepare(out: Path, plan: str, chunks: list[Chunk]) -> list[Chunk]:
    """Create ``out``, drop chunk files of another plan and return the chunks still to run."""
    (out / "chunks").mkdir(parents=True, exist_ok=True)
    keep = {chunk_path(out, c.index).name for c in chunks if finished(out, c)}
    for f in (out / "chunks").iterdir():
        if f.name not in keep:
            f.unlink()
    (out / "results.parquet").unlink(missing_ok=True)
    (out / "plan.json").write_text(json.dumps({"plan_hash": plan, "chunks": len(chunks)}) + "\n")
    return [c for c in chunks if chunk_path(out, c.index).name not in keep]


def combine(out: Path) -> pa.Table:
    """Every chunk file as one table ordered by point, also written to ``results.parquet``."""
    files = sorted((out / "chunks").glob("chunk-*.parquet"))
    tab = pa.concat_tables([pq.read_table(f).replace_schema_metadata(None) for f in files])
    tab = tab.sort_by("point")
    write_atomic(tab, out / "results.parquet")
    return tab


def load_results(path: str | Path) -> pa.Table:
    """A sweep's result table: ``path`` is the output directory (``results.parquet`` there, else
    its chunk files) or a Parquet file.  One row per scenario ordered by ``point``; columns as
    :func:`schema` (``table.to_pylist()`` gives a list of dicts).

    Raises
    ------
    FileNotFoundError
        When there is no result at ``path``.
    """
    p = Path(path)
    if p.is_dir():
        if (p / "results.parquet").is_file():
            return pq.read_table(p / "results.parquet")
        files = sorted((p / "chunks").glob("chunk-*.parquet"))
        if not files:
            raise FileNotFoundError(f"no sweep results in {p} (no results.parquet, no chunks/)")
        return pa.concat_tables([pq.read_table(f).replace_schema_metadata(None) for f in files]).sort_by("point")
    if not p.is_file():
        raise FileNotFoundError(f"no sweep results at {p}")
    return pq.read_table(p)
