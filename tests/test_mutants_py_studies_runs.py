"""Cases for the run-building study modules (``ijc_rt.studies.demo``, ``compare_linear``,
``compare_ideal``, ``compare_recovery``, ``compare_saturation``, ``compare_arm``, ``compare``,
``adaptive_report``) written for `make mutate-py` (group ``studies_runs``).

Each study's numbers are checked against what its own log says, recomputed here from the
samples (windows as sample indices, the formulas of docs/theory.md), against the physics of the
linear drive (the integrator of a PI loop ends at the disturbance voltage), or against the
closed-form design; the Markdown tables are checked to print those numbers.  Fixtures are
function-scoped (see ``demo``) and the runs short.
"""
from __future__ import annotations

import math
import re
from types import SimpleNamespace

import numpy as np
import pytest

from ijc_rt.design.metrics import FAULT_MASK, SAT_MASK
from ijc_rt.studies import compare_linear as CL
from ijc_rt.studies import demo as D


def table_rows(md: str) -> list[list[str]]:
    """The body cells of a Markdown table (header and rule left out)."""
    lines = [ln for ln in md.splitlines() if ln.startswith("|")]
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in lines[2:]]


def g4(x: float) -> str:
    return format(x, ".4g")


# --- demo ----------------------------------------------------------------------------------------

# function scope throughout: mutmut maps a function to the tests that call it, and a module fixture's
# call counts for the first test that uses it only (the others would not run against its mutants)
@pytest.fixture
def demo():
    s = D.DemoSetup()
    rows, log, names = D.run_demo(s)
    return s, rows, log, names


def test_demo_runs_the_three_schemes_and_their_equivalents_in_that_order(demo):
    s, rows, log, names = demo
    assert names == ["scheme1", "pi", "scheme2", "pid", "scheme3", "pidd2"]
    assert [r["controller"] for r in rows] == names
    assert log.pos.shape == (500, 6, 1)                       # 5 s at 10 ms, one joint per controller
    # reference: a 1 rad step at sample 10 (0.1 s), the same for every controller
    k = np.arange(500)
    np.testing.assert_array_equal(log.pos_d[:, :, 0], np.where(k >= 10, 1.0, 0.0)[:, None] * np.ones(6))
    # design requests: ω_n 4 / 20 / 20 rad/s, ζ 0.7; scheme 3 at the requested X_R = 80.8
    assert [r["omega_n"] for r in rows] == [4.0, 4.0, 20.0, 20.0, 20.0, 20.0]
    assert all(r["zeta"] == 0.7 for r in rows)
    assert rows[4]["X_R"] == pytest.approx(80.8, rel=1e-12) and rows[5]["X_R"] == rows[4]["X_R"]
    # scheme 2's X_R = ω_n² / k_m (docs/theory.md §2)
    assert rows[2]["X_R"] == pytest.approx(20.0 ** 2 / 9.9, rel=1e-12)


def test_demo_equivalent_regulators_command_what_their_nested_scheme_commands(demo):
    """Each equivalent regulator (PI, PID, PIDD2) is the same control law as its nested scheme:
    the applied voltages agree to the DAC's resolution (12 bits on ±10 V: 4.9 mV) on almost every
    sample (an LSB flip where the two float sums straddle a DAC level)."""
    _, _, log, _ = demo
    lsb = 20.0 / 4096
    for nested, eq in ((0, 1), (2, 3), (4, 5)):
        d = np.abs(log.u_applied[:, nested, 0] - log.u_applied[:, eq, 0])
        assert np.mean(d <= lsb * 1.01) > 0.95, (nested, float(d.max()))


def test_demo_rows_are_the_measures_of_the_log(demo):
    s, rows, log, names = demo
    from ijc_rt.design.metrics import step_metrics
    k = np.arange(500)
    t = k * s.T
    for b, r in enumerate(rows):
        y = log.pos[:, b, 0]
        e = 1.0 - y
        assert r["peak_dist_err_rad"] == float(np.max(np.abs(e[250:])))          # from 2.5 s = sample 250
        assert r["ss_err_rad"] == float(abs(np.mean(e[480:])))                    # the last 0.2 s = 20 samples
        assert r["time_in_sat_s"] == float(np.count_nonzero(log.status[:, b, 0] & SAT_MASK)) * 0.01
        assert r["faults"] == int(np.count_nonzero(log.status[:, b, 0] & FAULT_MASK))
        sm = step_metrics(t, y, 1.0, 0.1, 2.5)
        assert (r["overshoot_pct"], r["settling_time_s"]) == (sm["overshoot_pct"], sm["settling_time"])
        assert 0.0 < r["discrete_damping"] < 1.0
    # the disturbance is 0.05 N m = 1 V at R_a/k_t = 20 from 2.5 s: a peak error of the order
    # V/(X_R T_R); every loop with integral action ends near zero error
    assert all(r["ss_err_rad"] < 0.02 for r in rows)
    assert rows[0]["peak_dist_err_rad"] > rows[2]["peak_dist_err_rad"] > rows[4]["peak_dist_err_rad"]


def test_demo_disturbance_step_is_the_documented_one():
    """Without quantisation, the integrator of every loop ends at the disturbance voltage
    V_d = (R_a/k_t) d = 20 * 0.05 = 1 V (the last 0.2 s of the run)."""
    s = D.DemoSetup(encoder_cpr=None, dac=None, duration=8.0)
    _, log, names = D.run_demo(s)
    for b in range(len(names)):
        assert np.mean(log.u_applied[-20:, b, 0]) == pytest.approx(1.0, abs=2e-3), names[b]


def test_demo_options_reach_the_run():
    """precision, delay and the sensors of the setup are those of the run."""
    s = D.DemoSetup(duration=3.0, precision="float", delay=True)
    rows, log, names = D.run_demo(s)
    assert log.pos.shape[0] == 300
    # a computation delay lowers the least discrete damping of every loop
    s0 = D.DemoSetup(duration=3.0)
    rows0, _, _ = D.run_demo(s0)
    assert all(r["discrete_damping"] < r0["discrete_damping"] for r, r0 in zip(rows, rows0))


def test_demo_configs_limits_and_filters():
    s = D.DemoSetup()
    cases = D.demo_configs(s)
    by = {n: c for n, c, _ in cases}
    for n in ("scheme1", "scheme2", "scheme3"):
        c = by[n]
        assert (c.sat_u.lo, c.sat_u.hi) == (-10.0, 10.0) and c.T == 0.01
        assert c.svf.wn == 150.0 and c.svf.zeta == (1.5 if n == "scheme3" else 0.7)
    assert by["scheme1"].sat_v is None and by["scheme1"].sat_a is None
    assert (by["scheme2"].sat_v.lo, by["scheme2"].sat_v.hi) == (-30.0, 30.0) and by["scheme2"].sat_a is None
    assert (by["scheme3"].sat_a.lo, by["scheme3"].sat_a.hi) == (-1000.0, 1000.0)
    assert [n for n, _, _ in cases] == ["scheme1", "pi", "scheme2", "pid", "scheme3", "pidd2"]
    assert by["pi"] == by["scheme1"].equivalent


def test_demo_format_table_exact():
    row = {"controller": "scheme2", "omega_n": 20.0, "X_R": 40.40404, "overshoot_pct": 4.567,
           "settling_time_s": 0.41234, "peak_dist_err_rad": 0.0123456, "ss_err_rad": 1.5e-5,
           "time_in_sat_s": 0.12, "discrete_damping": 0.6789}
    inf = dict(row, controller="pi", settling_time_s=float("inf"))
    text = D.format_table([row, inf])
    hdr = ("controller", "wn", "X_R", "overshoot%", "t_settle[s]", "peak_dist_err[rad]", "ss_err[rad]",
           "t_sat[s]", "discrete_ζ")
    want = ["  ".join(h.rjust(18 if i == 5 else 11) for i, h in enumerate(hdr)),
            "  ".join(v.rjust(18 if i == 5 else 11) for i, v in enumerate(
                ("scheme2", "20", "40.4", "4.57", "0.412", "1.235e-02", "1.50e-05", "0.12", "0.68"))),
            "  ".join(v.rjust(18 if i == 5 else 11) for i, v in enumerate(
                ("pi", "20", "40.4", "4.57", "not settled", "1.235e-02", "1.50e-05", "0.12", "0.68")))]
    assert text.split("\n") == want


# --- compare_linear ------------------------------------------------------------------------------

def test_reference_is_the_quintic_move_on_0_1_to_1_1_s():
    s = CL.Setup()
    pos, vel, acc = CL._reference(s, 320)
    for k in (0, 5, 10, 37, 60, 110, 111, 200):
        t = k * 0.01
        u = min(max((t - 0.1) / 1.0, 0.0), 1.0)
        assert pos[k] == pytest.approx(2.0 * (10 * u**3 - 15 * u**4 + 6 * u**5), abs=1e-15)
        on = 10 <= k <= 110
        assert vel[k] == pytest.approx(2.0 * (30 * u**2 - 60 * u**3 + 30 * u**4) * on, abs=1e-12)
        assert acc[k] == pytest.approx(2.0 * (60 * u - 180 * u**2 + 120 * u**3) * on, abs=1e-12)
    assert pos[-1] == 2.0 and vel[111:].max() == 0.0 and acc[:10].max() == 0.0
    assert acc[10] == 0.0 and acc[11] > 0.0


@pytest.mark.parametrize("scheme, base, wn", [("scheme1", "scheme1", 4.0), ("pi", "scheme1", 4.0),
                                              ("scheme2", "scheme2", 20.0), ("pid", "scheme2", 20.0),
                                              ("scheme3", "scheme3", 20.0), ("pidd2", "scheme3", 20.0)])
def test_gains_for_designs_the_base_scheme_at_its_omega_n(scheme, base, wn):
    s = CL.Setup()
    assert CL.base_of(scheme) == base
    g = CL.gains_for(s, scheme)
    assert (g.scheme, g.omega_n, g.zeta) == (base, wn, 0.7)
    if base == "scheme3":                       # X_R = ω_n² (1 + g)/k_m, g = 1
        assert g.X_R == pytest.approx(wn * wn * 2.0 / 9.9, rel=1e-12)
        s2 = CL.Setup(accel_gain=4.0)
        assert CL.gains_for(s2, scheme).X_R == pytest.approx(wn * wn * 5.0 / 9.9, rel=1e-12)
    if base == "scheme2":
        assert g.X_R == pytest.approx(wn * wn / 9.9, rel=1e-12)


def test_config_for_limits_filter_feedforward_and_equivalents():
    s = CL.Setup()
    c = CL.config_for(s, "scheme3", True)
    assert (c.sat_u.lo, c.sat_u.hi) == (-10.0, 10.0) and c.aw == "clamp" and c.ff_mode == "decentralized"
    assert c.svf.wn == 150.0 and c.svf.zeta == 1.5 and c.T == 0.01
    c2 = CL.config_for(s, "scheme2", False, sat_u=0.6, aw="backcalc")
    assert (c2.sat_u.lo, c2.sat_u.hi) == (-0.6, 0.6) and c2.aw == "backcalc" and c2.ff_mode == "none"
    assert c2.svf.zeta == 0.7
    slow = CL.Setup(T=0.02)                    # 0.9 π / T = 141.4 rad/s < 150: the filter is capped
    assert CL.config_for(slow, "scheme1", True).svf.wn == pytest.approx(0.9 * math.pi / 0.02, rel=1e-15)
    assert CL.config_for(s, "pid", True) == CL.config_for(s, "scheme2", True).equivalent
    assert CL.config_for(s, "pidd2", True).scheme == "pidd2"


def fake_res(e, status, T=0.01):
    n = len(e)
    log = SimpleNamespace(err=np.asarray(e, float)[:, None, None], status=np.asarray(status, np.uint32)[:, None, None])
    return {"t": np.arange(n) * T, "log": log}


def test_linear_metrics_by_hand():
    s = CL.Setup(dist_time=0.5)               # disturbance from sample 50; 0.2 s before = samples 30..49
    rng = np.random.default_rng(4)
    e = rng.normal(scale=0.01, size=100)
    e[60] = 0.3                                # the peak after the step
    e[70:] = 0.0
    status = np.zeros(100, np.uint32)
    status[[3, 4, 55]] = SAT_MASK & -SAT_MASK
    m = CL.linear_metrics(s, fake_res(e, status), 0)
    pre = float(np.mean(e[30:50]))
    ed = e[50:] - pre
    assert m["max_track_err"] == float(np.max(np.abs(e[:50])))
    assert m["rms_track_err"] == pytest.approx(math.sqrt(float(np.mean(e[:50] ** 2))), rel=1e-14)
    assert m["peak_dist_err"] == float(np.max(np.abs(ed)))
    assert m["X_R_meas"] == pytest.approx(20.0 * 0.05 / (0.01 * float(np.sum(ed))), rel=1e-12)
    last = max(i for i in range(50) if abs(ed[i]) > 0.05 * m["peak_dist_err"])
    assert m["t_recovery"] == pytest.approx((last + 1) * 0.01, rel=1e-15)
    assert m["time_in_sat"] == pytest.approx(0.03, rel=1e-15)


def test_linear_metrics_zero_area_and_no_lead_in():
    s = CL.Setup(dist_time=0.05)              # 5 samples before the step, all inside the 0.2 s lead-in
    e = np.zeros(20)
    e[:5] = 0.1                                # the mean of the lead-in is removed: ed = -0.1 ... then 0
    e[5:] = 0.1
    m = CL.linear_metrics(s, fake_res(e, np.zeros(20)), 0)
    assert m["X_R_meas"] == math.inf and m["peak_dist_err"] == 0.0 and m["t_recovery"] == 0.0


@pytest.fixture
def lin():
    s = CL.Setup()
    cases = [("s2", CL.config_for(s, "scheme2", True), False), ("s3 inv", CL.config_for(s, "scheme3", True), True)]
    return s, cases, CL.run_linear(s, cases)


def test_run_linear_feedforward_of_the_known_load_only_with_the_inverse_model(lin):
    s, cases, r = lin
    pos = r["pos"]
    log = r["log"]
    assert r["t"].tolist() == (np.arange(320) * 0.01).tolist()
    np.testing.assert_array_equal(log.pos_d[:, 0, 0], pos)
    np.testing.assert_allclose(log.v_ff[:, 1, 0] - log.v_ff[:, 0, 0], 20.0 * 0.02 * np.sin(pos), rtol=0, atol=1e-12)


def test_run_linear_integrators_end_at_the_load_and_disturbance_voltage(lin):
    """At rest after the move the loop holds θ = 2 rad against the known load 0.02 sin θ N m and
    the 0.05 N m step: the applied voltage ends at (R_a/k_t)(d + load sin θ) = 20 (0.05 + 0.02 sin 2)
    (the inverse-model copy holds the same total, part of it as feedforward)."""
    s, cases, r = lin
    log = r["log"]
    want = 20.0 * (0.05 + 0.02 * math.sin(2.0))
    for b in range(2):
        assert float(np.mean(log.u_applied[-30:, b, 0])) == pytest.approx(want, abs=5e-3)
    before = 20.0 * 0.02 * math.sin(2.0)          # before the step at 1.6 s: the load alone
    assert float(np.mean(log.u_applied[140:160, 0, 0])) == pytest.approx(before, abs=5e-3)


def test_disturbance_run_at_rest_measures_the_design_X_R():
    s = CL.Setup(encoder_cpr=None, dac=None)
    cases = [("s2", CL.config_for(s, "scheme2", False), False), ("s3", CL.config_for(s, "scheme3", False), False)]
    out = CL.disturbance_run(s, cases, duration=6.0)
    # X_R_meas = V_d / (T Σ e) is exact for the discrete loop (docs/theory.md §2); without
    # quantisation the only difference is the truncation of the response at 6 s
    assert out[0]["X_R_meas"] == pytest.approx(20.0 ** 2 / 9.9, rel=1e-3)
    assert out[1]["X_R_meas"] == pytest.approx(20.0 ** 2 * 2.0 / 9.9, rel=1e-3)
    assert out[0]["u"].shape == (600,) and float(out[0]["u"][-1]) == pytest.approx(1.0, abs=1e-6)
    assert float(np.max(np.abs(out[0]["u"][:20]))) == 0.0          # nothing before t_d = 0.2 s


# --- the plots, read back from the figure (captured at plt.close) -----------------------------

@pytest.fixture
def figures(monkeypatch):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    got = []
    real = plt.close

    def close(fig=None):
        got.append(fig)
        real(fig)

    monkeypatch.setattr(plt, "close", close)
    return got


def png_size(path) -> tuple[int, int]:
    """Width and height [px] from a PNG's IHDR chunk."""
    b = open(path, "rb").read(24)
    assert b[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(b[16:20], "big"), int.from_bytes(b[20:24], "big")


def labelled(a):
    return {ln.get_label(): ln for ln in a.get_lines() if not ln.get_label().startswith("_")}


def grid_on(a, alpha=0.3):
    g = a.xaxis.get_gridlines()[0]
    return g.get_visible() and g.get_alpha() == alpha


def fake_demo_log(names, N=50, T=0.01):
    rng = np.random.default_rng(7)
    B_ = len(names)
    return SimpleNamespace(t=np.arange(N) * T, pos=rng.normal(size=(N, B_, 1)), pos_d=rng.normal(size=(N, B_, 1)),
                           u_applied=rng.normal(size=(N, B_, 1)))


def test_demo_plot_panels_lines_and_labels(figures, tmp_path):
    names = ["scheme1", "pi", "scheme2", "pid", "scheme3", "pidd2"]
    log = fake_demo_log(names)
    s = D.DemoSetup()
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")              # the figure is drawn without a warning
        D.plot_demo(log, names, s, str(tmp_path / "d.png"))
    (fig,) = figures
    ax = np.array(fig.axes).reshape(3, 2)
    assert png_size(tmp_path / "d.png") == (1300, 1000)
    for b, n in enumerate(names):
        col = 0 if n in ("scheme1", "pi") else 1
        for r, y in enumerate((log.pos[:, b, 0], (log.pos_d - log.pos)[:, b, 0], log.u_applied[:, b, 0])):
            ln = labelled(ax[r, col])[n]
            np.testing.assert_array_equal(ln.get_xdata(), log.t)
            np.testing.assert_array_equal(ln.get_ydata(), y)
            assert ln.get_linestyle() == ("-" if n.startswith("scheme") else "--")
            assert n not in labelled(ax[r, 1 - col])
    for col in (0, 1):
        ref = labelled(ax[0, col])["reference"]
        np.testing.assert_array_equal(ref.get_ydata(), log.pos_d[:, 0, 0])
        assert ref.get_linestyle() == ":"
        assert ax[2, col].get_xlabel() == "time [s]"
        for r, unit in enumerate(("motor position [rad]", "error [rad]", "applied voltage [V]")):
            assert ax[r, col].get_ylabel() == unit
            a = ax[r, col]
            v = labelled(a)["disturbance 0.05 N m"]
            assert v.get_xdata()[0] == 2.5 and v.get_linestyle() == ":" and v.get_linewidth() == 0.7
            assert grid_on(a) and a.get_legend() is not None
            assert a.get_legend().get_texts()[0].get_fontsize() == 7
    assert ax[0, 0].get_title() == "scheme 1 / PI (omega_n limited to 1/(2 zeta T_m))"
    assert ax[0, 1].get_title() == "schemes 2, 3 / PID, PIDD2"
    assert ax[1, 1].get_ylim() == (-0.2, 0.2)
    assert ax[1, 1].get_title() == "error, axis clipped to ±0.2 rad (the step itself is off scale)"
    assert fig.get_suptitle() == ("single joint k_m=9.9 rad/(V s), T_m=0.1 s, T=0.01 s: step at 0.1 s, "
                                        "disturbance 0.05 N m at 2.5 s (dashed: equivalent regulators)")


def test_linear_plot_panels(figures, tmp_path):
    from ijc_rt.studies.compare import _plot_linear
    s = CL.Setup()
    labels = [c[0] for c in CL.CONTROLLERS]
    N, B_ = 40, len(labels)
    rng = np.random.default_rng(8)
    log = SimpleNamespace(err=rng.normal(size=(N, B_, 1)), u_applied=rng.normal(size=(N, B_, 1)))
    t = np.arange(N) * 0.01
    _plot_linear({"log": log, "t": t, "labels": labels}, str(tmp_path / "l.png"), s)
    (fig,) = figures
    ax = np.array(fig.axes).reshape(2, 2)
    assert png_size(tmp_path / "l.png") == (1300, 800)
    for b, lab in enumerate(labels):
        ls = "-" if b < 6 else "--"
        top = ax[0, 0 if b < 3 else 1]
        for a, y in ((top, log.err[:, b, 0]), (ax[1, 0], log.err[:, b, 0]), (ax[1, 1], log.u_applied[:, b, 0])):
            ln = labelled(a)[lab]
            np.testing.assert_array_equal(ln.get_xdata(), t)
            np.testing.assert_array_equal(ln.get_ydata(), y)
            assert ln.get_linestyle() == ls
        assert lab not in labelled(ax[0, 1 if b < 3 else 0])
    assert ax[0, 0].get_title() == "regulation (no feedforward)"
    assert ax[0, 1].get_title() == "tracking (feedforward), axis clipped to ±0.05 rad"
    assert ax[0, 1].get_ylim() == (-0.05, 0.05)
    assert ax[1, 0].get_xlim() == pytest.approx((1.5, 3.2), abs=1e-12) and ax[1, 0].get_ylim() == (-0.15, 0.15)
    assert ax[1, 0].get_title() == "disturbance response (step 0.05 N m at 1.6 s), axis clipped to ±0.15 rad"
    assert ax[1, 1].get_title() == "applied voltage" and ax[1, 1].get_ylabel() == "voltage [V]"
    for a in ax.ravel():
        v = labelled(a)["disturbance 0.05 N m"]
        assert v.get_xdata()[0] == 1.6 and v.get_linestyle() == ":" and v.get_linewidth() == 0.7
        assert v.get_color() == "grey"
        assert grid_on(a) and a.get_xlabel() == "t [s]"
        leg = a.get_legend()
        assert leg.get_texts()[0].get_fontsize() == 6 and leg._ncols == 2     # (matplotlib keeps ncol there)
    for a in (ax[0, 0], ax[0, 1], ax[1, 0]):
        assert a.get_ylabel() == "error [rad]"


def fake_sat():
    from ijc_rt.studies.compare_saturation import LIMITS
    N = 30
    keys = [(k, lim) for k in (1, 2, 3) for lim in LIMITS[k]]
    rng = np.random.default_rng(9)
    rows = [{"scheme": k, "limit": lim, "value": 1.23456 + i} for i, (k, lim) in enumerate(keys)]
    return {"rows": rows, "t": np.arange(N) * 0.01, "err": rng.normal(size=(N, len(rows))),
            "err0": rng.normal(size=(N, 3)), "sat_on": [rng.random(N) < 0.3 for _ in rows]}


def test_saturation_plot_one_panel_per_case(figures, tmp_path):
    from ijc_rt.studies.compare_saturation import LIMIT_UNIT, plot_saturation
    sat = fake_sat()
    plot_saturation(sat, str(tmp_path / "s.png"))
    (fig,) = figures
    n = len(sat["rows"])
    assert len(fig.axes) == n == 6
    assert png_size(tmp_path / "s.png") == (1000, 1200)
    for b, (a, d) in enumerate(zip(fig.axes, sat["rows"])):
        lab = f"scheme {d['scheme']}, {d['limit']} ±{d['value']:.3g} {LIMIT_UNIT[d['limit']]}"
        lines = labelled(a)
        np.testing.assert_array_equal(lines[lab].get_xdata(), sat["t"])
        np.testing.assert_array_equal(lines[lab].get_ydata(), sat["err"][:, b])
        un = lines["unsaturated"]
        np.testing.assert_array_equal(un.get_xdata(), sat["t"])
        np.testing.assert_array_equal(un.get_ydata(), sat["err0"][:, d["scheme"] - 1])
        assert un.get_linestyle() == "--"
        (shade,) = a.collections
        assert shade.get_label() == "limit acts" and shade.get_alpha() == 0.15
        # the shaded spans are the samples where the limit acts, from 0 to 1 of the axis height
        ys = np.concatenate([p.vertices[:, 1] for p in shade.get_paths()])
        assert set(np.round(ys, 12)) <= {0.0, 1.0} and len(shade.get_paths()) >= 1
        assert a.get_ylabel() == "e [rad]" and grid_on(a)
        leg = a.get_legend()
        assert leg.get_texts()[0].get_fontsize() == 7 and leg._loc == 1            # 'upper right'
        assert a.get_shared_x_axes().joined(a, fig.axes[0])
    assert fig.axes[-1].get_xlabel() == "t [s]" and fig.axes[1].get_xlabel() == ""


def test_arm_plot_one_line_per_controller_and_joint(figures, tmp_path):
    from firmware_sim.stanford import stanford_drives
    from ijc_rt.studies.compare_arm import plot_arm
    N = 20
    rng = np.random.default_rng(10)
    log = SimpleNamespace(t=np.arange(N) * 0.01, pos=rng.normal(size=(N, 10, 3)), pos_d=rng.normal(size=(N, 10, 3)))
    plot_arm(log, str(tmp_path / "a.png"))
    (fig,) = figures
    assert png_size(tmp_path / "a.png") == (1100, 900)
    gear = np.asarray(stanford_drives().gear, float)
    err = (log.pos_d - log.pos) / gear
    for j, (a, u) in enumerate(zip(fig.axes, ("rad", "rad", "m"))):
        assert a.get_ylabel() == f"joint {j + 1} error [{u}]" and grid_on(a)
        for i, (lab, *_r) in enumerate(CL.CONTROLLERS):
            ln = labelled(a)[lab]
            np.testing.assert_array_equal(ln.get_ydata(), err[:, i, j])
            assert ln.get_linestyle() == ("-" if i < 6 else "--")
        assert labelled(a)["10 N m step on joint 2 at 2.5 s"].get_xdata()[0] == 2.5
        assert a.get_shared_x_axes().joined(a, fig.axes[0])
    assert fig.axes[0].get_ylim() == (-0.3, 0.3) and fig.axes[0].get_title() == "joint 1 axis clipped to ±0.3 rad"
    leg = fig.axes[0].get_legend()
    assert leg._ncols == 2 and leg.get_texts()[0].get_fontsize() == 6
    assert fig.axes[1].get_legend() is None and fig.axes[2].get_xlabel() == "t [s]"


# --- adaptive_report -------------------------------------------------------------------------

def joint_errors(r):
    """Joint-side errors (steps, 3) of a run, from its log."""
    g = np.asarray(r.scenario.drives.gear, float)
    return (r.log.pos_d - r.log.pos)[:, 0, :] / g


@pytest.mark.parametrize("exp", ["5.2", "5.3", "5.4.1"])
def test_experiment_table_prints_each_runs_errors_on_the_thesis_window(exp):
    from ijc_rt.studies import adaptive_report as AR
    from ijc_rt.studies import thesis_runs as R
    from ijc_rt.studies.thesis_claims import LEARN_WINDOW, RECOVERY_WINDOW
    tab, res = AR.experiment_table(exp)
    _, t0, t1 = AR.WINDOW[exp]
    what = {"5.2": "learning time", "5.3": "recovery time j2", "5.4.1": "learning time j3 (0.2-0.4 s)"}[exp]
    assert tab.splitlines()[0] == ("| controller | max e1 | rms e1 | max e2 | rms e2 | max e3 | rms e3 | "
                                   f"gripper max [m] | {what} [s] | faults |")
    rows = table_rows(tab)
    want_keys = list(AR.VARIANTS[exp]) + (list(R.LEARNED_PERTURBATION) if exp == "5.4.1" else [])
    assert list(res) == want_keys and [r[0] for r in rows] == [R.LABELS[v] for v in want_keys]
    for row, (v, r) in zip(rows, res.items()):
        e = joint_errors(r)
        k0, k1 = int(round(t0 / r.scenario.T)), int(round(t1 / r.scenario.T))
        w = e[k0:k1 + 1]
        cells = []
        for j in range(3):
            cells += [format(float(np.max(np.abs(w[:, j]))), ".3g"), format(float(np.sqrt(np.mean(w[:, j] ** 2))), ".3g")]
        assert row[1:7] == cells, v
        E = R.errors(r)
        if exp == "5.4.1":
            lt = E.learning_time(*LEARN_WINDOW[exp]) if v != "fixed" else float("nan")
            assert row[8] == format(lt, ".3g")
            assert row[7] == "nan"                                     # a joint-space path: no gripper error
        elif exp == "5.3":
            assert row[8] == format(E.recovery(*RECOVERY_WINDOW)[0], ".3g")
        else:
            assert row[8] == "nan"
        if r.scenario.cartesian:
            assert row[7] == format(R.gripper_max(r, t0), ".3g")
        assert row[9] == str(R.faults(r))


def test_claims_table_cells_and_the_reason_of_a_no_verdict():
    from ijc_rt.studies import adaptive_report as AR
    from ijc_rt.studies.thesis_claims import Claim
    cs = [Claim("k1", "Fig. 1", "it holds", "a < b", "a = 1", True),
          Claim("k2", "§2", "it also holds", "c < d", "tie", None, reason="a tie")]
    assert AR.claims_table(cs).splitlines() == [
        "| claim | the source says | where | criterion (measured) | measured | verdict |",
        "|---|---|---|---|---|---|",
        "| k1 | it holds | Fig. 1 | a < b | a = 1 | **confirmed** |",
        "| k2 | it also holds | §2 | c < d | tie | **no verdict** (a tie) |"]


def test_lines_5_2_rows_from_the_runs_of_each_path():
    from ijc_rt.studies import adaptive_report as AR
    from ijc_rt.studies import thesis_runs as R
    from ijc_rt.studies.thesis_claims import c_5_2_best
    tab = AR.lines_5_2()
    assert tab.splitlines()[0] == "| 5.2 path | min q3 [m] | max abs(q̇2) [rad/s] | max abs(e) controls 1 / 2 / 3 | verdict |"
    rows = table_rows(tab)
    paths = (("the thesis line (0.17 m from the axis)", None),) + tuple((lab, ov) for lab, ov in AR.LINES_5_2)
    assert [r[0] for r in rows] == [p[0] for p in paths]
    for row, (_, ov) in zip(rows, paths):
        r = R.run("5.2", "control2", ov)
        q, t = r.built.q_d, r.log.t
        assert row[1] == format(float(q[:, 2].min()), ".3g")
        assert row[2] == format(float(np.abs(np.gradient(q[:, 1], t)).max()), ".3g")
        c = c_5_2_best(ov)
        assert row[3:] == [c.measured, c.verdict]


def test_structural_table_symbols_numbers_and_the_bus_rows(monkeypatch):
    """The table's logic on stand-in claims: ✓/✗/– per verdict, n/a where a claim's runs do not
    exist with a bus alternative, the 5.2 joint-1 errors of controls 1/2/3 in mrad."""
    from ijc_rt.studies import adaptive_report as AR
    from ijc_rt.studies.thesis_claims import Claim

    def claim(key, ok, scale):
        mx = {c: [scale * (i + 1) * 1e-3, 9.0, 9.0] for i, c in enumerate(("control1", "control2", "control3"))}
        return Claim(key, "", "", "", "", ok, values={"max": mx})

    def all_claims(ov=None):
        assert ov == {"x": 1}
        return [claim("5.2-best", False, 2.0), claim("other", None, 2.0)]

    class Runs:
        def __init__(self, override, bus):
            assert override is None
            self.bus = bus

    def f1(src):
        return claim("5.2-best", src.bus == "delay", 3.0)

    def f2(src):
        raise KeyError("runA")

    monkeypatch.setattr(AR, "all_claims", all_claims)
    monkeypatch.setattr(AR, "Runs", Runs)
    monkeypatch.setattr(AR, "CLAIMS", (f1, f2))
    base = [claim("5.2-best", True, 1.0), claim("other", False, 1.0)]
    tab = AR.structural(base, cases=(("case x", {"x": 1}),))
    assert tab.splitlines() == [
        "| case | override (merged over every file and variant) | 5.2 max abs(e1) controls 1 / 2 / 3 [mrad] | 5.2-best | other |",
        "|---|---|---|---|---|",
        "| the files as shipped | - | 1 / 2 / 3 | ✓ | ✗ |",
        "| case x | `{'x': 1}` | 2 / 4 / 6 | ✗ | – |",
        "| bus signals one sample late (servo-side, no scenario key) | - | 3 / 6 / 9 | ✓ | n/a |",
        "| bus signals + 1 quantum rms noise (servo-side, no scenario key) | - | 3 / 6 / 9 | ✗ | n/a |"]


def test_lambda_table_cells_from_the_sweep_rows(monkeypatch, tmp_path):
    """5.4.1 reads the joint-3 error, the others the gripper error, both in mm; a missing cell is nan;
    rows sorted by λ; error rows left out; the sweep runs in one process into ``out``."""
    import ijc_rt.sweep as SW
    from ijc_rt.studies import adaptive_report as AR
    calls = []
    monkeypatch.setattr(SW, "load_spec", lambda name: ("spec", name))
    monkeypatch.setattr(SW, "run_sweep", lambda spec, out, **kw: calls.append((spec, out, kw)))

    def row(exp, model, lam, v, status="ok"):
        return {"experiment": exp, "controller.adaptive.model": model, "controller.adaptive.lam": lam,
                "max_err_j3": v, "cart_max_err": 10 * v, "status": status}

    rows = [row("5.2", 1, 0.99, 0.001), row("5.4.1", 2, 0.99, 0.002), row("5.3", 3, 0.9, 0.003),
            row("5.2", 2, 0.9, 5.0, status="error")]
    monkeypatch.setattr(SW, "load_results", lambda out: SimpleNamespace(to_pylist=lambda: rows))
    text = AR.lambda_table(str(tmp_path / "lt"))
    assert calls == [(("spec", "lambda_table"), str(tmp_path / "lt"), {"workers": 1, "progress": False})]
    lines = text.splitlines()
    assert lines[0] == ("| λ | 5.2 control 1 | 5.2 control 2 | 5.2 control 3 | 5.3 control 1 | 5.3 control 2 | "
                        "5.3 control 3 | 5.4.1 control 1 | 5.4.1 control 2 | 5.4.1 control 3 |")
    assert lines[2:] == ["| 0.9 | nan | nan | nan | nan | nan | 30 | nan | nan | nan |",
                         "| 0.99 | 10 | nan | nan | nan | nan | nan | nan | 2 | nan |"]


def test_lambda_table_without_the_sweep_engine_names_the_extra(monkeypatch):
    import sys
    from ijc_rt.studies import adaptive_report as AR
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    assert AR.lambda_table("unused") == "(the λ table needs the sweep engine: pip install 'ijc_rt[sweep]')"


# --- the report texts: every sentence pinned (tests/data/*_skeleton.md), the measured parts stand-ins

DATA = __import__("pathlib").Path(__file__).resolve().parent / "data"


def fake_compare(monkeypatch, calls):
    from ijc_rt.studies import compare as C
    res = {"labels": ["x"]}

    def setup_only(s):                          # every study gets the default study setup
        assert s == CL.Setup()
        return s

    monkeypatch.setattr(C, "linear_study", lambda s: setup_only(s) and ("<linear table>", {"res": res, "rows": "LIN"}))
    monkeypatch.setattr(C, "effects", lambda s: setup_only(s) and {k: f"<{k} table>" for k in
                                                                   ("saturation", "sample_period", "quantisation",
                                                                    "max_omega")})
    monkeypatch.setattr(C, "arm_study", lambda progress: calls.append(("arm", progress)) or ("<arm table>", "ARM", "ARMLOG"))
    paper = {"rec": {"gain": 4.0, "ta_fraction": 0.5, "table": "<recovery table>"}, "rec_sweep": "<T_A sweep table>",
             "ideal": {"table": "<ideal table>"}, "sat": {"table": "<saturation study table>"}}
    monkeypatch.setattr(C, "paper_studies", lambda s: setup_only(s) and paper)
    monkeypatch.setattr(C, "all_claims", lambda *a: calls.append(("claims", a)) or ["CLAIMS"])
    monkeypatch.setattr(C, "claims_table", lambda cl: calls.append(("table", cl)) or "<claims table>")
    monkeypatch.setattr(C, "model_gap_sensitivity", lambda: ("<gap table>", []))
    monkeypatch.setattr(C, "_plot_linear", lambda r, p, s: calls.append(("linear.png", r is res, p)))
    monkeypatch.setattr(C, "plot_saturation", lambda sat, p: calls.append(("saturation.png", sat is paper["sat"], p)))
    monkeypatch.setattr(C, "plot_arm", lambda log, p: calls.append(("arm.png", log, p)))
    return C


def test_compare_report_text_is_the_pinned_one(monkeypatch, tmp_path):
    calls = []
    C = fake_compare(monkeypatch, calls)
    text = C.run_compare(str(tmp_path / "c"), plots=True, progress=True)
    assert calls.pop(0) == ("arm", True)
    assert text == (DATA / "compare_report_skeleton.md").read_text(encoding="utf-8")
    assert (tmp_path / "c" / "report.md").read_text(encoding="utf-8") == text
    assert calls[0][1][0]["rows"] == "LIN"                        # the linear study's data, as returned
    assert calls == [("claims", (calls[0][1][0], {"gain": 4.0, "ta_fraction": 0.5, "table": "<recovery table>"},
                                 {"table": "<ideal table>"}, {"table": "<saturation study table>"}, "ARM")),
                     ("table", ["CLAIMS"]),
                     ("linear.png", True, str(tmp_path / "c" / "linear.png")),
                     ("saturation.png", True, str(tmp_path / "c" / "saturation.png")),
                     ("arm.png", "ARMLOG", str(tmp_path / "c" / "arm.png"))]


def test_compare_report_without_the_arm_or_plots(monkeypatch, tmp_path):
    calls = []
    C = fake_compare(monkeypatch, calls)
    monkeypatch.setattr(C, "arm_study", lambda progress: pytest.fail("the arm study ran"))
    text = C.run_compare(str(tmp_path), plots=False, arm=False)
    full = (DATA / "compare_report_skeleton.md").read_text(encoding="utf-8")
    assert "![" not in text and "(skipped)" in text and "Sensitivity: the gap" not in text
    assert text == full.split("\n### Sensitivity: the gap")[0].replace("<arm table>", "(skipped)").replace(
        "\n![linear](linear.png)\n", "").replace("\n![saturation](saturation.png)\n", "").replace(
        "\n![arm](arm.png)\n", "")
    assert calls[0][1][-1] is None                               # the claims get no arm data


def fake_adaptive(monkeypatch, calls):
    from ijc_rt.studies import adaptive_report as AR
    monkeypatch.setattr(AR, "experiment_table", lambda exp: (f"<table {exp}>", {"run": exp}))
    monkeypatch.setattr(AR, "plot_experiment", lambda exp, res, p: calls.append(("plot", exp, res, p)))
    monkeypatch.setattr(AR, "all_claims", lambda: ["BASE"])
    monkeypatch.setattr(AR, "claims_table", lambda cl: calls.append(("claims", cl)) or "<claims table>")
    monkeypatch.setattr(AR.CM, "section", lambda out, plots, plot_dir: calls.append(("map", out, plots, plot_dir))
                        or "<claim map section>")
    monkeypatch.setattr(AR, "structural", lambda base: calls.append(("structural", base)) or "<structural table>")
    monkeypatch.setattr(AR, "lines_5_2", lambda: "<lines table>")
    monkeypatch.setattr(AR, "lambda_table", lambda out: calls.append(("lambda", out)) or "<lambda table>")
    return AR


def test_adaptive_report_text_is_the_pinned_one(monkeypatch, tmp_path):
    calls = []
    AR = fake_adaptive(monkeypatch, calls)
    out = str(tmp_path / "a")
    text = AR.run_report(out, plots=True)
    assert text == (DATA / "adaptive_report_skeleton.md").read_text(encoding="utf-8").replace("OUTDIR", out)
    assert (tmp_path / "a" / "report.md").read_text(encoding="utf-8") == text
    assert calls == ([("plot", e, {"run": e}, f"{out}/exp_{e}.png") for e in ("5.2", "5.3", "5.4.1", "5.4.2")]
                     + [("claims", ["BASE"]), ("map", f"{out}/claim_map", True, out), ("structural", ["BASE"]),
                        ("lambda", f"{out}/lambda_table")])


def test_adaptive_report_quick_leaves_out_the_map_and_the_sensitivities(monkeypatch, tmp_path):
    calls = []
    AR = fake_adaptive(monkeypatch, calls)
    text = AR.run_report(str(tmp_path), plots=False, quick=True)
    full = (DATA / "adaptive_report_skeleton.md").read_text(encoding="utf-8")
    want = full.split("## Where the claims hold")[0]
    for e in ("5.2", "5.3", "5.4.1", "5.4.2"):
        want = want.replace(f"![{e}](exp_{e}.png)\n\n", "")
    assert text == want
    assert calls == [("claims", ["BASE"])]


# --- demo: the run's own set-up --------------------------------------------------------------

def test_demo_designs_on_the_setup_drive():
    for _, _, g in D.demo_configs(D.DemoSetup()):
        assert (g.drive.k_m, g.drive.T_m) == (9.9, 0.1)


def test_demo_starts_at_rest_and_the_disturbance_acts_from_its_sample():
    """The servos are reset at the plant's rest position: nothing moves or is commanded before the
    step at sample 10.  Without quantisation, the run with the disturbance leaves the one without it
    at sample 251: the step torque acts on [t_250, t_251) first (k_dist = 250)."""
    ideal = dict(encoder_cpr=None, dac=None, duration=3.0)
    rows, log, _ = D.run_demo(D.DemoSetup(**ideal))
    assert np.all(log.pos[:11] == 0.0) and np.all(log.u_applied[:10] == 0.0)
    _, log0, _ = D.run_demo(D.DemoSetup(dist=0.0, **ideal))
    differs = np.nonzero(np.any(log.pos[:, :, 0] != log0.pos[:, :, 0], axis=1))[0]
    assert differs[0] == 251


def test_demo_voltages_are_dac_levels_and_positions_encoder_counts():
    """The default sensors are in the loop: every applied voltage is a multiple of the 12-bit DAC's
    LSB (20 V / 4096)."""
    s = D.DemoSetup(duration=3.0)
    _, log, _ = D.run_demo(s)
    q = log.u_applied / s.dac.lsb
    np.testing.assert_allclose(q, np.round(q), rtol=0, atol=1e-9)
    assert len(np.unique(log.u_applied)) > 20                       # and it is not stuck at one level


# --- compare_arm -----------------------------------------------------------------------------

def test_arm_build_options_reach_the_scenario():
    from ijc_rt.studies import compare_arm as CA
    b = CA._build("scheme3", True, True, T=0.005, omega_n=30.0, accel_gain=0.5, check="off")
    c = b.scenario.controller
    assert c.sampled_check == "off" and c.ff == "decentralized" and c.computed_torque == "full"
    assert b.scenario.T == 0.005 and b.scenario.substep == 0.0025 and b.scenario.duration == 4.0
    np.testing.assert_array_equal(c.omega_n, [30.0] * 3)
    np.testing.assert_array_equal(c.svf_wn, [min(7.5 * 30.0, 0.9 * math.pi / 0.005)] * 3)
    np.testing.assert_array_equal(c.accel_gain, [0.5] * 3)
    (d,) = b.scenario.disturbances
    assert (d.joint, d.time, d.torque, d.until) == (1, 2.5, 10.0, math.inf)
    b1 = CA._build("pi", False, False)
    assert b1.scenario.controller.sampled_check == "warn" and b1.scenario.controller.ff == "none"
    assert np.all(b1.scenario.controller.omega_n <= 20.0)


def test_arm_run_asks_the_rig_for_its_progress_bar_only_when_asked(monkeypatch):
    """(The rig draws the bar only past 1 s of wall time: the label handed to it is checked.)"""
    from ijc_rt.studies import compare_arm as CA
    seen = []
    real = CA.run_loop
    monkeypatch.setattr(CA, "run_loop", lambda *a, **kw: seen.append(kw["progress"]) or real(*a, **kw))
    b = CA._build("scheme2", True, False)
    CA._run([b], progress=True)
    CA._run([b])
    assert seen == ["arm study", False]


def test_arm_study_table_and_joint_2_X_R_from_the_log():
    from ijc_rt.studies import compare_arm as CA
    tab, data, log = CA.arm_study()
    assert tab.splitlines()[0] == ("| controller | max e1 [rad] | max e2 [rad] | max e3 [m] | gripper [m] | X_R j2 pred | "
                                   "X_R j2 meas | peak dist err j2 [rad] | t_sat [s] |")
    rows = table_rows(tab)
    gear = np.asarray(__import__("firmware_sim.stanford", fromlist=["x"]).stanford_drives().gear, float)
    err = (log.pos_d - log.pos) / gear
    T = float(log.t[1] - log.t[0])
    kd = int(round(2.5 / T))
    from firmware_sim.stanford import stanford_drives
    dr = stanford_drives(R_a=1.0)                                    # the thesis files' R_a (thesis_5_2.toml)
    V = float(np.broadcast_to(dr.R_a, (3,))[1] / np.broadcast_to(dr.K_t, (3,))[1]) * 10.0 / gear[1]  # (R_a/K_t) τ/n
    for i, ((lab, *_r), row) in enumerate(zip(CL.CONTROLLERS, rows)):
        d = data[lab]
        e = err[:, i, :]
        pre = float(np.mean(e[kd - 20:kd, 1]))
        ed = (e[kd:, 1] - pre) * gear[1]
        assert d["X_R2_meas"] == pytest.approx(V / abs(T * float(np.sum(ed))), rel=1e-12)
        assert d["peak_dist_err2"] == pytest.approx(float(np.max(np.abs(ed))) / gear[1], rel=1e-12)
        assert d["max_err"] == pytest.approx(np.max(np.abs(e[:kd]), axis=0).tolist(), rel=1e-15)
        assert row == [lab] + [g4(x) for x in d["max_err"]] + [g4(d["gripper_err"]), g4(d["X_R2_pred"]),
                                                               g4(d["X_R2_meas"]), g4(d["peak_dist_err2"]), g4(d["t_sat"])]


def test_model_gap_sensitivity_rows():
    from ijc_rt.studies import compare_arm as CA
    tab, out = CA.model_gap_sensitivity(((0.01, 20.0, 0.25),))
    (d,) = out
    assert set(d) == {"T", "omega_n", "accel_gain", "ff", "ct", "ratio", "min_damping"}
    assert (d["T"], d["omega_n"], d["accel_gain"]) == (0.01, 20.0, 0.25) and d["ratio"] == d["ff"] / d["ct"]
    assert tab.splitlines()[0] == ("| T [ms] | ω_n [rad/s] | k_m K_A k_TA | least discrete ζ (3 joints) | "
                                   "gripper err S3 + ff [m] | gripper err S3 + ff + inverse model [m] | ratio |")
    assert table_rows(tab) == [["10", "20", "0.25", g4(d["min_damping"]), g4(d["ff"]), g4(d["ct"]), g4(d["ratio"])]]


# --- adaptive_report: the experiment plot ----------------------------------------------------

def test_experiment_plot_errors_estimates_and_b0(figures, tmp_path):
    from ijc_rt.studies import adaptive_report as AR
    from ijc_rt.studies import thesis_runs as R
    res = {v: R.run("5.2", v) for v in ("fixed", "control1")}
    AR.plot_experiment("5.2", res, str(tmp_path / "e.png"))
    (fig,) = figures
    ax = fig.axes
    assert len(ax) == 5 and png_size(tmp_path / "e.png") == (1000, 1300)
    for i, (v, r) in enumerate(res.items()):
        e = joint_errors(r)
        for j in range(3):
            ln = labelled(ax[j])[R.LABELS[v]]
            np.testing.assert_array_equal(ln.get_ydata(), e[:, j])
            assert ln.get_color() == f"C{i}"
    assert [a.get_ylabel() for a in ax[:3]] == ["joint 1 error [rad]", "joint 2 error [rad]", "joint 3 error [m]"]
    assert ax[3].get_ylabel() == "$\\hat b_0$, joint 2 [rad/(s V)]"          # 5.2 has no identified joint: 2
    assert ax[4].get_ylabel() == "joint 2 estimates / final value [-]" and ax[4].get_ylim() == (-1.0, 3.0)
    r1 = res["control1"]
    b0 = labelled(ax[3])
    assert "fixed scheme 3" not in b0                              # a fixed-gain run has no estimate
    np.testing.assert_array_equal(b0["control 1"].get_ydata(), r1.log.extra["b0_est"][:, 0, 1])
    assert b0["control 1"].get_color() == "C1"
    th = r1.log.extra["theta_j2"]
    rel = th / np.where(np.abs(th[-1]) > 1e-12, th[-1], 1.0)
    est = [ln for ln in ax[4].get_lines() if ln.get_color() == "C1"]
    assert len(est) == th.shape[1]
    for k, ln in enumerate(est):
        np.testing.assert_array_equal(ln.get_ydata(), rel[:, k])
        assert ln.get_linewidth() == 0.7 and ln.get_alpha() == 0.8
    assert est[0].get_label() == f"control 1 ({th.shape[1]} estimates)" and est[1].get_label().startswith("_")
    assert ax[0].get_title() == "thesis experiment 5.2" and ax[4].get_xlabel() == "t [s]"


# --- compare_ideal ---------------------------------------------------------------------------

def test_ideal_setup_and_config():
    from ijc_rt.studies import compare_ideal as CI
    s = CI.ideal_setup(0.002, duration=2.0)
    assert (s.T, s.load, s.dist, s.encoder_cpr, s.dac, s.duration, s.dist_time) == (0.002, 0.0, 0.0, None, None, 2.0, 2.0)
    assert s.svf_wn == 0.9 * math.pi / 0.002
    assert CI.ideal_setup(0.01).duration == 1.6
    for v in ("tach", "svf"):                 # scheme 1 has no velocity loop to feed: its config as designed
        assert CI.ideal_config(s, 1, True, v) == CL.config_for(s, "scheme1", True)
    assert CL.config_for(s, "scheme1", True).vel_source != "tach"
    for k in (2, 3):
        c = CI.ideal_config(s, k, False, "svf")
        assert c.vel_source == "svf" and c.ff_mode == "none" and CI.ideal_config(s, k, True).vel_source == "tach"


def test_ideal_tracking_study_numbers_from_independent_runs_and_its_table():
    import dataclasses
    from ijc_rt.studies import compare_ideal as CI
    periods = (0.01, 0.002)
    got = CI.ideal_tracking_study(periods=periods)
    for i, T in enumerate(periods):
        s = CL.Setup(T=T, load=0.0, dist=0.0, encoder_cpr=None, dac=None, duration=1.6, dist_time=1.6,
                     svf_wn=0.9 * math.pi / T)
        for k in (1, 2, 3):
            cases = [("ff", CL.config_for(s, f"scheme{k}", True), False),
                     ("no ff", CL.config_for(s, f"scheme{k}", False), False),
                     ("ff svf", CL.config_for(s, f"scheme{k}", True), False)]
            if k > 1:
                cases = [(n, dataclasses.replace(c, vel_source=v), f)
                         for (n, c, f), v in zip(cases, ("tach", "tach", "svf"))]
            log = CL.run_linear(s, cases)["log"]
            e = np.max(np.abs(log.err[:, :, 0]), axis=0)
            sat = float(np.count_nonzero(log.status[:, :, 0].astype(np.int64) & 0x7F)) * T
            d = got["data"][k]
            assert (d["ff"][i], d["no_ff"][i], d["ff_svf"][i]) == tuple(float(x) for x in e), (k, T)
            assert d["t_sat"][i] == pytest.approx(sat, abs=1e-12)
            assert d["C"][i] == d["ff"][i] / T
    for k in (1, 2, 3):
        d = got["data"][k]
        assert d["order"] == [pytest.approx(math.log10(d["ff"][0] / d["ff"][1]) / math.log10(5.0), rel=1e-12)]
    lines = got["table"].splitlines()
    assert lines[0] == ("| scheme | T [ms] | max abs(e) no ff [rad] | max abs(e) ff [rad] | ff, SVF velocity [rad] | "
                        "ff / no ff | ff error / T [rad/s] | order vs previous T | t_sat [s] |")
    rows = table_rows(got["table"])
    d1 = got["data"][1]
    assert rows[0] == ["scheme 1", "10", g4(d1["no_ff"][0]), g4(d1["ff"][0]), "(no velocity loop)",
                       g4(d1["ff"][0] / d1["no_ff"][0]), g4(d1["C"][0]), "-", g4(d1["t_sat"][0])]
    d2 = got["data"][2]
    assert rows[3] == ["scheme 2", "2", g4(d2["no_ff"][1]), g4(d2["ff"][1]), g4(d2["ff_svf"][1]),
                       g4(d2["ff"][1] / d2["no_ff"][1]), g4(d2["C"][1]), f"{d2['order'][0]:.3f}", g4(d2["t_sat"][1])]
    assert got["periods"] == list(periods)


# --- compare_linear: linear_study's table and effects ------------------------------------------

def test_linear_study_table_prints_its_data():
    s = CL.Setup()
    tab, data = CL.linear_study(s)
    assert tab.splitlines()[0] == ("| controller | ω_n | X_R pred | X_R meas | T_R pred [s] | recovery (5 %) meas [s] | "
                                   "peak dist err [rad] | max track err [rad] | rms track err [rad] | t_sat [s] | "
                                   "least discrete ζ |")
    for row, (lab, sch, ff, ct) in zip(table_rows(tab), CL.CONTROLLERS):
        d = data["rows"][lab]
        assert (d["scheme"], d["ff"], d["ct"]) == (sch, ff, ct)
        assert row == [lab, f"{CL.gains_for(s, sch).omega_n:g}", g4(d["X_R_pred"]), g4(d["X_R_meas"]),
                       g4(d["T_R_pred"]), g4(d["t_recovery"]), g4(d["peak_dist_err"]), g4(d["max_track_err"]),
                       g4(d["rms_track_err"]), g4(d["time_in_sat"]), g4(d["discrete_damping"])]
    assert data["res"]["labels"] == [c[0] for c in CL.CONTROLLERS]


def test_effects_tables_against_independent_runs(monkeypatch):
    """The four tables of effects(); the largest-ω_n search is stood in by a recorder of the
    design it is handed (the search itself is design.sampled's, tested there)."""
    s = CL.Setup()
    seen = []

    def fake_max(mk, k_m, T_m, min_damping=None):
        c = mk(5.0)                             # feasible for every scheme (scheme 1: below 7.14 rad/s)
        seen.append((c.scheme, c.T, c.svf.wn, c.svf.zeta, c.sat_u, k_m, T_m, min_damping))
        return 12.5 if min_damping is None else 7.5

    monkeypatch.setattr(CL, "max_omega_n", fake_max)
    out = CL.effects(s)
    assert set(out) == {"saturation", "sample_period", "quantisation", "max_omega"}
    # the largest ω_n: each scheme at 10 ms and 1 ms, SVF ω_f = min(7.5 ω_n, 0.9 π/T), no sat_u
    zf = {"scheme1": 0.7, "scheme2": 0.7, "scheme3": 1.5}
    want = [(sch, T, min(7.5 * 5.0, 0.9 * math.pi / T), zf[sch], None, 9.9, 0.1, md)
            for T in (0.01, 0.001) for sch in ("scheme1", "scheme2", "scheme3") for md in (None, 0.3)]
    assert seen == want
    assert table_rows(out["max_omega"])[0] == ["scheme1, T = 10 ms", "12.5", "7.5"]
    assert out["max_omega"].splitlines()[0] == ("| scheme, period | largest stable ω_n [rad/s] | "
                                                "largest ω_n with every mode damped ≥ 0.3 [rad/s] |")
    # saturation: 0.6 V cannot hold the 1.36 V the step needs, 1.5 V can
    sat = table_rows(out["saturation"])
    assert [r[0] for r in sat] == [f"S{k} ff sat {v} {aw}" for v in (0.6, 1.5) for aw in ("clamp", "backcalc", "none")
                                   for k in (2, 3)]
    assert sat[0][2:4] == ["not rejectable: needs 1.36 V > 0.6 V", "-"]
    cases = [("a", CL.config_for(s, "scheme3", True, sat_u=1.5, aw="backcalc"), False)]
    r = CL.run_linear(s, cases)
    m = CL.linear_metrics(s, r, 0)
    on = (r["log"].status[:, 0, 0] & SAT_MASK) != 0
    mv = r["t"] < 1.6
    assert sat[9] == ["S3 ff sat 1.5 backcalc", g4(m["max_track_err"]), g4(m["peak_dist_err"]), g4(m["t_recovery"]),
                      g4(float(on[mv].sum() * 0.01)), g4(float(on[~mv].sum() * 0.01))]
    # sample period: the labels carry the filter, its damping and the gain of scheme 3 only
    sp = table_rows(out["sample_period"])
    assert out["sample_period"].splitlines()[0] == (
        "| case | X_R pred | X_R meas | T_R pred | recovery meas | peak dist err | max track err | t_sat [s] | "
        "acc estimate std at rest [rad/s²] | voltage std at rest [V] |")
    assert [r[0] for r in sp] == [
        "S1 T=0.01 (ω_f 150, ζ_f 0.7, g -, cpr 4096)", "S2 T=0.01 (ω_f 150, ζ_f 0.7, g -, cpr 4096)",
        "S3 T=0.01 (ω_f 150, ζ_f 1.5, g 1.0, cpr 4096)", "S1 T=0.001 (ω_f 1000, ζ_f 0.7, g -, cpr 4096)",
        "S2 T=0.001 (ω_f 1000, ζ_f 0.7, g -, cpr 4096)", "S3 T=0.001 (ω_f 1000, ζ_f 1.5, g 1.0, cpr 4096)",
        "S3 T=0.001 (ω_f 1000, ζ_f 3.0, g 4.0, cpr 4096)", "S3 T=0.001 (ω_f 1000, ζ_f 3.0, g 4.0, cpr None)",
        "S3 T=0.001 (ω_f 300, ζ_f 3.0, g 4.0, cpr 4096)"]
    s2 = CL.Setup(T=0.01)
    dr = CL.disturbance_run(s2, [("S2", CL.config_for(s2, "scheme2", True), False)])[0]
    assert sp[1][2] == g4(dr["X_R_meas"]) and sp[1][4] == g4(dr["t_recovery"])
    # quantisation: the voltage ripple over the last 0.5 s, no inverse model
    q = table_rows(out["quantisation"])
    assert out["quantisation"].splitlines()[0] == "| case | rms track err [rad] | X_R meas | voltage ripple std [V] |"
    assert [r[0] for r in q] == [f"S{k} cpr={c}" for c in (None, 4096, 1024, 256) for k in (2, 3)]
    s3 = CL.Setup(encoder_cpr=256)
    r3 = CL.run_linear(s3, [("S3", CL.config_for(s3, "scheme3", True), False)])
    m3 = CL.linear_metrics(s3, r3, 0)
    dr3 = CL.disturbance_run(s3, [("S3", CL.config_for(s3, "scheme3", True), False)])[0]
    assert q[7] == ["S3 cpr=256", g4(m3["rms_track_err"]), g4(dr3["X_R_meas"]),
                    g4(float(np.std(r3["log"].u_cmd[-50:, 0, 0])))]


# --- compare_recovery -------------------------------------------------------------------------

def test_recovery_study_rows_formulas_and_table():
    from ijc_rt.design.gains import predict
    from ijc_rt.studies import compare_recovery as CR
    got = CR.recovery_study(periods=((0.01, 150.0),))
    d = got["data"][0.01]
    labs = ["scheme 1", "scheme 2", "scheme 3, T_A = T_m", "scheme 3, g = 4, T_A = T_m", "scheme 3, g = 4, T_A = 0.5 T_m"]
    assert list(d) == labs and got["lt"] == labs[-1] and (got["gain"], got["ta_fraction"]) == (4.0, 0.5)
    s2 = CL.Setup(T=0.01, svf_wn=150.0)
    # scheme 1 and 2 rows: the same numbers as their own disturbance run (bit for bit: batch slot = single run)
    for lab, sch in (("scheme 1", "scheme1"), ("scheme 2", "scheme2")):
        m = CL.disturbance_run(s2, [(lab, CL.config_for(s2, sch, False), False)])[0]
        assert (d[lab]["t_recovery"], d[lab]["peak"], d[lab]["X_R_meas"]) == (m["t_recovery"], m["peak_dist_err"],
                                                                               m["X_R_meas"])
        G = CL.gains_for(s2, sch)
        zn = 1 / (G.zeta * G.omega_n)
        assert d[lab]["T_R_pole"] == (max(G.T_P, zn) if sch == "scheme1" else max(0.1, zn))
        assert d[lab]["g"] == 0.0
    G3 = CL.gains_for(CL.Setup(T=0.01, svf_wn=150.0, accel_gain=4.0), "scheme3")
    g = 9.9 * G3.K_A * G3.k_ta
    assert g == pytest.approx(4.0, rel=1e-12)
    x = d[labs[-1]]
    zn = 1 / (G3.zeta * G3.omega_n)
    assert x["T_R_pole"] == pytest.approx(max((0.1 + g * 0.05) / (1 + g), zn), rel=1e-15)
    assert x["T_R_paper"] == max(0.05, zn) and x["gTA_over_Tm"] == pytest.approx(2.0, rel=1e-12)
    assert d[labs[3]]["gTA_over_Tm"] == pytest.approx(4.0, rel=1e-12)
    assert x["slowest_pole"] > 0 and d["scheme 2"]["slowest_pole"] == pytest.approx(
        min(-p.real for p in predict(CL.gains_for(s2, "scheme2")).poles), rel=1e-12)
    assert x["t_sat"] == 0.0 and d["scheme 1"]["X_R_pred"] == CL.gains_for(s2, "scheme1").X_R
    assert got["table"].splitlines()[0] == (
        "| T [ms] | design | X_R pred | X_R meas | T_R (eqs. 12/19/23) [s] | T_R from the real disturbance pole [s] | "
        "1/(slowest continuous pole) [s] | recovery (5 %) meas [s] | peak dist err [rad] | t_sat [s] | least discrete ζ |")
    r0 = table_rows(got["table"])[-1]
    assert r0 == ["10", labs[-1], g4(x["X_R_pred"]), g4(x["X_R_meas"]), g4(x["T_R_paper"]), g4(x["T_R_pole"]),
                  g4(1 / x["slowest_pole"]), g4(x["t_recovery"]), g4(x["peak"]), g4(x["t_sat"]), g4(x["min_damping"])]


def test_ta_sweep_uses_the_given_setup_and_prints_its_table():
    from ijc_rt.studies import compare_recovery as CR
    s = CL.Setup(omega=15.0)
    tab, out = CR.ta_sweep(s, fractions=(0.5,))
    r = CR.recovery_study(s, ta_fraction=0.5)
    assert out == {(T, 0.5): r["data"][T][r["lt"]]["t_recovery"] for T in (0.01, 0.001)}
    assert tab.splitlines()[0] == ("| T [ms] | T_A / T_m | g T_A / T_m (paper: > 1) | T_R from the disturbance pole [s] | "
                                   "recovery scheme 3 [s] | recovery scheme 2 [s] | peak dist err [rad] | least discrete ζ |")
    x, d = r["data"][0.01][r["lt"]], r["data"][0.01]
    assert table_rows(tab)[0] == ["10", "0.5", f"{x['gTA_over_Tm']:.3g}", g4(x["T_R_pole"]), g4(x["t_recovery"]),
                                  g4(d["scheme 2"]["t_recovery"]), g4(x["peak"]), g4(x["min_damping"])]


# --- compare_saturation -----------------------------------------------------------------------

def test_saturation_study_rows_from_the_runs():
    from ijc_rt.studies import compare_saturation as CS
    from ijc_rt.studies.compare_ideal import ideal_config, ideal_setup
    got = CS.saturation_study()
    s = ideal_setup(0.01, duration=3.0)
    assert got["setup"] == s
    r0 = CL.run_linear(s, [(f"S{k}", ideal_config(s, k, True), False) for k in (1, 2, 3)])
    np.testing.assert_array_equal(got["err0"], r0["log"].err[:, :, 0])
    t = got["t"]
    for b, d in enumerate(got["rows"]):
        on = got["sat_on"][b]
        idx = np.nonzero(on)[0]
        e, e0 = np.abs(got["err"][:, b]), np.abs(got["err0"][:, d["scheme"] - 1])
        assert d["t_sat"] == pytest.approx(on.sum() * 0.01, abs=1e-12) and idx.size > 0
        assert (d["e_sat"], d["e0_sat"]) == (float(e[on].max()), float(e0[on].max()))
        tail = np.arange(t.size) > idx[-1] + 30                     # 0.3 s after the last saturated sample
        assert (d["e_after"], d["e0_after"]) == (float(e[tail].max()), float(e0[tail].max()))
        assert d["t_on"] == (float(t[idx[0]]), float(t[idx[-1]])) and d["ratio"] == d["e_sat"] / d["e0_sat"]
        field, sig = CS._FIELD[d["limit"]]
        peak = float(np.max(np.abs(getattr(r0["log"], sig)[:, d["scheme"] - 1, 0])))
        assert d["value"] == 0.7 * peak


def test_saturation_study_edge_windows():
    """A limit above the peak never acts (ratio inf, no span); a release window past the run's end
    leaves nothing to measure (0)."""
    from ijc_rt.studies import compare_saturation as CS
    never = CS.saturation_study(fraction=2.0)
    for d in never["rows"]:
        assert (d["t_sat"], d["e_sat"], d["e0_sat"], d["ratio"]) == (0.0, 0.0, 0.0, math.inf)
        assert all(math.isnan(x) for x in d["t_on"])
    late = CS.saturation_study(after=10.0)
    assert all((d["e_after"], d["e0_after"]) == (0.0, 0.0) for d in late["rows"])
