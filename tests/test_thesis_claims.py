"""Thesis chapter 5 claims: the verdicts follow from the measured numbers, the
runs are exactly the shipped files and variants, and the variant mechanism is checked."""
from __future__ import annotations

import numpy as np
import pytest

from ijc_rt import scenario as S
from ijc_rt.cli import main
from ijc_rt.studies import adaptive_report as AR
from ijc_rt.studies import thesis_claims as TC
from ijc_rt.studies import thesis_runs as R

pytestmark = pytest.mark.filterwarnings("ignore::Warning")


@pytest.fixture(scope="module")
def claims():
    return {c.key: c for c in TC.all_claims()}


def test_thesis_files_carry_the_controllers_and_durations():
    want = {"5.2": 1.5, "5.4.1": 0.6, "5.4.2": 1.2}
    for exp, f in R.FILES.items():
        names = S.variant_names(S.SCENARIO_DIR / f)
        assert {"fixed", "control1", "control2", "control3"} <= set(names)
        for m in (1, 2, 3):
            s = S.load(S.SCENARIO_DIR / f, variant=f"control{m}")
            assert s.controller.scheme == ["adaptive"] * 3 and s.controller.adaptive.model == m
            assert s.variant == f"control{m}"
            learn = exp in ("5.4.1", "5.4.2")        # thesis: a learning signal on 0-0.2 s in 5.4.1, 5.4.2 only
            assert (s.controller.adaptive.learn_time == 0.2 and s.controller.adaptive.learn_amp[0] > 0) == learn
        assert S.load(S.SCENARIO_DIR / f).controller.scheme == ["scheme3"] * 3
        if exp in want:
            assert S.load(S.SCENARIO_DIR / f).duration == want[exp]


def test_runs_A_B_perturb_only_joint_3_initial_estimate():
    a = S.load(S.SCENARIO_DIR / R.FILES["5.4.1"], variant="control1_runA").controller.adaptive
    b = S.load(S.SCENARIO_DIR / R.FILES["5.4.1"], variant="control1_runB").controller.adaptive
    assert a.model == b.model == 1
    assert a.init_J_scale[:2].tolist() == b.init_J_scale[:2].tolist() == [1.0, 1.0]
    assert 1.0 < a.init_J_scale[2] < b.init_J_scale[2]
    ra, rb = R.run("5.4.1", "control1_runA"), R.run("5.4.1", "control1_runB")
    b0a, b0b = ra.log.extra["b0_est"][0, 0, 2], rb.log.extra["b0_est"][0, 0, 2]
    assert b0b < b0a              # larger inertia -> smaller input gain b0


def test_unknown_variant_is_rejected_naming_the_variants(tmp_path, capsys):
    with pytest.raises(S.ScenarioError) as ei:
        S.load(S.SCENARIO_DIR / R.FILES["5.2"], variant="control9")
    assert ei.value.key == "scenario.variant" and "control1" in str(ei.value)
    assert main(["run", str(S.SCENARIO_DIR / R.FILES["5.2"]), "--variant", "nope", "--quiet"]) == 2
    p = tmp_path / "v.toml"
    p.write_text((S.SCENARIO_DIR / R.FILES["5.4.2"]).read_text() + "\n[variants.bad.controller]\nomega_n = -1.0\n")
    with pytest.raises(S.ScenarioError) as ei:
        S.load(p, variant="bad")
    assert ei.value.key == "controller.omega_n"


def test_merging_a_variant_twice_changes_nothing():
    import tomllib
    raw = tomllib.loads((S.SCENARIO_DIR / R.FILES["5.3"]).read_text())
    once = S.merge_variant(raw, "control2")
    assert S.merge_variant(once) == once and once["controller"]["scheme"] == "adaptive"
    assert raw["controller"]["scheme"] == "scheme3"          # the input is not modified


def test_cli_variant_runs_the_adaptive_loop(capsys):
    import json
    assert main(["run", str(S.SCENARIO_DIR / R.FILES["5.4.1"]), "--variant", "control3", "--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["variant"] == "control3" and out["controller"]["scheme"] == ["adaptive"] * 3


def _mx(exp, variant, joint, t0, t1):
    """Independent recomputation of max |e| from the raw log."""
    r = R.run(exp, variant)
    g = np.asarray(r.scenario.drives.gear, float)
    e = (r.log.pos_d[:, 0, joint - 1] - r.log.pos[:, 0, joint - 1]) / g[joint - 1]
    m = (r.log.t >= t0 - 1e-9) & (r.log.t <= t1 + 1e-9)
    return float(np.max(np.abs(e[m])))


def test_5_4_1_discontinuity_verdict_follows_the_numbers(claims):
    c = claims["5.4.1-disc"]
    mx = [_mx("5.4.1", v, 3, 0.4, 0.6) for v in TC.C123]
    assert c.values["max"] == pytest.approx(mx, rel=1e-12)
    assert c.ok == (mx[0] < mx[1] and mx[2] < mx[1])


def test_5_4_2_verdict_follows_the_numbers(claims):
    mx = [_mx("5.4.2", v, 1, 0.2, 1.2) for v in TC.C123]
    assert claims["5.4.2-best"].ok == (mx[1] < mx[0] and mx[2] < mx[0])


def test_5_2_verdict_follows_the_numbers(claims):
    mx = {v: [_mx("5.2", v, j, 0.2, 1.5) for j in (1, 2, 3)] for v in TC.C123}
    wins = sum(1 for j in range(3) if mx["control2"][j] == min(mx[v][j] for v in TC.C123))
    assert claims["5.2-best"].ok == (wins >= 2)
    assert claims["5.2-best"].values["max"] == mx


def test_runs_AB_and_recovery_verdicts_follow_the_numbers(claims):
    ea, eb = _mx("5.4.1", "control1_runA", 3, 0.0, 0.3), _mx("5.4.1", "control1_runB", 3, 0.0, 0.3)
    db, d2 = _mx("5.4.1", "control1_runB", 3, 0.4, 0.6), _mx("5.4.1", "control2", 3, 0.4, 0.6)
    assert claims["5.4.1-runsAB"].ok == (eb > ea and db < d2)
    v = claims["5.3-recovery"].values
    assert v["peak"] == pytest.approx(_mx("5.3", "control2", 2, 0.75, 0.85))
    assert claims["5.3-recovery"].ok == (v["end"] - v["before"] <= 0.5 * (v["peak"] - v["before"]))


def test_learning_time_verdicts_follow_the_numbers(claims):
    def lt(exp, v, j):
        r = R.run(exp, v)
        b = r.log.extra["b0_est"][:, 0, j - 1]
        bad = np.nonzero(np.abs(b - b[-1]) > 0.1 * abs(b[-1]))[0]
        return float(r.log.t[bad[-1] + 1]) if bad.size else 0.0
    a = [lt("5.4.1", v, 3) for v in TC.C123]
    b = [lt("5.4.2", v, 1) for v in TC.C123]
    assert claims["5.4.1-learn"].ok == (a[0] > a[1] and a[2] > a[1])
    assert claims["5.4.2-learn"].ok == (b[0] > b[1])
    assert claims["5.5-order"].ok == all(x[1] <= x[2] <= x[0] for x in (a, b))


def test_every_claim_has_a_verdict_line_in_the_quick_report(tmp_path, claims):
    text = AR.run_report(str(tmp_path), plots=False, quick=True)
    for k, c in claims.items():
        row = next(line for line in text.splitlines() if line.startswith(f"| {k} |"))
        assert row.endswith(f"**{c.verdict}** |")
    assert text.count("## Experiment") == 4


def test_sensitivity_rows_recompute_the_claims_under_the_override():
    base = TC.all_claims()
    tab = AR.sensitivity(base, cases=(("learning off", {"controller": {"adaptive": {"learn_amp": 0.0}}}),))
    off = {c.key: c for c in TC.all_claims({"controller": {"adaptive": {"learn_amp": 0.0}}})}
    row = tab.splitlines()[-1].split("|")[3:-1]
    failed = [c.key for c in base if not c.ok]
    assert [x.strip() for x in row] == ["✓" if off[k].ok else "✗" for k in failed]
    s = R.scenario("5.4.1", "control2", {"controller": {"adaptive": {"learn_amp": 0.0}}})
    assert s.controller.adaptive.learn_amp.tolist() == [0.0, 0.0, 0.0] and s.controller.adaptive.model == 2
    assert R.scenario("5.4.1", "fixed", {"controller": {"adaptive": {"lam": 0.9}}}).controller.adaptive is None


def test_learning_signal_open_loop_lets_the_arm_fall():
    """docs/decisions.md: open loop, 5.4.2 joint 2 is ~28 mrad off at 0.2 s; added to the law, < 1 mrad."""
    for m in (1, 2, 3):
        op = R.errors(R.run("5.4.2", f"control{m}", {"controller": {"adaptive": {"learn_closed": False}}})).at(2, 0.2)
        cl = R.errors(R.run("5.4.2", f"control{m}")).at(2, 0.2)
        assert 0.02 < op < 0.035 and cl < 1e-3
