"""The paper's §3-§5 claims in ``ijc-rt compare``: the expected verdict
table is pinned (claim -> verdict, plus the measured numbers), the saturation study, the recovery
with T_A < T_m, the ideal linear tracking case, the explained sample-period rows, and each
criterion checked on altered study results."""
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


#: The expected verdicts of ``ijc-rt compare`` (the full studies, with the arm) and the numbers behind them.
#: A change of any verdict or number fails here and must be reviewed (issue 18 item 2).  Tolerance: a re-run
#: is bit-identical (spread 0); REL = 1e-3 is 5x below the report's 3 printed digits and leaves room for a
#: platform's libm moving a quantisation threshold.  Recovery and saturation times are whole samples.
REL = 1e-3
PINNED = {
    "P-XR": ("confirmed", {"pred.0": 0.711111, "pred.1": 40.404, "pred.2": 80.8081, "meas.0": 0.711111,
        "meas.1": 40.404, "meas.2": 80.8081}),
    "P-reject": ("confirmed", {"X_R.0": 0.711581, "X_R.1": 39.7124, "X_R.2": 88.7214, "peak.0": 1.99044,
        "peak.1": 0.13083, "peak.2": 0.060977}),
    "P-rec21": ("confirmed", {"tr.0.01.0": 1.34, "tr.0.01.1": 0.44, "tr.0.001.0": 1.357, "tr.0.001.1": 0.428}),
    "P-rec3-eq-10ms": ("NOT confirmed", {"tr.0": 1.34, "tr.1": 0.44, "tr.2": 0.48}),
    "P-rec3-lt-10ms": ("confirmed", {"tr.0": 1.34, "tr.1": 0.44, "tr.2": 0.37}),
    "P-rec3-eq-1ms": ("NOT confirmed", {"tr.0": 1.357, "tr.1": 0.428, "tr.2": 0.454}),
    "P-rec3-lt-1ms": ("confirmed", {"tr.0": 1.357, "tr.1": 0.428, "tr.2": 0.289}),
    "P-perfect": ("confirmed", {"order.1.0": 1.00923, "order.1.1": 1.00093, "order.2.0": 0.99629,
        "order.2.1": 0.999827, "order.3.0": 1.02211, "order.3.1": 1.00168, "flat.1": 0.0134669, "flat.2": 0.002642,
        "flat.3": 0.00120866}),
    "P-ff": ("confirmed", {"imp.0.0": 0.893091, "imp.0.1": 0.654032, "imp.1.0": 0.283454, "imp.1.1": 0.0221284,
        "imp.2.0": 0.268279, "imp.2.1": 0.0172317}),
    "P-sat": ("confirmed", {"rows.0.t_sat": 0.48, "rows.0.ratio": 25.7676, "rows.1.t_sat": 0.6,
        "rows.1.ratio": 407.704, "rows.2.t_sat": 0.62, "rows.2.ratio": 384.679, "rows.3.t_sat": 0.6,
        "rows.3.ratio": 624.032, "rows.4.t_sat": 1.91, "rows.4.ratio": 963.142, "rows.5.t_sat": 0.63,
        "rows.5.ratio": 591.796}),
    "P-equiv": ("confirmed", {"eq.0": 0.0, "eq.1": 0.00767438, "eq.2": 0.0238409}),
    "P-arm-ff": ("confirmed", {"no": 0.145708, "ff": 0.0192534}),
    "P-arm-pid": ("confirmed", {"pid": 0.0267517, "ff": 0.0192534}),
    "P-arm-ct": ("NOT confirmed", {"ff": 0.0192534, "ct": 0.00271483}),
}


def _flat(v, pre=""):
    out = {}
    if isinstance(v, dict):
        for k, x in v.items():
            out.update(_flat(x, f"{pre}{k}."))
    elif isinstance(v, (list, tuple)):
        for i, x in enumerate(v):
            out.update(_flat(x, f"{pre}{i}."))
    elif isinstance(v, (int, float)) and not isinstance(v, bool):
        out[pre[:-1]] = float(v)
    return out


@pytest.fixture(scope="module")
def paper():
    from ijc_rt.studies.compare_arm import arm_study
    _, lin = linear_study(Setup())
    _, arm, _ = arm_study()
    return CC.all_claims(lin, recovery_study(), ideal_tracking_study(), saturation_study(), arm)


def test_the_paper_verdict_table_is_pinned(paper):
    assert [c.key for c in paper] == list(PINNED)
    for c in paper:
        verdict, numbers = PINNED[c.key]
        assert c.verdict == verdict, (c.key, c.measured)
        got = _flat(c.values)
        for n, want in numbers.items():
            tol = dict(abs=1e-9) if ("tr." in n or "t_sat" in n or want == 0.0) else dict(rel=REL)
            assert got[n] == pytest.approx(want, **tol), (c.key, n)


def test_report_prints_every_pinned_verdict(tmp_path, paper):
    text = run_compare(str(tmp_path), plots=False, arm=False)
    no_arm = [c for c in paper if not c.key.startswith("P-arm")]
    assert len(no_arm) == 11                               # 3 + 2 x 2 recovery + 4 (no arm)
    for c in no_arm:
        assert f"| {c.measured} | **{PINNED[c.key][0]}** |" in text, c.key
    assert "X_R = -33" in text                             # the old row is explained, not silent
    assert "10.0 clamp" not in text                         # the identical unsaturated rows are gone


def test_arm_claims_and_the_model_based_gap():
    """The §5 arm claims from the arm study's numbers, and decisions.md's cause of the 'comparable with a
    model-based scheme' verdict: the gap closes within 2 only with the gains a 1 ms period allows."""
    from ijc_rt.studies.compare_arm import arm_study, model_gap_sensitivity
    _, data, _ = arm_study()
    # the criteria on altered numbers (the measured verdicts are pinned above)
    from ijc_rt.studies.compare_linear import CONTROLLERS
    L = [c[0] for c in CONTROLLERS]
    alt = copy.deepcopy(data)
    alt[L[5]]["gripper_err"] = 2.0 * alt[L[2]]["gripper_err"]              # ff worse than none
    alt[L[9]]["gripper_err"] = 0.6 * alt[L[5]]["gripper_err"]              # model-based within a factor 2
    ff, pid, ct = CC.c_arm(alt)
    assert not ff.ok and not pid.ok and ct.ok
    _, gap = model_gap_sensitivity(((0.01, 20.0, 0.25), (0.001, 40.0, 4.0)))
    assert gap[0]["ratio"] > 5 and gap[0]["min_damping"] > 0.3
    assert gap[1]["ratio"] < 2 and gap[1]["min_damping"] > 0.2
