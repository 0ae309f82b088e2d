"""Thesis chapter 5 claims: the expected verdict table is pinned (claim ->
verdict, plus the measured numbers), the criteria are checked on synthetic runs with known
answers (strict orderings, ties give no verdict), the runs are exactly the shipped files and
variants, and Fig. 5.10's runs start from the learned vector."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ijc_rt import scenario as S
from ijc_rt.cli import main
from ijc_rt.studies import adaptive_report as AR
from ijc_rt.studies import thesis_claims as TC
from ijc_rt.studies import thesis_runs as R
from ijc_rt.studies.thesis_runs import Errors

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


def test_crude_runs_A_B_perturb_only_joint_3_initial_estimate():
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


# ---------------------------------------------------------------------------- the pinned verdict table
#: The expected verdicts of ``ijc-rt adaptive-report`` (double build, the files as shipped) and the measured
#: numbers behind them.  A change of any verdict or number fails here and must be reviewed (issue 18 item 2).
#: Tolerance of the numbers: re-running is bit-identical (spread 0, and the sweep's batched runs equal these
#: sample for sample: tests/test_claim_map.py); perturbing λ by 1e-12 .. 1e-9 (relative) moves the Fig. 5.10
#: errors by up to 0.56 % (quantised sensors: a threshold crossing), everything else by 0.  REL = 2 % is 3.5x
#: that spread and below every margin that decides a verdict here except 5.4.1-runsAB's (B is 2.8 % above A).
#: Learning / recovery times are whole samples: pinned exactly (inf = does not settle in its window).
REL = 0.02
PINNED = {
    "5.2-best": ("NOT confirmed", {"max": {"control1": [3.4226e-3, 1.65495e-3, 1.72096e-3],
                                           "control2": [9.9349e-3, 3.0276e-3, 1.83048e-3],
                                           "control3": [3.10073e-3, 1.54195e-3, 2.11502e-3]}, "wins": 0}),
    "5.2-general": ("NOT confirmed", {"out": {"wins": 0}, "return": {"wins": 0}}),
    "5.3-recovery": ("NOT confirmed", {"recovery": [0.23, 0.45, 0.62, 0.44],
                                       "droop": [8.86373e-3, 2.47687e-3, 7.39809e-3, 2.34754e-3]}),
    "5.4.1-disc": ("confirmed", {"max": [2.84887e-4, 4.88631e-4, 2.57372e-4]}),
    "5.4.1-runsAB": ("confirmed", {"early": [4.07367e-4, 4.18798e-4], "disc": [3.83339e-4, 3.99348e-4, 4.88631e-4]}),
    "5.4.1-runsAB-crude": ("NOT confirmed", {"early": [4.60086e-4, 4.52835e-4],
                                             "disc": [2.70643e-4, 2.96392e-4, 4.88631e-4]}),
    "5.4.1-learn": ("NOT confirmed", {"lt": [0.03, 0.18, 0.13]}),
    "5.4.2-best": ("NOT confirmed", {"max": [6.22775e-4, 9.47940e-4, 7.93548e-4]}),
    "5.4.2-learn": ("confirmed", {"lt": [math.inf, 0.81, 0.83]}),
    "5.5-order": ("NOT confirmed", {"5.4.1": [0.03, 0.18, 0.13], "5.4.2": [math.inf, 0.81, 0.83]}),
    "5.5-model3": ("NOT confirmed", {"worst": {"5.2": "control2", "5.3": "control2", "5.4.1": "control3",
                                               "5.4.2": "control2"}}),
}
#: the float build (the microcontroller's; its RLS is the U-D factorised update, docs/theory.md §11)
#: reaches the same verdict as the double build on every claim
PINNED_FLOAT = {k: v[0] for k, v in PINNED.items()}


def _close(got, want, where):
    if isinstance(want, dict):
        for k, w in want.items():
            _close(got[k], w, f"{where}.{k}")
    elif isinstance(want, (list, tuple)):
        assert len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want)):
            _close(g, w, f"{where}[{i}]")
    elif isinstance(want, str) or isinstance(want, int):
        assert got == want, where
    elif math.isinf(want) or where.split(".")[1] in ("lt", "recovery", "5.4.1", "5.4.2"):
        assert got == pytest.approx(want, abs=1e-9), where        # whole samples
    else:
        assert got == pytest.approx(want, rel=REL), where


def test_the_verdict_table_is_pinned(claims):
    assert set(claims) == set(PINNED)
    for k, (verdict, numbers) in PINNED.items():
        c = claims[k]
        assert c.verdict == verdict, (k, c.measured)
        _close(c.values, numbers, k)
        assert (c.reason != "") == (c.ok is None), k


#: The structural row "joint-side coordinates" (``controller.adaptive.coordinates = "joint"``, issue 20 item 5):
#: the loop regresses on q = θ/n with F(0) = σ I in joint units (σ D² in motor terms, docs/theory.md §7), the
#: files' λ, σ.  Two verdicts move against the files as shipped (5.4.1-runsAB: confirmed -> NOT, run B's
#: 0.4-0.6 s error 0.675 mm above control 2's 0.380; 5.5-model3: NOT -> confirmed, control 2 the worst on all
#: four experiments); 5.2-best does not (control 2 still worst, 10.0 mrad on joint 1).  Tolerance: perturbing
#: λ by 1e-12 .. 1e-9 (relative) moves none of these numbers (spread 0: the 16-bit DAC absorbs the estimate's
#: 2e-9 change); REL as above, below every margin that decides a verdict here (the smallest: 5.4.2-learn,
#: 0.81 vs 0.82 s, whole samples pinned exactly).
JOINT_SIDE = {"controller": {"adaptive": {"coordinates": "joint"}}}
PINNED_JOINT_SIDE = {
    "5.2-best": ("NOT confirmed", {"max": {"control1": [3.22776e-3, 1.69567e-3, 9.62802e-4],
                                           "control2": [1.00409e-2, 3.03560e-3, 1.83986e-3],
                                           "control3": [2.78882e-3, 1.87813e-3, 1.89277e-3]}, "wins": 0}),
    "5.2-general": ("NOT confirmed", {"out": {"wins": 0}, "return": {"wins": 0}}),
    "5.3-recovery": ("NOT confirmed", {"recovery": [0.23, 0.5, 0.62, 0.6],
                                       "droop": [8.86373e-3, 4.86646e-3, 7.39272e-3, 2.33206e-3]}),
    "5.4.1-disc": ("confirmed", {"max": [2.68901e-4, 3.79809e-4, 1.73168e-4]}),
    "5.4.1-runsAB": ("NOT confirmed", {"early": [6.07569e-4, 8.64036e-4], "disc": [2.58717e-4, 6.74893e-4, 3.79809e-4]}),
    "5.4.1-runsAB-crude": ("NOT confirmed", {"early": [6.18644e-4, 7.39370e-4],
                                             "disc": [2.63036e-4, 5.53187e-4, 3.79809e-4]}),
    "5.4.1-learn": ("NOT confirmed", {"lt": [0.11, 0.19, 0.08]}),
    "5.4.2-best": ("NOT confirmed", {"max": [8.11157e-4, 9.63151e-4, 9.08441e-4]}),
    "5.4.2-learn": ("confirmed", {"lt": [math.inf, 0.81, 0.82]}),
    "5.5-order": ("NOT confirmed", {"5.4.1": [0.11, 0.19, 0.08], "5.4.2": [math.inf, 0.81, 0.82]}),
    "5.5-model3": ("confirmed", {"worst": {"5.2": "control2", "5.3": "control2", "5.4.1": "control2",
                                           "5.4.2": "control2"}}),
}


def test_the_joint_side_coordinates_row_is_pinned():
    got = {c.key: c for c in TC.all_claims(JOINT_SIDE)}
    assert set(got) == set(PINNED_JOINT_SIDE)
    for k, (verdict, numbers) in PINNED_JOINT_SIDE.items():
        assert got[k].verdict == verdict, (k, got[k].measured)
        _close(got[k].values, numbers, k)
    moved = {k for k in PINNED if PINNED[k][0] != PINNED_JOINT_SIDE[k][0]}
    assert moved == {"5.4.1-runsAB", "5.5-model3"}
    # the float build (the MCU's) reaches the same verdicts in joint coordinates
    fl = {c.key: c.verdict for c in TC.all_claims({"controller": {"precision": "float", "adaptive":
                                                                  {"coordinates": "joint"}}})}
    assert fl == {k: v[0] for k, v in PINNED_JOINT_SIDE.items()}


def test_the_docs_quote_the_pinned_joint_side_numbers():
    """docs/theory.md §7 and docs/decisions.md quote the row's 5.2 joint-1 errors and the two flipped claims'
    numbers: they must be the pinned ones (a re-pin that moves them fails here until the docs follow)."""
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    theory = (root / "docs" / "theory.md").read_text(encoding="utf-8")
    dec = (root / "docs" / "decisions.md").read_text(encoding="utf-8")
    mx = PINNED_JOINT_SIDE["5.2-best"][1]["max"]
    e1 = [1e3 * mx[c][0] for c in ("control1", "control2", "control3")]
    assert "joint 1: {:.2f} / {:.1f} / {:.2f} mrad".format(*e1) in theory
    assert "3.42/9.93/3.10 → {:.2f}/{:.2f}/{:.2f} mrad".format(*e1) in dec
    disc = PINNED_JOINT_SIDE["5.4.1-runsAB"][1]["disc"]
    assert f"run B's 0.4–0.6 s error {1e3 * disc[1]:.3f} mm, above control 2's {1e3 * disc[2]:.3f}" in theory
    assert f"0.259/0.675 mm against control 2's {1e3 * disc[2]:.3f}" in dec


def test_the_structural_table_has_the_joint_side_row_with_its_numbers(claims):
    row = next(r for r in AR.STRUCTURAL if r[1] == JOINT_SIDE)
    text = AR.structural(list(claims.values()), (row,))
    line = next(x for x in text.splitlines() if x.startswith(f"| {row[0]} |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[2] == "3.23 / 10 / 2.79"                   # 5.2 joint-1 max |e| of controls 1 / 2 / 3 [mrad]
    sym = {"confirmed": "✓", "NOT confirmed": "✗"}
    assert cells[3:] == [sym[PINNED_JOINT_SIDE[c.key][0]] for c in claims.values()]


def test_the_float_build_verdict_table_is_pinned():
    got = {c.key: c.verdict for c in TC.all_claims({"controller": {"precision": "float"}})}
    assert got == PINNED_FLOAT


def test_every_claim_has_a_verdict_line_in_the_quick_report(tmp_path, claims):
    text = AR.run_report(str(tmp_path), plots=False, quick=True)
    for k, (verdict, _) in PINNED.items():
        row = next(line for line in text.splitlines() if line.startswith(f"| {k} |"))
        assert f"**{verdict}**" in row, k
    assert text.count("## Experiment") == 4
    assert "learned θ̂, b̂0 / 4" in text                     # Fig. 5.10's runs in the 5.4.1 table


# ---------------------------------------------------------------------------- windows on the raw log
def _mx(exp, variant, joint, t0, t1):
    """Independent recomputation of max |e| from the raw log, windows as integer sample indices."""
    r = R.run(exp, variant)
    g = np.asarray(r.scenario.drives.gear, float)
    e = (r.log.pos_d[:, 0, joint - 1] - r.log.pos[:, 0, joint - 1]) / g[joint - 1]
    k0, k1 = round(t0 / r.scenario.T), round(t1 / r.scenario.T)
    return float(np.max(np.abs(e[k0:k1 + 1])))


def test_windowed_errors_equal_the_raw_log(claims):
    assert claims["5.4.1-disc"].values["max"] == [_mx("5.4.1", v, 3, 0.4, 0.6) for v in TC.C123]
    assert claims["5.4.2-best"].values["max"] == [_mx("5.4.2", v, 1, 0.2, 1.2) for v in TC.C123]
    assert claims["5.2-best"].values["max"]["control2"] == [_mx("5.2", "control2", j, 0.2, 1.5) for j in (1, 2, 3)]


# ---------------------------------------------------------------------------- criteria on synthetic runs
class Fake:
    """A claim source with given error traces: ``traces[(exp, variant)]`` = (n, 3) array, T = 10 ms."""

    def __init__(self, traces):
        self.traces = traces

    def errors(self, exp, variant):
        e = np.asarray(self.traces[(exp, variant)], float)
        return Errors(np.arange(e.shape[0]) * 0.01, e, 0.01)


def _flat(n, levels):
    """(n, 3) traces, joint j constant at levels[j]."""
    return np.tile(np.asarray(levels, float), (n, 1))


def test_strict_order_and_ties():
    assert TC.less(1.0, 2.0) is True and TC.less(2.0, 1.0) is False
    assert TC.less(1.0, 1.0) is None and TC.less(math.inf, math.inf) is None and TC.less(math.nan, 1.0) is None
    assert TC.less(0.5, math.inf) is True
    assert TC.all_of(True, None) is None and TC.all_of(None, False) is False and TC.all_of(True, True) is True


def _disc_source(c1, c2, c3):
    return Fake({("5.4.1", c): _flat(61, [0, 0, v]) for c, v in zip(TC.C123, (c1, c2, c3))})


def test_5_4_1_disc_criterion_is_strict():
    assert TC.c_5_4_1_disc(_disc_source(1, 2, 1)).ok is True
    assert TC.c_5_4_1_disc(_disc_source(1, 2, 3)).ok is False
    tie = TC.c_5_4_1_disc(_disc_source(2, 2, 1))
    assert tie.ok is None and tie.verdict == "no verdict" and tie.reason


def _best_source(exp, n, per_control):
    return Fake({(exp, c): _flat(n, per_control[c]) for c in TC.C123})


def test_5_2_general_needs_control_2_best_on_both_phases():
    """The claim that had no test (issue 18): 5.3 out 0.2-0.65 s and loaded return 0.85-1.5 s."""
    best = {"control1": [2, 2, 2], "control2": [1, 1, 1], "control3": [3, 3, 3]}
    assert TC.c_5_3_other(_best_source("5.3", 181, best)).ok is True
    # control 2 best on the out line only: the return phase (0.85-1.5 s) has control 1 best
    e = {c: _flat(181, v) for c, v in best.items()}
    e["control1"][85:151] = 0.5
    assert TC.c_5_3_other(Fake({("5.3", c): x for c, x in e.items()})).ok is False
    # a tie for the smallest error on two joints leaves the verdict open
    tie = {"control1": [1, 1, 2], "control2": [1, 1, 1], "control3": [3, 3, 3]}
    assert TC.c_5_3_other(_best_source("5.3", 181, tie)).ok is None


def test_5_5_model3_is_not_the_worst_anywhere():
    """The other claim that had no test: control 3 never strictly the worst of the three."""
    sizes = {"5.2": 151, "5.3": 181, "5.4.1": 61, "5.4.2": 121}
    good = {"control1": [3, 3, 3], "control2": [1, 1, 1], "control3": [2, 2, 2]}

    def src(per_exp):
        return Fake({(x, c): _flat(n, per_exp.get(x, good)[c]) for x, n in sizes.items() for c in TC.C123})

    c = TC.c_5_5_model3(src({}))
    assert c.ok is True and c.values["worst"] == {x: "control1" for x in sizes}
    worst3 = {"control1": [1, 1, 1], "control2": [2, 2, 2], "control3": [3, 3, 3]}
    c = TC.c_5_5_model3(src({"5.4.2": worst3}))
    assert c.ok is False and c.values["worst"]["5.4.2"] == "control3"
    tied = {"control1": [3, 3, 3], "control2": [1, 1, 1], "control3": [3, 3, 3]}
    assert TC.c_5_5_model3(src({"5.4.1": tied})).ok is None


def _decay(n, k0, tau_samples, floor=0.0):
    """|e| = 1 up to k0, then exp(-(k - k0)/tau) + floor (every joint)."""
    k = np.arange(n)
    e = np.where(k < k0, 1.0, np.exp(-(k - k0) / tau_samples) + floor)
    return np.repeat(e[:, None], 3, axis=1)


def test_learning_order_claims_on_known_decays():
    """Learning time = samples until exp(-k/tau) < 1/2, i.e. k = floor(tau ln 2) + 1 after the window start."""
    taus = {"control1": 12.0, "control2": 3.0, "control3": 7.0}     # more parameters, slower (the thesis's order)
    want = {c: (math.floor(t * math.log(2)) + 1) * 0.01 for c, t in taus.items()}
    src = Fake({(x, c): _decay({"5.4.1": 61, "5.4.2": 121}[x], 20, t) for x in ("5.4.1", "5.4.2")
                for c, t in taus.items()})
    lt = TC.c_5_4_1_learn(src)
    assert lt.values["lt"] == pytest.approx([want[c] for c in TC.C123], abs=1e-12) and lt.ok is True
    assert TC.c_5_4_2_learn(src).ok is True and TC.c_5_5_order(src).ok is True
    same = Fake({(x, c): _decay({"5.4.1": 61, "5.4.2": 121}[x], 20, 5.0) for x in ("5.4.1", "5.4.2")
                 for c in TC.C123})
    o = TC.c_5_5_order(same)
    assert o.ok is None and "equal" in o.reason                       # 0 / 0 / 0-like ties do not confirm


def test_recovery_claim_on_a_known_droop():
    """Droop peak 1 at 0.80 s decaying with tau samples: recovery to 1/2 in floor(tau ln 2) + 1 samples."""
    def droop(tau):
        k = np.arange(181)
        d = np.where(k < 75, 0.0, np.where(k < 80, (k - 74) / 7.0, np.exp(-(k - 80) / tau)))
        return np.repeat(d[:, None], 3, axis=1)
    src = Fake({("5.3", "fixed"): droop(20.0), ("5.3", "control1"): droop(5.0), ("5.3", "control2"): droop(4.0),
                ("5.3", "control3"): droop(9.0)})
    c = TC.c_5_3_recovery(src)
    assert c.values["recovery"] == pytest.approx([(math.floor(t * math.log(2)) + 1) * 0.01 for t in (20, 5, 4, 9)])
    assert c.ok is True
    src.traces[("5.3", "control2")] = droop(20.0)
    assert TC.c_5_3_recovery(src).ok is None


# ---------------------------------------------------------------------------- Fig. 5.10 from the learned vector
def test_runs_A_B_start_from_the_learned_vector():
    learned = R.run("5.4.1", "control1").log.extra["theta_j3"][-1]
    for name, f in R.LEARNED_PERTURBATION.items():
        r = R.run_learned(name)
        th0 = r.log.extra["theta0_j3"]
        assert th0[1:].tolist() == learned[1:].tolist()
        assert th0[0] == pytest.approx(learned[0] / f, rel=1e-15)
        assert r.log.extra["b0_est"][0, 0, 2] == pytest.approx(th0[0], rel=1e-12)   # the servo starts from it
        assert r.log.extra["b0_est"][0, 0, 1] == R.run("5.4.1", "control1").log.extra["b0_est"][0, 0, 1]
    with pytest.raises(ValueError, match="learned_A"):
        R.run_learned("runC")


def test_set_adaptive_theta_refuses_bad_vectors():
    from ijc_rt.scenario import build
    b = build(R.scenario("5.4.1", "control1"))
    st = b.servos.adaptive_state(2)
    with pytest.raises(ValueError, match="entries"):
        b.servos.set_adaptive_theta(2, st["theta"][:3])
    with pytest.raises(ValueError, match="finite"):
        b.servos.set_adaptive_theta(2, np.full(st["theta"].size, np.nan))
    bad = st["theta"].copy()
    bad[0] = 10 * st["b0_max"]
    with pytest.raises(ValueError, match="b0"):
        b.servos.set_adaptive_theta(2, bad)
    ok = st["theta"] * 1.01
    b.servos.set_adaptive_theta(2, ok)
    assert b.servos.adaptive_state(2)["theta"].tolist() == ok.tolist()


def test_learning_signal_open_loop_lets_the_arm_fall():
    """docs/decisions.md: open loop, 5.4.2 joint 2 is ~28 mrad off at 0.2 s; added to the law, < 1 mrad."""
    for m in (1, 2, 3):
        op = R.errors(R.run("5.4.2", f"control{m}", {"controller": {"adaptive": {"learn_closed": False}}})).at(2, 0.2)
        cl = R.errors(R.run("5.4.2", f"control{m}")).at(2, 0.2)
        assert 0.02 < op < 0.035 and cl < 1e-3


def test_bus_alternatives_reach_only_the_models_that_read_the_bus():
    """The structural rows 'bus one sample late' / 'noisy bus': model 2 reads no bus signal, so its runs are
    bit-identical; models 1 and 3 regress on the bus, so theirs change."""
    for mode in R.BUS_ALTERNATIVES:
        assert np.array_equal(R.errors(R.run("5.2", "control2", bus=mode)).e, R.errors(R.run("5.2", "control2")).e)
        for v in ("control1", "control3"):
            assert not np.array_equal(R.errors(R.run("5.2", v, bus=mode)).e, R.errors(R.run("5.2", v)).e), (mode, v)
    with pytest.raises(ValueError, match="delay"):
        R.run("5.2", "control1", bus="late")
    c = TC.c_5_2_best(TC.Runs(bus="delay"))
    assert c.verdict == "NOT confirmed"                       # pinned: control 2 is still worst on 5.2
    assert c.values["max"]["control2"][0] == pytest.approx(PINNED["5.2-best"][1]["max"]["control2"][0], rel=REL)
