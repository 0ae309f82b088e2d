"""VSA command block (C, both precisions) against numpy references; the VSA joint plant."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import brentq

from firmware_sim.vsa import bench_summary, ExpSpring, SinhSpring, VsaDeflectionWarning, VsaJointPlant, vsa_bench_drives
from ijc_rt.core.errors import IjcConfigError
from ijc_rt.core.vsa import VSA_FAULT, VSA_HI, VSA_LO, VsaCommand, VsaConfig
from helpers import examples

K, A, DEFL = 0.0222, 6.7328, 0.8
EXP = VsaConfig(law="exp", k=K, a=A)      # the bench's exp law: alpha = k, beta = a (decisions.md)
PREC = ("double", "float")
TOL = {"double": 1e-12, "float": 3e-6}


def ref_growth(law: str, p):            # independent numpy closed forms (docs/theory.md §9)
    return 2 * K * (np.cosh(A * p) if law == "sinh" else np.exp(A * p))


def ref_preset(law: str, sigma):
    r = np.maximum(sigma / (2 * K * A), 1.0)
    return (np.arccosh(r) if law == "sinh" else np.log(r)) / A


BLOCKS = {(law, prec): VsaCommand(VsaConfig(law=law), precision=prec) for law in ("sinh", "exp") for prec in PREC}


@pytest.mark.parametrize("prec", PREC)
@pytest.mark.parametrize("law", ["sinh", "exp"])
def test_stiffness_range_is_the_closed_form(law, prec):
    lo, hi = BLOCKS[law, prec].sigma_range
    np.testing.assert_allclose([lo, hi], [2 * K * A, A * ref_growth(law, DEFL)], rtol=TOL[prec])
    if law == "sinh":   # docs/theory.md §9: ~[0.30, 32.6] N m/rad
        assert round(lo, 2) == 0.30 and round(hi, 1) == 32.6


@settings(max_examples=examples(300), deadline=None)
@given(law=st.sampled_from(["sinh", "exp"]), prec=st.sampled_from(PREC),
       qbar=st.floats(-3.0, 3.0), p=st.floats(0.0, DEFL))
def test_round_trip_qbar_p(law, prec, qbar, p):
    """(q̄, p) -> (θ1, θ2) -> (q̄, p), and the sign convention of each law."""
    blk = BLOCKS[law, prec]
    t1, t2 = blk.split(qbar, p)
    f = np.float32 if prec == "float" else np.float64
    qb_, p_ = f(qbar), f(p)
    want = (qb_ + p_, qb_ - p_) if law == "sinh" else (qb_ - p_, qb_ + p_)
    assert (t1, t2) == (float(want[0]), float(want[1]))
    qb, pp = blk.merge(t1, t2)
    scale = max(abs(qbar), abs(p), 1.0)
    assert abs(qb - qbar) <= 4 * TOL[prec] * scale and abs(pp - p) <= 4 * TOL[prec] * scale


@settings(max_examples=examples(300), deadline=None)
@given(law=st.sampled_from(["sinh", "exp"]), prec=st.sampled_from(PREC), frac=st.floats(0.0, 1.0))
def test_round_trip_stiffness_preset_stiffness(law, prec, frac):
    """Over the whole achievable range: σ -> p -> σ, and p against numpy's arccosh / log."""
    blk = BLOCKS[law, prec]
    lo, hi = blk.sigma_range
    sigma = float(np.clip(lo + frac * (hi - lo), lo, hi))
    p = float(blk.preset(sigma))
    p_max = float(np.float32(DEFL)) if prec == "float" else DEFL     # preset_max as real_t
    assert 0.0 <= p <= p_max
    ref = max(ref_preset(law, sigma), 0.0)
    # dp/dσ is unbounded at p = 0 (cosh' = 0): compare the preset where it is conditioned
    if ref > 0.05:
        assert abs(p - ref) <= 50 * TOL[prec] * max(ref, 1.0), (p, ref)
    s2 = float(blk.stiffness(p))
    assert abs(s2 - sigma) <= 20 * TOL[prec] * sigma, (sigma, s2)
    np.testing.assert_allclose(s2, A * ref_growth(law, p), rtol=TOL[prec])


@pytest.mark.parametrize("prec", PREC)
def test_load_torque_and_refusals(prec):
    blk = BLOCKS["sinh", prec]
    x = np.linspace(-0.5, 0.5, 11)
    np.testing.assert_allclose(blk.load_torque(x, 0.3), ref_growth("sinh", 0.3) * np.sinh(A * x),
                               rtol=10 * TOL[prec], atol=1e-12)
    lo, hi = blk.sigma_range
    cases = [(lambda: blk.preset(lo * 0.99), 210, "sigma"), (lambda: blk.preset(hi * 1.01), 210, "sigma"),
             (lambda: blk.stiffness(-0.01), 211, "p"), (lambda: blk.stiffness(0.81), 211, "p"),
             (lambda: blk.split(0.0, 0.9), 211, "p"), (lambda: blk.load_torque(0.6, 0.3), 212, "x"),
             (lambda: blk.preset(np.nan), 213, "input")]
    for call, code, field in cases:
        with pytest.raises(IjcConfigError) as ei:
            call()
        assert (ei.value.code, ei.value.field) == (code, field)


@pytest.mark.parametrize("field, value, code", [
    ("k", 0.0, 201), ("k", np.nan, 201), ("a", -1.0, 202), ("defl_max", 0.0, 203),
    ("preset_max", 0.9, 204), ("preset_max", -0.1, 204), ("gear", 0.0, 205), ("a", 1e6, 207),
])
def test_config_errors_name_the_field(field, value, code):
    with pytest.raises(IjcConfigError) as ei:
        VsaCommand(VsaConfig(**{field: value}))
    assert ei.value.code == code and field in ei.value.field
    with pytest.raises(IjcConfigError, match="law"):
        VsaCommand(VsaConfig(law="tanh"))  # type: ignore[arg-type]
    with pytest.raises(IjcConfigError, match="cmd"):
        VsaCommand(VsaConfig(cmd="torque"))  # type: ignore[arg-type]


@pytest.mark.parametrize("prec", PREC)
def test_batched_step_clamps_flags_and_holds(prec):
    blk = VsaCommand(VsaConfig(gear=100.0, preset_max=0.6, cmd="stiffness"), n=5, precision=prec)
    lo, hi = blk.sigma_range
    qbar = np.array([0.0, 0.1, -0.2, 0.3, 0.4])
    sig = np.array([lo / 2, 1.0, 5.0, hi * 2, np.nan])
    out, flags = blk.step(qbar, sig)
    assert list(flags) == [VSA_LO, 0, 0, VSA_HI, VSA_FAULT]
    p_ref = np.clip(ref_preset("sinh", np.clip(sig[:4], lo, hi)), 0, 0.6)
    np.testing.assert_allclose(out["p"][:4], p_ref, rtol=100 * TOL[prec], atol=100 * TOL[prec])
    np.testing.assert_allclose(out["motor1"][:4], 100 * (qbar[:4] + out["p"][:4]), rtol=TOL[prec])
    np.testing.assert_allclose(out["motor2"][:4], 100 * (qbar[:4] - out["p"][:4]), rtol=TOL[prec])
    assert out["qbar"][4] == 0.0 and out["p"][4] == 0.0          # held: the reset output
    assert np.all(np.isfinite(np.stack(list(out.values()))))


# ---------------------------------------------------------------------- plant
SPRINGS = {"sinh": SinhSpring(), "exp": ExpSpring(k=K, a=A, eta=0.0)}


def _link_torque(spring, q, th1, th2):
    t1, t2 = spring.torques(q, 0.0 * q, th1, th2)
    return t1 + t2


@pytest.mark.parametrize("law", ["sinh", "exp"])
@pytest.mark.parametrize("p", [0.0, 0.2, 0.5, 0.8])
def test_plant_statics_match_the_closed_forms(law, p):
    """Unloaded equilibrium at the semi-sum, loaded equilibrium, stiffness (complex step to
    1e-9, central differences to 1e-6) -- from the plant's own spring torques."""
    spring, blk = SPRINGS[law], BLOCKS[law, "double"]
    qbar = 0.37
    th1, th2 = spring.references(qbar, p)
    assert (float(th1), float(th2)) == blk.split(qbar, p)
    qeq = brentq(lambda q: _link_torque(spring, q, th1, th2), qbar - 0.5, qbar + 0.5, xtol=1e-15, rtol=1e-15)
    assert abs(qeq - qbar) < 1e-9
    h = 1e-20
    sigma_cs = -np.imag(_link_torque(spring, qbar + 1j * h, th1, th2)) / h
    assert abs(sigma_cs - blk.stiffness(p)) <= 1e-9 * blk.stiffness(p)
    d = 1e-5
    sigma_fd = -(_link_torque(spring, qbar + d, th1, th2) - _link_torque(spring, qbar - d, th1, th2)) / (2 * d)
    assert abs(sigma_fd - blk.stiffness(p)) <= 1e-6 * blk.stiffness(p)
    if p < DEFL:   # a load moves the link to x = asinh(τ/A(p))/a
        x_max = DEFL - p
        tau = 0.5 * blk.load_torque(x_max, p)
        qx = brentq(lambda q: _link_torque(spring, q, th1, th2) + tau, qbar, qbar + x_max, xtol=1e-15, rtol=1e-15)
        assert abs((qx - qbar) - np.arcsinh(tau / ref_growth(law, p)) / A) < 1e-9


@pytest.mark.parametrize("law", ["sinh", "exp"])
def test_vsa_plant_energy_conserved_to_rk4_order(law):
    errs = []
    for h in (4e-3, 2e-3, 1e-3):
        plant = VsaJointPlant(SPRINGS[law], None, motor_inertia=(0.01, 0.01), gravity_torque=0.3,
                              batch=2, dt_control=8e-3, substep=h, q0=[0.1, -0.2], qd0=[1.0, 0.0],
                              theta0=[[0.5, -0.3], [0.0, -0.5]], thetad0=[[0.0, 1.0], [-2.0, 0.0]],
                              warn_limits=False)
        e0 = plant.energy()
        worst = 0.0
        for _ in range(100):
            plant.step(np.zeros(2))
            worst = max(worst, float(np.abs(plant.energy() - e0).max()))
        errs.append(worst)
    assert errs[-1] < 1e-6 * float(np.abs(e0).max())
    orders = np.log2([errs[0] / errs[1], errs[1] / errs[2]])
    assert orders.min() >= 3.5 and orders.mean() >= 3.8, (errs, orders)      # RK4: 4


def test_vsa_plant_deflection_warning_and_validation():
    plant = VsaJointPlant(SinhSpring(), None, motor_inertia=1.0, q0=0.0, theta0=[0.79, -0.79],
                          dt_control=1e-3, substep=2.5e-4)
    with pytest.warns(VsaDeflectionWarning):
        plant.step(np.zeros(2), tau_ext=2.0)
        for _ in range(200):
            plant.step(np.zeros(2), tau_ext=2.0)
    assert plant.max_deflection[0, 1] > 0.8 > plant.max_deflection[0, 0]   # the load stretches spring 2
    with pytest.raises(ValueError, match="link_inertia"):
        VsaJointPlant(SinhSpring(), vsa_bench_drives(), link_inertia=0.0)
    with pytest.raises(ValueError, match="substep"):
        VsaJointPlant(SinhSpring(), vsa_bench_drives(), substep=0.05, dt_control=0.05)
    with pytest.raises(ValueError, match="eta"):
        ExpSpring(eta=-1.0)
    with pytest.raises(ValueError, match="2 motor units"):
        VsaJointPlant(SinhSpring(), vsa_bench_drives(gear=(100.0, 100.0, 100.0)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        VsaJointPlant(SinhSpring(), vsa_bench_drives()).step(np.zeros(2))


def test_bench_numbers_in_decisions():
    """The derived bench numbers quoted in docs/decisions.md "Soft joints"."""
    b = bench_summary()
    assert round(b["stall_torque_Nm"], 2) == 4.35 and round(b["max_spring_torque_Nm"], 2) == 2.42
    assert round(b["no_load_speed_rad_s"], 1) == 8.3 and b["reflected_inertia"] == pytest.approx(0.01)
    assert round(b["sinh_sigma_min"], 3) == 0.299 and round(b["sinh_sigma_max"], 1) == 32.6
    assert round(b["exp_sigma_max"], 1) == 65.3
    assert round(b["sinh_omega_a_min"], 1) == 8.9 and round(b["sinh_omega_a_max"]) == 93
    assert round(b["exp_omega_a_max"]) == 132
    assert round(b["exp_zeta_min"], 3) == 0.045 and round(b["exp_zeta_max"], 2) == 0.66


@pytest.mark.parametrize("law", ["sinh", "exp"])
def test_closed_loop_static_stiffness_matches_closed_form(law):
    """Two scheme-2 servos hold the motors (motor position); ±load -> link position slope
    equals the closed-form stiffness, up to the secant's sinh(a x)/(a x) at x = ±0.005 rad."""
    from ijc_rt.scenario.vsa_bench import static_stiffness
    spring = SinhSpring() if law == "sinh" else ExpSpring(k=K, a=A)
    # exp law: the pretension alpha (e^{beta p} - 1) exceeds the bench motors' 4.35 N m stall
    # torque above p = 0.78 rad (decisions.md), so its top preset is 0.7 here
    top = 0.79 if law == "sinh" else 0.7
    r = static_stiffness([0.0, 0.3, 0.6, top], spring=spring, settle=1.5)
    assert np.all(r["motor_error"] < 1e-4)                 # the servos hold the motors (motor rad)
    x = 0.5 * (r["q_plus"] - r["q_minus"])
    secant = r["sigma_closed_form"] * np.sinh(A * x) / (A * x)
    np.testing.assert_allclose(r["sigma_measured"], secant, rtol=5e-5)
    np.testing.assert_allclose(r["sigma_measured"], r["sigma_closed_form"], rtol=5e-4)
    np.testing.assert_allclose(r["sigma_closed_form"], A * ref_growth(law, r["presets"]), rtol=1e-12)
