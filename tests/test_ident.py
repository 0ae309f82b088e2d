"""Identification and tuning of a joint drive (``ijc_rt.ident``, ``identify``/``excite``/``tune`` CLI).

Independent reference: the drive is simulated here from its continuous-time solution under a
zero-order hold (the exponential of the 2x2 state matrix written out), not with the model code.
"""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from ijc_rt import scenario as S
from ijc_rt.cli import main
from ijc_rt.core.servo import ServoBank
from ijc_rt.ident.excite import play, prbs_bits, signal
from ijc_rt.ident.logs import LogError, check, write_csv
from ijc_rt.ident.model import fit, zoh_coefficients
from ijc_rt.ident.report import identify
from ijc_rt.ident.tune import tune

from helpers import examples


def simulate_drive(k_m: float, T_m: float, T: float, u: np.ndarray, u0: float = 0.0, w0: float = 0.0) -> np.ndarray:
    """Exact samples q[0..n] of  T_m q'' + q' = k_m (u + u0)  under ZOH, from q = 0, q' = w0."""
    a = math.exp(-T / T_m)
    q = np.zeros(len(u) + 1)
    w = w0
    for k, uk in enumerate(u):
        v = uk + u0
        q[k + 1] = q[k] + T_m * (1 - a) * w + k_m * (T - T_m * (1 - a)) * v
        w = a * w + k_m * (1 - a) * v
    return q


def test_zoh_coefficients_match_the_step_response():
    # a unit step from rest: q(T) = k_m (T - T_m (1 - a)) = k_m * b1
    a, b1, b2 = zoh_coefficients(0.1, 0.01)
    assert a == pytest.approx(math.exp(-0.1))
    q = simulate_drive(2.0, 0.1, 0.01, np.ones(2))
    assert q[1] == pytest.approx(2.0 * b1, rel=1e-14)
    # second increment: a*dq1 + k_m (b1 + b2) for a held unit input
    assert q[2] - q[1] == pytest.approx(a * q[1] + 2.0 * (b1 + b2), rel=1e-13)


@settings(max_examples=examples(25), deadline=None)
@given(k_m=st.floats(0.5, 50.0), T_m=st.floats(0.004, 0.5), T=st.sampled_from([0.001, 0.005, 0.01]),
       u0=st.floats(-1.0, 1.0), w0=st.floats(-5.0, 5.0), seed=st.integers(0, 2**31 - 1))
def test_noiseless_identification_is_exact(k_m, T_m, T, u0, w0, seed):
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.choice([-1.0, 1.0], 200), 4) * 2.0
    q = simulate_drive(k_m, T_m, T, u, u0, w0)
    f = fit(u, q, T)
    # noiseless data satisfy the model exactly: only rounding remains (1e-9 relative is ~1e6 ulp)
    assert f.k_m == pytest.approx(k_m, rel=1e-9)
    assert f.T_m == pytest.approx(T_m, rel=1e-9)
    assert f.value("u_0") == pytest.approx(u0, rel=1e-9, abs=1e-9)


def test_error_shrinks_as_the_log_grows():
    """Quantised position (4096 counts/rev) plus noise: the mean |error| over 6 seeds of a log
    16x longer is at least 2x smaller (1/sqrt(n) predicts 4x; 2x leaves room for the spread)."""
    k_m, T_m, T = 9.9, 0.1, 0.01
    res = 2 * math.pi / 4096

    def err(n: int, seed: int) -> float:
        rng = np.random.default_rng(seed)
        u = np.repeat(prbs_bits(n // 5 + 1), 5)[:n] * 2.0
        q = simulate_drive(k_m, T_m, T, u)
        qm = np.round((q + rng.normal(0, 2e-3, q.shape)) / res) * res
        f = fit(u, qm, T)
        return abs(f.k_m / k_m - 1) + abs(f.T_m / T_m - 1)

    short = np.mean([err(600, s) for s in range(6)])
    long_ = np.mean([err(9600, s) for s in range(6)])
    assert long_ < short / 2, (short, long_)


def test_intervals_cover_the_truth_on_noisy_data():
    """White position noise, no other error: the 95 % intervals contain the true values in at
    least 16 of 20 seeds (a binomial(20, 0.95) falls below 16 with probability 0.3 %)."""
    k_m, T_m, T = 9.9, 0.1, 0.01
    hits = 0
    for seed in range(20):
        rng = np.random.default_rng(100 + seed)
        u = np.repeat(prbs_bits(300), 5)[:1500] * 2.0
        q = simulate_drive(k_m, T_m, T, u) + rng.normal(0, 1e-3, 1501)
        f = fit(u, q, T)
        lo_k, hi_k = f.interval("k_m")
        lo_t, hi_t = f.interval("T_m")
        hits += (lo_k <= k_m <= hi_k) and (lo_t <= T_m <= hi_t)
    assert hits >= 16, hits


# ---- bad logs: one line naming the column and the row ------------------------------------------
def _cols(n: int = 800) -> dict[str, np.ndarray]:
    u = signal("prbs", n, 0.01, 2.0)
    return {"t": np.arange(n) * 0.01, "u": u, "q": simulate_drive(9.9, 0.1, 0.01, u)[:n]}


@pytest.mark.parametrize("mutate, expect", [
    (lambda c: c["q"].__setitem__(17, np.nan), "column 'q', row 18"),
    (lambda c: c["t"].__setitem__(40, c["t"][38]), "column 't', row 41"),
    (lambda c: c["t"].__setitem__(slice(300, None), c["t"][300:] + 0.05), "column 't', row 301"),
    (lambda c: c["u"].__setitem__(slice(None), 1.5), "column 'u' is constant"),
    (lambda c: c.__setitem__("q", np.round(c["q"] * 4096)), "look like encoder counts"),
])
def test_bad_logs_are_named(mutate, expect):
    c = _cols()
    mutate(c)
    with pytest.raises(LogError, match=expect.replace("(", r"\(").replace(")", r"\)")):
        check(c, "log.csv")


def test_short_and_saturated_logs_are_refused():
    c = _cols(100)
    with pytest.raises(LogError, match="100 rows"):
        check(c, "log.csv")
    c = _cols()
    c["u"][200:260] = 10.0
    with pytest.raises(LogError, match="column 'u', row 201: the voltage reaches the limit 10 V"):
        check(c, "log.csv", u_max=10.0)


# ---- the simulated Stanford arm --------------------------------------------------------------------
def _noisy(s):
    return s.replace(sensors=dataclasses.replace(s.sensors, pos_noise=5e-4, vel_noise=0.05, seed=7))


@pytest.mark.slow
def test_stanford_joints_identified_within_3_and_5_percent():
    """Each joint excited in closed loop (PRBS, 10 V, 15 s) at the start pose of `default`, the
    others held; quantised encoder/tach/DAC and noise on.  True values: docs/theory.md §1 at the
    link inertia b_jj of the hold pose (the mass-matrix diagonal at that pose)."""
    s = _noisy(S.load(S.resolve("default")))
    for j in range(3):
        pl = play(s, j, signal("prbs", 1500, s.T, 10.0, bit=3))
        r = identify(check({"t": pl.t, "u": pl.u, "q": pl.q}, "sim"))
        b = np.ones(3)
        b[j] = pl.link_inertia
        k_true, T_true = s.drives.first_order(b, friction=True)
        assert r["parameters"]["k_m"]["value"] == pytest.approx(k_true[j], rel=0.03), j
        assert r["parameters"]["T_m"]["value"] == pytest.approx(T_true[j], rel=0.05), j
        assert r["fit_percent"] > 90, j


@pytest.mark.slow
def test_servo_tuned_from_identification_tracks_like_the_true_design():
    """thesis 5.2: servos designed (same scheme, zeta, omega_n) on the drives identified at the
    start pose track the line with a max error within 1.2x of those designed on the true drives at
    the inertia the experiment saw (controller.inertia_average = 'start': the start pose)."""
    s = _noisy(S.load(S.resolve("thesis_5_2")))
    s = s.replace(controller=s.controller.replace(inertia_average="start"))
    cfgs = []
    for j in range(3):
        pl = play(s, j, signal("prbs", 1500, s.T, 10.0, bit=3))
        r = identify(check({"t": pl.t, "u": pl.u, "q": pl.q}, "sim"))
        t = tune(s, j, r["fit"], omega_n=float(s.controller.omega_n[j]))
        assert t.verdict.ok, (j, t.verdict.message)
        cfgs.append(t.config)
    true_run = S.run(s, progress=False)
    tuned_run = S.run(s, progress=False, servo_factory=lambda flat: ServoBank(cfgs, precision=s.controller.precision))
    for j in range(3):
        e_true = true_run.metrics[j]["max_abs_err"]
        e_tuned = tuned_run.metrics[j]["max_abs_err"]
        print(f"joint {j + 1}: max error tuned {e_tuned:.4g}, true {e_true:.4g}, ratio {e_tuned / e_true:.3f}")
        assert e_tuned <= 1.2 * e_true, (j, e_tuned, e_true)


# ---- command line -------------------------------------------------------------------------------
def test_cli_excite_identify_tune(tmp_path, capsys):
    log = tmp_path / "j1.csv"
    assert main(["excite", "--run", "default", "--joint", "1", "--amplitude", "10", "--duration", "8",
                 "-o", str(log), "--counts"]) == 0
    assert main(["identify", str(log), "--json"]) == 2            # counts without --cpr
    assert "encoder counts; pass --cpr" in capsys.readouterr().err
    assert main(["identify", str(log), "--cpr", "4096", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["parameters"]["k_m"]["value"] == pytest.approx(22.79, rel=0.03)
    h = tmp_path / "jc.h"
    assert main(["tune", str(log), "--cpr", "4096", "--scenario", "default", "--joint", "1", "-o", str(h)]) == 0
    text = h.read_text()
    assert "joint 1 tuned by ijc-rt tune" in text and "ijc_servo_cfg_t" in text


def test_cli_refusals(tmp_path, capsys):
    assert main(["identify", str(tmp_path / "missing.csv")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["excite", "--amplitude", "1", "--duration", "0.015", "-o", str(tmp_path / "x.csv")]) == 2
    assert "not a whole number of periods" in capsys.readouterr().err
    assert main(["excite", "--run", "default", "--amplitude", "200", "-o", str(tmp_path / "x.csv")]) == 2
    assert "not below the voltage limit 150 V" in capsys.readouterr().err
    for j in ("0", "7", "-1"):
        assert main(["excite", "--run", "default", "--joint", j, "--amplitude", "1", "-o", str(tmp_path / "x.csv")]) == 2
        assert "the joints are 1..3" in capsys.readouterr().err
    p = tmp_path / "sig.csv"
    assert main(["excite", "--amplitude", "2", "--duration", "1", "-o", str(p)]) == 0
    rows = p.read_text().splitlines()
    assert rows[1] == "t,u" and len(rows) == 102
    write_csv(tmp_path / "c.csv", np.arange(600) * 0.01, np.ones(600), np.zeros(600))
    assert main(["identify", str(tmp_path / "c.csv")]) == 2
    assert "is constant" in capsys.readouterr().err


# ---- the relay autotune block (csrc/ijc_relay.c) ---------------------------------------------------
from ijc_rt.core.errors import IjcConfigError  # noqa: E402
from ijc_rt.core.relay import Relay, RelayConfig, RelayFlag  # noqa: E402
from ijc_rt.ident.relay import run_relay, ultimate_point  # noqa: E402

PREC = ("double", "float")


@pytest.mark.parametrize("precision", PREC)
def test_relay_switches_with_hysteresis(precision):
    r = Relay(RelayConfig(d=2.0, bias=0.5, u_max=3.0, hyst=0.1, e_max=5.0), T=0.01, precision=precision)
    seq = [(0.0, 2.5), (0.05, 2.5), (-0.05, 2.5), (-0.11, -1.5), (0.0, -1.5), (0.1, -1.5), (0.11, 2.5)]
    for e, u in seq:
        got, f = r.step(e)
        assert got == u, (e, got)
    assert f == RelayFlag.RUNNING           # the first upward switch opens the first cycle


@pytest.mark.parametrize("precision", PREC)
def test_relay_measures_a_sinusoid(precision):
    """e = A sin(2 pi k / 40 + 0.3): period 40 samples exactly (both crossings of a cycle sit at the
    same phase), amplitude the sampled half peak-to-peak, done after skip + 1 + n_cycles cycles."""
    T, A, P = 0.01, 0.7, 40
    r = Relay(RelayConfig(d=1.0, u_max=2.0, hyst=0.05, e_max=1.0, n_cycles=3, skip_cycles=1), T, precision)
    k = np.arange(P * 10)
    e = A * np.sin(2 * np.pi * k / P + 0.3)
    done_at = None
    for i, ei in enumerate(e):
        u, f = r.step(float(ei))
        if f & RelayFlag.DONE and done_at is None:
            done_at = i
            assert u == 0.0                      # stops at the bias on the sample it is done
    period, amp, cycles = r.result
    tol = 1e-12 if precision == "double" else 1e-5   # float: the interpolated fraction's rounding
    assert period == pytest.approx(P * T, rel=tol)
    samp = e[:P]
    assert amp == pytest.approx((samp.max() - samp.min()) / 2, rel=1e-6)
    assert cycles == 1 + 1 + 3                   # skip 1, one to compare against, 3 steady
    assert r.step(0.3)[0] == 0.0                 # held at the bias until reset


@pytest.mark.parametrize("precision", PREC)
def test_relay_aborts_and_faults(precision):
    r = Relay(RelayConfig(d=1.0, u_max=2.0, hyst=0.0, e_max=1.0, max_steps=10), 0.01, precision)
    r.step(0.5)
    u, f = r.step(1.5)
    assert u == 0.0 and f == RelayFlag.ABORT_LIMIT
    r.reset()
    for _ in range(10):
        u, f = r.step(0.2)
    assert f == RelayFlag(0) and u == 1.0       # 10 steps run (no upward switch yet)
    u, f = r.step(0.2)
    assert f == RelayFlag.ABORT_TIME and u == 0.0
    r.reset()
    u, f = r.step(float("nan"))
    assert f == RelayFlag.FAULT and u == 0.0 and math.isfinite(u)


@pytest.mark.parametrize("field, value, code", [
    ("d", 0.0, "RELAY_D"), ("d", float("nan"), "RELAY_D"), ("u_max", 0.5, "RELAY_LIMIT"),
    ("bias", 9.5, "RELAY_LIMIT"), ("hyst", -1.0, "RELAY_HYST"), ("e_max", 0.0, "RELAY_EMAX"),
    ("n_cycles", 1, "RELAY_CYCLES"), ("skip_cycles", 65, "RELAY_CYCLES"), ("tol", 1.0, "RELAY_TOL"),
    ("max_steps", 3, "RELAY_STEPS"),
])
def test_relay_validation_names_the_field(field, value, code):
    with pytest.raises(IjcConfigError, match=field):
        Relay(dataclasses.replace(RelayConfig(), **{field: value}), 0.01)


def test_relay_float_equals_double_on_a_cycle():
    """Same switching sequence in both builds on a double-rounded input; results within float
    rounding (period to 1e-5, amplitude to 1e-6 relative)."""
    rs = [Relay(RelayConfig(d=1.0, u_max=2.0, hyst=0.05, e_max=1.0), 0.01, p) for p in PREC]
    e = np.float32(0.6 * np.sin(2 * np.pi * np.arange(600) / 37.3))
    outs = [[r.step(float(x))[0] for x in e] for r in rs]
    assert outs[0] == outs[1]
    (p0, a0, c0), (p1, a1, c1) = rs[0].result, rs[1].result
    assert c0 == c1 and p1 == pytest.approx(p0, rel=1e-5) and a1 == pytest.approx(a0, rel=1e-6)


def test_ultimate_point():
    K_u, T_u = ultimate_point(0.5, 2.0, 10.0, 0.0)
    assert K_u == pytest.approx(40 / (2 * math.pi)) and T_u == 0.5
    with pytest.raises(ValueError):
        ultimate_point(0.5, 0.1, 10.0, 0.2)


@pytest.mark.slow
def test_relay_experiment_predicts_the_identified_model():
    """The relay (d = 10 V, hysteresis 5 motor rad) on each joint of `default`: it finishes, and
    the model fitted to its log is within 10 % of the PRBS identification (measured: < 1 %)."""
    s = _noisy(S.load(S.resolve("default")))
    for j in range(3):
        rr = run_relay(s, j, RelayConfig(d=10.0, u_max=150.0, hyst=5.0, e_max=200.0, max_steps=1500, tol=0.02))
        assert rr.flags == RelayFlag.DONE, (j, rr.flags)
        # the log runs to the stop plus the 100-period tail: a relay cycle spans 30-90 periods,
        # and skip 2 + 1 + 4 steady cycles come first
        assert len(rr.u) >= 7 * 30 + 100, (j, len(rr.u))
        f_relay = fit(rr.u, rr.q, s.T)
        pl = play(s, j, signal("prbs", 1500, s.T, 10.0, bit=3))
        f_prbs = fit(pl.u, pl.q, s.T)
        assert f_relay.k_m == pytest.approx(f_prbs.k_m, rel=0.10), j
        assert f_relay.T_m == pytest.approx(f_prbs.T_m, rel=0.10), j


def test_closed_loop_log_without_excitation_is_flagged(tmp_path, capsys):
    """The servo holding a still reference: the voltage moves with the noise only, the intervals are
    wide (+-35 % measured) and the held-out fit poor, and identify says so (exit 1)."""
    s = _noisy(S.load(S.resolve("default")))
    pl = play(s, 0, np.zeros(1500))
    p = tmp_path / "still.csv"
    write_csv(p, pl.t, pl.u, pl.q)
    rc = main(["identify", str(p)])
    out = capsys.readouterr()
    assert rc == 1 and "the data do not determine the drive" in out.out, out


def test_parquet_log_reads_like_csv(tmp_path):
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq
    c = _cols(800)
    pq.write_table(pa.table({"time": c["t"], "voltage": c["u"], "position": c["q"]}), tmp_path / "log.parquet")
    write_csv(tmp_path / "log.csv", c["t"], c["u"], c["q"])
    from ijc_rt.ident.logs import load
    a, b = load(tmp_path / "log.parquet"), load(tmp_path / "log.csv")
    assert np.array_equal(a.q, b.q) and np.array_equal(a.u, b.u) and a.T == b.T


def test_drive_split_inverts_drive_constants():
    """(B_v, I) from (k_m, T_m) and the datasheet: the round trip through docs/theory.md §1."""
    from firmware_sim.drives import drive_constants, drive_split
    R_a, K_t, K_B, J_m, B_v, n, b = 1.3, 0.2, 0.19, 2e-4, 1e-3, 100.0, 0.8
    k_m, T_m = drive_constants(R_a, K_t, K_B, J_m, B_v, n, b)
    B, I = drive_split(k_m, T_m, R_a, K_t, K_B)
    assert float(B) == pytest.approx(B_v, rel=1e-12)
    assert float(I) == pytest.approx(J_m + b / n ** 2, rel=1e-12)


def test_relay_config_defaults_are_the_c_defaults():
    from ijc_rt.core.relay import RelayConfig
    assert RelayConfig() == RelayConfig(d=1.0, bias=0.0, u_max=10.0, hyst=0.0, e_max=1.0, tol=0.05,
                                        n_cycles=4, skip_cycles=2, max_steps=100000)
