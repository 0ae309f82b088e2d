"""The sweep engine against a plain batched run of the same scenarios, in ONE process.

    .venv/bin/python bench/sweep_engine.py [--masses 20] [--zetas 100] [--chunk 500] [--repeat 1]

A Stanford 5.2 sweep (payload mass x zeta grid, 1.5 s each) through ``ijc_rt.sweep.run_sweep``
with ``workers=1`` (the up-front check, the chunks, the Parquet files, the merged result), and
the same scenarios as plain batched runs: ``ijc_rt.scenario.run(s, batch=B, signals=())`` of the
base scenario for every chunk of B (one design per chunk, no per-point work, only the signals its
metrics read, like the engine: the fastest the rig runs these scenarios).  Both measured in this process, one after the other, by process CPU
time (the figure that does not depend on the other load of a shared machine) and wall time.

Prints both throughputs in scenarios per CPU-second and the ratio engine / batched (target
>= 0.80) for each of ``--repeat`` alternating pairs, the ratio of the least-disturbed runs (the
smallest CPU time of each) and the median, with the load average before and after, and the rig
path the engine's batched runs took; ``--profile`` adds ``--repeat`` engine runs with the CPU time
of each phase counted (designs, sampled-data checks, metrics, ServoBank setup, the plan, Parquet).  A benchmark, not a test: nothing here asserts a speed.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def loadavg() -> list[str]:
    """1/5/15-minute load averages (empty where /proc/loadavg is missing)."""
    p = Path("/proc/loadavg")
    return p.read_text().split()[:3] if p.exists() else []


def spec_doc(masses: int, zetas: int, chunk: int) -> dict[str, Any]:
    """The sweep: ``masses`` payload masses x ``zetas`` damping ratios on thesis 5.2."""
    import numpy as np

    ms = [float(m) for m in np.round(np.linspace(0.1, 5.0, masses), 6)]
    zs = [float(z) for z in np.round(np.linspace(0.7, 0.9, zetas), 6)]
    return {"sweep": {"name": "bench_engine", "base": "thesis_5_2", "chunk": chunk,
                      "metrics": ["cart_max_err", "max_err"]},
            "set": {"payload": {"time": 0.5, "mass": 1.0}},
            "axes": {"payload.mass": ms, "controller.zeta": zs}}


def engine(doc: dict[str, Any]) -> dict[str, float]:
    """``run_sweep`` in process, from the parsed sweep file to ``results.parquet``."""
    from ijc_rt.sweep import parse, run_sweep
    from ijc_rt.sweep.batch import clear_caches

    clear_caches()                      # every run starts cold: no design of an earlier run reused
    with tempfile.TemporaryDirectory() as d:
        t0, c0 = time.perf_counter(), time.process_time()
        st = run_sweep(parse(json.loads(json.dumps(doc)), source="bench_engine.toml"), d, workers=1, progress=False)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"scenarios": st.scenarios, "wall_s": wall, "cpu_s": cpu}


def batched(doc: dict[str, Any]) -> dict[str, float]:
    """The same number of scenarios as plain batched runs of the base scenario, chunk by chunk."""
    from ijc_rt import scenario as S

    raw = S.parse.merge_variant(__import__("tomllib").loads((S.SCENARIO_DIR / "thesis_5_2.toml").read_text()))
    raw["payload"] = dict(doc["set"]["payload"])
    s = S.from_dict(raw, source="thesis_5_2")
    n = len(doc["axes"]["payload.mass"]) * len(doc["axes"]["controller.zeta"])
    B = doc["sweep"]["chunk"]
    sizes = [B] * (n // B) + ([n % B] if n % B else [])
    t0, c0 = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for b in sizes:       # recording only what its metrics read: its fastest honest run, as the engine's
            S.run(s, batch=b, progress=False, signals=())
    return {"scenarios": n, "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}


#: where the engine's time goes: (module, attribute, label) of the functions ``--profile`` times
#: (indented labels are part of the phase above them)
PHASES = [("ijc_rt.sweep.batch", "run_loop", "simulation (rig loop, fused C)"),
          ("ijc_rt.sweep.batch", "servo_configs", "servo designs"),
          ("ijc_rt.design.sampled", "check", "  of which sampled-data checks"),
          ("ijc_rt.sweep.batch", "metric_table", "metrics"),
          ("ijc_rt.sweep.batch", "cartesian_max_err", "  of which Cartesian error"),
          ("ijc_rt.core.servo.ServoBank", "__init__", "ServoBank setup"),
          ("ijc_rt.sweep.batch", "_point", "point scenarios (tables re-read)"),
          ("ijc_rt.scenario.meaning", "check_unloaded", "  of which meaning checks"),
          ("ijc_rt.scenario.meaning", "check_payload", "  of which payload checks"),
          ("ijc_rt.sweep", "check", "up-front check (reads points too)"),
          ("ijc_rt.sweep", "points", "plan points"),
          ("ijc_rt.sweep", "chunks", "plan hash and chunks"),
          ("ijc_rt.sweep.batch", "_finish", "result rows"),
          ("ijc_rt.sweep.store", "to_table", "Arrow tables"),
          ("ijc_rt.sweep.store", "write_atomic", "chunk Parquet files"),
          ("ijc_rt.sweep.store", "combine", "results.parquet")]


def profile(doc: dict[str, Any], repeat: int) -> None:
    """``repeat`` engine runs with the functions of :data:`PHASES` wrapped in process-CPU-time
    counters (no profiler: its per-call overhead would inflate the Python-heavy phases); prints
    each phase's CPU time per run and its share of the run."""
    import importlib

    acc = dict.fromkeys(range(len(PHASES)), 0.0)
    saved = []
    for i, (mod, attr, _) in enumerate(PHASES):
        owner_name, _, cls = mod.rpartition(".") if mod.endswith("ServoBank") else (mod, "", "")
        owner: Any = importlib.import_module(owner_name)
        owner = getattr(owner, cls) if cls else owner
        f = getattr(owner, attr)

        def timed(*a: Any, _f: Any = f, _i: int = i, **k: Any) -> Any:
            c0 = time.process_time()
            try:
                return _f(*a, **k)
            finally:
                acc[_i] += time.process_time() - c0
        saved.append((owner, attr, f))
        setattr(owner, attr, timed)
    try:
        total = sum(engine(doc)["cpu_s"] for _ in range(repeat)) / repeat
    finally:
        for owner, attr, f in saved:
            setattr(owner, attr, f)
    print(f"where the engine's CPU time goes ({repeat} runs, per run: {total * 1e3:.0f} ms; load {' '.join(loadavg())})")
    print(f"{'phase':<36} {'ms CPU':>8} {'share':>6}")
    for i, (_, _, label) in enumerate(PHASES):
        print(f"{label:<36} {acc[i] / repeat * 1e3:>8.0f} {acc[i] / repeat / total:>6.0%}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--masses", type=int, default=20)
    ap.add_argument("--zetas", type=int, default=100)
    ap.add_argument("--chunk", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=3, help="alternate the two measurements this many times")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--profile", action="store_true", help="then --repeat engine runs timed per phase (CPU)")
    a = ap.parse_args(argv)
    for k in ("masses", "zetas", "chunk", "repeat"):
        if getattr(a, k) < 1:
            ap.error(f"--{k} must be >= 1, got {getattr(a, k)}")
    doc = spec_doc(a.masses, a.zetas, a.chunk)
    import ijc_rt.sweep.batch  # noqa: F401  imports before the clock
    from ijc_rt.sweep.batch import PATHS
    load0 = loadavg()
    runs = []
    for _ in range(a.repeat):
        e, b = engine(doc), batched(doc)
        runs.append({"engine": e, "batched": b,
                     "ratio_cpu": (e["scenarios"] / e["cpu_s"]) / (b["scenarios"] / b["cpu_s"]),
                     "ratio_wall": (e["scenarios"] / e["wall_s"]) / (b["scenarios"] / b["wall_s"])})
    paths = dict(PATHS)                 # of the last engine run (each run starts with cleared caches)
    res = {"masses": a.masses, "zetas": a.zetas, "chunk": a.chunk, "runs": runs, "rig_paths": paths,
           "loadavg_before": load0, "loadavg_after": loadavg()}
    if a.json:
        print(json.dumps(res, indent=2))
        return 0
    n = runs[0]["engine"]["scenarios"]
    print(f"sweep engine vs plain batched run: {n} Stanford 5.2 scenarios ({a.masses} payloads x {a.zetas} zeta), "
          f"chunks of {a.chunk}, one process; load {' '.join(load0)} before, {' '.join(res['loadavg_after'])} after")
    print(f"{'':>8} {'engine sc/CPU-s':>16} {'batched sc/CPU-s':>17} {'ratio (CPU)':>12} {'ratio (wall)':>13}")
    for i, r in enumerate(runs):
        e, b = r["engine"], r["batched"]
        print(f"{'run ' + str(i + 1):>8} {e['scenarios'] / e['cpu_s']:>16.0f} {b['scenarios'] / b['cpu_s']:>17.0f} "
              f"{r['ratio_cpu']:>12.2f} {r['ratio_wall']:>13.2f}")
    best_e = min(r["engine"]["cpu_s"] for r in runs)
    best_b = min(r["batched"]["cpu_s"] for r in runs)
    ratios = sorted(r["ratio_cpu"] for r in runs)
    print(f"least-disturbed runs (min CPU of each): ratio {best_b / best_e:.2f}; median of the pairs "
          f"{ratios[len(ratios) // 2]:.2f}; target: engine >= 0.80 x the batched run (ratio by CPU time)")
    print("(on a loaded machine CPU time itself varies by tens of percent: cache and core sharing)")
    print("engine rig paths (scenarios): " + ", ".join(f"{k} {v}" for k, v in sorted(paths.items())))
    if a.profile:
        profile(doc, a.repeat)
    return 0


if __name__ == "__main__":
    sys.exit(main())
