"""The sweep engine against plain batched runs of the same scenarios, in ONE process.

    .venv/bin/python bench/sweep_engine.py [--masses 20] [--zetas 100] [--chunk 500] [--repeat 3] [--profile]

A Stanford 5.2 sweep (payload mass x zeta grid, 1.5 s each) through ``ijc_rt.sweep.run_sweep``
with ``workers=1`` (the up-front check, the chunks, the Parquet files, the merged result), against
two references measured in this process, one after the other, by process CPU time (the figure that
does not depend on the other load of a shared machine) and wall time:

- ``same`` (the issue's comparison): THE SAME scenarios as plain batched runs written with the
  public API, without the engine (:func:`same_scenarios`): each distinct zeta designed once (with
  the sampled-data check a plain run does), one ServoBank per chunk, each copy its own payload
  mass on the fused rig path, only the metrics' signals, ``max_err`` and ``cart_max_err`` of every
  copy.  Its values are checked equal to the engine's rows bit for bit (an assertion): the same work.
- ``bare`` (a lower bound, not the same scenarios): ``ijc_rt.scenario.run(s, batch=B, signals=())``
  of the base scenario for every chunk of B: one design, one mass, metrics of copy 0 only.

After ``--warmup`` untimed rounds (default 1: imports and first-touch memory, which round 1 would
charge to the engine, measured first), prints the throughputs in scenarios per CPU-second and both
ratios engine / reference (target engine / same >= 0.80) for each of ``--repeat`` rounds, the ratio of the least-disturbed runs (the
smallest CPU time of each) and the median, with the load average before and after, and the rig
path the engine's batched runs took; ``--profile`` adds ``--repeat`` engine runs with the CPU time
of each phase counted (designs, sampled-data checks, metrics, ServoBank setup, the plan, Parquet).
A benchmark, not a test: nothing here asserts a speed.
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


def engine(doc: dict[str, Any], rows: list[dict[str, Any]] | None = None) -> dict[str, float]:
    """``run_sweep`` in process, from the parsed sweep file to ``results.parquet``; its rows are
    appended to ``rows`` (read after the clock stopped)."""
    from ijc_rt.sweep import load_results, parse, run_sweep
    from ijc_rt.sweep.batch import clear_caches

    clear_caches()                      # every run starts cold: no design of an earlier run reused
    with tempfile.TemporaryDirectory() as d:
        t0, c0 = time.perf_counter(), time.process_time()
        st = run_sweep(parse(json.loads(json.dumps(doc)), source="bench_engine.toml"), d, workers=1, progress=False)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        if rows is not None:
            rows += load_results(d).to_pylist()
    return {"scenarios": st.scenarios, "wall_s": wall, "cpu_s": cpu}


def base_scenario(doc: dict[str, Any]) -> Any:
    """The sweep's base scenario (``thesis_5_2`` with the sweep's ``[set]`` payload), read as a user
    reads a scenario file."""
    import tomllib

    from ijc_rt import scenario as S

    raw = S.parse.merge_variant(tomllib.loads((S.SCENARIO_DIR / "thesis_5_2.toml").read_text()))
    raw["payload"] = dict(doc["set"]["payload"])
    return S.from_dict(raw, source="thesis_5_2")


def bare(doc: dict[str, Any]) -> dict[str, float]:
    """The bare lower bound: the base scenario (one zeta, the base payload mass) run as plain batched
    runs of ``chunk`` copies, ``scenario.run(s, batch=B, signals=())``: ONE design per chunk, every
    copy the same mass, metrics of copy 0 only.  Not the sweep's scenarios: a floor no sweep of
    them can reach, printed for what it is."""
    from ijc_rt import scenario as S

    s = base_scenario(doc)
    n = len(doc["axes"]["payload.mass"]) * len(doc["axes"]["controller.zeta"])
    B = doc["sweep"]["chunk"]
    sizes = [B] * (n // B) + ([n % B] if n % B else [])
    t0, c0 = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for b in sizes:       # recording only what its metrics read: its fastest run
            S.run(s, batch=b, progress=False, signals=())
    return {"scenarios": n, "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}


def same_scenarios(doc: dict[str, Any]) -> tuple[dict[str, float], dict[tuple[float, float], list[float]]]:
    """THE SAME scenarios as the sweep, as plain batched runs written by a careful user with the
    public API, without the sweep engine: the base scenario read once; each distinct zeta designed
    once per run (``scenario.servo_configs``: the design and its sampled-data check, as a plain run
    of that scenario does); per chunk of ``chunk`` points (the sweep's order: mass outer, zeta
    inner) ONE ServoBank holding every copy's configs, each copy its own payload mass on the rig's
    fused path (``arms=``), only the metrics' signals recorded; ``max_err`` (per joint) and
    ``cart_max_err`` of EVERY copy by the sweep's metric function (``sweep.batch.metric_table``).

    Returns the timing and ``{(mass, zeta): [max_err_j1, max_err_j2, max_err_j3, cart_max_err]}``."""
    import numpy as np

    from firmware_sim.plant import ManipulatorPlant
    from firmware_sim.rig import Reference, run_loop
    from firmware_sim.stanford import stanford_cube_payload
    from firmware_sim.timing import sample_index
    from ijc_rt.control.feedforward import computed_torque_voltage
    from ijc_rt.core.servo import ServoBank
    from ijc_rt.scenario import effective_inertia, servo_configs
    from ijc_rt.sweep.batch import metric_table

    masses, zetas = doc["axes"]["payload.mass"], doc["axes"]["controller.zeta"]
    pts = [(m, z) for m in masses for z in zetas]            # the sweep's point order
    B = doc["sweep"]["chunk"]
    out: dict[tuple[float, float], list[float]] = {}
    t0, c0 = time.perf_counter(), time.process_time()
    s = base_scenario(doc)
    N, T = s.steps, s.T
    t = np.arange(N) * T
    q_d, qd_d, qdd_d, jerk_d = s.trajectory.sample(t)
    gear = np.asarray(s.drives.gear, float)
    b_bar = effective_inertia(s, q_d)                        # does not depend on zeta or the payload
    v_ff1 = computed_torque_voltage(s.arm, s.drives, b_bar, q_d, qd_d, qdd_d, s.controller.computed_torque)
    k_pay = sample_index(s.payload.time, T)
    designs: dict[float, list[Any]] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for i in range(0, len(pts), B):
            part = pts[i:i + B]
            b = len(part)
            cfgs: list[Any] = []
            for _, z in part:
                if z not in designs:                          # each zeta designed once per run
                    sz = s.replace(controller=s.controller.replace(zeta=np.full(3, z)))
                    designs[z] = servo_configs(sz, b_bar)[0]
                cfgs += designs[z]
            plant = ManipulatorPlant(s.arm, s.drives, batch=b, dt_control=T, substep=s.substep, q0=q_d[0],
                                     warn_limits=False)
            servos = ServoBank(cfgs, precision=s.controller.precision)
            servos.reset(np.tile(gear * q_d[0], b))

            def tile(x: np.ndarray, b: int = b) -> np.ndarray:
                return np.broadcast_to((x * gear)[:, None, :], (N, b, 3))

            ref = Reference(tile(q_d), tile(qd_d), tile(qdd_d), tile(jerk_d))
            v_ff = np.broadcast_to(v_ff1[:, None, :], (N, b, 3))
            ms = np.array([m for m, _ in part])
            arms = [(k_pay, stanford_cube_payload(s.arm, ms, s.payload.side))]
            log = run_loop(servos, plant, ref, T, sensors=s.sensors, v_ff=v_ff, arms=arms, progress=False,
                           signals=("pos", "u_applied", "status"))
            mt = metric_table(s, [], log, q_d, np.zeros(b), {"max_err", "cart_max_err"})
            for k, key in enumerate(part):
                out[key] = mt["max_err"][k].tolist() + [float(mt["cart_max_err"][k])]
    return {"scenarios": len(pts), "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}, out


def engine_values(rows: list[dict[str, Any]]) -> dict[tuple[float, float], list[float]]:
    """The engine's rows as ``{(mass, zeta): [max_err_j1..j3, cart_max_err]}``."""
    return {(r["payload.mass"], r["controller.zeta"]): [r["max_err_j1"], r["max_err_j2"], r["max_err_j3"],
                                                         r["cart_max_err"]] for r in rows}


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
    ap.add_argument("--warmup", type=int, default=1,
                    help="untimed rounds first (imports, first-touch memory: round 1 would charge them to the engine)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--profile", action="store_true", help="then --repeat engine runs timed per phase (CPU)")
    a = ap.parse_args(argv)
    for k in ("masses", "zetas", "chunk", "repeat"):
        if getattr(a, k) < 1:
            ap.error(f"--{k} must be >= 1, got {getattr(a, k)}")
    if a.warmup < 0:
        ap.error(f"--warmup must be >= 0, got {a.warmup}")
    doc = spec_doc(a.masses, a.zetas, a.chunk)
    import ijc_rt.sweep.batch  # noqa: F401  imports before the clock
    from ijc_rt.sweep.batch import PATHS
    for _ in range(a.warmup):
        engine(doc), same_scenarios(doc), bare(doc)
    load0 = loadavg()
    runs = []
    for r in range(a.repeat):
        rows: list[dict[str, Any]] = []
        e = engine(doc, rows if r == 0 else None)
        same, vals = same_scenarios(doc)
        b = bare(doc)
        if r == 0:                      # the same work: every metric of every point, bit for bit
            got = engine_values(rows)
            assert len(got) == len(vals) == e["scenarios"], (len(got), len(vals), e["scenarios"])
            diff = [k for k, v in vals.items() if [x.hex() for x in v] != [x.hex() for x in got[k]]]
            assert not diff, f"same-scenarios reference differs from the engine at {len(diff)} points, e.g. {diff[:3]}"
            identical = len(vals)
        runs.append({"engine": e, "same": same, "bare": b,
                     **{f"ratio_{ref}_{c}": (e["scenarios"] / e[f"{c}_s"]) / (x["scenarios"] / x[f"{c}_s"])
                        for ref, x in (("same", same), ("bare", b)) for c in ("cpu", "wall")}})
    paths = dict(PATHS)                 # of the last engine run (each run starts with cleared caches)
    res = {"masses": a.masses, "zetas": a.zetas, "chunk": a.chunk, "warmup": a.warmup, "runs": runs, "rig_paths": paths,
           "identical_points": identical, "loadavg_before": load0, "loadavg_after": loadavg()}
    if a.json:
        print(json.dumps(res, indent=2))
        return 0
    n = runs[0]["engine"]["scenarios"]
    print(f"sweep engine vs plain batched runs: {n} Stanford 5.2 scenarios ({a.masses} payloads x {a.zetas} zeta), "
          f"chunks of {a.chunk}, one process, after {a.warmup} untimed round(s); load {' '.join(load0)} before, {' '.join(res['loadavg_after'])} after")
    print(f"same-scenarios reference: max_err_j1..j3 and cart_max_err of all {identical} points equal the "
          f"engine's rows bit for bit (checked)")
    print(f"{'':>8} {'engine':>8} {'same':>8} {'bare':>8}   {'engine/same':>11} {'engine/bare':>11}  (sc/CPU-s; "
          f"ratios by CPU, wall in brackets)")
    for i, r in enumerate(runs):
        e, sm, b = r["engine"], r["same"], r["bare"]
        print(f"{'run ' + str(i + 1):>8} {e['scenarios'] / e['cpu_s']:>8.0f} {sm['scenarios'] / sm['cpu_s']:>8.0f} "
              f"{b['scenarios'] / b['cpu_s']:>8.0f}   {r['ratio_same_cpu']:>5.2f} ({r['ratio_same_wall']:.2f}) "
              f"{r['ratio_bare_cpu']:>5.2f} ({r['ratio_bare_wall']:.2f})")
    best = {k: min(r[k]["cpu_s"] for r in runs) for k in ("engine", "same", "bare")}
    med = {k: sorted(r[f"ratio_{k}_cpu"] for r in runs)[len(runs) // 2] for k in ("same", "bare")}
    print(f"engine / same scenarios (the issue's ratio, target >= 0.80): median {med['same']:.2f}, "
          f"least-disturbed runs (min CPU of each) {best['same'] / best['engine']:.2f}")
    print(f"engine / bare lower bound (one design, one mass, copy-0 metrics): median {med['bare']:.2f}, "
          f"least-disturbed runs {best['bare'] / best['engine']:.2f}")
    print("(on a loaded machine CPU time itself varies by tens of percent: cache and core sharing)")
    print("engine rig paths (scenarios): " + ", ".join(f"{k} {v}" for k, v in sorted(paths.items())))
    if a.profile:
        profile(doc, a.repeat)
    return 0


if __name__ == "__main__":
    sys.exit(main())
