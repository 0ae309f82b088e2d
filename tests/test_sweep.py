"""ijc-rt sweep on the real engine: Dask LocalCluster (2 worker processes) vs in process,
a killed worker, resume, error rows, the up-front check; results that are verified when read
(checksums), one plan per output directory (lock), option domains, exit statuses, a clean
Ctrl-C on Dask."""
from __future__ import annotations

import math
import os
import signal
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

from ijc_rt import scenario as S  # noqa: E402
from ijc_rt.cli import main  # noqa: E402
from ijc_rt.sweep import SWEEP_DIR, load_results, load_spec, parse, prepare, run_sweep  # noqa: E402
from ijc_rt.sweep.plan import points  # noqa: E402

SMALL = """
[sweep]
name = "small"
base = "thesis_5_4_1"
chunk = CHUNK
metrics = ["max_err", "cart_max_err", "faults"]
[set]
"controller.sampled_check" = "warn"
[axes]
"controller.omega_n" = [10.0, 15.0, 20.0]
"controller.zeta" = [0.7, 0.8, 0.9, 1.0]
"""


def small(chunk: int = 2) -> object:
    return parse(tomllib.loads(SMALL.replace("CHUNK", str(chunk))), source="small.toml")


def same(a: list[dict], b: list[dict]) -> bool:
    """Row lists equal bit for bit (NaN equal to NaN), ignoring the chunk column."""
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        for k in x:
            if k == "chunk":
                continue
            u, v = x[k], y[k]
            if isinstance(u, float) and isinstance(v, float) and math.isnan(u) and math.isnan(v):
                continue
            if u != v:
                return False
    return True


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    import logging
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    st = run_sweep(small(), out, workers=1, progress=False)
    assert st.computed == 6 and not st.interrupted
    return load_results(out).to_pylist()


def test_a_sweep_row_equals_a_single_scenario_run(serial):
    r = [x for x in serial if x["controller.omega_n"] == 15.0 and x["controller.zeta"] == 0.9][0]
    s = S.load(S.SCENARIO_DIR / "thesis_5_4_1.toml")
    s.controller.omega_n = np.full(3, 15.0)
    s.controller.zeta = np.full(3, 0.9)
    s.controller.sampled_check = "warn"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = S.run(s, progress=False)
    assert r["status"] == "ok"
    assert [r[f"max_err_j{j}"] for j in (1, 2, 3)] == [m["max_abs_err"] for m in res.metrics]
    assert [x["point"] for x in serial] == list(range(12))


def test_dask_two_workers_equal_serial_bit_for_bit(client, serial, tmp_path):
    st = run_sweep(small(), tmp_path, client=client, progress=False)
    assert st.workers == 2 and st.computed == 6
    assert same(load_results(tmp_path).to_pylist(), serial)


def test_killed_worker_chunk_is_recomputed_every_row_once(serial, tmp_path):
    # a cluster of its own: the killed worker's restart is not waited for (no wall-time
    # bound that a loaded machine exceeds), and the shared cluster keeps its two workers
    import logging

    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
        pids = client.run(os.getpid)
        killed: list[int] = []

        def on_chunk(i: int, path: Path) -> None:
            if not killed:                   # the other worker is busy with a chunk right now
                pid = next(p for p in pids.values() if p != os.getpid())
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)

        st = run_sweep(small(chunk=1), tmp_path, client=client, progress=False, on_chunk=on_chunk)
        assert killed and st.computed == 12
        assert killed[0] not in client.run(os.getpid).values()   # the workers that answer now
    rows = load_results(tmp_path).to_pylist()
    assert sorted(r["point"] for r in rows) == list(range(12))
    assert same(rows, serial)


def test_interrupted_sweep_resumes_without_recomputing(serial, tmp_path):
    done: list[int] = []

    def stop_after_two(i: int, path: Path) -> None:
        done.append(i)
        if len(done) == 2:
            raise KeyboardInterrupt

    st = run_sweep(small(), tmp_path, workers=1, progress=False, on_chunk=stop_after_two)
    assert st.interrupted
    files = sorted((tmp_path / "chunks").glob("chunk-*.parquet"))
    assert len(files) == 2 and not (tmp_path / "results.parquet").exists()
    mtimes = {f.name: f.stat().st_mtime_ns for f in files}
    again: list[int] = []
    st2 = run_sweep(small(), tmp_path, workers=1, progress=False, on_chunk=lambda i, p: again.append(i))
    assert st2.skipped == 2 and st2.computed == 4 and sorted(again + done) == list(range(6))
    assert {f.name: f.stat().st_mtime_ns for f in files} == mtimes
    assert same(load_results(tmp_path).to_pylist(), serial)
    st3 = run_sweep(small(), tmp_path, workers=1, progress=False)
    assert st3.computed == 0 and st3.skipped == 6


def test_a_chunk_that_raises_records_error_rows_and_the_sweep_goes_on(tmp_path):
    # each value alone is valid; T = 5 ms with a 2 ms RK4 step is not (T must be a multiple)
    spec = parse(tomllib.loads("""
[sweep]
base = "thesis_5_4_1"
chunk = 2
[axes]
"scenario.T" = [0.01, 0.005]
"scenario.substep" = [0.0025, 0.002]
"""), source="combo.toml")
    run_sweep(spec, tmp_path, workers=1, progress=False)
    rows = load_results(tmp_path).to_pylist()
    bad = [r for r in rows if r["status"] == "error"]
    assert len(rows) == 4 and len(bad) == 1
    assert bad[0]["scenario.T"] == 0.005 and bad[0]["scenario.substep"] == 0.002
    assert "substep" in bad[0]["reason"] and bad[0]["max_err_j1"] is None
    assert all(r["status"] == "ok" and r["max_err_j1"] > 0 for r in rows if r is not bad[0])


@pytest.mark.parametrize("axis, value, why", [
    ('"payload.mass"', "[1.0, -2.0]", "must be > 0"),
    ('"controller.omega"', "[10.0]", "not a scenario key"),
    ('"controller.zeta"', '{dist = "uniform", lo = -1.0, hi = 1.0}', "must be > 0"),
    ('"controller.adaptive.lam"', "[0.9, 1.5]", "must be <= 1"),
])
def test_bad_axis_exits_2_naming_it_before_anything_runs(tmp_path, capsys, axis, value, why):
    f = tmp_path / "bad.toml"
    extra = 'samples = 20\n' if "dist" in value else ""
    sch = '"controller.scheme" = "adaptive"\n' if "adaptive" in axis else ""
    f.write_text(f'[sweep]\nbase = "thesis_5_3"\n{extra}[set]\n{sch}[axes]\n{axis} = {value}\n')
    assert main(["sweep", str(f), "--out", str(tmp_path / "out"), "--workers", "2"]) == 2
    err = capsys.readouterr().err
    assert f"axes.{axis.strip(chr(34))}" in err and why in err
    assert not (tmp_path / "out").exists()


def test_monte_carlo_draws_are_seeded_and_independent_of_the_sample_count():
    doc = """
[sweep]
base = "thesis_5_4_1"
samples = SAMPLES
seed = 7
[axes]
"controller.zeta" = {dist = "uniform", lo = 0.6, hi = 1.0}
"controller.omega_n" = {dist = "loguniform", lo = 8.0, hi = 25.0}
"""
    a = points(parse(tomllib.loads(doc.replace("SAMPLES", "50"))))
    b = points(parse(tomllib.loads(doc.replace("SAMPLES", "10"))))
    assert [p.overrides for p in a[:10]] == [p.overrides for p in b]
    z = np.array([p.overrides["controller.zeta"] for p in a])
    w = np.array([p.overrides["controller.omega_n"] for p in a])
    assert 0.6 <= z.min() and z.max() <= 1.0 and 8.0 <= w.min() and w.max() <= 25.0
    assert len(set(z)) == 50 and all(p.seed == 7 for p in a)


@pytest.mark.parametrize("name", ["payload_robustness", "period_encoder", "inertia_error", "lambda_table"])
def test_shipped_sweeps_load_by_name_and_pass_the_check(name):
    assert (SWEEP_DIR / f"{name}.toml").is_file()
    assert (Path(__file__).resolve().parents[1] / "sweeps" / f"{name}.toml").is_file()
    spec = load_spec(name)
    plan, chs = prepare(spec)
    assert len(plan) == 64 and sum(len(c.points) for c in chs) == len(points(spec))


def test_ctrl_c_on_dask_is_one_line_and_exit_130(tmp_path):
    """SIGINT to the whole process group (what a terminal's Ctrl-C does) once a chunk is
    written: no worker traceback, the one-line message, exit 130, the chunk kept."""
    import subprocess
    import sys
    import time

    f = tmp_path / "long.toml"
    # 6 x 40 one-point chunks: the run must still be going when the signal lands after the first
    # chunk (24 points raced to the end on a loaded machine once the engine got faster)
    zetas = ", ".join(f"{0.6 + 0.01 * k:.2f}" for k in range(40))
    f.write_text(SMALL.replace("CHUNK", "1").replace("[10.0, 15.0, 20.0]", "[10.0, 12.0, 14.0, 16.0, 18.0, 20.0]")
                 .replace("[0.7, 0.8, 0.9, 1.0]", f"[{zetas}]"))
    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-m", "ijc_rt", "sweep", str(f), "--out", str(out), "--workers", "2",
                          "--quiet"], stderr=subprocess.PIPE, text=True, start_new_session=True,
                         env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])})
    while p.poll() is None and not list((out / "chunks").glob("chunk-*.parquet")):
        time.sleep(0.1)                     # a condition, not a wall-time bound
    assert p.poll() is None, p.stderr.read()
    os.killpg(p.pid, signal.SIGINT)
    rc, err = p.wait(), p.stderr.read()
    assert rc == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip().splitlines()[-1].startswith("ijc-rt sweep: interrupted;"), err
    assert len(err.strip().splitlines()) <= 2, err
    assert list((out / "chunks").glob("chunk-*.parquet"))


def test_inertia_error_runs_scheme_1_at_its_own_feasible_omega_n(tmp_path):
    """Every point of the shipped inertia_error sweep passes the design check: scheme 1 has its
    own omega_n (the base's 20 rad/s refused every scheme-1 point, which vanished from the plot)."""
    st = run_sweep(load_spec("inertia_error"), tmp_path, workers=1, progress=False)
    rows = load_results(tmp_path).to_pylist()
    assert st.simulated == len(rows) == 21
    s1 = [r for r in rows if r["scheme"].startswith("scheme1")]
    assert len(s1) == 7 and all(r["status"] == "ok" for r in s1)
