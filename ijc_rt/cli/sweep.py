"""``ijc-rt sweep``: many scenarios from one sweep file, on Dask (see :mod:`ijc_rt.sweep`)."""
from __future__ import annotations

import argparse
import os
import re
import sys
from collections import Counter
from pathlib import Path

from ._user import UserError

#: option domains, checked before anything starts
WORKERS_MAX = 1024
CHUNK_MAX = 100_000
SCHEDULER = re.compile(r"^(tcp|tls|ws|wss|ucx|inproc)://\S+$")

EXIT = """exit status:
  0    every row ok, or refused by the design check with its reason (report.md lists them)
  1    some rows are `error`: the scenario could not be read or run (the reason names the
       exception, its message and where)
  3    no error rows, but some are `faulted`: a servo latched a fault (joint, time in the row)
  2    bad input: an option or sweep value out of its domain, a missing file or extra, an
       output directory held by another plan or another run, a damaged result file
  130  interrupted (Ctrl-C): the finished chunks are kept; the same command resumes"""


def _positive(name: str, v: int | None, hi: int, what: str) -> None:
    if v is not None and not 1 <= v <= hi:
        raise UserError(f"{name} {v}: must be an integer in 1..{hi} ({what})")


def _out_ok(path: Path) -> None:
    """``--out`` must be a folder we can create and write: checked without creating it yet
    (a sweep refused by its up-front check leaves nothing behind)."""
    from ._user import output_dir

    if path.exists() and not path.is_dir():
        raise UserError(f"--out {path}: exists and is not a folder")
    anc = path
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise UserError(f"--out {path}: {anc} is not a folder")
    try:
        output_dir(str(anc), "--out")  # writable (a probe file), without creating ``path``
    except UserError as exc:
        raise UserError(f"--out {path}: {str(exc).split(': ', 1)[-1]}") from None


def check_options(a: argparse.Namespace) -> None:
    """Every option's domain, before anything runs (raises :class:`UserError`)."""
    _positive("--workers", a.workers, WORKERS_MAX, "1 = in this process; default: one per core")
    _positive("--chunk", a.chunk, CHUNK_MAX, "scenarios per batched run; default: the sweep file's")
    sched = a.scheduler if a.scheduler is not None else os.environ.get("DASK_SCHEDULER_ADDRESS")
    if sched is not None and not SCHEDULER.match(sched):
        src = "--scheduler" if a.scheduler is not None else "DASK_SCHEDULER_ADDRESS"
        raise UserError(f"{src} {sched!r}: not a scheduler address (tcp://HOST:PORT)")
    if a.out is not None:
        if not a.out.strip():
            raise UserError("--out '': an output folder name is required")
        _out_ok(Path(a.out))


def status_exit(statuses: Counter) -> int:
    """The exit status of a finished sweep from its row statuses (see ``EXIT``)."""
    if statuses.get("error"):
        return 1
    if statuses.get("faulted"):
        return 3
    return 0


def cmd(a: argparse.Namespace) -> int:
    """Run ``ijc-rt sweep`` with the parsed arguments ``a``; return the exit status."""
    from ._user import require_extra

    require_extra("pyarrow", "ijc-rt sweep (its Parquet results)")
    check_options(a)
    if a.workers != 1 and not a.report_only:
        require_extra("distributed", "ijc-rt sweep on Dask", "or run with --workers 1")
    if a.plot:
        require_extra("matplotlib", "--plot")
    from ..sweep import SweepError, load_results, load_spec, run_sweep
    from ..sweep import report as R
    from ..sweep.store import Damaged

    def note(line: str) -> None:
        print(f"ijc-rt sweep: {line}", file=sys.stderr)

    try:
        spec = load_spec(a.sweep)
        if a.chunk:
            spec.chunk = a.chunk
        out = Path(a.out or Path("out") / "sweeps" / spec.name)
        if a.out is None:
            _out_ok(out)
        if a.report_only:
            tab = load_results(out)
            st = None
        else:
            st = run_sweep(spec, out, workers=a.workers, scheduler=a.scheduler,
                           progress=not a.quiet, replace=a.replace, notes=note)
            if st.interrupted:
                print(f"ijc-rt sweep: interrupted; {st.computed} chunks finished and kept in {out}/chunks "
                      f"(re-run the same command to resume)", file=sys.stderr)
                return 130
            tab = load_results(out)
    except SweepError as exc:
        print(f"ijc-rt sweep: error: {exc}", file=sys.stderr)
        return 2
    except Damaged as exc:
        print(f"ijc-rt sweep: error: {exc} (re-run the sweep to recompute it)", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"ijc-rt sweep: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ijc-rt sweep: interrupted before the first chunk finished", file=sys.stderr)
        return 130
    files = R.write(spec, tab, out, plot=a.plot, stats=st)
    statuses = Counter(tab.column("status").to_pylist())
    if st is not None and not a.quiet:
        print(f"{st.computed} chunks computed, {st.skipped} already done; {tab.num_rows} rows in {out}/results.parquet",
              file=sys.stderr)
    print(R.text(spec, tab, st) if not a.quiet else "", end="")
    for f in files:
        print(f"written: {f}", file=sys.stderr)
    rc = status_exit(statuses)
    if rc:
        print(f"ijc-rt sweep: {statuses.get('error', 0)} error and {statuses.get('faulted', 0)} faulted rows of "
              f"{tab.num_rows} (exit {rc}; report.md lists them)", file=sys.stderr)
    return rc


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``ijc-rt sweep``."""
    r = sub.add_parser("sweep", help="run a sweep file (grid / Monte Carlo over scenario keys) on Dask",
                       description="Run a sweep file (docs/sweeps.md): one batched run per chunk, as Dask "
                                   "tasks or in this process; results in DIR/results.parquet and report.md.",
                       epilog=EXIT, formatter_class=argparse.RawDescriptionHelpFormatter)
    r.add_argument("sweep", help="sweep file (TOML) or a shipped sweep name, e.g. payload_robustness")
    r.add_argument("--out", metavar="DIR", help="output directory (default out/sweeps/<name>); it holds one plan")
    r.add_argument("--workers", type=int, metavar="N", help=f"local Dask worker processes, 1..{WORKERS_MAX} "
                   "(default: one per core); 1 = synchronous in this process")
    r.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="an existing Dask scheduler "
                   "(default: DASK_SCHEDULER_ADDRESS, else a local cluster)")
    r.add_argument("--chunk", type=int, metavar="B", help=f"scenarios per chunk, 1..{CHUNK_MAX} (overrides the "
                   "file; another size than the finished chunks' recomputes them, and says so)")
    r.add_argument("--replace", action="store_true", help="discard the results of another plan in --out")
    r.add_argument("--plot", action="store_true", help="also write the plots next to report.md")
    r.add_argument("--report-only", action="store_true", help="re-write the report from the stored results")
    r.add_argument("--quiet", action="store_true", help="no progress bar, no report on stdout")
    r.set_defaults(func=cmd)
