"""Cases written because a mutant of the claim-holding Python modules survived the other tests
(`make mutate-py`, tools/mutation/py_mutate.py).  Each test names what it pins down; the expected
values are computed independently (numpy polynomial products, the closed forms of THEORY (B6.8)
written out here) or are exact literals."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ijc_rt.design.gains import DesignError, Gains, drive_from_motor

# relative tolerance for a handful of float operations done in a different order: a few ulps
REL = 1e-14

MOTOR = dict(R_a=1.5, K_t=0.25, K_B=0.3, J_m=2e-4, B_v=3e-3, gear=50.0, b_ii=2.0, G_v=4.0)


def test_design_error_carries_condition_and_detail():
    e = DesignError("X_R > 1", "X_R = 0.5")
    assert e.condition == "X_R > 1"
    assert e.detail == "X_R = 0.5"
    assert str(e) == "infeasible design: X_R > 1 is violated (X_R = 0.5)"
    assert isinstance(e, ValueError)


def test_drive_from_motor_closed_form_with_and_without_friction():
    m = MOTOR
    inertia = m["J_m"] + m["b_ii"] / m["gear"] ** 2
    den = m["R_a"] * m["B_v"] + m["K_B"] * m["K_t"]
    d = drive_from_motor(**m)
    assert d.k_m == pytest.approx(m["G_v"] * m["K_t"] / den, rel=REL)
    assert d.T_m == pytest.approx(m["R_a"] * inertia / den, rel=REL)
    d0 = drive_from_motor(**m, friction=False)
    assert d0.k_m == pytest.approx(m["G_v"] / m["K_B"], rel=REL)
    assert d0.T_m == pytest.approx(m["R_a"] * inertia / (m["K_B"] * m["K_t"]), rel=REL)
    assert type(d.k_m) is float and type(d.T_m) is float
    # G_v defaults to 1 and friction to True
    d1 = drive_from_motor(*(m[k] for k in ("R_a", "K_t", "K_B", "J_m", "B_v", "gear", "b_ii")))
    assert d1.k_m == pytest.approx(m["K_t"] / den, rel=REL)


@pytest.mark.parametrize("name", ["R_a", "K_t", "K_B", "gear", "G_v"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_drive_from_motor_positive_parameters_named(name, bad):
    with pytest.raises(DesignError) as ei:
        drive_from_motor(**{**MOTOR, name: bad})
    assert ei.value.condition == f"{name} > 0"
    assert ei.value.detail == f"{name} = {bad!r}"


@pytest.mark.parametrize("name", ["J_m", "B_v", "b_ii"])
@pytest.mark.parametrize("bad", [-1e-9, math.nan, math.inf])
def test_drive_from_motor_nonnegative_parameters_named(name, bad):
    with pytest.raises(DesignError) as ei:
        drive_from_motor(**{**MOTOR, name: bad})
    assert ei.value.condition == "J_m, B_v, b_ii >= 0"
    vals = {**MOTOR, name: bad}
    assert ei.value.detail == f"J_m={vals['J_m']!r}, B_v={vals['B_v']!r}, b_ii={vals['b_ii']!r}"


@pytest.mark.parametrize("name", ["J_m", "B_v", "b_ii"])
def test_drive_from_motor_zero_is_allowed(name):
    d = drive_from_motor(**{**MOTOR, name: 0.0})
    assert d.k_m > 0 and d.T_m > 0


def test_gains_as_dict_drops_only_the_drive():
    g = Gains("scheme2", 10.0, 0.8, 3.0, 0.5, k_tp=2.0, K_P=7.0, drive=drive_from_motor(**MOTOR))
    d = g.as_dict()
    assert "drive" not in d
    assert d == {"scheme": "scheme2", "omega_n": 10.0, "zeta": 0.8, "X_R": 3.0, "T_R": 0.5,
                 "k_tp": 2.0, "k_tv": 1.0, "k_ta": 1.0, "K_P": 7.0, "T_P": 0.0, "K_V": 0.0,
                 "T_V": 0.0, "K_A": 0.0, "T_A": 0.0, "real_pole": None}


GAINS = dict(k_tp=2.0, k_tv=3.0, k_ta=5.0, K_P=7.0, T_P=11.0, K_V=13.0, T_V=17.0, K_A=19.0, T_A=23.0)


@pytest.mark.parametrize("scheme", ["scheme1", "scheme2", "scheme3"])
def test_equivalent_coefficients_are_the_expanded_products(scheme):
    """R(s) s = sum of the nested PI products, expanded here with numpy.polymul (independent)."""
    g = Gains(scheme, 10.0, 0.8, 1.0, 1.0, **GAINS)
    G = GAINS
    if scheme == "scheme1":    # K_P k_tp (1 + s T_P) / s
        num = G["K_P"] * G["k_tp"] * np.array([G["T_P"], 1.0])
    elif scheme == "scheme2":  # K_V (1 + s T_V)(K_P k_tp + k_tv s) / s
        num = G["K_V"] * np.polymul([G["T_V"], 1.0], [G["k_tv"], G["K_P"] * G["k_tp"]])
    else:                      # K_A (1 + s T_A)(K_V K_P k_tp + K_V k_tv s + k_ta s^2) / s
        num = G["K_A"] * np.polymul([G["T_A"], 1.0],
                                    [G["k_ta"], G["K_V"] * G["k_tv"], G["K_V"] * G["K_P"] * G["k_tp"]])
    coeffs = list(num[::-1]) + [0.0] * (4 - len(num))   # Ki, Kp, Kd, Kdd
    got = g.equivalent_coefficients()
    assert set(got) == {"Ki", "Kp", "Kd", "Kdd"}
    for k, want in zip(("Ki", "Kp", "Kd", "Kdd"), coeffs):
        assert got[k] == pytest.approx(want, rel=REL), k


def test_max_omega_scheme1_is_one_over_two_zeta_T_m():
    from ijc_rt.design.gains import Drive, max_omega_scheme1
    drv = Drive(2.0, 0.125)
    assert max_omega_scheme1(drv, 0.5) == 1.0 / (2.0 * 0.5 * 0.125)  # = 8 exactly
    assert max_omega_scheme1(drv, 0.8) == pytest.approx(5.0, rel=REL)
    with pytest.raises(DesignError, match=r"zeta > 0"):
        max_omega_scheme1(drv, 0.0)


def test_sampled_loop_simulate_from_an_initial_state():
    """Free response from x0: theta(k) = C A^k x0, u(k) = Cu A^k x0 (matrix powers, independent
    of the sample loop); a short w (2 columns) is padded with zeros."""
    from ijc_rt import SVFConfig
    from ijc_rt.design.gains import Drive, design
    from ijc_rt.design.sampled import sampled_loop
    drv = Drive(9.9, 0.1)
    cfg = design("scheme2", drv, 20.0, 0.7).servo_config(T=0.01, sat_u=None, svf=SVFConfig(wn=150.0))
    loop = sampled_loop(cfg, drv.k_m, drv.T_m)
    x0 = np.linspace(0.1, 0.5, loop.A.shape[0])
    n = 12
    th, u = loop.simulate(np.zeros((n, 2)), x0=list(x0))
    # A^k x0 by repeated products in another order: ~10 roundings of O(1) numbers, ~1e-15;
    # 1e-12 leaves a margin and is far below any mutant's change
    for k in range(n):
        xk = np.linalg.matrix_power(loop.A, k) @ x0
        assert th[k] == pytest.approx(float(loop.C @ xk), rel=1e-12, abs=1e-12)
        assert u[k] == pytest.approx(float(loop.Cu @ xk), rel=1e-12, abs=1e-12)


DRV_P = dict(k_tp=2.0, k_tv=3.0, k_ta=5.0)   # distinct transducer constants: a k_tp / k_tv mix-up shows


def _tf(tf, s):
    return np.polyval(tf[0], s) / np.polyval(tf[1], s)


@pytest.mark.parametrize("scheme,X_R", [("scheme1", None), ("scheme2", None), ("scheme3", 60.0)])
def test_predict_properties_with_distinct_transducers(scheme, X_R):
    """Independent facts of the nested loops (THEORY sections 2-4): the designed pole pair is
    closed-loop, integral action gives Theta/Theta_d = 1 at DC, a disturbance voltage is
    rejected as Theta/V_d ~ -s/X_R at low frequency, and the bandwidth is where
    |Theta/Theta_d| = 1/sqrt(2) (found here by bisection, not on a grid)."""
    from scipy.optimize import brentq
    from ijc_rt.design.gains import Drive, design, predict
    drv = Drive(9.9, 0.1)
    wn, z = (4.0 if scheme == "scheme1" else 15.0), 0.7   # scheme 1: omega_n < 1/(2 zeta T_m) = 7.1
    g = design(scheme, drv, wn, z, X_R=X_R, **(DRV_P if scheme != "scheme1" else {"k_tp": 2.0}))
    pr = predict(g)
    pair = complex(-z * wn, wn * math.sqrt(1 - z * z))
    assert np.min(np.abs(pr.poles - pair)) < 1e-6 * wn
    assert np.min(np.abs(pr.poles - pair.conjugate())) < 1e-6 * wn
    assert abs(_tf(pr.ref_to_pos, 0.0)) == pytest.approx(1.0, rel=1e-12)
    s = 1e-7   # the next term of the expansion is O(s^2): relative error ~1e-6
    assert _tf(pr.dist_to_pos, s) / s == pytest.approx(-1.0 / pr.X_R, rel=1e-5)
    mag = lambda w: abs(_tf(pr.ref_to_pos, 1j * w)) - 1.0 / math.sqrt(2.0)
    lo = 1e-2
    hi = lo
    while mag(hi) > 0:
        hi *= 1.5
    bw = brentq(mag, lo, hi, xtol=1e-12)
    # predict() reads the first grid point below the -3 dB line on a 4000-point grid over
    # 6 decades: one step is a factor 10^(6/3999) = 1.0035
    assert bw <= pr.bandwidth <= bw * 1.0036


def test_predict_without_a_drive_names_it():
    from ijc_rt.design.gains import predict
    g = Gains("scheme1", 4.0, 0.7, 1.0, 1.0, K_P=1.0, T_P=1.0)
    with pytest.raises(DesignError) as ei:
        predict(g)
    assert ei.value.condition == "a drive is given"
    assert ei.value.detail == "predict() needs the drive (k_m, T_m)"


def _scheme2_cfg(wn):
    from ijc_rt import SVFConfig
    from ijc_rt.design.gains import Drive, design
    return design("scheme2", Drive(9.9, 0.1), wn, 0.7).servo_config(T=0.01, sat_u=None, svf=SVFConfig(wn=150.0))


def test_check_message_layout_pinned():
    """The one-line verdict of ijc_rt.design.sampled.check, field by field (numbers from the
    verdict; the words and the layout are pinned here)."""
    from ijc_rt.design.sampled import check
    for delay in (False, True):
        v = check(_scheme2_cfg(20.0), 9.9, 0.1, delay=delay, min_damping=0.3, on_fail="ignore")
        assert v.ok and v.stable
        assert v.message == (f"scheme2 at T = 0.01 s{' with delay' if delay else ''}: spectral radius "
                             f"{v.spectral_radius:.4f} (stable), least damping {v.min_damping:.3f} "
                             f"(required 0.3)")
    v = check(_scheme2_cfg(20.0), 9.9, 0.1, min_damping=0.99, on_fail="ignore")
    assert v.stable and not v.ok
    assert v.message.endswith("(required 0.99: FAILS the damping requirement)")
    v = check(_scheme2_cfg(400.0), 9.9, 0.1, on_fail="ignore")
    assert not v.stable and not v.ok
    assert "(UNSTABLE)" in v.message and "FAILS" not in v.message



@pytest.mark.parametrize("scheme,wn,X_R,tach,delay", [
    ("scheme1", 4.0, None, False, False), ("scheme1", 4.0, None, False, True),
    ("scheme2", 20.0, None, False, True), ("scheme2", 20.0, None, True, False),
    ("scheme3", 20.0, 60.0, True, False), ("scheme3", 15.0, 40.0, False, True)])
def test_sampled_model_with_feedforward_and_transducers_reproduces_the_c_servo(scheme, wn, X_R, tach, delay):
    """The discrete model of ijc_rt.design.sampled against the C servo on the linear plant
    (independent implementations), with what test_sampled.py leaves at its default: decentralized
    feedforward on a mismatched drive model (ff_k_m 8 vs k_m 9.9, ff_T_m 0.125 vs 0.1), distinct
    transducer constants, and velocity/acceleration references.  Observed agreement 3e-14 (rounding
    over 300 samples); the tolerances are those of test_sampled.py."""
    from helpers import closed_loop
    from firmware_sim.linear_joint import LinearDrive
    from firmware_sim.rig import SensorSuite
    from ijc_rt import SVFConfig
    from ijc_rt.design.gains import Drive, design
    from ijc_rt.design.sampled import sampled_loop
    drv, lin = Drive(9.9, 0.1), LinearDrive(9.9, 0.1, 20.0)
    kt = {"k_tp": 2.0} if scheme == "scheme1" else DRV_P
    g = design(scheme, drv, wn, 0.7, X_R=X_R, **kt)
    cfg = g.servo_config(T=0.01, sat_u=None, svf=SVFConfig(wn=150.0), vel_source="tach" if tach else "svf",
                         ff_mode="decentralized", ff_k_m=8.0, ff_T_m=0.125)
    loop = sampled_loop(cfg, drv.k_m, drv.T_m, delay)
    n = 300
    t = np.arange(n) * 0.01
    r, v, a = np.sin(2 * t), 2 * np.cos(2 * t), -4 * np.sin(2 * t)
    d = np.where(np.arange(n) >= 150, 0.05, 0.0)
    th, u = loop.simulate(np.c_[r, 20.0 * d, v, a])
    log = closed_loop([cfg], lin, 0.01, n, pos_d=r, vel_d=v, acc_d=a, dist=d, sensors=SensorSuite(delay=delay))
    np.testing.assert_allclose(log.pos[:, 0, 0], th, atol=1e-11)
    np.testing.assert_allclose(log.u_cmd[:, 0, 0], u, atol=1e-9 * np.max(np.abs(u)))


def test_gains_servo_config_carries_every_gain_and_the_drive():
    from ijc_rt.design.gains import Drive
    g = Gains("scheme3", 10.0, 0.8, 1.0, 1.0, K_P=7.0, T_P=11.0, K_V=13.0, T_V=17.0, K_A=19.0, T_A=23.0,
              drive=Drive(8.0, 0.125), **DRV_P)
    c = g.servo_config()
    assert (c.scheme, c.k_tp, c.k_tv, c.k_ta) == ("scheme3", 2.0, 3.0, 5.0)
    assert (c.K_P, c.T_P, c.K_V, c.T_V, c.K_A, c.T_A) == (7.0, 11.0, 13.0, 17.0, 19.0, 23.0)
    assert (c.ff_k_m, c.ff_T_m) == (8.0, 0.125)
    # gains a scheme does not use (0) become the neutral 1.0 that validation accepts; no drive:
    # the ServoConfig defaults of the feedforward model
    c0 = Gains("scheme1", 4.0, 0.7, 1.0, 1.0, K_P=3.0).servo_config(T=0.02)
    assert (c0.K_P, c0.T_P, c0.K_V, c0.K_A, c0.T) == (3.0, 1.0, 1.0, 1.0, 0.02)
    assert (c0.ff_k_m, c0.ff_T_m) == (1.0, 0.1)


def test_predict_bandwidth_far_beyond_the_old_grid():
    """omega_n = 5e4: the -3 dB point of Theta/Theta_d lies above the old 1e4 rad/s scan grid (which
    used to give inf); it is found all the same and equals a bisection on |N(jw)/D(jw)| written
    here (relative 1e-6: the bisection's own tolerance)."""
    from ijc_rt.design.gains import Drive, design, predict
    p = predict(design("scheme2", Drive(9.9, 0.1), 5e4, 0.7))
    num, den = (np.asarray(x, float) for x in p.ref_to_pos)

    def mag(w: float) -> float:
        return abs(np.polyval(num, 1j * w) / np.polyval(den, 1j * w))
    lo, hi = 1e4, 1e7
    assert mag(lo) > 2 ** -0.5 > mag(hi)
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if mag(mid) > 2 ** -0.5 else (lo, mid)
    assert p.bandwidth > 1e4
    assert p.bandwidth == pytest.approx(lo, rel=1e-6)


@pytest.mark.parametrize("name", ["k_tp", "k_tv", "k_ta"])
def test_design_transducer_constants_named(name):
    from ijc_rt.design.gains import Drive, design
    with pytest.raises(DesignError) as ei:
        design("scheme2", Drive(9.9, 0.1), 20.0, 0.7, **{name: 0.0})
    assert (ei.value.condition, ei.value.detail) == (f"{name} > 0", f"{name} = 0.0")


def test_design_scheme3_X_R_named():
    from ijc_rt.design.gains import Drive, design
    with pytest.raises(DesignError) as ei:
        design("scheme3", Drive(9.9, 0.1), 20.0, 0.7, X_R=-1.0)
    assert (ei.value.condition, ei.value.detail) == ("X_R > 0", "X_R = -1.0")
    with pytest.raises(DesignError) as ei:
        design("scheme3", Drive(9.9, 0.1), 20.0, 0.7)
    assert ei.value.detail == "scheme 3 sets X_R independently: pass X_R"



def test_design_scheme1_recovery_time_and_real_pole():
    """Scheme 1: T_R = max(T_P, 1/(zeta omega_n)); the third pole -p, p = 1/T_m - 2 zeta omega_n
    (THEORY B6.10); K_P = X_R / k_tp."""
    from ijc_rt.design.gains import Drive, design
    drv = Drive(9.9, 0.1)
    g = design("scheme1", drv, 4.0, 0.7, k_tp=2.0)
    p = 1.0 / 0.1 - 2.0 * 0.7 * 4.0
    assert g.real_pole == pytest.approx(-p, rel=REL)
    assert g.T_R == pytest.approx(max(g.T_P, 1.0 / (0.7 * 4.0)), rel=REL)
    assert g.K_P == pytest.approx(g.X_R / 2.0, rel=REL)
