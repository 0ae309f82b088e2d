"""Distributed sweep speed: a Stanford 5.2 sweep (1.5 s each, payload mass x zeta grid) through
``ijc_rt.sweep`` in process and on a local Dask cluster of 1 and of 2 worker processes, for one or
more chunk sizes: wall time, CPU time, the work per CPU-second (scenarios per CPU-second summed
over the client and every worker) and how it holds up from 1 to 2 workers, the wall speed-up,
and the scheduler overhead per chunk, with the load average printed beside them.

    .venv/bin/python bench/sweep_dask.py [--n 10000] [--chunk 250 500 1000] [--json] [--out PATH]
    .venv/bin/python bench/sweep_dask.py --readme bench/sweep_dask.json   # rewrite the README region

CPU time: this process's ``time.process_time`` (in process) or the sum over the worker processes
(``client.run(time.process_time)`` before and after) plus this client process.  The scaling
figure is ``(scenarios / CPU-s with 2 workers) / (scenarios / CPU-s with 1 worker)``: 1.0 means
distributing costs no extra work; it cannot exceed 1 by much (a figure above 2x for 2 workers
would be an accounting error).  The wall speed-up only means something when the machine has
at least 2 free cores (cores - 1-minute load before the run); the region says plainly when not.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def spec_for(n: int, chunk: int):  # type: ignore[no-untyped-def]
    """A 5.2 sweep of ``n`` scenarios (n a multiple of the zeta count): n/100 payload masses x 100
    zeta values (few distinct values per axis: the up-front check parses each value once)."""
    import numpy as np

    from ijc_rt.sweep import parse

    nz = min(100, n)
    masses = [float(m) for m in np.round(np.linspace(0.1, 5.0, max(n // nz, 1)), 6)]
    zetas = [float(z) for z in np.round(np.linspace(0.7, 0.9, nz), 6)]
    doc = {"sweep": {"name": "bench", "base": "thesis_5_2", "chunk": chunk, "metrics": ["cart_max_err", "max_err"]},
           "set": {"scenario.duration": 1.5,
                   "payload": {"time": 0.5, "mass": 1.0}},
           "axes": {"payload.mass": masses, "controller.zeta": zetas}}
    return parse(doc, source="bench")


def _warm_up() -> None:
    import ijc_rt.scenario  # noqa: F401
    import ijc_rt.sweep.batch  # noqa: F401


def _worker_cpu(client) -> dict[str, float]:  # type: ignore[no-untyped-def]
    return client.run(time.process_time)  # type: ignore[no-any-return]


def measure(n: int, chunk: int, workers: int) -> dict:
    """workers 0: in process; else a LocalCluster of that many worker processes (started
    before the clock starts, so the figure is the sweep itself).  ``prepare_s``: the up-front
    point check and chunking in this process; ``execute_s``: running the chunks."""
    import logging

    from ijc_rt.sweep import run_sweep

    spec = spec_for(n, chunk)
    client = cluster = None
    if workers:
        from distributed import Client, LocalCluster
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
        client = Client(cluster)
        client.run(_warm_up)          # imports on every worker before the clock starts
    try:
        with tempfile.TemporaryDirectory() as d:
            w0 = _worker_cpu(client) if client is not None else {}
            t0, c0 = time.perf_counter(), time.process_time()
            st = run_sweep(spec, d, workers=1 if not workers else None, client=client, progress=False)
            wall, client_cpu = time.perf_counter() - t0, time.process_time() - c0
            w1 = _worker_cpu(client) if client is not None else {}
    finally:
        if client is not None:
            client.close()
            cluster.close()
    per_worker = sorted(w1[k] - w0[k] for k in w1)
    cpu = client_cpu + sum(per_worker)
    return {"workers": workers, "scenarios": st.scenarios, "chunks": st.computed, "wall_s": wall,
            "execute_s": st.wall_s, "prepare_s": wall - st.wall_s, "scenarios_per_s": st.scenarios / wall,
            "client_cpu_s": client_cpu, "worker_cpu_s": per_worker, "cpu_s": cpu,
            "scenarios_per_cpu_s": st.scenarios / cpu, "loadavg": loadavg()}


def loadavg() -> list[str]:
    """1/5/15-minute load averages (empty where /proc/loadavg is missing)."""
    p = Path("/proc/loadavg")
    return p.read_text().split()[:3] if p.exists() else []


def one_chunk_size(n: int, chunk: int) -> dict:
    """In process, 1 and 2 workers at one chunk size, with the derived figures."""
    serial, d1, d2 = measure(n, chunk, 0), measure(n, chunk, 1), measure(n, chunk, 2)
    return {"chunk": chunk, "in_process": serial, "dask_1": d1, "dask_2": d2,
            "speedup_2_vs_1": d1["execute_s"] / d2["execute_s"],
            "work_per_cpu_2_vs_1": d2["scenarios_per_cpu_s"] / d1["scenarios_per_cpu_s"],
            "overhead_per_chunk_s": (d1["execute_s"] - serial["execute_s"]) / max(d1["chunks"], 1),
            "overhead_per_chunk_cpu_s": (d1["cpu_s"] - serial["cpu_s"]) / max(d1["chunks"], 1)}


README = ROOT / "bench" / "README.md"
BEGIN, END = "<!-- sweep_dask: generated by bench/sweep_dask.py --readme, do not edit -->", "<!-- sweep_dask: end -->"


def free_cores(res: dict) -> float:
    """Cores minus the 1-minute load average before the run."""
    return float(res["machine"]["cores"]) - float(res["loadavg_before"][0])


def readme_region(res: dict) -> str:
    """The README table of a result (every figure from the JSON)."""
    free = free_cores(res)
    L = [BEGIN, "",
         f"{res['n']} Stanford 5.2 scenarios (1.5 s each); load average {' '.join(res['loadavg_before'])} before, "
         f"{' '.join(res['loadavg_after'])} after; {res['machine']['cores']} cores, {res['machine']['cpu']}.", "",
         "| chunk | chunks | in process [sc/CPU-s] | 1 worker [sc/CPU-s] | 2 workers [sc/CPU-s] | work per CPU-s, "
         "2 vs 1 | wall 2 vs 1 | overhead/chunk CPU [ms] | prepare [s] |",
         "|---|---|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        L.append(f"| {r['chunk']} | {r['dask_1']['chunks']} | {r['in_process']['scenarios_per_cpu_s']:.0f} | "
                 f"{r['dask_1']['scenarios_per_cpu_s']:.0f} | {r['dask_2']['scenarios_per_cpu_s']:.0f} | "
                 f"{r['work_per_cpu_2_vs_1']:.2f} | {r['speedup_2_vs_1']:.2f}x | "
                 f"{1e3 * r['overhead_per_chunk_cpu_s']:.0f} | {r['dask_2']['prepare_s']:.1f} |")
    L += ["", "Work per CPU-second, 2 vs 1 worker: 1.00 = distributing costs no extra CPU (it cannot exceed 1 by "
              "much).  The wall speed-up needs 2 free cores to mean anything: "
              + (f"this machine had {free:.1f} free cores (cores - 1-minute load), too few: the wall figure above "
                 "says nothing about scaling." if free < 2 else
                 f"this machine had {free:.1f} free cores."),
          "", END]
    return "\n".join(L)


def write_readme(res: dict, path: Path = README) -> None:
    """Replace the generated region of ``path`` (appended when missing)."""
    text = path.read_text()
    region = readme_region(res)
    if BEGIN in text and END in text:
        text = text[:text.index(BEGIN)] + region + text[text.index(END) + len(END):]
    else:
        text = text.rstrip("\n") + "\n\n" + region + "\n"
    path.write_text(text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--chunk", type=int, nargs="+", default=[250, 500, 1000])
    ap.add_argument("--json", action="store_true", help="print the JSON result")
    ap.add_argument("--out", type=Path, help="also write the JSON result here")
    ap.add_argument("--readme", type=Path, metavar="JSON", help="rewrite bench/README.md's region from JSON; no run")
    a = ap.parse_args(argv)
    if a.readme is not None:
        if not a.readme.is_file():
            ap.error(f"--readme: no such file {str(a.readme)!r} (make bench-sweep writes bench/sweep_dask.json)")
        write_readme(json.loads(a.readme.read_text()))
        return 0
    if a.n < 1 or any(c < 1 for c in a.chunk):
        ap.error(f"--n and --chunk must be >= 1, got {a.n} and {a.chunk}")
    sys.path.insert(0, str(ROOT / "bench"))
    from run import machine

    load = loadavg()
    rows = [one_chunk_size(a.n, c) for c in a.chunk]
    res = {"n": a.n, "machine": machine(), "loadavg_before": load, "rows": rows, "loadavg_after": loadavg()}
    if a.out is not None:
        a.out.write_text(json.dumps(res, indent=2) + "\n")
    if a.json:
        print(json.dumps(res, indent=2))
        return 0
    print(readme_region(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
