"""Issue 12 part B: every scenario key and `ijc-rt design` option has a documented domain checked
up front; values that make a run meaningless are refused naming the key; the design defaults
pass the project's own sampled-data check, and a failing check names a value that passes."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ijc_rt.design import defaults as D
from ijc_rt import scenario as S
from ijc_rt.cli import main
from ijc_rt.design.gains import DesignError, Drive, design
from ijc_rt.scenario import schema

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "firmware_sim" / "scenarios"
BASE = (SCEN / "thesis_5_4_2.toml").read_text()
MINIMAL = """[scenario]
duration = 1.0
[controller]
omega_n = 20.0
[trajectory]
start = [0.0, 0.5, 0.5]
[[trajectory.segment]]
kind = "joint_quintic"
to = [0.3, 0.7, 0.7]
t0 = 0.0
t1 = 0.8
"""


def _load(tmp_path: Path, text: str) -> S.Scenario:
    p = tmp_path / "s.toml"
    p.write_text(text, encoding="utf-8")
    return S.load(p)


def _set(text: str, table: str, line: str) -> str:
    """``text`` with ``line`` (``key = value``) in ``[table]``, replacing the key if present."""
    key = line.split("=")[0].strip()
    out, cur = [], None
    for ln in text.split("\n"):
        if ln.startswith("["):
            cur = ln.strip("[] ")
        if cur == table and re.match(rf"{key}\s*=", ln):
            continue
        out.append(ln)
    text = "\n".join(out)
    if f"[{table}]\n" in text:
        return text.replace(f"[{table}]\n", f"[{table}]\n{line}\n", 1)
    return text + f"\n[{table}]\n{line}\n"


# ---------------------------------------------------------------- the domain column of the docs
def _doc_domains() -> dict[str, str]:
    out, table = {}, None
    for line in (ROOT / "docs" / "scenarios.md").read_text(encoding="utf-8").splitlines():
        h = re.match(r"## `\[\[?([\w.]+)\]\]?`", line)
        if h:
            table = h.group(1)
        row = re.match(r"\| `(\w+)` \| (.*?) \| (.*?) \| (.*?) \| (.*) \|$", line)
        if row and table:
            out[f"{table}.{row.group(1)}"] = row.group(4)
    return out


def test_docs_state_every_keys_domain():
    docs = _doc_domains()
    assert set(docs) == {k.path for k in schema.KEYS}
    for k in schema.KEYS:
        assert docs[k.path] == schema.domain_text(k), k.path


def test_every_number_key_has_a_finite_range():
    """No number is unbounded above (no overflow to inf downstream) except disturbance.until,
    whose default is inf and which is only compared with times."""
    for k in schema.KEYS:
        if k.kind in ("num", "int", "joint", "vec") and k.path != "disturbance.until":
            assert k.lo is not None and k.hi is not None, k.path


# ---------------------------------------------------------------- every key: out of its domain
def _numeric_keys():
    return [k for k in schema.KEYS if k.table in ("scenario", "plant", "drives", "sensors", "controller",
                                                  "controller.gains")
            and k.kind in ("num", "int", "joint", "vec") and k.name not in ("Kp", "Kd", "X_R")]


@pytest.mark.parametrize("k", _numeric_keys(), ids=lambda k: k.path)
@pytest.mark.parametrize("bad", ["nan", "inf", "1e308", "-1e308", "1" + "0" * 400, '"7"'])
def test_out_of_domain_values_name_the_key_and_value(tmp_path, k, bad):
    if k.kind == "vec":
        val = f"[{bad}, {bad}]" if k.size == 2 else f"[{bad}, {bad}, {bad}]"
    else:
        val = bad
    if k.table == "controller.gains":
        text = MINIMAL.replace("[trajectory]", f"[controller.gains]\n{k.name} = {val}\n[trajectory]")
    elif k.path == "trajectory.start":
        text = MINIMAL.replace("start = [0.0, 0.5, 0.5]", f"start = {val}")
    else:
        text = _set(MINIMAL, k.table, f"{k.name} = {val}")
    with pytest.raises(S.ScenarioError) as ei:
        _load(tmp_path, text)
    assert ei.value.key == k.path
    msg = str(ei.value)
    assert f"[{k.path}]" in msg and len(msg.splitlines()) == 1 and len(msg) < 600


@pytest.mark.parametrize("cpr,ok", [(4096, True), (0, True), (2, True), (1e9, True), (4096.5, False),
                                    (5e-324, False), (1, False), (1e308, False), (1e10, False)])
def test_encoder_counts_are_zero_or_an_integer_of_at_least_two(tmp_path, cpr, ok):
    text = _set(BASE, "sensors", f"encoder_cpr = {cpr!r}")
    if ok:
        s = _load(tmp_path, text)
        assert np.all(s.sensor_spec.encoder_cpr == cpr)
    else:
        with pytest.raises(S.ScenarioError, match=r"\[sensors.encoder_cpr\].*integer in \[2, 1e9\]"):
            _load(tmp_path, text)


# ---------------------------------------------------------------- meaningless runs
def test_a_dac_coarser_than_the_command_range_is_refused(tmp_path):
    # 4 bits over +-1e4 V: LSB 1250 V, half of it above the 150 V limit: every command is 0 V
    text = _set(_set(BASE, "sensors", "dac_bits = 4"), "sensors", "dac_range = 1e4")
    with pytest.raises(S.ScenarioError, match=r"\[sensors.dac_range\].*quantised to 0 V") as ei:
        _load(tmp_path, text)
    limit = float(re.search(r"lower dac_range to <= ([\d.e+]+)", str(ei.value)).group(1))
    assert limit == pytest.approx(150.0 * 2 ** 4)
    _load(tmp_path, _set(_set(BASE, "sensors", "dac_bits = 4"), "sensors", f"dac_range = {0.99 * limit}"))


def test_a_tachometer_coarser_than_the_speed_is_refused(tmp_path):
    s = _load(tmp_path, BASE)
    t = np.linspace(0, s.duration, 2000)
    peak = np.max(np.abs(s.trajectory.sample(t)[1]), axis=0) * np.asarray(s.drives.gear)
    rng = float(peak[0]) * 2 ** 2 * 1.01          # 2 bits: LSB/2 = range/4 just above the peak
    text = _set(_set(BASE, "sensors", "tach_bits = 2"), "sensors", f"tach_range = {rng}")
    with pytest.raises(S.ScenarioError, match=r"\[sensors.tach_range\].*every reading would be 0"):
        _load(tmp_path, text)


def _stall(s: S.Scenario) -> np.ndarray:
    d = s.drives
    return np.asarray(d.gear) * np.asarray(d.K_t) * np.minimum(np.asarray(d.v_supply) / np.asarray(d.R_a),
                                                               np.asarray(d.i_max))


def test_a_disturbance_beyond_the_stall_torque_is_refused(tmp_path):
    cap = _stall(_load(tmp_path, BASE))
    assert cap[0] == pytest.approx(100 * 4.3e-2 * 150.0)       # Appendix B, R_a = 1, 150 V
    for torque, ok in ((0.99 * float(cap[0]), True), (1.01 * float(cap[0]), False), (1e19, False)):
        text = BASE + f"\n[[disturbance]]\njoint = 1\ntime = 0.5\ntorque = {torque!r}\n"
        if ok:
            _load(tmp_path, text)
        else:
            with pytest.raises(S.ScenarioError, match=r"\[disturbance\[0\].torque\]"):
                _load(tmp_path, text)


def test_a_payload_the_drives_cannot_hold_is_refused(tmp_path):
    s = _load(tmp_path, BASE)
    cap = _stall(s)
    # independent: the payload weight alone on the fully extended boom, joint 3 along gravity
    # at worst; the check uses the full gravity vector of the loaded arm along the path
    for mass, ok in ((5.0, True), (500.0, False), (1e300, False)):
        text = BASE + f"\n[payload]\ntime = 0.5\nmass = {mass!r}\n"
        if ok:
            _load(tmp_path, text)
        else:
            with pytest.raises(S.ScenarioError, match=r"\[payload.mass\]"):
                _load(tmp_path, text)
    assert 500.0 * 9.81 > cap[2] * 0.5          # 500 kg is beyond joint 3 at any boom angle > 30 deg


@pytest.mark.parametrize("edit,key", [
    (lambda t: t.replace("to = [0.325, 0.4, 0.5]", "to = [2.0, 0.4, 0.5]"), "trajectory.segment[0].to"),
    (lambda t: t.replace("start_cartesian = [0.0, -0.5, -0.5]", "start_cartesian = [0.0, -2.5, -0.5]"),
     "trajectory.start_cartesian"),
])
def test_cartesian_targets_past_the_stroke_are_errors(tmp_path, edit, key):
    text = edit((SCEN / "default.toml").read_text())
    with pytest.raises(S.ScenarioError, match="outside plant.stroke") as ei:
        _load(tmp_path, text)
    assert ei.value.key == key


def test_a_joint_target_past_the_stroke_is_an_error(tmp_path):
    with pytest.raises(S.ScenarioError, match="outside plant.stroke") as ei:
        _load(tmp_path, MINIMAL.replace("to = [0.3, 0.7, 0.7]", "to = [0.3, 0.7, 1.5]"))
    assert ei.value.key == "trajectory.segment[0].to"


# ---------------------------------------------------------------- defaults and remedies
def test_the_minimal_scenario_with_documented_defaults_runs(tmp_path):
    s = _load(tmp_path, MINIMAL)
    assert s.controller.svf_zeta == D.SVF_ZETA and s.controller.svf_wn is None
    r = S.run(s, progress=False)
    assert all(m["faults"] == 0 and np.isfinite(m["max_abs_err"]) for m in r.metrics)
    for cfg in r.built.configs:
        assert cfg.svf.wn == pytest.approx(D.svf_wn(20.0, 0.01)) and cfg.svf.zeta == D.SVF_ZETA


def test_a_failing_check_names_values_that_pass(tmp_path):
    text = MINIMAL.replace("omega_n = 20.0", "omega_n = 20.0\nsvf_zeta = 0.7")
    with pytest.raises(S.ScenarioError) as ei:
        S.build(_load(tmp_path, text))
    m = re.search(r"raise controller.svf_zeta to ([\d.]+), or lower controller.omega_n \(joint 1\) to <= ([\d.]+)",
                  str(ei.value))
    assert m, str(ei.value)
    z, w = float(m.group(1)), float(m.group(2))
    assert 0.7 < z < D.SVF_ZETA and 0 < w < 20.0
    S.build(_load(tmp_path, text.replace("svf_zeta = 0.7", f"svf_zeta = {z}")))
    S.build(_load(tmp_path, text.replace("omega_n = 20.0", f"omega_n = {w}")))


def test_design_cli_uses_the_scenario_defaults(capsys):
    import json
    assert main(["design", "scheme3", "--k-m", "9.9", "--T-m", "0.1", "--omega-n", "20", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["gains"]["zeta"] == D.ZETA
    assert out["gains"]["X_R"] == pytest.approx(D.x_r(20.0, 9.9))
    assert out["svf"] == {"wn": D.svf_wn(20.0, 0.01), "zeta": D.SVF_ZETA}


def test_design_cli_failing_check_names_values_that_pass(capsys):
    args = ["design", "scheme3", "--k-m", "9.9", "--T-m", "0.1", "--omega-n", "20", "--X-R", "80.8"]
    assert main(args) == 1
    m = re.search(r"raise --svf-zeta to ([\d.]+), or lower --omega-n to <= ([\d.]+)", capsys.readouterr().out)
    assert m
    assert main(args + ["--svf-zeta", m.group(1)]) == 0
    w = float(m.group(2))
    assert main(["design", "scheme3", "--k-m", "9.9", "--T-m", "0.1", "--omega-n", str(w),
                 "--X-R", str(80.8 * w * w / 400.0)]) == 0


@pytest.mark.parametrize("extra,option", [
    (["--omega-n", "1e308"], "--omega-n"), (["--omega-n", "nan"], "--omega-n"), (["--omega-n", "-3"], "--omega-n"),
    (["--min-damping", "5"], "--min-damping"), (["--min-damping", "-1"], "--min-damping"),
    (["--min-damping", "1"], "--min-damping"), (["--k-m", "abc"], "--k-m"), (["--T", "0"], "--T"),
    (["--svf-zeta", "inf"], "--svf-zeta"), (["--zeta", "1" + "0" * 400], "--zeta"),
])
def test_design_cli_options_are_checked_naming_the_option(capsys, extra, option):
    base = {"--k-m": "9.9", "--T-m": "0.1", "--omega-n": "20"}
    base.update(dict(zip(extra[::2], extra[1::2])))
    argv = ["design", "scheme3"] + [x for kv in base.items() for x in kv]
    with pytest.raises(SystemExit) as ei:
        main(argv)
    assert ei.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {option}" in err and "Traceback" not in err


@pytest.mark.parametrize("scheme", ["scheme1", "scheme2"])
@pytest.mark.parametrize("opt", [["--X-R", "80"], ["--accel-gain", "1"], ["--cancel", "pole"]])
def test_design_cli_refuses_scheme3_options_for_other_schemes(capsys, scheme, opt):
    assert main(["design", scheme, "--k-m", "9.9", "--T-m", "0.1", "--omega-n", "5"] + opt) == 2
    assert f"argument {opt[0]}: applies to scheme3 only" in capsys.readouterr().err


# ---------------------------------------------------------------- design() at the scheme-1 boundary
@settings(max_examples=300, deadline=None)
@given(T_m=st.floats(1e-4, 10.0), zeta=st.floats(1e-2, 10.0), k_m=st.floats(1e-2, 1e3),
       ulp=st.integers(-3, 3))
def test_scheme1_at_its_feasibility_boundary_raises_design_error_or_is_valid(T_m, zeta, k_m, ulp):
    """2 zeta omega_n T_m < 1 (p = 1/T_m - 2 zeta omega_n > 0); at and around the boundary in ulps."""
    wn = 1.0 / (2.0 * zeta * T_m)
    for _ in range(abs(ulp)):
        wn = float(np.nextafter(wn, np.inf if ulp > 0 else 0.0))
    try:
        g = design("scheme1", Drive(k_m, T_m), wn, zeta)
    except DesignError as exc:
        assert "2 zeta omega_n T_m < 1" in exc.condition or "finite" in exc.condition
        assert not (1.0 / T_m - 2.0 * zeta * wn > 0) or "finite" in exc.condition
        return
    p = 1.0 / T_m - 2.0 * zeta * wn
    assert p > 0 and g.real_pole == -p
    assert np.isfinite([g.K_P, g.T_P, g.X_R]).all() and g.K_P > 0 and g.T_P > 0


@pytest.mark.parametrize("scheme", ["scheme1", "scheme2", "scheme3"])
@pytest.mark.parametrize("wn", [1e308, 1e-300, 5e-324])
def test_extreme_omega_n_is_a_design_error(scheme, wn):
    with pytest.raises(DesignError):
        design(scheme, Drive(9.9, 0.1), wn, 0.7, X_R=1e300 if scheme == "scheme3" else None)


@pytest.mark.parametrize("line,key", [("v_supply = 1.0", "drives.v_supply"), ("i_max = 0.01", "drives.i_max")])
def test_drives_too_weak_to_hold_the_arm_are_refused(tmp_path, line, key):
    s = _load(tmp_path, BASE)
    t = np.linspace(0, s.duration, 500)
    need = np.max(np.abs(s.arm.gravity(s.trajectory.sample(t)[0])), axis=0)
    assert np.all(need < _stall(s))                      # the shipped file can hold its arm
    with pytest.raises(S.ScenarioError, match="cannot hold the arm") as ei:
        _load(tmp_path, _set(BASE, "drives", line))
    assert ei.value.key == key


def least_damping_of_minimal(tmp_path: Path, omega_n: float, svf_zeta: float) -> float:
    """Least discrete damping over the three joints of MINIMAL at (omega_n, svf_zeta) (check off)."""
    from ijc_rt.design.sampled import check
    from ijc_rt.scenario.build import _fixed_config, drive_model, effective_inertia

    s = _load(tmp_path, MINIMAL.replace("omega_n = 20.0", f"omega_n = {omega_n}\nsvf_zeta = {svf_zeta}\n"
                                        "sampled_check = 'off'"))
    q_d = s.trajectory.sample(np.arange(s.steps) * s.T)[0]
    k_m, T_m = drive_model(s.drives, effective_inertia(s, q_d))
    return min(check(_fixed_config(s, j, float(k_m[j]), float(T_m[j]))[0], float(k_m[j]), float(T_m[j]),
                     on_fail="ignore").min_damping for j in range(3))


def test_decisions_table_of_the_svf_damping_default_is_measured(tmp_path):
    """docs/decisions.md "Design defaults that pass the discrete check": the table is this measurement."""
    text = (ROOT / "docs" / "decisions.md").read_text(encoding="utf-8")
    sec = text.split("## Design defaults that pass the discrete check")[1].split("\n## ")[0]
    rows = re.findall(r"^\| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|$", sec, re.M)
    assert len(rows) == 2
    for row in rows:
        z = float(row[0])
        for wn, doc in zip((10.0, 20.0, 30.0), row[1:]):
            assert f"{least_damping_of_minimal(tmp_path, wn, z):.3f}" == doc, (z, wn)
    assert f"ζ_f = {D.SVF_ZETA}" in sec
