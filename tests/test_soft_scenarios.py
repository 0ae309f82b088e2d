"""Soft-joint scenarios, motor references and the sampled-data check with the link mode."""
from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest

from firmware_sim.stanford import stanford_arm
from ijc_rt.scenario import SCENARIO_DIR, ScenarioError, from_dict, load, run


def _vsa(study: str, **vsa: object) -> dict:
    return {"scenario": {"duration": 0.6, "T": 0.001, "substep": 0.00025}, "plant": {"type": "vsa"},
            "vsa": {"study": study, **vsa}}


# ---------------------------------------------------------------------- motor references
def test_full_motor_reference_solves_the_link_equation():
    """θ_d − q_d = K⁻¹(B q̈ + C q̇ + g) on elastic joints, against the arm's own RNE terms."""
    from ijc_rt.scenario.elastic_run import motor_references

    arm = stanford_arm()
    rng = np.random.default_rng(3)
    q = np.tile([0.3, 1.0, 0.6], (5, 1)) + 0.1 * rng.standard_normal((5, 3))
    qd, qdd = rng.standard_normal((5, 3)), rng.standard_normal((5, 3))
    K = np.array([1e4, 2e4, np.inf])
    th, *_ = motor_references(arm, K, np.zeros(3), q, qd, qdd, np.zeros((5, 3)), 0.01, "full")
    tau = np.array([arm.inverse_dynamics(q[i], qd[i], qdd[i]) if hasattr(arm, "inverse_dynamics")
                    else arm.mass_matrix(q[i:i + 1])[0] @ qdd[i] + arm.dynamics_terms(q[i:i + 1], qd[i:i + 1])[1][0]
                    for i in range(5)])
    np.testing.assert_allclose((th - q)[:, :2] * K[:2], tau[:, :2], rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(th[:, 2], q[:, 2])
    ths, *_ = motor_references(arm, K, np.zeros(3), q, qd, qdd, np.zeros((5, 3)), 0.01, "static")
    np.testing.assert_allclose((ths - q)[:, :2] * K[:2], arm.gravity(q)[:, :2], rtol=1e-12, atol=1e-12)


def test_sea_stanford_compensation_beats_motor_side_control_alone():
    res = run(load(SCENARIO_DIR / "sea_stanford.toml"), progress=False)
    rows = {r["label"]: r for r in res.rows}
    e2 = {k: r["joints"][1]["max_abs_err"] for k, r in rows.items()}
    assert set(rows) == {"rigid arm", "elastic, ref=link", "elastic, ref=static", "elastic, ref=full"}
    # the spring costs tracking without compensation; the full references recover most of it
    assert e2["elastic, ref=link"] > 1.5 * e2["rigid arm"]
    assert e2["elastic, ref=full"] < 0.6 * e2["elastic, ref=link"]
    assert e2["elastic, ref=static"] < e2["elastic, ref=link"]
    assert all(m["regime"] == "rigid" and m["stable"] for m in res.rows[-1]["link_mode"])


# ---------------------------------------------------------------------- VSA bench
def test_vsa_static_measured_stiffness_equals_closed_form():
    raw = {**_vsa("static", presets=3, link_viscous=0.05, points=5, x_span=0.15),
           "scenario": {"duration": 2.0, "T": 0.001, "substep": 0.00025}}
    res = run(from_dict(raw, "<t>"), progress=False)
    from firmware_sim.vsa import SinhSpring

    sp = SinhSpring()
    for r in res.rows:
        assert r["sigma_closed_form_Nm_rad"] == pytest.approx(float(sp.stiffness(r["preset_rad"])), rel=1e-12)
        # secant of the closed form over ±x_probe: measured to the settling residue
        assert abs(r["secant_rel_err"]) < 1e-4, r
        assert r["rel_err"] == pytest.approx((6.7328 * 0.005) ** 2 / 6, abs=5e-5), r
    # the measured points lie on the closed-form curve τ = A(p) sinh(a q)
    tau_cf = sp.load_torque(res.curves["q"], res.presets[:, None])
    np.testing.assert_allclose(res.curves["tau"], tau_cf, rtol=1e-3, atol=1e-6)


def test_vsa_impact_soft_joint_passes_less_torque_and_deflects_more():
    res = run(from_dict(_vsa("impact", presets=2, link_viscous=0.02, preset_max=0.6, time=0.05), "<t>"),
              progress=False)
    soft, stiff = res.rows
    assert soft["peak_link_defl_rad"] > 2 * stiff["peak_link_defl_rad"]
    assert soft["peak_net_spring_Nm"] < 0.5 * stiff["peak_net_spring_Nm"]


def test_vsa_step_reaches_the_step():
    res = run(from_dict({**_vsa("step", presets=2, link_viscous=0.05, step=0.3, time=0.05),
                         "scenario": {"duration": 2.0, "T": 0.001, "substep": 0.00025}}, "<t>"), progress=False)
    for r in res.rows:
        assert abs(r["final_err_rad"]) < 5e-3, r
        assert r["settling_s"] == r["settling_s"], r          # settled (not nan)
    assert res.signals["sigma"].shape == (2000, 2)


@pytest.mark.parametrize("raw,key", [
    (dict(_vsa("static"), vsa={"study": "static", "preset_max": 0.7}), "vsa.x_span"),
    (dict(_vsa("static"), vsa={"study": "static", "preset_max": 0.9}), "vsa.preset_max"),
    (dict(_vsa("step"), vsa={"study": "step", "eta": 0.1}), "vsa.eta"),
    (dict(_vsa("step"), drives={"R_a": 1.0}), "drives"),
    (dict(_vsa("impact"), vsa={"study": "impact", "time": 5.0}), "vsa.time"),
    ({**_vsa("step"), "plant": {"type": "rigid"}}, "vsa"),
    ({**_vsa("step"), "plant": {"type": "vsa", "stiffness": 1.0}}, "plant.stiffness"),
    ({**_vsa("step"), "vsa": {"study": "wobble"}}, "vsa.study"),
])
def test_vsa_file_errors_name_the_key(raw, key):
    with pytest.raises(ScenarioError) as ei:
        from_dict(raw, "<t>")
    assert ei.value.key == key


@pytest.mark.parametrize("T", [0.04, 1.0])
def test_vsa_period_too_long_for_the_motor_servos_is_blamed_on_T(T):
    # the bench motor servos' SVF runs at 100 rad/s: wn T < pi needs T < 0.0314 s; the bench
    # has no servo keys, so the refusal names the period the user set, not "svf.wn"
    raw = {**_vsa("impact", time=0.1), "scenario": {"duration": 5.0, "T": T, "substep": T / 4}}
    with pytest.raises(ScenarioError) as ei:
        from_dict(raw, "<t>")
    assert ei.value.key == "scenario.T" and ei.value.value == T
    assert "vsa.omega_n" in str(ei.value)


def test_vsa_period_below_the_servo_limit_is_accepted():
    # 0.02 s: wn T = 2.0 < pi, the same file as above one step inside the limit
    raw = {**_vsa("impact", time=0.1), "scenario": {"duration": 5.0, "T": 0.02, "substep": 0.005}}
    assert from_dict(raw, "<t>").T == 0.02


def test_elastic_keys_refused_on_rigid_plants_and_damping_on_rigid_joints():
    raw = load(SCENARIO_DIR / "sea_stanford.toml")    # parses
    assert raw.plant.type == "elastic"
    import tomllib
    doc = tomllib.loads((SCENARIO_DIR / "sea_stanford.toml").read_text())
    doc["plant"]["type"] = "rigid"
    with pytest.raises(ScenarioError) as ei:
        from_dict(doc, "<t>")
    assert ei.value.key.startswith("plant.")
    doc["plant"] = {"type": "elastic", "stiffness": [1e4, 0.0, 0.0], "spring_damping": [0.0, 1.0, 0.0]}
    with pytest.raises(ScenarioError, match="joint 2 is rigid"):
        from_dict(doc, "<t>")


def test_cli_runs_shipped_names_with_json():
    import json

    out = subprocess.run([sys.executable, "-m", "ijc_rt", "run", "vsa_impact", "--json", "--quiet"],
                         capture_output=True, text=True, check=True)
    doc = json.loads(out.stdout)
    assert doc["study"] == "impact" and len(doc["presets"]) == 3


# ---------------------------------------------------------------------- sampled check with the spring
def _cfg(T: float = 0.002):
    from ijc_rt.design.gains import Drive, design

    return design("scheme2", Drive(2.0, 0.05), 20.0, 0.8).servo_config(T=T, vel_source="tach")


def test_elastic_loop_tends_to_the_rigid_loop_for_a_stiff_spring():
    from ijc_rt.design.sampled import sampled_loop
    from ijc_rt.design.sampled_elastic import elastic_loop

    rigid = sampled_loop(_cfg(), 2.0, 0.05)
    stiff = elastic_loop(_cfg(), 2.0, 0.05, omega_a=3e4, ratio=3.0, zeta_s=0.7)
    w = np.zeros((400, 5))
    w[:, 0] = 1.0
    th_r, _ = rigid.simulate(w)
    x0 = np.zeros(len(stiff.A))
    th_s, _ = stiff.simulate(w, x0)
    np.testing.assert_allclose(th_s, th_r, atol=2e-3)


def test_elastic_plant_has_the_closed_form_resonance():
    from ijc_rt.design.sampled_elastic import elastic_plant

    T, wa, r = 1e-3, 50.0, 2.0
    Ap, _, _ = elastic_plant(1.0, 1e6, wa, r, T)      # T_m huge: negligible motor damping
    s = np.log(np.linalg.eigvals(Ap).astype(complex)) / T
    osc = s[np.abs(s.imag) > 1.0]
    assert np.abs(osc.imag).max() == pytest.approx(wa * np.sqrt(1 + r), rel=1e-6)


def test_check_warns_when_the_bandwidth_approaches_the_link_resonance():
    from ijc_rt.design.sampled_elastic import LinkModeWarning, check_elastic

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        far = check_elastic(_cfg(), 2.0, 0.05, omega_a=1000.0, ratio=3.0, zeta_s=0.05)
    assert far.regime == "rigid" and far.stable
    with pytest.warns(LinkModeWarning, match="approaches the link resonance"):
        near = check_elastic(_cfg(), 2.0, 0.05, omega_a=30.0, ratio=3.0, zeta_s=0.05)
    assert near.regime == "near"
    assert near.omega_r == pytest.approx(60.0)
    with pytest.raises(ValueError, match="omega_a"):
        check_elastic(_cfg(), 2.0, 0.05, omega_a=0.0, ratio=3.0)
