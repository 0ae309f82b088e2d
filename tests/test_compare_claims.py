"""The paper's §3-§5 claims in ``ijc-rt compare`` (issue 13 item 5): the saturation study, the
recovery with T_A < T_m, the ideal linear tracking case, the explained sample-period rows, and the
verdicts computed from the numbers by each claim's criterion."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from ijc_rt.studies import compare_claims as CC
from ijc_rt.studies.compare import run_compare
from ijc_rt.studies.compare_ideal import ideal_tracking_study
from ijc_rt.studies.compare_linear import Setup, config_for, disturbance_run, linear_study, run_linear
from ijc_rt.studies.compare_recovery import recovery_study
from ijc_rt.studies.compare_saturation import LIMITS, saturation_study


@pytest.fixture(scope="module")
def sat():
    return saturation_study()


@pytest.fixture(scope="module")
def ideal():
    return ideal_tracking_study(periods=(0.01, 0.001))


@pytest.fixture(scope="module")
def rec():
    return recovery_study()


def test_each_limit_really_saturates_and_only_that_one(sat):
    got = {(d["scheme"], d["limit"]) for d in sat["rows"]}
    assert got == {(k, lim) for k, lims in LIMITS.items() for lim in lims}
    for d in sat["rows"]:
        assert d["t_sat"] > 0.1, d                       # the limit acts for a sizeable part of the move
        assert d["t_other"] == 0.0, d                    # and no other limit does
        assert d["e_sat"] > 10 * d["e0_sat"], d          # tracking lost while it acts
        assert d["e_after"] < 0.5 * d["e_sat"], d        # and regained afterwards


@pytest.mark.parametrize("lim", [2.0, 3.0])
def test_velocity_limit_loss_is_the_velocity_area_it_cuts_off(lim):
    """Independent of the study's bookkeeping: with sat_V the joint falls behind by the area the limit
    cuts off the reference velocity, int (θ̇_d - lim)+ dt, and the limited reference equals the limit."""
    import dataclasses
    from ijc_rt.core.config import Limit
    from ijc_rt.studies.compare_ideal import ideal_config, ideal_setup
    s = ideal_setup(0.01, duration=3.0)
    cfg = dataclasses.replace(ideal_config(s, 2, True), sat_v=Limit.symmetric(lim))
    log = run_linear(s, [("v", cfg, False)])["log"]
    on = (log.status[:, 0, 0].astype(np.int64) & 3) != 0
    assert on.sum() > 10
    np.testing.assert_allclose(np.abs(log.ref_v[on, 0, 0]), lim, rtol=1e-12)
    deficit = float(np.sum(np.clip(log.vel_d[:, 0, 0] - lim, 0, None)) * s.T)
    assert np.max(np.abs(log.err[:, 0, 0])) == pytest.approx(deficit, rel=0.06)


def test_saturation_claim_verdict_follows_its_criterion(sat):
    assert CC.c_saturation_loses_tracking(sat).ok
    weak = copy.deepcopy(sat)
    weak["rows"][0]["ratio"] = 9.9                       # one limit that does not lose tracking
    assert not CC.c_saturation_loses_tracking(weak).ok
    idle = copy.deepcopy(sat)
    idle["rows"][-1]["t_sat"] = 0.0                      # one limit that never acts
    assert not CC.c_saturation_loses_tracking(idle).ok


def test_ideal_feedforward_error_is_first_order_in_T(ideal):
    for k in (1, 2, 3):
        d = ideal["data"][k]
        assert d["ff"][1] == pytest.approx(d["ff"][0] / 10, rel=0.1)     # ten times smaller per decade
        assert d["no_ff"][1] == pytest.approx(d["no_ff"][0], rel=0.05)   # no ff: T-independent
        assert d["ff"][1] < 0.01 * d["no_ff"][1]
        assert max(d["t_sat"]) == 0.0
    assert CC.c_perfect_tracking(ideal).ok
    bad = copy.deepcopy(ideal)
    bad["data"][2]["order"] = [0.5]
    assert not CC.c_perfect_tracking(bad).ok


def test_recovery_with_T_A_below_T_m_beats_scheme_2_at_both_periods(rec):
    for T, d in rec["data"].items():
        s1, s2 = d["scheme 1"]["t_recovery"], d["scheme 2"]["t_recovery"]
        eq, eq4, lt = d["scheme 3, T_A = T_m"], d["scheme 3, g = 4, T_A = T_m"], d[rec["lt"]]
        assert lt["X_R_pred"] == pytest.approx(eq4["X_R_pred"])          # only T_A changed
        assert lt["gTA_over_Tm"] == pytest.approx(2.0)                    # the paper's k_m K_A k_TA T_A > T_m
        assert lt["t_recovery"] < s2 < s1, T
        assert eq["t_recovery"] == pytest.approx(s2, rel=0.15), T       # same T_R by design
        assert lt["min_damping"] > 0.2 and lt["t_sat"] == 0.0
        # the real disturbance pole of the acceleration loop, (T_m + g T_A)/(1 + g), g = 4
        assert lt["T_R_pole"] == pytest.approx(max((0.1 + 4 * 0.05) / 5, 1 / (0.7 * 20)))
        assert CC.c_recovery_3(rec, T, equal=False).ok
        assert not CC.c_recovery_3(rec, T, equal=True).ok
    # the report's note: at 10 ms g = 4 with T_A = T_m has no sampled-data stability, T_A = T_m/2 has
    assert rec["data"][0.01]["scheme 3, g = 4, T_A = T_m"]["min_damping"] < 0
    assert CC.c_recovery_2_vs_1(rec).ok


def test_ta_sweep_recovery_shrinks_with_T_A_at_1ms():
    from ijc_rt.studies.compare_recovery import ta_sweep
    _, out = ta_sweep(fractions=(1.0, 0.5, 0.25))
    r = [out[(0.001, f)] for f in (1.0, 0.5, 0.25)]
    assert r[0] > r[1] > r[2]


def test_xr_formulas_claim():
    c = CC.c_xr_formulas()
    assert c.ok
    for m, p in zip(c.values["meas"], c.values["pred"]):
        assert m == pytest.approx(p, rel=0.01)


def test_the_minus_33_row_is_encoder_noise_through_the_svf():
    """The report's explanation: 1 ms, g = 4, ζ_f = 3, ω_f = 1000 saturates with the encoder and not without;
    ω_f = 300 removes it."""
    base = Setup()
    out = {}
    for wf, cpr in ((1000.0, 4096), (1000.0, None), (300.0, 4096)):
        s = Setup(**{**base.__dict__, "T": 0.001, "svf_wn": wf, "svf_zeta3": 3.0, "accel_gain": 4.0,
                     "encoder_cpr": cpr})
        m = disturbance_run(s, [("S3", config_for(s, "scheme3", True), False)])[0]
        out[(wf, cpr)] = m
    X = 20.0 ** 2 * (1 + 4.0) / 9.9                   # X_R = ω_n² (1 + g)/k_m
    assert out[(1000.0, 4096)]["time_in_sat"] > 1.0
    assert not math.isclose(out[(1000.0, 4096)]["X_R_meas"], X, rel_tol=0.5)
    assert out[(1000.0, None)]["time_in_sat"] == 0.0
    assert out[(1000.0, None)]["X_R_meas"] == pytest.approx(X, rel=0.01)
    assert out[(300.0, 4096)]["time_in_sat"] == 0.0
    assert out[(300.0, 4096)]["X_R_meas"] == pytest.approx(X, rel=0.1)


def test_report_prints_every_computed_verdict(tmp_path, sat, ideal, rec):
    text = run_compare(str(tmp_path), plots=False, arm=False)
    _, lin = linear_study(Setup())
    full_ideal = ideal_tracking_study()
    claims = CC.all_claims(lin, rec, full_ideal, sat)
    assert len(claims) == 11                               # 3 + 2 x 2 recovery + 4 (no arm)
    for c in claims:
        assert f"| {c.measured} | **{c.verdict}** |" in text, c.key
    assert "X_R = -33" in text                             # the old row is explained, not silent
    assert "10.0 clamp" not in text                         # the identical unsaturated rows are gone


def test_arm_claims_and_the_model_based_gap():
    """The §5 arm claims from the arm study's numbers, and decisions.md's cause of the 'comparable with a
    model-based scheme' verdict: the gap closes within 2 only with the gains a 1 ms period allows."""
    from ijc_rt.studies.compare_arm import arm_study, model_gap_sensitivity
    _, data, _ = arm_study()
    ff, pid, ct = (CC.c_arm(data)[i] for i in range(3))
    assert ff.ok == (ff.values["ff"] < ff.values["no"]) and ff.ok
    assert pid.ok == (pid.values["ff"] < pid.values["pid"])
    assert ct.ok == (ct.values["ff"] <= 2 * ct.values["ct"]) and not ct.ok
    _, gap = model_gap_sensitivity(((0.01, 20.0, 0.25), (0.001, 40.0, 4.0)))
    assert gap[0]["ratio"] > 5 and gap[0]["min_damping"] > 0.3
    assert gap[1]["ratio"] < 2 and gap[1]["min_damping"] > 0.2
