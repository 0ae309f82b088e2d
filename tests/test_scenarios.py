"""Scenario files: every shipped scenario round-trips (file -> run -> metrics)
within its predicted error bound; bad files are rejected with the key named; settings are
never silently dropped; the CLI's ``run --json`` output is complete and strict.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ijc_rt import scenario as S
from ijc_rt.cli import main

SCEN = Path(__file__).resolve().parents[1] / "firmware_sim" / "scenarios"
SHIPPED = sorted(SCEN.glob("*.toml"))


@pytest.fixture(scope="module")
def results():
    return {p.stem: S.run(S.load(p), progress=False) for p in SHIPPED}


def test_all_thesis_scenarios_and_a_default_are_shipped():
    names = {p.stem for p in SHIPPED}
    assert {"default", "thesis_5_2", "thesis_5_3", "thesis_5_4_1", "thesis_5_4_2"} <= names


# VSA bench: tests/test_soft_scenarios.py; gain_schedule changes its gains mid-run, so the linear
# prediction of one designed loop does not describe it: tests/test_gain_schedule.py
@pytest.mark.parametrize("name", [p.stem for p in SHIPPED if not p.stem.startswith("vsa_")
                                  and p.stem != "gain_schedule"])
def test_scenario_round_trip_within_predicted_bound(results, name):
    """The plant follows the linear theory: measured max error <= 1.5 x the
    exact sampled-data LINEAR prediction (scenario.linear_prediction: the
    designed loop, the feedforward and the disturbance voltage (R_a/k_t) d of
    docs/theory.md §1 along the desired path) + 2 encoder counts + one
    tachometer LSB.  The 1.5 covers what the linear model leaves out (d on the
    actual rather than the desired path, configuration-dependent inertia); the
    measured/predicted ratios are 0.8-1.3 here.  With computed torque the
    residual d is ~0 by construction and the error is all second-order, so
    those runs are held to the bound of the same run without it."""
    r = results[name]
    c = r.scenario.controller
    if c.type != "decentralized":
        # centralized PD(+gravity): a regulation law; at steady velocity K_P e = K_D q'_d,
        # so the lag is about (K_D/K_P) max|q'_d| (joint space; x2 for the transients)
        for m in r.metrics:
            assert m["faults"] == 0 and abs(m["final_err"]) < 1e-3
        if c.type == "op_space_pd":
            # no closed-form lag for the Cartesian law near the singular cylinder (its lag is far
            # above (K_D/K_P) |p'_d|), so the run is pinned: max |e| per joint [rad, rad, m] and at
            # the gripper [m], measured by `python tests/measure_tolerances.py scenarios`.  The run
            # is deterministic (compiled-kernel and numpy-RK4 plant paths agree to < 1e-8
            # relative); rel 1e-3 leaves room for roundoff-level changes of the integration and
            # catches any change of the law, its gains or the plant (0.1 % of the lag).
            got = [m["max_abs_err"] for m in r.metrics] + [r.cartesian_max_err]
            assert got == pytest.approx([0.88478, 0.81296, 0.25790, 0.25814], rel=1e-3)
        if c.type == "pd_gravity":
            lag = c.Kd / c.Kp * np.max(np.abs(r.built.qd_d), axis=0)
            for m, b in zip(r.metrics, lag):
                assert m["max_abs_err"] <= 2.0 * b
        return
    if r.scenario.controller.computed_torque != "none":
        plain = S.load(r.scenario.source)
        plain.controller.computed_torque = "none"
        bound = S.error_bound(S.build(plain))
    else:
        bound = S.error_bound(r.built)
    for m, bnd in zip(r.metrics, bound):
        assert m["faults"] == 0
        assert np.isfinite(m["max_abs_err"])
        assert m["max_abs_err"] <= bnd, (name, m, bnd)
        assert abs(m["final_err"]) < 2e-3        # settled by the end (rad, rad, m)
        assert m["time_in_saturation"] == 0.0


def test_linear_prediction_matches_the_nonlinear_plant_closely(results):
    """On the thesis runs without computed torque the linear sampled-data model
    predicts the max error of every excited joint within 15 %.

    Tolerance from the measured ratios measured/predicted (`python tests/measure_tolerances.py
    scenarios`): 5.2: 1.128, 1.008, 0.988; 5.4.2: 0.994, 0.999, 1.001; 5.4.1: 0.995, 0.956 -- the
    worst is 12.8 % (5.2 joint 1: the coupling and gravity the decoupled model leaves out);
    15 % is that plus 2 points for roundoff-level changes of the plant, not the 35 % it was."""
    for name in ("thesis_5_2", "thesis_5_4_2", "thesis_5_4_1"):
        r = results[name]
        pred = np.max(np.abs(S.linear_prediction(r.built)), axis=0)
        meas = np.array([m["max_abs_err"] for m in r.metrics])
        big = pred > 1e-4
        assert big.any()
        np.testing.assert_allclose(meas[big], pred[big], rtol=0.15)


def test_computed_torque_and_decentralized_feedforward_improve_tracking(results):
    base = S.load(SCEN / "thesis_5_2.toml")
    no_ff = S.load(SCEN / "thesis_5_2.toml")
    no_ff.controller.ff = "none"
    r_no = S.run(no_ff, progress=False)
    r_dec = results["thesis_5_2"]
    r_ct = results["default"]      # same path, + full computed torque
    e = lambda r: np.array([m["max_abs_err"] for m in r.metrics])   # noqa: E731
    assert np.all(e(r_dec) < 0.5 * e(r_no))
    assert np.all(e(r_ct) <= e(r_dec))
    assert r_ct.cartesian_max_err < 0.5 * r_dec.cartesian_max_err
    assert base.controller.computed_torque == "none"


def test_payload_grasp_droop_and_recovery():
    """5.3 without the return leg: grasping the cube makes joint 2 droop, the
    integral action recovers it; the droop is what the linear model predicts."""
    s = S.load(SCEN / "thesis_5_3.toml")
    s.trajectory.segments = s.trajectory.segments[:1]
    s.duration = 1.3
    r = S.run(s, progress=False)
    gear = np.asarray(s.drives.gear)
    e2 = (r.log.pos_d - r.log.pos)[:, 0, 1] / gear[1]
    k = int(round(0.75 / s.T))
    droop = np.max(np.abs(e2[k:k + 30]))
    assert droop > 5 * np.max(np.abs(e2[k - 10:k]))          # the cube makes joint 2 droop ...
    assert np.max(np.abs(e2[k + 40:])) < 0.15 * droop         # ... and within 0.4 s it has recovered
    pred = S.linear_prediction(r.built)[:, 1]
    # measured droop / predicted = 1.156 (tests/measure_tolerances.py scenarios): the linear model
    # sees the cube's weight, not the inertia change it brings; 20 % = that 15.6 % plus a margin
    assert droop == pytest.approx(np.max(np.abs(pred[k:k + 30])), rel=0.20)


def test_cli_run_json(capsys):
    assert main(["run", str(SCEN / "thesis_5_4_2.toml"), "--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["scenario"] == "thesis-5.4.2"
    assert len(out["joints"]) == 3
    assert {"max_abs_err", "rms_err", "final_err", "peak_voltage", "time_in_saturation",
            "faults"} <= set(out["joints"][0])


BASE = (SCEN / "thesis_5_4_2.toml").read_text()


def _bad(tmp_path, text):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("edit,key,why", [
    (lambda t: t.replace("duration = 1.2", "duration = -1.2"), "scenario.duration", "> 0"),
    (lambda t: t.replace("duration = 1.2", 'duration = "long"'), "scenario.duration", "number"),
    (lambda t: t.replace("substep = 0.0025", "substep = 0.003"), "scenario.substep", "multiple"),
    (lambda t: t.replace("[plant]", "[plant]\nspeed = 3"), "plant.speed", "unknown key"),
    (lambda t: t.replace("[drives]\n", "[drives]\nR_a = [1.0, 2.0]\n").replace("R_a = 1.0\n", ""),
     "drives.R_a", "3 values"),
    (lambda t: t.replace('scheme = "scheme3"', 'scheme = "scheme9"'), "controller.scheme", "one of"),
    (lambda t: t.replace("omega_n = 20.0", "omega_n = 0.0"), "controller.omega_n", "> 0"),
    (lambda t: t.replace('kind = "joint_quintic"', 'kind = "spline"'), "trajectory.segment[0].kind", "one of"),
    (lambda t: t.replace("t1 = 1.2", "t1 = 9.0"), "trajectory.segment[0].t1", "after the run"),
    (lambda t: t.replace("dac_bits = 16", "dac_bits = 40"), "sensors.dac_bits", "[0, 32]"),
])
def test_bad_scenario_files_name_the_key(tmp_path, edit, key, why):
    text = edit(BASE)
    assert text != BASE
    with pytest.raises(S.ScenarioError) as ei:
        S.load(_bad(tmp_path, text))
    assert ei.value.key == key
    assert why in str(ei.value)
    assert key in str(ei.value)


def test_unreachable_line_is_rejected_with_the_point(tmp_path):
    # the end point lies inside the cylinder of radius d2 around the joint-1 axis
    text = (SCEN / "thesis_5_2.toml").read_text().replace("to = [0.325, 0.4, 0.5]", "to = [0.03, 0.0, 0.7]")
    with pytest.raises(S.ScenarioError) as ei:
        S.load(_bad(tmp_path, text))
    assert "trajectory.segment[0]" in ei.value.key
    assert "0.03" in str(ei.value)


def test_infeasible_design_in_a_scenario_names_the_inequality(tmp_path):
    text = BASE.replace('scheme = "scheme3"', 'scheme = "scheme1"').replace("omega_n = 20.0", "omega_n = 200.0")
    s = S.load(_bad(tmp_path, text))
    with pytest.raises(S.ScenarioError, match="2 zeta omega_n T_m < 1"):
        S.build(s)


def test_cli_reports_bad_file_and_exits_2(tmp_path, capsys):
    p = _bad(tmp_path, BASE.replace("[plant]", "[plant]\nspeed = 3"))
    assert main(["run", str(p), "--quiet"]) == 2
    assert "plant.speed" in capsys.readouterr().err


# ----------------------------------------------------------------------------
# schema, dataclasses and docs/scenarios.md cannot drift apart
# ----------------------------------------------------------------------------
def _doc_tables() -> dict[str, dict[str, tuple[str, str]]]:
    """{table: {key: (unit, default)}} from the tables of docs/scenarios.md."""
    import re

    out: dict[str, dict[str, tuple[str, str]]] = {}
    table = None
    text = (Path(__file__).resolve().parents[1] / "docs" / "scenarios.md").read_text(encoding="utf-8")
    for line in text.splitlines():
        h = re.match(r"## `\[\[?([\w.]+)\]\]?`", line)
        if h:
            table = h.group(1)
            out[table] = {}
            continue
        row = re.match(r"\| `([\w]+)` \| (.*?) \| (.*?) \| .* \|$", line)
        if row and table is not None:
            assert row.group(1) not in out[table], (table, row.group(1))
            out[table][row.group(1)] = (row.group(2), row.group(3))
    return out


def test_docs_list_every_schema_key_with_its_unit_and_default():
    from ijc_rt.scenario import schema

    docs = _doc_tables()
    assert set(docs) == set(schema.TABLES)
    for t in schema.TABLES:
        ks = schema.keys(t)
        assert set(docs[t]) == set(ks), t
        for name, k in ks.items():
            assert docs[t][name] == (k.unit, schema.default_text(k)), k.path


def test_dataclasses_carry_every_schema_key_with_its_unit_and_default():
    import dataclasses

    from ijc_rt.scenario import schema
    from ijc_rt.scenario.model import CLASSES

    assert set(CLASSES) == set(schema.TABLES)
    for t, cls in CLASSES.items():
        fields = {f.metadata["key"]: f for f in dataclasses.fields(cls) if "key" in f.metadata}
        ks = schema.keys(t)
        assert set(fields) == set(ks), t
        for name, k in ks.items():
            f = fields[name]
            assert f.metadata["unit"] == k.unit, k.path
            if f.default is not dataclasses.MISSING:
                got = f.default
            elif f.default_factory is not dataclasses.MISSING:
                got = f.default_factory()
            else:
                got = None
            want = None if k.default is schema.REQUIRED else k.default
            if k.kind == "list":
                assert got in (None, []), k.path
            elif k.kind == "joint" and want is not None:
                np.testing.assert_array_equal(got, np.full(schema.N_JOINTS, want), err_msg=k.path)
            elif k.kind == "schemes":
                assert got == [want] * schema.N_JOINTS, k.path
            elif isinstance(want, list):
                np.testing.assert_array_equal(got, want, err_msg=k.path)
            else:
                assert got == want and type(got) is type(want), k.path


def test_parser_applies_every_schema_default_and_domain(tmp_path):
    """A minimal file gets the schema's defaults; each numeric key rejects a value outside its domain."""
    from ijc_rt.scenario import schema

    minimal = BASE.split("[controller]")[0] + "[controller]\nomega_n = 20.0\n[trajectory]\n" + \
        BASE.split("[trajectory]")[1]
    s = S.load(_bad(tmp_path, minimal))
    for name, k in schema.keys("controller").items():
        if k.kind in ("num", "str") and k.default is not schema.REQUIRED:
            assert getattr(s.controller, name) == k.default, name
    for table, obj in (("sensors", S.load(_bad(tmp_path, "[scenario]\nduration = 1.5\n[controller]\nomega_n = 20.0\n[trajectory]\n"
                                                 + BASE.split("[trajectory]")[1])).sensor_spec),):
        for name, k in schema.keys(table).items():
            want = np.full(3, k.default) if k.kind == "joint" else k.default
            np.testing.assert_array_equal(getattr(obj, name), want, err_msg=name)
    for k in schema.KEYS:
        if k.table == "controller" and k.kind in ("num", "joint") and k.lo is not None and k.name not in ("Kp", "Kd"):
            bad = k.lo - 1.0 if not k.lo_open else k.lo
            text = (minimal.replace("omega_n = 20.0", f"omega_n = {bad}") if k.name == "omega_n" else
                    minimal.replace("[controller]\n", f"[controller]\n{k.name} = {bad}\n"))
            with pytest.raises(S.ScenarioError) as ei:
                S.load(_bad(tmp_path, text))
            assert ei.value.key == k.path


# --------------------------------------------------------------------------
# regressions found by an independent review (each failed before its fix)
# --------------------------------------------------------------------------
def _load(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return S.load(p)


@pytest.mark.parametrize("edit,key", [
    (lambda t: t.replace('scheme = "scheme3"', 'scheme = "scheme1"').replace("[controller]", "[controller]\nsat_v = 1.0"),
     "controller.sat_v"),
    (lambda t: t.replace('scheme = "scheme3"', 'scheme = "scheme2"').replace("[controller]", "[controller]\nsat_a = 1.0"),
     "controller.sat_a"),
    (lambda t: t + "\n[controller.adaptive]\nmodel = 2\n", "controller.adaptive"),
    (lambda t: t + "\n[[disturbance]]\njoint = 1\ntime = 1.0\ntorque = 1.0\nuntil = 0.5\n", "disturbance[0].until"),
    (lambda t: t + "\n[scenariox]\na = 1\n", "scenariox"),
])
def test_scenario_settings_are_never_silently_dropped(tmp_path, edit, key):
    text = edit(BASE)
    with pytest.raises(S.ScenarioError) as ei:
        _load(tmp_path, text)
    assert ei.value.key == key


def test_run_json_is_complete_and_strict(capsys):
    path = Path(__file__).resolve().parents[1] / "firmware_sim" / "scenarios" / "thesis_5_4_2.toml"
    assert main(["run", str(path), "--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["controller"]["omega_n"] == [20.0, 20.0, 20.0]
    assert out["gains"][0]["X_R"] > 0 and len(out["servo_configs"]) == 3
