"""Gain design and predictions (docs/theory.md §2); the sampled-data check is in test_sampled.py."""
from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_sim.linear_joint import LinearDrive
from firmware_sim.rig import SensorSuite
from ijc_rt import SVFConfig
from ijc_rt.cli import main
from ijc_rt.design.gains import DesignError, Drive, design, drive_from_motor, predict
from ijc_rt.design.sampled import sampled_loop

from helpers import closed_loop

DRV = Drive(9.9, 0.1)
LIN = LinearDrive(9.9, 0.1, 20.0)


def dominant(p: np.ndarray, wn: float) -> np.ndarray:
    return p[np.argsort(np.abs(np.abs(p) - wn))][:2]


@pytest.mark.parametrize("scheme,wn,zeta,X_R", [
    ("scheme1", 3.0, 0.7, None), ("scheme1", 5.0, 0.9, None), ("scheme2", 20.0, 0.7, None),
    ("scheme2", 35.0, 1.0, None), ("scheme3", 20.0, 0.7, 70.0), ("scheme3", 12.0, 0.5, 300.0),
])
def test_designed_gains_place_the_asked_poles(scheme, wn, zeta, X_R):
    g = design(scheme, DRV, wn, zeta, X_R=X_R)
    p = predict(g).poles
    target = np.array([complex(-zeta * wn, wn * math.sqrt(max(1 - zeta**2, 0))),
                       complex(-zeta * wn, -wn * math.sqrt(max(1 - zeta**2, 0)))])
    # the characteristic polynomial contains (s^2 + 2 zeta wn s + wn^2) exactly
    char = np.poly(p).real
    q, r = np.polydiv(char, [1.0, 2 * zeta * wn, wn * wn])
    assert np.max(np.abs(r)) < 1e-9 * np.max(np.abs(char))
    third = np.roots(q)[0]
    if scheme == "scheme1":
        assert third.real == pytest.approx(-(1 / DRV.T_m - 2 * zeta * wn), rel=1e-9)
        assert g.X_R == pytest.approx(DRV.T_m * wn**2 * (1 / DRV.T_m - 2 * zeta * wn) / DRV.k_m, rel=1e-12)
    else:
        assert third.real == pytest.approx(-1 / DRV.T_m, rel=1e-9)      # the cancelled motor pole
    if zeta < 1:
        np.testing.assert_allclose(np.sort_complex(dominant(p, wn)), np.sort_complex(target), rtol=1e-9)
    if scheme == "scheme2":
        assert g.X_R == pytest.approx(wn * wn / DRV.k_m, rel=1e-12)
    if scheme == "scheme3":
        assert g.K_P * g.k_tp * g.K_V * g.K_A == pytest.approx(X_R, rel=1e-12)


def test_infeasible_requests_name_the_violated_condition():
    with pytest.raises(DesignError, match=r"2 zeta omega_n T_m < 1") as ei:
        design("scheme1", DRV, 8.0, 0.7)
    assert "7.143" in str(ei.value)                           # says the largest feasible omega_n
    with pytest.raises(DesignError, match=r"X_R > omega_n\^2 / k_m") as ei:
        design("scheme3", DRV, 20.0, 0.7, X_R=30.0)
    assert "short by 10.4" in str(ei.value)                   # by how much (400/9.9 - 30)
    with pytest.raises(DesignError, match="X_R given"):
        design("scheme3", DRV, 20.0, 0.7)
    with pytest.raises(DesignError, match="omega_n > 0"):
        design("scheme2", DRV, -1.0, 0.7)
    with pytest.raises(DesignError, match="zeta > 0"):
        design("scheme2", DRV, 10.0, float("nan"))


def test_drive_from_motor_reduces_to_B68_without_friction():
    d0 = drive_from_motor(1.0, 0.102, 0.101, 2.33e-4, 3.03e-4, 100.0, 1.27, friction=False)
    assert d0.k_m == pytest.approx(1 / 0.101)
    assert d0.T_m == pytest.approx(1.0 * (2.33e-4 + 1.27 / 1e4) / (0.101 * 0.102))
    d1 = drive_from_motor(1.0, 0.283, 0.303, 2.05e-4, 3.11e-2, 82.9, 4.25)
    assert d1.k_m == pytest.approx(0.283 / (0.0311 + 0.303 * 0.283))


@pytest.mark.parametrize("scheme,wn,X_R", [("scheme1", 4.0, None), ("scheme2", 20.0, None),
                                           ("scheme3", 20.0, 70.0), ("scheme3", 10.0, 25.0)])
def test_measured_XR_equals_predicted(scheme, wn, X_R):
    """X_R_meas = V_d / (T sum e) after a step disturbance voltage V_d: exact for the
    discrete loop too (the integrator ends at V_d, the velocity/acceleration
    estimates sum to zero), so ideal sensors give the design value to ~1e-6
    (the tail cut-off); a 4096-count encoder within 15 % (limit cycles)."""
    g = design(scheme, DRV, wn, 0.7, X_R=X_R)
    cfg = g.servo_config(T=0.01, sat_u=None, svf=SVFConfig(wn=150.0, zeta=1.5))
    assert sampled_loop(cfg, DRV.k_m, DRV.T_m).stable
    n = 1500 if scheme != "scheme1" else 3000
    d = np.where(np.arange(n) >= 10, 0.05, 0.0)
    log = closed_loop([cfg], LIN, 0.01, n, dist=d)
    X_meas = 20.0 * 0.05 / (0.01 * np.sum(log.err[:, 0, 0]))
    assert X_meas == pytest.approx(g.X_R, rel=1e-6)
    log_q = closed_loop([cfg], LIN, 0.01, n, dist=d, sensors=SensorSuite(encoder_cpr=4096))
    X_q = 20.0 * 0.05 / (0.01 * np.sum(log_q.err[:, 0, 0]))
    assert X_q == pytest.approx(g.X_R, rel=0.15)


def test_python_control_interop():
    control = pytest.importorskip("control")
    p = predict(design("scheme2", DRV, 20.0, 0.7))
    tfs = p.to_control()
    np.testing.assert_allclose(np.sort_complex(control.poles(tfs["ref_to_pos"])), np.sort_complex(p.poles),
                               rtol=1e-9)
    assert float(control.dcgain(tfs["ref_to_pos"])) == pytest.approx(1.0)


def test_joint_drive_models_of_the_stanford_arm():
    from ijc_rt.scenario.joint_models import effective_inertia, joint_drives
    from firmware_sim.stanford import stanford_arm, stanford_drives

    arm, drv = stanford_arm(), stanford_drives()
    q = np.array([0.3, 1.2, 0.9])
    models = joint_drives(arm, drv, q=q, friction=False)
    B = arm.mass_matrix(q[None])[0]
    for j, m in enumerate(models):
        n, Kt, Kb, Jm = drv.gear[j], drv.K_t[j], drv.K_B[j], drv.J_m[j]
        assert m.k_m == pytest.approx(1 / Kb)
        assert m.T_m == pytest.approx(1.0 * (Jm + B[j, j] / n**2) / (Kb * Kt), rel=1e-12)
    ws = effective_inertia(arm, average="workspace")
    qs = np.random.default_rng(0).uniform(arm.qlim[:, 0], arm.qlim[:, 1], size=(500, 3))
    d = np.diagonal(arm.mass_matrix(qs), axis1=-2, axis2=-1)
    assert np.all(ws > d.min(axis=0)) and np.all(ws < d.max(axis=0))
    np.testing.assert_allclose(ws, d.mean(axis=0), rtol=0.05)
    with pytest.raises(ValueError, match="exactly one"):
        effective_inertia(arm)


def test_high_gain_alternative_places_poles_approximately():
    g = design("scheme3", DRV, 20.0, 0.7, X_R=20 * 400 / 9.9, cancel="high_gain")
    assert DRV.k_m * g.K_A * g.k_ta * g.T_A == pytest.approx(10 * DRV.T_m)
    p = predict(g).poles
    dom = p[np.argsort(np.abs(p.real))][:2]          # the slow pair
    assert np.abs(dom).mean() == pytest.approx(20.0, rel=0.15)
    with pytest.raises(DesignError, match="k_m K_A k_TA >> 1"):
        design("scheme3", DRV, 20.0, 0.7, X_R=60.0, cancel="high_gain")


@pytest.mark.parametrize("scheme,X_R", [("scheme1", None), ("scheme2", None), ("scheme3", 70.0)])
def test_equivalent_coefficients_expand_the_factored_regulator(scheme, X_R):
    wn = 4.0 if scheme == "scheme1" else 20.0
    g = design(scheme, DRV, wn, 0.7, X_R=X_R)
    c = g.equivalent_coefficients()
    s = 2.7j                                              # compare R(s) at a test point
    R_std = c["Ki"] / s + c["Kp"] + c["Kd"] * s + c["Kdd"] * s * s
    if scheme == "scheme1":
        R = g.K_P * g.k_tp * (1 + s * g.T_P) / s
    elif scheme == "scheme2":
        R = g.K_V * (1 + s * g.T_V) * (g.K_P * g.k_tp + g.k_tv * s) / s
    else:
        R = g.K_A * (1 + s * g.T_A) * (g.K_V * g.K_P * g.k_tp + g.K_V * g.k_tv * s + g.k_ta * s * s) / s
    assert R_std == pytest.approx(R, rel=1e-12)


# --------------------------------------------------------------------------
# regressions found by an independent review (each failed before its fix)
# --------------------------------------------------------------------------
def test_design_cli_exit_code_follows_the_damping_verdict(capsys):
    args = ["design", "scheme3", "--k-m", "9.9", "--T-m", "0.1", "--omega-n", "20"]
    assert main(args + ["--X-R", "70"]) == 1
    assert "FAILS the damping requirement" in capsys.readouterr().out
    assert main(args + ["--X-R", "80.8", "--svf-zeta", "1.5"]) == 0
