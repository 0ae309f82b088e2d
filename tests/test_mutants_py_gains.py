"""Cases for ``ijc_rt.design.gains`` written because a mutant survived the other tests
(`make mutate-py`, group ``gains``).  The expected values are closed forms worked out here
(first-order and notch crossings of |H(jw)| = |H(0)|/sqrt(2)) or an independent root finder
(scipy's brentq), never the module's own numbers."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ijc_rt.design.gains import Drive, Gains, bandwidth, design, predict

LEVEL = 1.0 / math.sqrt(2.0)
# bandwidth() bisects ln w until the bracket is below 1e-9 and returns its upper end, so its
# result is within a relative 1e-9 of the crossing (above it); brentq's own error is ~1e-14
BISECT = 2e-9


def crossing(num, den, a, b):
    """The crossing |H(jw)| = |H(0)|/sqrt(2) on [a, b], found by brentq (independent of bandwidth)."""
    dc = abs(np.polyval(num, 0.0) / np.polyval(den, 0.0))

    def f(w):
        return abs(np.polyval(num, 1j * w) / np.polyval(den, 1j * w)) - dc * LEVEL
    return brentq(f, a, b, xtol=1e-18, rtol=1e-14)


def test_first_order_bandwidth_is_its_pole_also_below_1_rad_s():
    """H = a/(s + a): |H(ja)| = 1/sqrt(2) exactly, so the bandwidth is a; a = 0.01 (a pole slower
    than 1 rad/s) and a single pole (the scan range comes from it alone); poles not given."""
    for a in (0.01, 3.0):
        bw = bandwidth(np.array([a]), np.array([1.0, a]))
        assert bw == pytest.approx(a, rel=BISECT) and bw >= a


def test_flat_response_has_no_bandwidth():
    """H = (s + 1)/(s + 1) never falls below the level: inf (a float)."""
    bw = bandwidth(np.array([1.0, 1.0]), np.array([1.0, 1.0]))
    assert bw == math.inf and isinstance(bw, float)


def test_no_pole_with_a_magnitude_gives_inf():
    """A constant (no poles at all) has no scan range: inf, returned at once."""
    bw = bandwidth(np.array([2.0]), np.array([1.0]))
    assert bw == math.inf and isinstance(bw, float)


def test_a_pole_at_the_origin_is_left_out_of_the_scan_range():
    """An open loop of type 1, 1/(s (s + 1)): the pole at 0 has no magnitude to scale the range by
    (log 0); the range comes from the pole at 1, so it starts at 1e-3, where |H| is already below
    the (infinite) DC level."""
    with np.errstate(divide="ignore"):
        bw = bandwidth(np.array([1.0]), np.array([1.0, 1.0, 0.0]))
    assert bw == 1e-3


def test_a_narrow_notch_is_found_on_the_4000_point_grid():
    """H = (s^2 + 1)/(s^2 + 2 z s + 1), z = 0.05: |H| < 1/sqrt(2) only where |1 - w^2| < 2 z w,
    i.e. w in (sqrt(1 + z^2) - z, sqrt(1 + z^2) + z) -- 0.04 decades wide, narrower than the
    step of a coarse grid (50 points over 6 decades: 0.12); the first crossing is the lower end."""
    z = 0.05
    bw = bandwidth(np.array([1.0, 0.0, 1.0]), np.array([1.0, 2 * z, 1.0]))
    assert bw == pytest.approx(math.sqrt(1 + z * z) - z, rel=BISECT)


def test_a_crossing_between_the_first_two_grid_points_is_bisected():
    """Zeros at +-j wz, a pole at -1: |H(jw)| = |1 - (w/wz)^2| / |1 + jw|.  wz is placed so that
    the crossing lies between the first grid point (1e-3) and the second (10**(-3 + 6/3999)):
    the result is the crossing (brentq), not a grid point."""
    wz = 1.0017e-3 / math.sqrt(1 - LEVEL)
    num, den = np.array([1.0, 0.0, wz * wz]) / (wz * wz), np.array([1.0, 1.0])
    w1 = 10 ** (-3 + 6 / 3999)
    ref = crossing(num, den, 1e-3, w1)
    assert 1e-3 < ref < w1
    assert bandwidth(num, den) == pytest.approx(ref, rel=BISECT)


def test_already_below_the_level_at_the_scan_start_returns_the_scan_start():
    """The same notch with wz = 1.5e-3: |H(j 1e-3)| = 1 - (1/1.5)^2 = 0.556 < 0.707, so the first
    w of the scan (1e-3 x the slowest pole) is returned, as a float."""
    wz = 1.5e-3
    bw = bandwidth(np.array([1.0, 0.0, wz * wz]) / (wz * wz), np.array([1.0, 1.0]))
    assert bw == 1e-3 and isinstance(bw, float)


def test_the_scan_stops_three_decades_above_the_fastest_pole():
    """Documented range: up to 1e3 x the fastest pole magnitude.  H = (k s + 1)/(s + 1) has
    |H|^2 = k^2 + (1 - k^2)/(1 + w^2); k is chosen so that it crosses 1/2 at w = 3000, beyond the
    range (pole at 1): not seen, inf.  (The lower end, 1e-3 x the slowest pole, is pinned by the
    scan-start case above: a scan from lower would find that notch's crossing at 8.1e-4.)"""
    wc = 3000.0
    k = math.sqrt((LEVEL ** 2 * (1 + wc * wc) - 1) / (wc * wc))
    num, den = np.array([k, 1.0]), np.array([1.0, 1.0])
    assert crossing(num, den, 1e3, 1e4) == pytest.approx(wc, rel=1e-9)   # the crossing exists
    assert bandwidth(num, den) == math.inf


def test_servo_config_keeps_time_constants_and_gains_between_0_and_1():
    """T_P, K_V, K_A of 0 mean 'no such gain' (ServoConfig gets 1.0); any positive value, also one
    below 1, is passed through unchanged."""
    g = Gains("scheme3", 10.0, 0.7, 5.0, 0.1, K_P=2.0, T_P=0.5, K_V=0.25, K_A=0.75, T_A=0.02)
    c = g.servo_config()
    assert (c.T_P, c.K_V, c.K_A, c.T_A) == (0.5, 0.25, 0.75, 0.02)
    z = Gains("scheme1", 10.0, 0.7, 5.0, 0.1, K_P=2.0).servo_config()
    assert (z.T_P, z.K_V, z.K_A) == (1.0, 1.0, 1.0)


def test_to_control_names_both_transfer_functions():
    """The python-control form keeps the two names of Prediction (ref_to_pos, dist_to_pos) and
    the same coefficients."""
    p = predict(design("scheme2", Drive(2.0, 0.05), 20.0, 0.7))
    tf = p.to_control()
    assert sorted(tf) == ["dist_to_pos", "ref_to_pos"]
    for k in tf:
        num, den = getattr(p, k)
        assert np.allclose(np.ravel(tf[k].num[0][0]), num) and np.allclose(np.ravel(tf[k].den[0][0]), den)


def test_gains_that_overflow_or_vanish_are_refused_naming_them():
    """Scheme 2 with k_TV = 1e-320 (positive, subnormal): K_V = 2 zeta omega_n/(k_m k_TV) = inf and
    K_P = omega_n^2/(k_m k_TP K_V) = 0 -- both named, K_P first (the order of the design)."""
    from ijc_rt.design.gains import DesignError
    with pytest.raises(DesignError) as ei:
        design("scheme2", Drive(1.0, 0.1), 10.0, 1.0, k_tv=1e-320)
    assert ei.value.condition == "finite, positive gains (representable in floating point)"
    assert ei.value.detail == "scheme2 at omega_n = 10 rad/s, zeta = 1 gives K_P = 0, K_V = inf"


def test_design_transducer_constants_default_to_1():
    """Without k_TP, k_TV, k_TA the design assumes 1: scheme 3 closed forms (docs/theory.md §2,
    P24-26) K_P = omega_n k_TV/(2 zeta k_TP), K_A = (k_m X_R/omega_n^2 - 1)/(k_m k_TA),
    K_V = X_R/(K_P k_TP K_A) with every k = 1."""
    km, wn, z, X = 9.9, 20.0, 0.7, 60.0
    g = design("scheme3", Drive(km, 0.1), wn, z, X_R=X)
    assert (g.k_tp, g.k_tv, g.k_ta) == (1.0, 1.0, 1.0)
    K_P, K_A = wn / (2 * z), (km * X / wn ** 2 - 1) / km
    assert g.K_P == pytest.approx(K_P, rel=1e-15) and g.K_A == pytest.approx(K_A, rel=1e-15)
    assert g.K_V == pytest.approx(X / (K_P * K_A), rel=1e-14)


def test_prediction_carries_the_design_figures():
    """X_R and T_R of the prediction are the design's (scheme 1: T_R = max(T_P, 1/(zeta omega_n)))."""
    g = design("scheme1", Drive(9.9, 0.1), 2.0, 0.7)
    p = predict(g)
    assert (p.X_R, p.T_R) == (g.X_R, g.T_R) and g.T_R == max(g.T_P, 1 / (0.7 * 2.0))


# design() refusals: (scheme, drive (k_m, T_m), omega_n, zeta, keywords, condition, detail).  The
# numbers in the details were checked by hand: 1/(2 x 0.7 x 0.1) = 7.143; on the boundary
# 1/T_m = 8 = 2 zeta omega_n exactly (p = 0 is refused); omega_n^2/k_m = 400/9.9 = 40.404;
# k_m K_A k_TA = k_m X_R/omega_n^2 - 1 = 0.485 and 11 omega_n^2/k_m = 444.4; in the underflow
# case T_m omega_n^2 = 9e-334 rounds to 0, so K_P = X/k_TP = 0 and T_P = inf are both named.
DESIGN_REFUSALS = [
    pytest.param('scheme3', (9.9, 0.1), 20.0, 0.7, {'X_R': 20.0 * 20.0 / 9.9},
                 'X_R > omega_n^2 / k_m (else K_A k_TA <= 0, P25)',
                 'X_R = 40.404 <= 40.404; short by 0', id='scheme 3 X_R exactly omega_n^2/k_m'),
    # K_P k_TP K_A = (omega_n k_TV/(2 zeta)) K_A = 1.4e-19 x 4.9e-309 underflows: K_V = inf, named
    pytest.param('scheme3', (9.9, 0.1), 20.0, 0.7, {'X_R': 60.0, 'k_tv': 1e-20, 'k_ta': 1e307},
                 'finite, positive gains (representable in floating point)',
                 'scheme3 at omega_n = 20 rad/s, zeta = 0.7 gives K_V = inf', id='scheme 3 K_V overflows'),
    pytest.param('scheme3', (9.9, 0.1), 20.0, 0.7, {'X_R': 60.0, 'k_tp': 1e-320},
                 'finite, positive gains (representable in floating point)',
                 'scheme3 at omega_n = 20 rad/s, zeta = 0.7 gives K_P = inf, K_V = 0', id='scheme 3 K_P overflows'),
    # X_R one ulp above omega_n^2/k_m: k_m X_R/omega_n^2 - 1 ~ 1e-16, / (k_m k_TA = 9.9e308) -> K_A = 0
    pytest.param('scheme3', (9.9, 0.1), 20.0, 0.7, {'X_R': math.nextafter(400 / 9.9, 1e9), 'k_ta': 1e308},
                 'finite, positive gains (representable in floating point)',
                 'scheme3 at omega_n = 20 rad/s, zeta = 0.7 gives K_V = inf, K_A = 0', id='scheme 3 K_A underflows'),
    pytest.param('scheme2', (1e30, 0.1), 1e-150, 0.7, {},
                 'omega_n^2 / k_m representable in floating point (neither 0 nor inf)',
                 'omega_n = 1e-150 rad/s, k_m = 1e+30', id='omega_n^2/k_m underflows, omega_n^2 k_m does not'),
    pytest.param('scheme2', (1e+200, 0.1), 1e-200, 0.7, {},
                 'omega_n^2 / k_m representable in floating point (neither 0 nor inf)',
                 'omega_n = 1e-200 rad/s, k_m = 1e+200', id='omega_n^2/k_m underflows'),
    pytest.param('scheme2', (1.0, 0.1), 1e+200, 0.7, {},
                 'omega_n^2 / k_m representable in floating point (neither 0 nor inf)',
                 'omega_n = 1e+200 rad/s, k_m = 1', id='omega_n^2/k_m overflows'),
    pytest.param('scheme1', (9.9, 0.1), 10.0, 0.7, {},
                 '2 zeta omega_n T_m < 1 (dominant poles no faster than -1/(2 T_m))',
                 '2*0.7*10*0.1 = 1.4 >= 1; largest omega_n for this zeta is 7.143 rad/s (exclusive)', id='scheme 1 too fast'),
    pytest.param('scheme1', (9.9, 0.125), 8.0, 0.5, {},
                 '2 zeta omega_n T_m < 1 (dominant poles no faster than -1/(2 T_m))',
                 '2*0.5*8*0.125 = 1 >= 1; largest omega_n for this zeta is 8 rad/s (exclusive)', id='scheme 1 on the boundary p = 0'),
    pytest.param('scheme1', (1.0, 1e-10), 3e-162, 1.0, {},
                 'finite, positive gains (representable in floating point)',
                 'scheme1 at omega_n = 3e-162 rad/s, zeta = 1 gives K_P = 0, T_P = inf', id='scheme 1 gain underflows'),
    pytest.param('scheme3', (9.9, 0.1), 20.0, 0.7, {},
                 'X_R given for scheme 3',
                 'scheme 3 sets X_R independently: pass X_R', id='scheme 3 without X_R'),
    pytest.param('scheme3', (9.9, 0.1), 20.0, 0.7, {'X_R': 40.0},
                 'X_R > omega_n^2 / k_m (else K_A k_TA <= 0, P25)',
                 'X_R = 40 <= 40.404; short by 0.40404', id='scheme 3 X_R too small'),
    pytest.param('scheme3', (9.9, 0.1), 20.0, 0.7, {'X_R': 60.0, 'cancel': 'high_gain'},
                 'k_m K_A k_TA >> 1 for the high-gain alternative (here >= 10)',
                 'k_m K_A k_TA = 0.485; raise X_R above 444.4', id='scheme 3 high gain too low'),
    pytest.param('scheme3', (9.9, 0.1), 20.0, 0.7, {'X_R': 60.0, 'cancel': 'zero'},
                 "cancel in {'pole', 'high_gain'}",
                 "got 'zero'", id='scheme 3 unknown cancel'),
]


@pytest.mark.parametrize("scheme,drive,wn,z,kw,condition,detail", DESIGN_REFUSALS)
def test_design_refusals_name_the_condition_and_the_numbers(scheme, drive, wn, z, kw, condition, detail):
    from ijc_rt.design.gains import DesignError
    with pytest.raises(DesignError) as ei:
        design(scheme, Drive(*drive), wn, z, **kw)
    assert (ei.value.condition, ei.value.detail) == (condition, detail)


def test_high_gain_alternative_places_T_A_from_the_loop_gain():
    """cancel='high_gain': T_A = 10 T_m/(k_m K_A k_TA) with k_m K_A k_TA = k_m X_R/omega_n^2 - 1
    (= 9.9 x 600/400 - 1 = 13.85 >= 10, whatever k_TA); the loop gain exactly 10 (k_m = omega_n = 1,
    X_R = 11) is accepted, T_A = T_m."""
    for k_ta in (1.0, 5.0):
        g = design("scheme3", Drive(9.9, 0.1), 20.0, 0.7, X_R=600.0, k_ta=k_ta, cancel="high_gain")
        assert g.T_A == pytest.approx(10 * 0.1 / (9.9 * 600 / 400 - 1), rel=1e-14)
    assert design("scheme3", Drive(1.0, 0.1), 1.0, 0.7, X_R=11.0, cancel="high_gain").T_A == 0.1


def test_extreme_but_representable_design_is_not_refused():
    """omega_n = 1e100, k_m = 1e200: omega_n^2/k_m = 1 (omega_n^2 k_m would overflow, it is not what
    is checked); scheme 2 closed forms K_V = 2 zeta omega_n/k_m, K_P = omega_n^2/(k_m K_V)."""
    g = design("scheme2", Drive(1e200, 0.1), 1e100, 0.7)
    assert g.K_V == pytest.approx(1.4e-100, rel=1e-15) and g.K_P == pytest.approx(1 / 1.4e-100, rel=1e-15)


def test_scheme1_design_keeps_what_it_was_given():
    """Scheme 1 (docs/theory.md §2): p = 1/T_m - 2 zeta omega_n, X_R = T_m omega_n^2 p/k_m,
    K_P = X_R/k_TP; omega_n, zeta and the unused transducer constants are stored as given."""
    km, Tm, wn, z = 9.9, 0.1, 2.0, 0.7
    g = design("scheme1", Drive(km, Tm), wn, z, k_tp=2.0, k_tv=3.0, k_ta=5.0)
    p = 1 / Tm - 2 * z * wn
    assert (g.omega_n, g.zeta, g.k_tp, g.k_tv, g.k_ta) == (wn, z, 2.0, 3.0, 5.0)
    assert g.X_R == pytest.approx(Tm * wn * wn * p / km, rel=1e-15)
    assert g.K_P == pytest.approx(g.X_R / 2.0, rel=1e-15) and g.real_pole == pytest.approx(-p, rel=1e-15)
    # K_P = X_R/k_TP is checked, not X_R k_TP: k_TP = 1e300 with X_R = 8.6e10 designs (K_P = 8.6e-290)
    h = design("scheme1", Drive(0.1, 1e-6), 1e5, 0.7, k_tp=1e300)
    assert h.K_P == pytest.approx(h.X_R / 1e300, rel=1e-15) and h.K_P > 0


@pytest.mark.parametrize("scheme,wn,X_R", [("scheme2", 2.0, None), ("scheme2", 100.0, None),
                                            ("scheme3", 2.0, 1.0), ("scheme3", 100.0, 2000.0)])
def test_schemes_2_3_store_inputs_and_the_recovery_time(scheme, wn, X_R):
    """T_R = max(T_V or T_A (= T_m, pole cancellation), 1/(zeta omega_n)) (docs/theory.md §2):
    omega_n = 2 gives 1/(0.7 x 2) = 0.714 s > T_m = 0.1 s, omega_n = 100 gives T_m; the given
    omega_n, zeta and transducer constants are stored."""
    z, Tm = 0.7, 0.1
    g = design(scheme, Drive(9.9, Tm), wn, z, X_R=X_R, k_tp=2.0, k_tv=3.0, k_ta=5.0)
    assert (g.scheme, g.omega_n, g.zeta, g.k_tp, g.k_tv, g.k_ta) == (scheme, wn, z, 2.0, 3.0, 5.0)
    assert g.T_R == max(Tm, 1 / (z * wn))
    assert (g.T_V, g.T_A) == ((Tm, 0.0) if scheme == "scheme2" else (0.0, Tm))


DRV_G = Drive(9.9, 0.1)


def test_design_refuses_a_regulator_name_and_takes_a_huge_k_tp():
    """design() places the nested schemes only: 'pid' is refused naming the three; k_TP = 1e200
    (K_P = omega_n k_TV/(2 zeta k_TP) = 1.4e-199) still designs, K_V = X_R/(K_P k_TP K_A) with
    K_P k_TP = omega_n/(2 zeta) = 14.29."""
    from ijc_rt.design.gains import DesignError
    with pytest.raises(DesignError) as ei:
        design("pid", DRV_G, 20.0, 0.7)
    assert (ei.value.condition, ei.value.detail) == ("scheme in {scheme1, scheme2, scheme3}", "got 'pid'")
    g = design("scheme3", DRV_G, 20.0, 0.7, X_R=60.0, k_tp=1e200)
    K_A = (9.9 * 60.0 / 400.0 - 1) / 9.9
    assert g.K_V == pytest.approx(60.0 / (20.0 / 1.4 * K_A), rel=1e-13)

