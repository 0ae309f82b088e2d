"""Results that are never lost nor trusted blindly: one Parquet file per chunk, written
atomically (a temporary file, then :func:`os.replace`), tagged with the plan hash, the chunk
hash and a SHA-256 of its rows (:func:`content_hash`) that is verified whenever the file is
read, so a re-run skips exactly the chunks already finished for the same plan and recomputes
(and reports) a chunk whose data was altered or damaged.  One output directory holds one plan:
a lock file names the process writing it (:func:`lock`).

Layout of a sweep's output directory::

    chunks/chunk-00000.parquet ...   the dataset (one row per scenario), written as chunks finish
    results.parquet                  all rows ordered by point, written at the end (checksummed too)
    plan.json                        the plan hash, the sweep's name, the chunk size and count
    .lock                            while a run writes here: its pid, host, plan and start time
    report.md, *.png                 :mod:`ijc_rt.sweep.report`
"""
from __future__ import annotations

import hashlib
import json
import os
import socket
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import pyarrow as pa
import pyarrow.parquet as pq

from .plan import Chunk, Point
from .spec import LIST_METRICS, Axis, SweepError, SweepSpec

FORMAT = b"2"          # chunk files carry rows_sha256 (format 1 did not: recomputed on resume)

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
    return stamp(tab, {b"plan_hash": plan.encode(), b"chunk_hash": ch.hash.encode(), b"chunk": str(ch.index).encode()})


def content_hash(tab: pa.Table) -> str:
    """SHA-256 of a table's column names, types, null masks and values (numbers by their bytes,
    strings as JSON): equal for a table and what Parquet gives back, different after any
    change of data."""
    h = hashlib.sha256()
    for name, col in zip(tab.column_names, tab.columns):
        # a list column's item field is named 'item' in memory and 'element' once read back from
        # Parquet: hash the value type, not the field name
        kind = f"list<{col.type.value_type}>" if pa.types.is_list(col.type) or pa.types.is_large_list(col.type) \
            else str(col.type)
        h.update(json.dumps([name, kind, tab.num_rows]).encode())
        if pa.types.is_integer(col.type) or pa.types.is_floating(col.type) or pa.types.is_boolean(col.type):
            h.update(col.is_null().to_numpy(zero_copy_only=False).tobytes())
            h.update(col.fill_null(False if pa.types.is_boolean(col.type) else 0)
                     .to_numpy(zero_copy_only=False).tobytes())
        else:
            h.update(json.dumps(col.to_pylist()).encode())
    return h.hexdigest()


def stamp(tab: pa.Table, meta: dict[bytes, bytes]) -> pa.Table:
    """``tab`` with ``meta`` plus its :func:`content_hash` and the format in the schema metadata."""
    return tab.replace_schema_metadata({**meta, b"format": FORMAT, b"rows_sha256": content_hash(tab).encode()})


class Damaged(Exception):
    """A result file that cannot be trusted: unreadable, or its rows do not match their checksum."""

    def __init__(self, path: Path, why: str) -> None:
        self.path, self.why = path, why
        super().__init__(f"{path}: {why}")


def read_verified(path: Path) -> pa.Table:
    """Read a chunk or results file and verify its rows against the checksum it carries.

    Raises
    ------
    Damaged
        Naming the file: unreadable (a garbled page, a cut file), no checksum (written before
        format 2) or rows that differ from the checksum (altered after they were written).
    """
    try:
        tab = pq.read_table(path)
    except (pa.ArrowException, OSError, ValueError) as exc:
        raise Damaged(path, f"unreadable ({type(exc).__name__}: {exc})") from None
    meta = tab.schema.metadata or {}
    want = meta.get(b"rows_sha256")
    if want is None:
        raise Damaged(path, "carries no checksum of its rows (written by an older ijc_rt)")
    got = content_hash(tab.replace_schema_metadata(None))
    if got.encode() != want:
        raise Damaged(path, f"its rows do not match their checksum (altered after they were written: "
                            f"sha256 {got[:12]}.. != {want.decode()[:12]}..)")
    return tab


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


@dataclass
class Resume:
    """What :func:`prepare` found in the output directory: the chunks still to run, the files
    it could not trust (recomputed; ``(file, why)``) and a note when the finished chunks were
    cut with another chunk size (recomputed)."""

    todo: list[Chunk]
    damaged: list[tuple[str, str]] = field(default_factory=list)
    rechunked: str = ""


def _plan_file(out: Path) -> dict[str, Any]:
    try:
        return json.loads((out / "plan.json").read_text())  # type: ignore[no-any-return]
    except (OSError, ValueError):
        return {}


def prepare(out: Path, plan: str, chunks: list[Chunk], spec: SweepSpec, replace: bool = False) -> Resume:
    """Take ``out`` for ``plan``: keep the verified chunk files of this very chunking, drop the
    rest (damaged ones reported), write ``plan.json``; return what is still to run.

    Raises
    ------
    SweepError
        ``--out``: the directory holds the results of another plan (``replace`` discards them).
    """
    (out / "chunks").mkdir(parents=True, exist_ok=True)
    old = _plan_file(out)
    files = sorted((out / "chunks").glob("chunk-*.parquet"))
    mine = old.get("plan_hash") in (None, plan) or "name" not in old    # format 1 had no name: recomputed
    if not mine and not replace and (files or (out / "results.parquet").exists()):
        raise SweepError("--out", str(out), f"holds the results of another plan: sweep {old.get('name', '?')!r} "
                                            f"(plan {str(old.get('plan_hash'))[:12]}..); one directory holds one "
                                            f"plan: give another --out, or --replace to discard them")
    res = Resume([])
    want = {chunk_path(out, c.index).name: c for c in chunks}
    keep: set[str] = set()
    stale = 0
    for f in files:
        c = want.get(f.name)
        try:
            tab = read_verified(f)
        except Damaged as exc:
            if old.get("plan_hash") == plan:
                res.damaged.append((str(f), exc.why))
            continue
        meta = tab.schema.metadata or {}
        if c is not None and meta.get(b"chunk_hash") == c.hash.encode():
            keep.add(f.name)
        elif meta.get(b"plan_hash") == plan.encode():
            stale += 1
    for f in (out / "chunks").iterdir():
        if f.name not in keep:
            f.unlink()
    if stale and old.get("chunk") not in (None, spec.chunk):
        res.rechunked = (f"{stale} finished chunks of this plan were cut with chunk = {old.get('chunk')}, not "
                         f"{spec.chunk}: their points are recomputed (re-run with --chunk {old.get('chunk')} "
                         f"to keep them)")
    (out / "results.parquet").unlink(missing_ok=True)
    (out / "plan.json").write_text(json.dumps({"plan_hash": plan, "name": spec.name, "chunk": spec.chunk,
                                               "chunks": len(chunks)}) + "\n")
    res.todo = [c for c in chunks if chunk_path(out, c.index).name not in keep]
    return res


def combine(out: Path, written: dict[str, pa.Table] | None = None) -> pa.Table:
    """Every chunk file as one table ordered by point, also written to ``results.parquet``;
    ``written`` holds the tables this run wrote (by file name), the other files are read and
    verified.

    Raises
    ------
    Damaged
        A chunk file that no longer matches its checksum.
    """
    files = sorted((out / "chunks").glob("chunk-*.parquet"))
    mem = written or {}
    tab = pa.concat_tables([(mem[f.name] if f.name in mem else read_verified(f)).replace_schema_metadata(None)
                            for f in files])
    tab = tab.sort_by("point")
    write_atomic(stamp(tab, {}), out / "results.parquet")
    return tab


LOCK = ".lock"


def _start_time(pid: int) -> str:
    """The start time of process ``pid`` (clock ticks since boot, /proc) or "" where unknown."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return ""


def _alive(pid: int, start: str) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return not start or _start_time(pid) in ("", start)    # a reused pid is another process


class lock:
    """``with lock(out, plan, name):`` -- hold ``out/.lock`` while a run writes ``out``.

    A lock of a live process refuses the run (:class:`SweepError` naming the directory, the
    sweep and plan holding it, its pid and host); a lock of a process that is gone (same host,
    pid not running or reused) is stale: it is taken over and :attr:`stale` says whose it was.
    """

    def __init__(self, out: Path, plan: str, name: str) -> None:
        self.path, self.plan, self.name = Path(out) / LOCK, plan, name
        self.stale = ""

    def __enter__(self) -> "lock":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        me = {"pid": os.getpid(), "host": socket.gethostname(), "plan": self.plan, "name": self.name,
              "start": _start_time(os.getpid()), "since": time.strftime("%Y-%m-%d %H:%M:%S")}
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    held = json.loads(self.path.read_text())
                except (OSError, ValueError):
                    held = {}
                if not held:                      # being written right now, or garbage: look again
                    time.sleep(0.05)
                    if self.path.exists() and not self.path.read_text().strip():
                        self.path.unlink(missing_ok=True)
                    continue
                pid, host = int(held.get("pid", -1)), str(held.get("host", "?"))
                if host == me["host"] and not _alive(pid, str(held.get("start", ""))):
                    self.stale = f"pid {pid} (sweep {held.get('name', '?')!r}, since {held.get('since', '?')})"
                    self.path.unlink(missing_ok=True)
                    continue
                out = str(self.path.parent)
                who = f"pid {pid} on {host}, since {held.get('since', '?')}"
                if held.get("plan") == self.plan:
                    raise SweepError("--out", out, f"another run of this same plan is writing it ({who}); wait "
                                                   f"for it to finish, then re-run to resume")
                raise SweepError("--out", out, f"is being written by sweep {held.get('name', '?')!r} (plan "
                                               f"{str(held.get('plan'))[:12]}.., {who}); one directory holds one "
                                               f"plan: give another --out" + (
                                                   "" if host == me["host"] else
                                                   f" (or remove {self.path} if that run on {host} is gone)"))
            with os.fdopen(fd, "w") as f:
                f.write(json.dumps(me) + "\n")
            return self
        raise SweepError("--out", str(self.path.parent), f"cannot take the lock {self.path}")

    def __exit__(self, *exc: Any) -> None:
        try:
            if json.loads(self.path.read_text()).get("pid") == os.getpid():
                self.path.unlink()
        except (OSError, ValueError):
            pass


def iter_chunks(out: Path) -> Iterator[Path]:
    """The chunk files of ``out`` in index order."""
    yield from sorted((out / "chunks").glob("chunk-*.parquet"))


def load_results(path: str | Path) -> pa.Table:
    """A sweep's result table: ``path`` is the output directory (``results.parquet`` there, else
    its chunk files) or a Parquet file.  One row per scenario ordered by ``point``; columns as
    :func:`schema` (``table.to_pylist()`` gives a list of dicts).

    Every file read is verified against the checksum of its rows.

    Raises
    ------
    FileNotFoundError
        When there is no result at ``path``.
    Damaged
        A file that is unreadable or whose rows do not match their checksum (named).
    """
    p = Path(path)
    if p.is_dir():
        if (p / "results.parquet").is_file():
            return read_verified(p / "results.parquet").replace_schema_metadata(None)
        files = list(iter_chunks(p))
        if not files:
            raise FileNotFoundError(f"no sweep results in {p} (no results.parquet, no chunks/)")
        return pa.concat_tables([read_verified(f).replace_schema_metadata(None) for f in files]).sort_by("point")
    if not p.is_file():
        raise FileNotFoundError(f"no sweep results at {p}")
    return read_verified(p).replace_schema_metadata(None)
