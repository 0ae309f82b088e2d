"""The sampled-data check (``ijc_rt.design.sampled``): the discrete model of the C servo on the
ZOH drive reproduces the simulation, its stability verdict agrees with it, refusals and
warnings quote the numbers, the largest omega_n is the stability boundary (docs/theory.md §2).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import ijc_rt as ij
from firmware_sim.linear_joint import LinearDrive
from firmware_sim.rig import SensorSuite
from ijc_rt import SVFConfig
from ijc_rt.core.constants import St
from ijc_rt.design.gains import Drive, design
from ijc_rt.design.sampled import UnstableDesignError, check, max_omega_n, sampled_loop

from helpers import closed_loop, examples

DRV = Drive(9.9, 0.1)
LIN = LinearDrive(9.9, 0.1, 20.0)


@pytest.mark.parametrize("scheme,wn,X_R,tach,delay", [
    ("scheme1", 4.0, None, False, False), ("scheme2", 20.0, None, False, True),
    ("scheme3", 20.0, 60.0, True, False), ("scheme3", 15.0, 40.0, False, True)])
def test_sampled_model_reproduces_the_c_servo_on_the_plant(scheme, wn, X_R, tach, delay):
    g = design(scheme, DRV, wn, 0.7, X_R=X_R)
    cfg = g.servo_config(T=0.01, sat_u=None, svf=SVFConfig(wn=150.0), vel_source="tach" if tach else "svf")
    loop = sampled_loop(cfg, DRV.k_m, DRV.T_m, delay)
    n = 300
    r = np.where(np.arange(n) >= 5, 1.0, 0.0)
    d = np.where(np.arange(n) >= 150, 0.05, 0.0)
    th, u = loop.simulate(np.c_[r, 20.0 * d])
    log = closed_loop([cfg], LIN, 0.01, n, pos_d=r, dist=d, sensors=SensorSuite(delay=delay))
    np.testing.assert_allclose(log.pos[:, 0, 0], th, atol=1e-11)
    np.testing.assert_allclose(log.u_cmd[:, 0, 0], u, atol=1e-9 * np.max(np.abs(u)))


@settings(max_examples=examples(30))
@given(scheme=st.sampled_from(["scheme1", "scheme2", "scheme3"]), frac=st.floats(0.1, 1.0),
       zeta=st.floats(0.4, 1.3), g=st.floats(0.05, 3.0), wf=st.floats(60.0, 300.0),
       tach=st.booleans(), delay=st.booleans())
def test_sampled_check_verdict_agrees_with_simulation(scheme, frac, zeta, g, wf, tach, delay):
    """stable => the C servo on the plant converges; unstable => it grows."""
    wmax = {"scheme1": 0.98 / (2 * zeta * DRV.T_m), "scheme2": 120.0, "scheme3": 120.0}[scheme]
    wn = max(wmax * frac, 1.0)
    X_R = wn * wn * (1 + g) / DRV.k_m if scheme == "scheme3" else None
    cfg = design(scheme, DRV, wn, zeta, X_R=X_R).servo_config(
        T=0.01, sat_u=None, svf=SVFConfig(wn=wf), vel_source="tach" if tach else "svf", input_max=1e12)
    loop = sampled_loop(cfg, DRV.k_m, DRV.T_m, delay)
    rho = loop.spectral_radius
    if abs(rho - 1.0) < 2e-3:
        return                                   # too close to the boundary to simulate a verdict
    if rho < 1:
        n = int(min(math.log(1e-7) / math.log(rho), 20000)) + 50
    else:
        n = int(math.log(1e4) / math.log(rho)) + 50
    log = closed_loop([cfg], LIN, 0.01, n, pos_d=np.ones(n), sensors=SensorSuite(delay=delay))
    e = np.abs(log.err[:, 0, 0])
    faulted = (log.status[:, 0, 0] & St.FAULT_ANY).any()
    if rho < 1:
        assert not faulted
        assert e[-1] < 1e-4 * max(e.max(), 1.0), (rho, e[-1])
    else:
        assert faulted or e[-20:].max() > 100 * e[:20].max()


def test_check_refuses_or_warns_with_the_numbers():
    g = design("scheme3", DRV, 20.0, 0.7, X_R=400.0)
    cfg = g.servo_config(T=0.01, svf=SVFConfig(wn=200.0))
    with pytest.raises(UnstableDesignError, match="UNSTABLE") as ei:
        check(cfg, DRV.k_m, DRV.T_m)
    assert ei.value.verdict.spectral_radius > 1.0
    with pytest.warns(RuntimeWarning, match="spectral radius"):
        v = check(cfg, DRV.k_m, DRV.T_m, on_fail="warn")
    assert not v.stable
    ok = check(design("scheme2", DRV, 20.0, 0.7).servo_config(T=0.01, vel_source="tach"), DRV.k_m, DRV.T_m)
    assert ok.stable and ok.min_damping > 0.6


@pytest.mark.parametrize("scheme", ["scheme1", "scheme2", "scheme3"])
def test_largest_omega_n_is_the_stability_boundary(scheme):
    def mk(w):
        X_R = w * w * 1.25 / DRV.k_m if scheme == "scheme3" else None
        return design(scheme, DRV, w, 0.7, X_R=X_R).servo_config(T=0.01, svf=SVFConfig(wn=150.0))
    w = max_omega_n(mk, DRV.k_m, DRV.T_m)
    assert w > 1.0
    if scheme == "scheme1":
        assert w == pytest.approx(1 / (2 * 0.7 * DRV.T_m), rel=2e-3)   # the design limit comes first
        return
    assert sampled_loop(mk(w), DRV.k_m, DRV.T_m).stable
    assert not sampled_loop(mk(w * 1.01), DRV.k_m, DRV.T_m).stable


# --------------------------------------------------------------------------
# regressions found by an independent review (each failed before its fix)
# --------------------------------------------------------------------------
def test_sampled_model_covers_the_velocity_fed_filter():
    drv = Drive(9.9, 0.1)
    for scheme, X_R in (("scheme2", None), ("scheme3", 60.0)):
        cfg = design(scheme, drv, 20.0, 0.7, X_R=X_R).servo_config(
            T=0.01, sat_u=None, svf=ij.SVFConfig(wn=150.0, input="velocity"))
        loop = sampled_loop(cfg, 9.9, 0.1)
        n = 200
        r = np.where(np.arange(n) >= 5, 1.0, 0.0)
        th, _ = loop.simulate(np.c_[r, np.zeros(n)])
        log = closed_loop([cfg], LinearDrive(9.9, 0.1, 20.0), 0.01, n, pos_d=r)
        np.testing.assert_allclose(log.pos[:, 0, 0], th, atol=1e-11)
