"""Joint-side coordinates for the adaptive loop (``controller.adaptive.coordinates``, issue 20 item 5;
docs/theory.md §7 "Coordinates").

The theory: with q = θ/n the regressor becomes φ_J = D φ_M (D = diag(1, 1/n_i, 1/n_j .., 1)), the target
C_R q̇ = C_R θ̇ / n_i, so θ_J = S θ_M with S = D⁻¹ / n_i, and the RLS (T4.3.14-15) maps exactly iff
F_J = D⁻¹ F_M D⁻¹.  The crude θ̂(0), the b̂0 interval and the control law map exactly; F(0) = σ I does
not (it is σ D² in motor terms).  Checked here: the input scaling against an independent computation,
the whole loop against the motor-side loop where the estimator is frozen (exactly equivalent), the C
estimator's congruence rule, and that F(0) = σ I in joint units is a different estimator."""
from __future__ import annotations

import numpy as np
import pytest

from ijc_rt import scenario as S
from ijc_rt.cli import main
from ijc_rt.core.rls import RLS, RLSConfig
from ijc_rt.core.servo import BUS_POS, BUS_VEL, IN, OUT
from ijc_rt.scenario.coordinates import JointCoordinates, in_coordinates
from ijc_rt.studies import thesis_runs as R

pytestmark = pytest.mark.filterwarnings("ignore::Warning")

GEAR = np.array([100.0, 100.0, 82.9])      # the thesis's Appendix B ratios (the shipped drives)
JOINT = {"controller": {"adaptive": {"coordinates": "joint"}}}


class _Recorder:
    """A fake bank: keeps the inputs it was stepped on, returns known outputs."""

    def __init__(self, n: int) -> None:
        self.inputs = np.zeros((n, 19))
        self.outputs = np.zeros((n, 10))
        self.seen: list[np.ndarray] = []
        self.pos0 = None

    def __len__(self) -> int:
        return self.inputs.shape[0]

    def reset(self, pos0=0.0):
        self.pos0 = np.array(pos0, float)

    def step(self):
        self.seen.append(self.inputs.copy())
        self.outputs[:] = np.arange(10.0) + 1.0
        return self.outputs, np.zeros(len(self), np.uint32)


def test_inputs_are_divided_by_the_gear_and_outputs_multiplied_back():
    rng = np.random.default_rng(5)
    rec = _Recorder(6)                                       # two arms of 3 joints
    flags = np.array([[True, True, True], [True, False, True]])
    w = JointCoordinates(rec, GEAR, flags)
    x = rng.normal(size=(6, 19)) * 1e3
    w.inputs[:] = x
    out, _ = w.step()
    got = rec.seen[-1]
    for b in range(2):
        for i in range(3):
            r, m = 3 * b + i, x[3 * b + i]
            if not flags[b, i]:
                assert np.array_equal(got[r], m)             # a motor-side servo is untouched
                assert np.array_equal(out[r], np.arange(10.0) + 1.0)
                continue
            for col in ("pos", "vel", "pos_d", "vel_d", "acc_d", "jerk_d"):
                assert got[r, IN[col]] == pytest.approx(m[IN[col]] / GEAR[i], rel=1e-15)
            assert got[r, IN.v_ff] == m[IN.v_ff]             # volts are no coordinate
            for j in range(3):
                assert got[r, BUS_POS + j] == pytest.approx(m[BUS_POS + j] / GEAR[j], rel=1e-15)
                assert got[r, BUS_VEL + j] == pytest.approx(m[BUS_VEL + j] / GEAR[j], rel=1e-15)
            for col in ("u", "u_unsat", "trace_f"):
                assert out[r, OUT[col]] == OUT[col] + 1.0
            for col in ("pos_est", "vel_est", "acc_est", "ref_v", "ref_a", "b0_est", "eps"):
                assert out[r, OUT[col]] == pytest.approx((OUT[col] + 1.0) * GEAR[i], rel=1e-15)
    w.reset(np.tile(GEAR * [0.1, 0.2, 0.3], 2))
    assert rec.pos0 == pytest.approx([0.1, 0.2, 0.3, 0.1, 20.0, 0.3], rel=1e-15)
    assert w.batch_step_pointer is None                      # the fused period would skip the scaling


def test_motor_side_default_is_not_wrapped():
    s = R.scenario("5.2", "control2")
    assert s.controller.adaptive.coordinates == "motor"
    bank = _Recorder(3)
    assert in_coordinates([s], bank, GEAR) is bank


def _frozen(coords: str, model: int, precision: str) -> object:
    # a dead zone no |ε| reaches (motor side ~1e2 rad/s at most): θ̂ stays at the crude θ̂(0) in both
    # coordinates; ideal encoder and DAC, so that rounding-level differences cross no quantiser step
    ov = {"controller": {"precision": precision, "adaptive": {"coordinates": coords, "dead_zone": 1e6}},
          "sensors": {"encoder_cpr": 0.0, "dac_bits": 0, "tach_bits": 24}}
    return R.run("5.4.1", f"control{model}", ov)


#: relative bound on the difference of the frozen runs per build: measured max |Δu| / max |u| 3.6e-15 (double),
#: 2.4e-6 (float), positions 3.6e-16 / 1.5e-8 -- the rounding of the /n and ·n; the bounds leave 40x and more
#: and a missing factor n anywhere changes u by O(1)
FROZEN_REL = {"double": 1e-12, "float": 1e-4}


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("model", [1, 2, 3])
def test_frozen_estimator_runs_are_the_same_in_both_coordinates(model, precision):
    """Position loop, crude θ̂(0) (b̂0 / n), b̂0 interval and control law map exactly: with the estimator
    frozen, the joint-side loop applies the motor-side voltages (both builds)."""
    m, j = _frozen("motor", model, precision), _frozen("joint", model, precision)
    tol = FROZEN_REL[precision]
    um, uj = m.log.u_applied[:, 0, :], j.log.u_applied[:, 0, :]
    assert np.max(np.abs(uj - um)) <= tol * np.max(np.abs(um))
    assert np.max(np.abs(j.log.pos - m.log.pos)) <= tol * np.max(np.abs(m.log.pos))
    bm, bj = m.log.extra["b0_est"][0, 0], j.log.extra["b0_est"][0, 0]     # logged motor side
    assert bj == pytest.approx(bm, rel=tol)
    th_m, th_j = m.log.extra["theta_j3"][-1], j.log.extra["theta_j3"][-1]  # the loop's own units
    assert th_j[0] == pytest.approx(th_m[0] / GEAR[2], rel=tol)           # b̂0 / n_3
    assert th_j[1] == pytest.approx(th_m[1], rel=tol)                     # r0 = c_R1 - a1: no unit change


def _regressors(m: int = 400) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Motor-side model-3 regressors of joint 1 [u, w1, w2, w2(k-1), w3, w3(k-1), 1], a target, D."""
    rng = np.random.default_rng(11)
    u = rng.normal(size=m)
    w = np.cumsum(rng.normal(size=(m + 1, 3)), axis=0) * GEAR          # motor-side velocities
    phi = np.column_stack([u, w[1:, 0], w[1:, 1], w[:-1, 1], w[1:, 2], w[:-1, 2], np.ones(m)])
    theta = np.array([2.6, -0.9, 1e-3, -5e-4, 2e-3, -1e-3, 0.5])
    y = phi @ theta + 0.01 * rng.normal(size=m)
    D = np.array([1.0, 1 / GEAR[0], 1 / GEAR[1], 1 / GEAR[1], 1 / GEAR[2], 1 / GEAR[2], 1.0])
    return phi, y, D


def _numpy_rls(phi, y, lam, F0, th0):
    """Independent a priori RLS (T4.3.14-15) with a full initial covariance F0."""
    F, th = F0.copy(), th0.copy()
    for p, t in zip(phi, y):
        Fp = F @ p
        th = th + Fp * (t - th @ p) / (1.0 + p @ Fp)
        F = (F - np.outer(Fp, Fp) / (lam + p @ Fp)) / lam
    return th


def test_rls_maps_exactly_with_the_congruent_covariance():
    """θ_J = S θ_M when F_J(0) = D⁻¹ F_M(0) D⁻¹ = σ D⁻²: the C estimator on motor-side data with σ I
    equals the independent joint-side update with σ D⁻², mapped back (rel 1e-9: rounding over 400
    updates, measured 3e-13)."""
    phi, y, D = _regressors()
    n1, sig, lam = GEAR[0], 100.0, 0.98
    cfg = RLSConfig(n=7, lam=lam, sigma=sig, bound="none", b0_index=-1, fact="full")
    c = RLS(cfg, theta0=np.zeros(7))
    c.run(phi, y, history=False)
    th_j = _numpy_rls(phi * D, y / n1, lam, np.diag(sig / D ** 2), np.zeros(7))
    S_ = 1.0 / (n1 * D)
    np.testing.assert_allclose(th_j / S_, c.theta, rtol=1e-9, atol=1e-12)


def test_c_rls_obeys_the_congruence_rule_for_a_uniform_scaling():
    """Every regressor entry x d and the target x t, F(0), reset and trace bound / d²: θ' = (t/d) θ (the
    C core itself, both sides).  d = 1/100, t = 1/82.9; rel 1e-9 (measured 9e-13)."""
    phi, y, _ = _regressors()
    d, t = 0.01, 1 / 82.9
    a = RLS(RLSConfig(n=7, lam=0.98, sigma=100.0, trace_max=1e4, reset_sigma=100.0, b0_index=-1))
    b = RLS(RLSConfig(n=7, lam=0.98, sigma=100.0 / d ** 2, trace_max=1e4 / d ** 2, reset_sigma=100.0 / d ** 2,
                      b0_index=-1))
    a.run(phi, y, history=False)
    b.run(phi * d, y * t, history=False)
    np.testing.assert_allclose(b.theta, a.theta * t / d, rtol=1e-9, atol=1e-12)
    assert a.counters["n_resets"] == b.counters["n_resets"]


def test_sigma_identity_in_joint_units_is_a_different_estimator():
    """F(0) = σ I on the joint-side regressors is σ D² in motor terms: a different prior.  While the data
    do not yet determine θ (10 samples, 7 parameters) the two estimates differ by a factor (measured: the
    worst entry off by 6.1x its value); once λ has forgotten the prior (400 samples, λ^400 = 3e-4) they
    agree (measured 2e-5).  Bounds: > 1 and < 1e-3, each a decade and more from the measurement."""
    phi, y, D = _regressors()
    n1 = GEAR[0]
    cfg = RLSConfig(n=7, lam=0.98, sigma=100.0, bound="none", b0_index=-1, fact="full")
    for m_, lo, hi in ((10, 1.0, np.inf), (400, 0.0, 1e-3)):
        m, j = RLS(cfg, theta0=np.zeros(7)), RLS(cfg, theta0=np.zeros(7))
        m.run(phi[:m_], y[:m_], history=False)
        j.run(phi[:m_] * D, y[:m_] / n1, history=False)
        back = j.theta * n1 * D                             # θ_M = S⁻¹ θ_J
        rel = np.max(np.abs(back - m.theta) / np.maximum(np.abs(m.theta), 1e-6))
        assert lo < rel < hi, (m_, rel)


def test_bad_coordinates_are_one_line_errors(tmp_path, capsys):
    with pytest.raises(S.ScenarioError) as ei:
        R.scenario("5.2", "control1", {"controller": {"adaptive": {"coordinates": "jiont"}}})
    assert ei.value.key == "controller.adaptive.coordinates" and "motor" in str(ei.value)
    p = tmp_path / "j.toml"
    p.write_text((S.SCENARIO_DIR / R.FILES["5.4.1"]).read_text()
                 + '\n[variants.bad.controller]\nscheme = "adaptive"\n[variants.bad.controller.adaptive]\n'
                   'coordinates = ""\n')
    assert main(["run", str(p), "--variant", "bad", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "coordinates" in err and "Traceback" not in err


def test_joint_coordinates_are_not_exported(tmp_path, capsys):
    p = tmp_path / "j.toml"
    p.write_text((S.SCENARIO_DIR / R.FILES["5.4.1"]).read_text()
                 + '\n[variants.js.controller]\nscheme = "adaptive"\n[variants.js.controller.adaptive]\n'
                   'coordinates = "joint"\n')
    assert main(["run", str(p), "--variant", "js", "--quiet"]) == 0
    code = main(["export-c", str(p), "--variant", "js", "-o", str(tmp_path / "h.h")])
    err = capsys.readouterr().err
    assert code == 2 and "coordinates" in err and "Traceback" not in err


def test_a_sweep_runs_joint_coordinates_as_the_scenario_runner_does(tmp_path):
    """The sweep's batched path wraps its bank like ``scenario.build`` (one batch, motor and joint points
    side by side): each point's error trace equals the single run's sample for sample."""
    pytest.importorskip("pyarrow", reason="the sweep extra (ijc_rt[sweep]) is installed by make test")
    from ijc_rt.sweep import load_results, run_sweep
    from ijc_rt.sweep.spec import parse

    ad = {"controller.scheme": "adaptive", "controller.adaptive.model": 3, "controller.adaptive.learn_amp": 0.3,
          "controller.adaptive.learn_time": 0.2, "controller.adaptive.learn_closed": True}
    spec = parse({"sweep": {"name": "coords", "base": "thesis_5_4_1", "metrics": ["err_trace"], "metrics_from": 0.0},
                  "axes": {"run": [{"name": c, "set": {**ad, "controller.adaptive.coordinates": c}}
                                   for c in ("motor", "joint")]}}, rel=S.SCENARIO_DIR)
    run_sweep(spec, tmp_path, workers=1, progress=False)
    rows = {r["run"]: r for r in load_results(tmp_path).to_pylist()}
    assert {r["status"] for r in rows.values()} == {"ok"}
    for c in ("motor", "joint"):
        ov = {"controller": {"adaptive": {"coordinates": c}}}
        want = R.errors(R.run("5.4.1", "control3", ov)).e
        got = np.array([rows[c][f"err_trace_j{j}"] for j in (1, 2, 3)], float).T
        np.testing.assert_array_equal(got, want, err_msg=c)
    assert not np.array_equal(rows["motor"]["err_trace_j3"], rows["joint"]["err_trace_j3"])
