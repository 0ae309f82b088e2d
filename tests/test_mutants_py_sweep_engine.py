"""Cases for the sweep engine (``ijc_rt.sweep.execute``, ``ijc_rt.sweep.batch``) written for
`make mutate-py` (group ``sweep``): fast, in-process, deterministic.

- ``execute``: the Dask path driven through stand-ins for ``distributed.Client``,
  ``LocalCluster`` and ``as_completed`` that record what they are asked (the cluster's options,
  the map call, SIGINT ignored while the workers start, cancel and close on Ctrl-C, a failing
  future), so no cluster is started (``tests/test_sweep.py`` runs the real one);
- ``metric_table`` against a per-copy hand computation from the logged samples (window, RMS,
  saturation time, fault count, the measured X_R of a disturbance step);
- ``cartesian_max_err`` against forward kinematics written here from the DH convention of
  ``firmware_sim.arm`` (A_i = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha));
- ``run_group``'s paths (invalid first point, refusals, centralized laws, the tachometer check)
  against single runs of the same scenarios.
"""
from __future__ import annotations

import importlib
import logging
import math
import signal
import threading
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from ijc_rt.sweep import batch as B
from ijc_rt.sweep.plan import Point

E = importlib.import_module("ijc_rt.sweep.execute")     # the package's ``execute`` is the function


# --- stand-ins for distributed ----------------------------------------------------------------

class FakeFuture:
    def __init__(self, key, value=None, exc=None):
        self.key, self.value, self.exc, self.released = key, value, exc, False

    def release(self):
        self.released = True

    def result(self):
        if self.exc is not None:
            raise self.exc
        return self.value


class FakeDask:
    """Records every call the engine makes; ``order`` is the completion order (indices into the
    mapped tasks), ``fail`` the indices whose result raises, ``interrupt_after`` raises
    KeyboardInterrupt from ``as_completed`` after that many futures."""

    def __init__(self, order=None, fail=(), interrupt_after=None, close_raises=False):
        self.order, self.fail, self.interrupt_after = order, set(fail), interrupt_after
        self.close_raises = close_raises
        self.calls: list[tuple] = []
        self.sigint_at_cluster = None
        dask = self

        class Cluster:
            def __init__(self, **kw):
                dask.sigint_at_cluster = signal.getsignal(signal.SIGINT)
                dask.calls.append(("LocalCluster", kw))

            def close(self):
                dask.calls.append(("cluster.close",))
                if dask.close_raises:
                    raise RuntimeError("gone")

        class Client:
            def __init__(self, arg):
                dask.calls.append(("Client", arg))
                self.scheduler = SimpleNamespace(address="tcp://fake:1")

            def scheduler_info(self):
                return {"workers": {"w1": {}, "w2": {}, "w3": {}}}

            def map(self, fn, tasks, **kw):
                dask.calls.append(("map", fn, len(tasks), kw))
                dask.futs = [FakeFuture(f"k{i}", value=[{"point": p.id, "status": "ok", "i": i} for p in t.points],
                                        exc=RuntimeError(f"boom {i}") if i in dask.fail else None)
                             for i, t in enumerate(tasks)]
                return dask.futs

            def cancel(self, futs):
                dask.calls.append(("cancel", list(futs)))

            def close(self):
                dask.calls.append(("client.close",))
                if dask.close_raises:
                    raise RuntimeError("gone")

        def as_completed(futs):
            order = dask.order if dask.order is not None else range(len(futs))
            for n, i in enumerate(order):
                if dask.interrupt_after is not None and n == dask.interrupt_after:
                    raise KeyboardInterrupt
                yield futs[i]

        self.Cluster, self.Client, self.as_completed = Cluster, Client, as_completed

    def install(self, monkeypatch):
        import distributed
        monkeypatch.setattr(distributed, "LocalCluster", self.Cluster)
        monkeypatch.setattr(distributed, "Client", self.Client)
        monkeypatch.setattr(distributed, "as_completed", self.as_completed)
        return self

    def names(self):
        return [c[0] for c in self.calls]


def tasks(sizes=(2, 1, 3)):
    out, pid = [], 0
    for i, n in enumerate(sizes):
        pts = [Point(pid + k, {}, "b", {}, -1, -1) for k in range(n)]
        pid += n
        out.append(B.Task(i, pts, {"b": {}}, ["max_err"], 0.0))
    return out


def collect():
    got: list[tuple[int, list]] = []
    return got, (lambda task, rows: got.append((task.index, rows)))


@pytest.fixture
def handler():
    """A SIGINT handler of this test's own, restored afterwards."""
    def h(signum, frame):  # pragma: no cover - never delivered
        pass
    old = signal.signal(signal.SIGINT, h)
    yield h
    signal.signal(signal.SIGINT, old)


def test_local_cluster_options_sigint_ignored_while_it_starts_results_in_completion_order(monkeypatch, handler):
    d = FakeDask(order=[2, 0, 1]).install(monkeypatch)
    got, on = collect()
    st = E.execute(tasks(), on, workers=3, progress=False)
    assert d.calls[0] == ("LocalCluster", {"n_workers": 3, "threads_per_worker": 1, "processes": True,
                                           "dashboard_address": None, "silence_logs": logging.ERROR})
    assert d.sigint_at_cluster is signal.SIG_IGN          # the workers inherit SIGINT ignored
    assert signal.getsignal(signal.SIGINT) is handler     # this process gets its own handler back
    assert isinstance(d.calls[1][1], d.Cluster) and d.calls[1][0] == "Client"
    assert d.calls[2] == ("map", B.run_chunk, 3, {"pure": False})
    assert d.names()[3:] == ["client.close", "cluster.close"]
    # each result goes with its own task, in the order the futures finished
    assert [i for i, _ in got] == [2, 0, 1]
    assert got[0][1] == [{"point": p, "status": "ok", "i": 2} for p in (3, 4, 5)]
    assert got[1][1] == [{"point": p, "status": "ok", "i": 0} for p in (0, 1)]
    assert all(f.released for f in d.futs)
    assert (st.computed, st.scenarios, st.workers, st.scheduler, st.interrupted) == (3, 6, 3, "tcp://fake:1", False)


@pytest.mark.parametrize("cpus, n", [(5, 5), (None, 1)])
def test_local_cluster_size_defaults_to_the_cores(monkeypatch, cpus, n):
    d = FakeDask().install(monkeypatch)
    monkeypatch.setattr(E.os, "cpu_count", lambda: cpus)
    E.execute(tasks(), lambda t, r: None, progress=False)
    assert d.calls[0][1]["n_workers"] == n


def test_a_future_that_raises_gives_error_rows_naming_the_worker_and_the_rest_go_on(monkeypatch):
    d = FakeDask(fail=[1]).install(monkeypatch)
    got, on = collect()
    st = E.execute(tasks(), on, workers=2, progress=False)
    assert [i for i, _ in got] == [0, 1, 2] and st.computed == 3 and st.scenarios == 6
    (row,) = got[1][1]
    assert set(row) == {"point", "status", "reason", "fault_joint", "fault_time"}
    assert (row["point"], row["status"], row["fault_joint"]) == (2, "error", -1) and math.isnan(row["fault_time"])
    assert row["reason"].startswith("RuntimeError: boom 1 (at ") and row["reason"].endswith(" on a Dask worker")
    assert "in result)" in row["reason"]
    assert d.futs[1].released


def test_ctrl_c_cancels_the_outstanding_futures_keeps_the_finished_and_closes(monkeypatch):
    d = FakeDask(interrupt_after=1).install(monkeypatch)
    got, on = collect()
    st = E.execute(tasks(), on, workers=2, progress=False)
    assert st.interrupted and st.computed == 1 and st.scenarios == 2 and [i for i, _ in got] == [0]
    cancel = [c for c in d.calls if c[0] == "cancel"]
    assert cancel == [("cancel", d.futs)]
    assert d.names()[-2:] == ["client.close", "cluster.close"]


def test_a_scheduler_address_connects_to_it_without_a_cluster_and_closes_the_client(monkeypatch):
    d = FakeDask().install(monkeypatch)
    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
    st = E.execute(tasks(), lambda t, r: None, workers=1, scheduler="tcp://sched:8786", progress=False)
    assert d.calls[0] == ("Client", "tcp://sched:8786")
    assert "LocalCluster" not in d.names() and d.names()[-1] == "client.close"
    assert st.workers == 3 and st.computed == 3


def test_the_scheduler_of_the_environment_is_used_even_with_one_worker(monkeypatch):
    d = FakeDask().install(monkeypatch)
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://env:8786")
    E.execute(tasks(), lambda t, r: None, workers=1, progress=False)
    assert d.calls[0] == ("Client", "tcp://env:8786")


def test_a_given_client_is_used_and_left_open(monkeypatch):
    d = FakeDask().install(monkeypatch)
    c = d.Client("mine")
    d.calls.clear()
    got, on = collect()
    st = E.execute(tasks(), on, workers=1, client=c, progress=False)
    assert d.names() == ["map"] and st.computed == 3 and st.workers == 3


def test_shutdown_errors_are_swallowed(monkeypatch):
    d = FakeDask(close_raises=True).install(monkeypatch)
    st = E.execute(tasks(), lambda t, r: None, workers=2, progress=False)
    assert d.names()[-2:] == ["client.close", "cluster.close"] and st.computed == 3


def test_quietly_holds_off_ctrl_c_and_silences_distributed_then_restores_both(handler):
    lg = logging.getLogger("distributed")
    old_level = lg.level
    lg.setLevel(logging.WARNING)
    seen = []

    def f(*args):
        seen.append((args, signal.getsignal(signal.SIGINT), lg.level))
        raise RuntimeError("worker went away")

    try:
        E._quietly(f, 1, 2)
        assert seen == [((1, 2), signal.SIG_IGN, logging.CRITICAL)]
        assert signal.getsignal(signal.SIGINT) is handler and lg.level == logging.WARNING
    finally:
        lg.setLevel(old_level)


def test_quietly_off_the_main_thread_leaves_signals_alone():
    """signal.signal raises ValueError off the main thread: _quietly must not call it there."""
    out = []

    def body():
        try:
            E._quietly(lambda: out.append("ran"))
            out.append("ok")
        except Exception as exc:  # noqa: BLE001
            out.append(repr(exc))

    th = threading.Thread(target=body)
    th.start()
    th.join()
    assert out == ["ran", "ok"]


def test_local_cluster_started_off_the_main_thread(monkeypatch):
    d = FakeDask().install(monkeypatch)
    out = []

    def body():
        try:
            out.append(E.execute(tasks(), lambda t, r: None, workers=2, progress=False).computed)
        except Exception as exc:  # noqa: BLE001
            out.append(repr(exc))

    th = threading.Thread(target=body)
    th.start()
    th.join()
    assert out == [3] and d.names()[0] == "LocalCluster"


def test_serial_path_error_rows_counts_and_ctrl_c(monkeypatch):
    import distributed
    monkeypatch.setattr(distributed, "Client", None)      # the serial path never touches Dask
    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
    calls = []

    def chunk(task):
        calls.append(task.index)
        if task.index == 1:
            raise ValueError("bad chunk")
        if task.index == 2:
            raise KeyboardInterrupt
        return [{"point": p.id, "status": "ok"} for p in task.points]

    monkeypatch.setattr(E, "run_chunk", chunk)
    got, on = collect()
    st = E.execute(tasks((2, 1, 3, 1)), on, workers=1, progress=False)
    assert calls == [0, 1, 2] and st.interrupted and (st.computed, st.scenarios, st.workers) == (2, 3, 0)
    assert got[0] == (0, [{"point": 0, "status": "ok"}, {"point": 1, "status": "ok"}])
    (row,) = got[1][1]
    assert row["status"] == "error" and row["point"] == 2
    assert row["reason"].startswith("ValueError: bad chunk (at tests/test_mutants_py_sweep_engine.py:")
    assert not row["reason"].endswith("on a Dask worker")


def test_progress_line_rate_and_eta_from_the_clock(monkeypatch):
    import io
    clock = iter([10.0, 12.0, 14.0])
    monkeypatch.setattr(E.time, "perf_counter", lambda: next(clock))

    class Tty(io.StringIO):
        def isatty(self):
            return True

    s = Tty()
    monkeypatch.setattr(E.sys, "stderr", s)
    p = E.Progress(2, 10, True)                          # t0 = 10
    p.update(4)                                          # t = 12: 2 scenarios/s, 6 left: 3 s
    p.update(2)                                          # t = 14: 1.5 /s, 4 left: 2.67 s
    p.close()
    assert s.getvalue() == ("\rsweep: chunks 1/2 |     2.0 scenarios/s | ETA      3 s "
                            "\rsweep: chunks 2/2 |     1.5 scenarios/s | ETA      3 s \n")


def test_execute_reports_the_wall_time_and_the_total_it_was_given(monkeypatch):
    clock = iter([100.0, 101.0, 107.5])
    monkeypatch.setattr(E.time, "perf_counter", lambda: next(clock))
    seen = {}
    real = E.Progress

    def spy(n, total, enabled, stream=None):
        seen["args"] = (n, total, enabled)
        return real(n, total, False)

    monkeypatch.setattr(E, "Progress", spy)
    monkeypatch.setattr(E, "run_chunk", lambda task: [])
    st = E.execute(tasks((2, 2)), lambda t, r: None, workers=1, progress=True, total_scenarios=9)
    assert seen["args"] == (2, 9, True) and st.wall_s == 6.5


def test_progress_closes_only_a_line_it_drew():
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True

    s = Tty()
    E.Progress(3, 3, True, s).close()                    # nothing drawn: no newline
    assert s.getvalue() == ""
    p = E.Progress(3, 3, False, s)
    p.update(1)
    p.close()
    assert s.getvalue() == "" and (p.done, p.sc) == (1, 1)


def test_error_rows_one_per_point():
    t = tasks((3,))[0]
    rows = E.error_rows(t, "why")
    assert [r["point"] for r in rows] == [0, 1, 2]
    assert all(r["status"] == "error" and r["reason"] == "why" and r["fault_joint"] == -1
               and math.isnan(r["fault_time"]) for r in rows)


# --- batch.metric_table against a hand computation ---------------------------------------------

SAT, FAULT = B.SAT_MASK & -B.SAT_MASK, B.FAULT_MASK & -B.FAULT_MASK    # the lowest bit of each mask


def synthetic(B_=3, N=60, T=0.01, seed=1):
    """A scenario stand-in (the fields metric_table reads) and a log of random samples."""
    rng = np.random.default_rng(seed)
    gear = np.array([2.0, 4.0, 8.0])
    dist = [SimpleNamespace(joint=1, torque=3.0, time=0.3, until=0.45),     # 20 samples before, 15 on
            SimpleNamespace(joint=2, torque=-1.0, time=0.0, until=0.2)]      # nothing before: NaN
    s0 = SimpleNamespace(drives=SimpleNamespace(gear=gear, R_a=np.array([1.0, 2.0, 0.5]), K_t=0.25),
                         T=T, cartesian=False, arm=None, disturbances=dist)
    status = np.zeros((N, B_, 3), np.uint32)
    status[rng.random((N, B_, 3)) < 0.2] |= SAT
    status[rng.random((N, B_, 3)) < 0.1] |= FAULT
    log = SimpleNamespace(t=np.arange(N) * T, pos_d=rng.normal(size=(N, B_, 3)), pos=rng.normal(size=(N, B_, 3)),
                          u_applied=rng.normal(scale=5, size=(N, B_, 3)), status=status)
    return s0, log


def test_metric_table_equals_a_per_copy_hand_computation():
    s0, log = synthetic()
    N, T = len(log.t), s0.T
    gear = s0.drives.gear
    # copy 0 from the start, copy 1 from the sample at 0.25 s (0.25 + 1e-13: within the 1e-12 slack
    # of the window test), copy 2 from past the end (no sample: max 0, RMS 0)
    t_from = np.array([0.0, log.t[25] + 1e-13, 10.0])
    mt = B.metric_table(s0, [], log, np.zeros((N, 3)), t_from)
    for b in range(3):
        k0 = [0, 25, N][b]
        for j in range(3):
            e = [(log.pos_d[k, b, j] - log.pos[k, b, j]) / gear[j] for k in range(N)]
            w = e[k0:]
            assert mt["max_err"][b, j] == (max(abs(x) for x in w) if w else 0.0)
            want_rms = math.sqrt(sum(x * x for x in w) / len(w)) if w else 0.0
            assert mt["rms_err"][b, j] == pytest.approx(want_rms, rel=1e-14, abs=0.0)   # summation order
            assert mt["final_err"][b, j] == e[-1]
            assert list(mt["err_trace"][b, j]) == e
            assert mt["peak_voltage"][b, j] == max(abs(log.u_applied[k, b, j]) for k in range(N))
            assert mt["sat_time"][b, j] == sum(bool(log.status[k, b, j] & B.SAT_MASK) for k in range(N)) * T
            assert mt["faults"][b, j] == float(sum(bool(log.status[k, b, j] & B.FAULT_MASK) for k in range(N)))
        # X_R of the step on joint 2 (index 1): V = R_a/K_t * torque/gear; the error area over the
        # step's 15 samples, minus the mean of the 20 samples (0.2 s) before it, motor side
        e1 = [(log.pos_d[k, b, 1] - log.pos[k, b, 1]) / gear[1] for k in range(N)]
        pre = sum(e1[10:30]) / 20
        area = T * sum((x - pre) * gear[1] for x in e1[30:45])
        V = 2.0 / 0.25 * 3.0 / 4.0
        assert mt["x_r_meas"][b, 1] == pytest.approx(abs(V) / abs(area), rel=1e-12)
        assert math.isnan(mt["x_r_meas"][b, 0]) and math.isnan(mt["x_r_meas"][b, 2])   # no step / nothing before
        assert math.isnan(mt["cart_max_err"][b])                                      # joint-space path
    assert mt["max_err"].shape == (3, 3) and mt["cart_max_err"].shape == (3,) and mt["err_trace"].shape == (3, 3, N)


def test_metric_table_x_r_with_a_short_lead_in_and_a_step_with_no_area():
    s0, log = synthetic(B_=2)
    s0.disturbances = [SimpleNamespace(joint=0, torque=2.0, time=0.05, until=0.1)]   # only 5 samples before
    log.pos_d[:, 1, 0] = log.pos[:, 1, 0]                                              # copy 1: no error at all
    mt = B.metric_table(s0, [], log, np.zeros((60, 3)), np.zeros(2))
    e = (log.pos_d[:, 0, 0] - log.pos[:, 0, 0]) / 2.0
    area = 0.01 * float(np.sum((e[5:10] - e[0:5].mean()) * 2.0))
    assert mt["x_r_meas"][0, 0] == pytest.approx(abs(1.0 / 0.25 * 2.0 / 2.0) / abs(area), rel=1e-12)
    assert mt["x_r_meas"][1, 0] == math.inf                  # zero area: infinitely stiff, not a division error


def test_metric_table_computes_only_the_families_asked_for():
    s0, log = synthetic()
    tf = np.zeros(3)
    only_max = B.metric_table(s0, [], log, np.zeros((60, 3)), tf, {"max_err"})
    assert set(only_max) == {"max_err", "final_err", "cart_max_err", "x_r_meas", "err_trace"}
    assert np.isnan(only_max["x_r_meas"]).all()             # not asked: not measured
    only_rms = B.metric_table(s0, [], log, np.zeros((60, 3)), tf, {"rms_err"})
    assert {"max_err", "rms_err"} <= set(only_rms)
    full = B.metric_table(s0, [], log, np.zeros((60, 3)), tf)
    assert set(full) == {"max_err", "rms_err", "final_err", "peak_voltage", "sat_time", "faults", "cart_max_err",
                         "x_r_meas", "err_trace"}
    np.testing.assert_array_equal(only_rms["rms_err"], full["rms_err"])


def test_metric_table_cartesian_only_on_cartesian_paths_and_when_asked(monkeypatch):
    s0, log = synthetic()
    seen = []

    def fake(arm, pos, gear, q_d, m):
        seen.append((arm, pos is log.pos, gear.tolist(), q_d.shape, m.sum(axis=0).tolist()))
        return np.array([1.0, 2.0, 3.0])

    monkeypatch.setattr(B, "cartesian_max_err", fake)
    s0.cartesian, s0.arm = True, "arm"
    tf = np.array([0.0, 0.1, 0.5])
    mt = B.metric_table(s0, [], log, np.zeros((60, 3)), tf, {"cart_max_err"})
    assert mt["cart_max_err"].tolist() == [1.0, 2.0, 3.0]
    assert seen == [("arm", True, [2.0, 4.0, 8.0], (60, 3), [60, 50, 10])]
    assert np.isnan(B.metric_table(s0, [], log, np.zeros((60, 3)), tf, {"max_err"})["cart_max_err"]).all()


# --- batch.cartesian_max_err against forward kinematics written here ---------------------------

def dh_tool_point(arm, q):
    """Tool point of ``arm`` at joint vector ``q`` (n,), one 4x4 product per link."""
    M = np.eye(4)
    for lk, qi in zip(arm.links, q):
        th = lk.theta + (qi if lk.joint == "R" else 0.0)
        d = lk.d + (qi if lk.joint == "P" else 0.0)
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(lk.alpha), math.sin(lk.alpha)
        M = M @ np.array([[ct, -st * ca, st * sa, lk.a * ct], [st, ct * ca, -ct * sa, lk.a * st],
                          [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]])
    return M[:3, :3] @ np.asarray(arm.tool, float) + M[:3, 3]


@pytest.fixture(scope="module")
def stanford():
    from ijc_rt.studies.thesis_runs import scenario
    s = scenario("5.2", "fixed")
    return s.arm, np.asarray(s.drives.gear, float)


@pytest.mark.parametrize("scale", [1e-4, 0.05, 0.6])
def test_cartesian_max_err_equals_forward_kinematics_at_every_pose(stanford, scale):
    """Errors from tiny (the linear bound prunes almost every sample) to large (it prunes few);
    a mask that leaves out some copies' largest errors; one copy with no sample at all."""
    arm, gear = stanford
    rng = np.random.default_rng(int(scale * 1e4))
    N, Bn = 40, 4
    q_d = np.column_stack([np.linspace(-1, 1, N), np.linspace(0.5, 1.5, N), np.linspace(0.2, 0.6, N)])
    q = q_d[:, None, :] + rng.normal(scale=scale, size=(N, Bn, 3))
    pos = q * gear
    m = rng.random((N, Bn)) < 0.6
    m[:, 3] = False
    want = np.zeros(Bn)
    for b in range(Bn):
        for k in range(N):
            if m[k, b]:
                err = float(np.linalg.norm(dh_tool_point(arm, pos[k, b] / gear) - dh_tool_point(arm, q_d[k])))
                want[b] = max(want[b], err)
    got = B.cartesian_max_err(arm, pos, gear, q_d, m)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)     # two evaluation orders of the same products
    assert got[3] == 0.0 and (got[:3] > 0).all()
    np.testing.assert_array_equal(got, B.cartesian_max_err_all(arm, pos, gear, q_d, m))   # bit for bit


def test_cartesian_max_err_with_a_non_finite_pose_outside_the_window(stanford):
    arm, gear = stanford
    N = 10
    q_d = np.tile([0.3, 1.0, 0.4], (N, 1))
    pos = (q_d[:, None, :] + 0.01) * gear
    pos[0, 0, 0] = np.nan                                 # a diverged first sample, outside the window
    m = np.ones((N, 1), bool)
    m[0] = False
    want = float(np.linalg.norm(dh_tool_point(arm, q_d[1] + 0.01) - dh_tool_point(arm, q_d[1])))
    got = B.cartesian_max_err(arm, pos, gear, q_d, m)
    assert got[0] == pytest.approx(want, rel=1e-12)
    np.testing.assert_array_equal(got, B.cartesian_max_err_all(arm, pos, gear, q_d, m))


def test_cartesian_max_err_all_in_blocks_equals_one_block(stanford, monkeypatch):
    arm, gear = stanford
    rng = np.random.default_rng(3)
    N, Bn = 25, 3
    q_d = rng.normal(scale=0.5, size=(N, 3)) + [0, 1, 0.4]
    pos = (q_d[:, None, :] + rng.normal(scale=0.1, size=(N, Bn, 3))) * gear
    m = rng.random((N, Bn)) < 0.7
    one = B.cartesian_max_err_all(arm, pos, gear, q_d, m)
    monkeypatch.setattr(B, "POSE_BLOCK", 7)               # blocks of 2 samples x 3 copies
    np.testing.assert_array_equal(B.cartesian_max_err_all(arm, pos, gear, q_d, m), one)
    want = [max((float(np.linalg.norm(dh_tool_point(arm, pos[k, b] / gear) - dh_tool_point(arm, q_d[k])))
                 for k in range(N) if m[k, b]), default=0.0) for b in range(Bn)]
    np.testing.assert_allclose(one, want, rtol=1e-12)


# --- batch.run_group / run_chunk: each path against single runs of the same scenarios ----------

def task_for(doc):
    from ijc_rt.sweep import plan as P
    from ijc_rt.sweep import spec as S
    sp = S.parse(doc, source="t.toml")
    return B.Task(0, P.points(sp), sp.bases, sp.metrics, sp.metrics_from)


def single_max_err(task, p, t_from=0.0):
    """max |joint error| per joint of one ``scenario.run`` of point ``p``'s document, from the log."""
    from ijc_rt.scenario import from_dict, run
    s = from_dict(B.point_doc(task, p), source=p.base)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run(s, progress=False)
    gear = np.asarray(s.drives.gear, float)
    e = np.abs(res.log.pos_d[:, 0, :] - res.log.pos[:, 0, :]) / gear
    w = res.log.t >= t_from - 1e-12
    return [float(x) for x in e[w].max(axis=0)], res


def test_a_centralized_law_runs_each_point_on_its_own_and_rows_equal_single_runs():
    B.clear_caches()
    task = task_for({"sweep": {"base": "centralized_pd_gravity", "metrics": ["max_err", "faults"]},
                     "axes": {"scenario.T": [0.01]}})
    (row,) = B.run_chunk(task)
    want, res = single_max_err(task, task.points[0])
    assert row["status"] == "ok" and [row[f"max_err_j{j}"] for j in (1, 2, 3)] == want
    assert [row[f"faults_j{j}"] for j in (1, 2, 3)] == [0.0, 0.0, 0.0]


def test_invalid_points_get_error_rows_and_the_valid_ones_equal_single_runs():
    """The first point of the group is invalid: every point is read in full."""
    B.clear_caches()
    task = task_for({"sweep": {"base": "thesis_5_2", "metrics": ["max_err"]},
                     "axes": {"controller.omega_n": [-5.0, 20.0, 25.0]}})
    rows = B.run_chunk(task)
    assert [r["point"] for r in rows] == [0, 1, 2]
    assert rows[0]["status"] == "error" and rows[0]["reason"] == (
        "invalid scenario: thesis_5_2: [controller.omega_n] = -5.0: every entry must be > 0 (finite, (0, 10000]) "
        "(ScenarioError, reading the point's scenario)")
    for r, p in zip(rows[1:], task.points[1:]):
        assert r["status"] == "ok" and [r[f"max_err_j{j}"] for j in (1, 2, 3)] == single_max_err(task, p)[0]
    only_bad = task_for({"sweep": {"base": "thesis_5_2", "metrics": ["max_err"]},
                         "axes": {"controller.omega_n": [-5.0, -6.0]}})
    assert [r["status"] for r in B.run_chunk(only_bad)] == ["error", "error"]


def test_an_adaptive_loop_without_a_tachometer_is_refused_naming_the_key():
    B.clear_caches()
    task = task_for({"sweep": {"base": "thesis_5_2", "metrics": ["max_err"]},
                     "set": {"controller.scheme": "adaptive", "sensors.tach_bits": 0},
                     "axes": {"controller.adaptive.model": [1, 2]}})
    rows = B.run_chunk(task)
    assert [(r["status"], r["reason"]) for r in rows] == [
        ("refused", "design check: [sensors.tach_bits] the adaptive loop needs a tachometer")] * 2


def test_a_soft_joint_base_reaching_the_engine_gives_error_rows_naming_the_plant():
    B.clear_caches()
    task = task_for({"sweep": {"base": "sea_stanford", "metrics": ["max_err"]}, "axes": {"controller.zeta": [0.8, 0.9]}})
    rows = B.run_chunk(task)
    assert [(r["point"], r["status"], r["reason"]) for r in rows] == [
        (i, "error", "plant.type = 'elastic': sweeps run rigid-arm scenarios only (at sweep/batch.py in run_group)")
        for i in (0, 1)]


@pytest.mark.parametrize("ct", ["full", "gravity_inertia"])
def test_computed_torque_feedforward_rows_equal_single_runs(ct):
    B.clear_caches()
    task = task_for({"sweep": {"base": "thesis_5_2", "metrics": ["max_err"]},
                     "set": {"controller.computed_torque": ct}, "axes": {"controller.zeta": [0.8, 0.9]}})
    rows = B.run_chunk(task)
    for r, p in zip(rows, task.points):
        assert r["status"] == "ok" and [r[f"max_err_j{j}"] for j in (1, 2, 3)] == single_max_err(task, p)[0]


@pytest.mark.parametrize("masses", [[3.0], [1.0, 4.0]])
def test_a_payload_sweep_row_equals_the_single_run_with_that_mass(masses):
    """thesis 5.3 grasps a payload mid-run: one copy (scalar mass) or several (one mass each)."""
    B.clear_caches()
    task = task_for({"sweep": {"base": "thesis_5_3", "metrics": ["max_err"]}, "axes": {"payload.mass": masses}})
    rows = B.run_chunk(task)
    assert len(rows) == len(masses)
    for r, p in zip(rows, task.points):
        assert r["status"] == "ok" and [r[f"max_err_j{j}"] for j in (1, 2, 3)] == single_max_err(task, p)[0]


def test_finish_flags_the_copy_that_faulted_with_its_first_fault():
    """Two copies over 5 samples: copy 1 raises a fault bit on joint 3 at sample 3 (and joint 1 at 4);
    copy 0 none.  Per-joint names split at the last '_j'."""
    pts = [Point(7, {}, "b", {}, -1, -1), Point(9, {}, "b", {}, -1, -1)]
    task = B.Task(0, pts, {}, ["max_err_j2", "faults", "cart_max_err"], 0.0)
    status = np.zeros((5, 2, 3), np.uint32)
    status[3, 1, 2] = FAULT
    status[4, 1, 0] = FAULT
    mt = {"max_err": np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]), "faults": np.array([[0.0, 0, 0], [1.0, 0, 1]]),
          "cart_max_err": np.array([0.5, 0.25])}
    rows = B._finish(task, pts, mt, status, np.arange(5) * 0.1)
    assert rows[0] == {"point": 7, "status": "ok", "reason": "", "fault_joint": -1, "fault_time": rows[0]["fault_time"],
                       "max_err_j2": 2.0, "faults_j1": 0.0, "faults_j2": 0.0, "faults_j3": 0.0, "cart_max_err": 0.5}
    assert math.isnan(rows[0]["fault_time"])
    assert rows[1]["status"] == "faulted" and rows[1]["fault_joint"] == 3
    assert rows[1]["fault_time"] == pytest.approx(0.3, abs=1e-15)
    assert rows[1]["reason"] == "fault bit on joint 3 at t = 0.3 s"
    assert (rows[1]["max_err_j2"], rows[1]["faults_j1"], rows[1]["cart_max_err"]) == (5.0, 1.0, 0.25)


def test_cartesian_max_err_of_a_diverged_pose_in_the_window_is_nan(stanford):
    """A non-finite pose inside the window makes the copy's error NaN (as evaluating every pose
    does), never a finite number from the other samples."""
    arm, gear = stanford
    N = 6
    q_d = np.tile([0.3, 1.0, 0.4], (N, 1))
    pos = (q_d[:, None, :] + 0.01) * gear
    pos = np.repeat(pos, 2, axis=1)
    pos[2, 1, 1] = np.inf
    m = np.ones((N, 2), bool)
    with np.errstate(invalid="ignore"):                  # cos(inf) of the diverged pose: NaN, as intended
        got = B.cartesian_max_err(arm, pos, gear, q_d, m)
    assert np.isfinite(got[0]) and math.isnan(got[1])


def test_without_dask_installed_the_error_names_the_extra(monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, "distributed", None)       # import distributed -> ImportError
    with pytest.raises(RuntimeError) as ei:
        E.execute(tasks(), lambda t, r: None, workers=2, progress=False)
    assert str(ei.value) == "Dask is not installed: pip install 'ijc_rt[sweep]' (or use --workers 1)"


def test_progress_of_a_chunk_with_no_scenarios_and_a_stream_without_isatty(monkeypatch):
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True

    clock = iter([0.0, 1.0, 2.0])
    monkeypatch.setattr(E.time, "perf_counter", lambda: next(clock))
    s = Tty()
    p = E.Progress(1, 0, True, s)
    p.update(0)                                          # rate 0: the ETA is unknown, not a division error
    assert s.getvalue() == "\rsweep: chunks 1/1 |     0.0 scenarios/s | ETA    inf s "
    assert not E.Progress(1, 1, True, object()).enabled  # a stream with no isatty is not a terminal
