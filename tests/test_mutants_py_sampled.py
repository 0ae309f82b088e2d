"""Cases for ``ijc_rt.design.sampled`` written because a mutant survived the other tests
(`make mutate-py`, group ``sampled``).  The verdict cache of :func:`check` is process-wide, so a
test that an earlier one warmed would never reach the code under test: these tests start from an
empty cache (``monkeypatch``) and compare with the loop built directly (:func:`sampled_loop`,
whose numbers tests/test_sampled.py checks against the C servo)."""
from __future__ import annotations

import numpy as np
import pytest

from ijc_rt import SVFConfig
from ijc_rt.design import sampled as SD
from ijc_rt.design.gains import Drive, design

DRV = Drive(9.9, 0.1)


@pytest.fixture
def cold(monkeypatch):
    """check() with an empty verdict cache (restored afterwards)."""
    cache: dict = {}
    monkeypatch.setattr(SD, "_CHECKED", cache)
    return cache


def _cfg(wn=20.0):
    return design("scheme2", DRV, wn, 0.7).servo_config(T=0.01, vel_source="svf", svf=SVFConfig(wn=150.0))


def test_check_judges_the_loop_it_builds_and_caches_the_verdict(cold):
    cfg = _cfg()
    loop = SD.sampled_loop(cfg, DRV.k_m, DRV.T_m)
    v = SD.check(cfg, DRV.k_m, DRV.T_m, on_fail="ignore")
    assert (v.stable, v.spectral_radius, v.min_damping) == (loop.stable, loop.spectral_radius, loop.min_damping)
    np.testing.assert_array_equal(v.poles, loop.poles)
    assert not v.poles.flags.writeable                     # the cached poles cannot be altered
    assert list(cold) == [(repr(cfg), DRV.k_m, DRV.T_m, False)]
    again = SD.check(cfg, DRV.k_m, DRV.T_m, on_fail="ignore")
    assert again.poles is v.poles and again.message == v.message


def test_check_keys_the_delay_and_the_drive(cold):
    """The one-sample delay and the drive constants change the loop, and so the verdict."""
    cfg = _cfg()
    plain = SD.check(cfg, DRV.k_m, DRV.T_m, on_fail="ignore")
    late = SD.check(cfg, DRV.k_m, DRV.T_m, delay=True, on_fail="ignore")
    ref = SD.sampled_loop(cfg, DRV.k_m, DRV.T_m, delay=True)
    assert late.spectral_radius == ref.spectral_radius != plain.spectral_radius
    assert len(late.poles) == len(plain.poles) + 1         # the held command is a state
    other = SD.check(cfg, 2 * DRV.k_m, 0.5 * DRV.T_m, on_fail="ignore")
    assert other.spectral_radius == SD.sampled_loop(cfg, 2 * DRV.k_m, 0.5 * DRV.T_m).spectral_radius
    assert len(cold) == 3


def test_check_cache_keeps_the_latest_256_verdicts(cold):
    for i in range(256):
        cold[("filler", i)] = (True, 0.5, 1.0, np.zeros(1))
    SD.check(_cfg(), DRV.k_m, DRV.T_m, on_fail="ignore")
    assert len(cold) == 256 and ("filler", 0) not in cold and ("filler", 1) in cold


def test_check_passes_a_loop_damped_exactly_as_required(cold):
    """ok = stable and least damping >= the requirement (a loop damped exactly as required passes)."""
    cfg = _cfg()
    z = SD.check(cfg, DRV.k_m, DRV.T_m, min_damping=0.0, on_fail="ignore").min_damping
    assert 0.0 < z < 1.0
    assert SD.check(cfg, DRV.k_m, DRV.T_m, min_damping=z, on_fail="raise").ok
    assert not SD.check(cfg, DRV.k_m, DRV.T_m, min_damping=z + 1e-12, on_fail="ignore").ok


def _mk(W):
    """Scheme 2 with the tachometer at 10 ms; stable up to omega_n = 141.7 (49.5 with a delay)."""
    return design("scheme2", DRV, W, 0.7).servo_config(T=0.01, vel_source="tach")


def _boundary(passes, a, b):
    """Largest W with passes(W) on [a, b] (passes(a), not passes(b)): plain bisection to 1e-12."""
    assert passes(a) and not passes(b)
    while b - a > 1e-12 * a:
        m = 0.5 * (a + b)
        a, b = (m, b) if passes(m) else (a, m)
    return a


def test_loop_passes_requirement_and_delay():
    k, T = DRV.k_m, DRV.T_m
    z = SD.sampled_loop(_mk(20.0), k, T).min_damping
    assert 0.5 < z < 0.9
    assert SD.loop_passes(lambda: _mk(20.0), k, T)                      # default: stability only
    assert SD.loop_passes(lambda: _mk(20.0), k, T, min_damping=z)       # damped exactly as required
    assert not SD.loop_passes(lambda: _mk(20.0), k, T, min_damping=0.9)
    assert SD.loop_passes(lambda: _mk(100.0), k, T) and not SD.loop_passes(lambda: _mk(100.0), k, T, delay=True)


@pytest.mark.parametrize("delay,zmin", [(False, 0.0), (True, 0.0), (True, 0.3)])
def test_max_omega_n_is_the_boundary_of_an_independent_bisection(delay, zmin):
    """max_omega_n returns the lower end of its final bracket: within tol = 1e-3 below the boundary
    that a bisection on sampled_loop's own verdict (written here) finds."""
    k, T = DRV.k_m, DRV.T_m

    def passes(W):
        lp = SD.sampled_loop(_mk(W), k, T, delay)
        return lp.stable and lp.min_damping >= zmin
    ref = _boundary(passes, 10.0, 1000.0)
    w = SD.max_omega_n(_mk, k, T, delay=delay, min_damping=zmin)
    assert ref * (1 - 1e-3) <= w <= ref


def test_max_omega_n_search_range_and_its_ends():
    k, T = DRV.k_m, DRV.T_m
    # a boundary at 0.1417 (omega_n scaled by 1000) lies inside the default range from lo = 0.1;
    # the bracket stops at a relative width of tol = 1e-3 there too
    ref = _boundary(lambda W: SD.sampled_loop(_mk(1000 * W), k, T).stable, 0.1, 1.0)
    w = SD.max_omega_n(lambda W: _mk(1000 * W), k, T)
    assert ref * (1 - 1e-3) <= w <= ref
    assert SD.max_omega_n(lambda W: _mk(20.0), k, T) == 2000.0          # nothing fails: hi
    assert SD.max_omega_n(lambda W: _mk(20.0), k, T, lo=1.0, hi=1.25 ** 3) == 1.25 ** 3   # hi reached exactly
    assert SD.max_omega_n(lambda W: _mk(1e4), k, T) == 0.0              # lo already fails


def _diag_loop():
    """A hand-made loop with known modes: A = diag(0.5, -0.6, 0, 0.7, 0.8), eigenvectors = I, so
    the residue of mode i is max(|C_i|, |Cu_i|) x max_j |B_ij|: 1e-3, 1e-10, 1e-3 (the pole at 0),
    0 (not reached from the inputs: B row 0) and 0 (not seen in theta or u: C_i = 0)."""
    A = np.diag([0.5, -0.6, 0.0, 0.7, 0.8])
    B = np.zeros((5, 5))
    B[0, 0], B[1, 1], B[2, 0], B[4, 2] = 1e-3, 1e-3, 1e-3, 1.0
    C = np.array([1.0, 1e-7, 1.0, 1.0, 0.0])
    return SD.SampledLoop(A=A, B=B, C=C, Cu=np.zeros(5), Du=np.zeros(5), T=0.01,
                          states=("a", "b", "c", "d", "e"))


def test_relevant_poles_keep_the_modes_reached_and_seen():
    """Relative threshold 1e-8 of the largest residue (1e-3): 1e-10 is kept, the unreached and
    the unseen modes drop out."""
    lp = _diag_loop()
    assert lp.relevant_poles().tolist() == [0.5, -0.6, 0.0]
    assert lp.relevant_poles(rel=1e-6).tolist() == [0.5, 0.0]


def test_s_poles_are_ln_z_over_T_without_the_pole_at_0():
    """s = ln(z)/T for the relevant non-zero poles, complex for a negative real z (ln 0.6 + i pi)."""
    lp = _diag_loop()
    s = lp.s_poles()
    np.testing.assert_allclose(s, [np.log(0.5) / 0.01, (np.log(0.6) + 1j * np.pi) / 0.01], rtol=1e-15)
    # least damping: the oscillatory pole's -Re(s)/|s| = -ln 0.6 / sqrt(ln^2 0.6 + pi^2)
    assert lp.min_damping == pytest.approx(-np.log(0.6) / np.hypot(np.log(0.6), np.pi), rel=1e-14)


def test_loop_state_names_and_the_adaptive_refusal():
    cfg = _cfg()
    assert SD.sampled_loop(cfg, DRV.k_m, DRV.T_m).states == ("theta", "omega", "svf1", "svf2", "I", "e_prev")
    assert SD.sampled_loop(cfg, DRV.k_m, DRV.T_m, delay=True).states[-1] == "u_held"
    import ijc_rt as ij
    ad = ij.ServoConfig(scheme="adaptive")
    with pytest.raises(ValueError) as ei:
        SD.sampled_loop(ad, DRV.k_m, DRV.T_m)
    assert str(ei.value) == "sampled_loop covers schemes 1-3 and their regulators, not 'adaptive'"


REGULATOR = {"scheme1": "pi", "scheme2": "pid", "scheme3": "pidd2"}


@pytest.mark.parametrize("scheme,X_R", [("scheme2", None), ("scheme3", 60.0), ("pi", None), ("pid", None),
                                         ("pidd2", 60.0)])
@pytest.mark.parametrize("ff,disc", [(False, "tustin"), (True, "tustin"), (True, "backward_euler")])
def test_every_scheme_and_regulator_with_references_reproduces_the_c_servo(scheme, X_R, ff, disc):
    """The sampled model against the C servo on the linear plant (independent implementations) for
    the nested schemes and the equivalent regulators (pi/pid/pidd2: the same gains, the regulator
    form of docs/theory.md §5), with velocity and acceleration references, with and without the
    decentralized feedforward on a mismatched model (ff_k_m 8, ff_T_m 0.125), Tustin and backward-Euler
    integrators.  Tolerances are
    those of tests/test_sampled.py (observed agreement ~1e-14)."""
    from firmware_sim.linear_joint import LinearDrive
    from firmware_sim.rig import SensorSuite
    from helpers import closed_loop
    nested = {v: k for k, v in REGULATOR.items()}.get(scheme, scheme)
    g = design(nested, DRV, 20.0 if nested != "scheme1" else 4.0, 0.7, X_R=X_R, k_tp=2.0, k_tv=3.0, k_ta=5.0)
    kw = dict(ff_mode="decentralized", ff_k_m=8.0, ff_T_m=0.125) if ff else {}
    cfg = g.servo_config(T=0.01, sat_u=None, svf=SVFConfig(wn=150.0), vel_source="svf", scheme=scheme, disc=disc,
                         **kw)
    loop = SD.sampled_loop(cfg, DRV.k_m, DRV.T_m)
    n = 300
    t = np.arange(n) * 0.01
    r, v, a = np.sin(2 * t), 2 * np.cos(2 * t), -4 * np.sin(2 * t)
    d = np.where(np.arange(n) >= 150, 0.05, 0.0)
    th, u = loop.simulate(np.c_[r, 20.0 * d, v, a])
    log = closed_loop([cfg], LinearDrive(DRV.k_m, DRV.T_m, 20.0), 0.01, n, pos_d=r, vel_d=v, acc_d=a, dist=d,
                      sensors=SensorSuite())
    np.testing.assert_allclose(log.pos[:, 0, 0], th, atol=1e-11)
    np.testing.assert_allclose(log.u_cmd[:, 0, 0], u, atol=1e-9 * np.max(np.abs(u)))


def test_loop_shapes_and_a_plant_given_in_place_of_the_drive():
    """B is (nX, 5) (five inputs), Du (5,); a plant given as (Ap, Bp, names) -- here the ZOH drive
    plus two extra states that nothing drives -- adds its named states in order and leaves theta
    and u as they are with the built-in drive."""
    import math
    cfg = _cfg()
    base = SD.sampled_loop(cfg, DRV.k_m, DRV.T_m)
    assert base.B.shape == (6, 5) and base.Du.shape == (5,) and base.A.shape == (6, 6)
    T, k, Tm = 0.01, DRV.k_m, DRV.T_m
    e = math.exp(-T / Tm)
    Ap = np.array([[1.0, Tm * (1 - e), 0.0, 0.0], [0.0, e, 0.0, 0.0], [0.0, 0.0, 0.5, 0.2], [0.0, 0.0, 0.0, 0.3]])
    Bp = np.array([k * (T - Tm * (1 - e)), k * (1 - e), 0.0, 0.0])
    lp = SD.sampled_loop(cfg, k, Tm, plant=(Ap, Bp, ("x1", "x2")))
    assert lp.states == base.states + ("x1", "x2") and lp.A.shape == (8, 8)
    np.testing.assert_array_equal(lp.A[6:, 6:], [[0.5, 0.2], [0.0, 0.3]])    # the extra states in order
    np.testing.assert_array_equal(lp.A[6:, :6], 0.0)
    w = np.c_[np.ones(50), np.zeros(50)]
    for x, y in zip(lp.simulate(w), base.simulate(w)):
        # rounding only: the 8-state products sum in another order (observed 1.3e-14 of a peak of 4.3)
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * np.max(np.abs(y)))
