"""The comparison study and the adaptive report: they run, and their numbers
say what the theory says (measured X_R = predicted, equivalences, learning)."""
from __future__ import annotations

import numpy as np
import pytest

from ijc_rt.studies import adaptive_report as AR
from ijc_rt.studies import compare as C


@pytest.fixture(scope="module")
def linear():
    s = C.Setup()
    table, data = C.linear_study(s)
    return s, table, data["rows"]


def test_linear_study_measures_the_predicted_X_R(linear):
    s, table, rows = linear
    assert table.count("\n") >= 11                          # header + 10 controllers
    for lab, r in rows.items():
        # 4096-count encoder: quantisation limit cycles bias the integral by < 15 %
        assert r["X_R_meas"] == pytest.approx(r["X_R_pred"], rel=0.15), lab
        assert r["discrete_damping"] > 0.3


def test_linear_study_feedforward_and_equivalence(linear):
    _, _, rows = linear
    L = [c[0] for c in C.CONTROLLERS]
    for i in range(3):
        assert rows[L[i + 3]]["max_track_err"] < rows[L[i]]["max_track_err"]     # ff helps
        u_nested, u_eq = rows[L[i + 3]]["u_dist"], rows[L[i + 6]]["u_dist"]
        np.testing.assert_allclose(u_eq, u_nested, atol=1e-9 * np.max(np.abs(u_nested)))
    # scheme 3 rejects best at equal omega_n
    assert rows[L[2]]["peak_dist_err"] < rows[L[1]]["peak_dist_err"] < rows[L[0]]["peak_dist_err"]


def test_compare_report_is_written(tmp_path):
    text = C.run_compare(str(tmp_path), plots=False, arm=False)
    assert (tmp_path / "report.md").read_text() == text
    assert "Effect of the sample period" in text and "Effect of encoder quantisation" in text


def test_arm_study_measures_joint2_X_R():
    table, data, _ = C.arm_study()
    for lab, d in data.items():
        assert np.isfinite(d["gripper_err"])
        assert d["X_R2_meas"] == pytest.approx(d["X_R2_pred"], rel=0.15), lab


def test_adaptive_controls_learn_and_beat_the_fixed_gain_baseline_on_5_2():
    base = AR.run_experiment("5.2", None)
    for model in (1, 2, 3):
        r = AR.run_experiment("5.2", model)
        assert all(m["faults"] == 0 for m in r.metrics)
        assert r.cartesian_max_err < 0.5 * base.cartesian_max_err
        # learning: b̂0 of joint 2 leaves the crude drive-model value (2.61 rad/(s V)) by more than 10 %
        # (measured 14-22 % at the end of the run for models 1-3) and stays inside its projection interval
        b0 = r.log.extra["b0_est"][:, 0, 1]
        assert np.all(np.isfinite(b0)) and abs(b0[-1] / b0[0] - 1) > 0.10, (model, b0[0], b0[-1])
        assert 0.1 * b0[0] <= b0.min() and b0.max() <= 10 * b0[0]
        th = r.log.extra["theta_j2"]
        assert th.shape[1] == {1: 11, 2: 3, 3: 7}[model]


def test_adaptive_report_runs(tmp_path):
    text = AR.run_report(str(tmp_path), plots=False, quick=True)
    assert text.count("## Experiment") == 4
    assert "The thesis's conclusions, checked" in text
