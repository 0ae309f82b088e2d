"""Cases for ``ijc_rt.studies`` written for `make mutate-py` (group ``studies``): the verdict
machinery on synthetic error traces and rows whose answers are worked out by hand here, so that a
mutant of the claim logic fails in milliseconds instead of needing the thesis runs.  Expected
values are exact literals (sample indices, sentences, verdict codes)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ijc_rt.studies import claim_map as CM
from ijc_rt.studies import thesis_claims as TC
from ijc_rt.studies.tables import md_table
from ijc_rt.studies.thesis_runs import Errors


def test_md_table_formats_floats_only():
    t = md_table([[1.23456, 2, "x"], [0.5, None, 1e-7]], ["a", "b", "c"])
    assert t == "| a | b | c |\n|---|---|---|\n| 1.235 | 2 | x |\n| 0.5 | None | 1e-07 |"
    assert md_table([[1.23456]], ["v"], fmt=".2f") == "| v |\n|---|\n| 1.23 |"


def _errors(n=101, T=0.01):
    """e[k] = (k, -2k, 3k) * 1e-3: |e| grows with k, so a window's max is its last sample."""
    k = np.arange(n, dtype=float)
    return Errors(k * T, np.c_[k, -2 * k, 3 * k] * 1e-3, T)


def test_errors_windows_are_inclusive_sample_ranges():
    E = _errors()
    assert E.k(0.0) == 0 and E.k(0.25) == 25 and E.k(5.0) == 100 and E.k(math.inf) == 100
    assert E.max(1, 0.0, 0.25) == pytest.approx(0.025, abs=0)       # samples 0..25: |e1| = 25e-3
    assert E.max(2, 0.1, 0.2) == pytest.approx(0.040, abs=0)        # joint 2: 2 x 20e-3
    assert E.max(3, 0.5) == pytest.approx(0.300, abs=0)             # to the end (t1 = inf)
    assert E.at(2, 0.3) == pytest.approx(0.060, abs=0)              # |-2 x 30e-3|


def test_sweep_runs_take_the_point_and_the_fixed_runs_only():
    """Rows of other (λ, σ) points and failed rows are left out; rows without λ (the fixed-gain
    runs) belong to every point; the error trace of joint j is column j."""
    def row(run, lam, sigma, status="ok", scale=1.0):
        return {"run": run, "controller.adaptive.lam": lam, "sigma": sigma, "status": status,
                "err_trace_j1": [scale * 1, scale * 2], "err_trace_j2": [scale * 3, scale * 4],
                "err_trace_j3": [scale * 5, scale * 6]}
    rows = [row("5.3 fixed", None, None, scale=7.0), row("5.3 control1", 0.98, "100"),
            row("5.3 control2", 0.98, "1e-4"), row("5.3 control3", 0.9, "100"),
            row("5.2 control1", 0.98, "100", status="error")]
    src = CM.SweepRuns(rows, 0.98, "100", T=0.02)
    e = src.errors("5.3", "control1")
    assert e.e.tolist() == [[1, 3, 5], [2, 4, 6]] and e.T == 0.02 and e.t.tolist() == [0.0, 0.02]
    assert src.errors("5.3", "fixed").e.tolist() == [[7, 21, 35], [14, 28, 42]]
    for exp, v in (("5.3", "control2"), ("5.3", "control3"), ("5.2", "control1")):
        with pytest.raises(KeyError):
            src.errors(exp, v)
    assert CM.SweepRuns(rows, 0.98, "100").T == 0.01


def _disc_rows(lam, sigma, c1, c2, c3):
    """5.4.1 rows of one point: joint-3 error constant c1 / c2 / c3 over 61 samples (0-0.6 s)."""
    return [{"run": f"5.4.1 {c}", "controller.adaptive.lam": lam, "sigma": sigma, "status": "ok",
             "err_trace_j1": [0.0] * 61, "err_trace_j2": [0.0] * 61, "err_trace_j3": [v] * 61}
            for c, v in zip(TC.C123, (c1, c2, c3))]


def test_claim_map_codes_per_point_and_unjudged_points():
    """5.4.1-disc on a 2 x 2 grid: confirmed (1 < 2 > 1), not (3 > 2), a tie (no verdict, -1), and
    a point without runs (-2, never judged); claims whose runs are missing are left out."""
    rows = (_disc_rows(0.9, "a", 1, 2, 1) + _disc_rows(0.9, "b", 3, 2, 1) + _disc_rows(1.0, "a", 2, 2, 1))
    cm = CM.claim_map(rows, [0.9, 1.0], ["a", "b"], claims=(TC.c_5_4_1_disc, TC.c_5_2_best))
    assert list(cm) == ["5.4.1-disc"]
    d = cm["5.4.1-disc"]
    assert d["codes"].tolist() == [[1, 0], [-1, -2]]
    assert d["fn"] == "c_5_4_1_disc" and d["source"] == "thesis 5.4.1, Fig. 5.11; 5.5"
    assert d["claim"].startswith("control 2 deviates sharply at t = 0.4 s")


def test_claim_map_skips_the_claims_it_cannot_judge():
    """5.4.1-runsAB-crude runs from the point's own rows but is listed as not mapped."""
    rows = _disc_rows(0.9, "a", 1, 2, 1) + [
        {"run": f"5.4.1 {v}", "controller.adaptive.lam": 0.9, "sigma": "a", "status": "ok",
         "err_trace_j1": [0.0] * 61, "err_trace_j2": [0.0] * 61, "err_trace_j3": [1.0] * 61}
        for v in ("control1_runA", "control1_runB")]
    assert list(CM.claim_map(rows, [0.9], ["a"], claims=(TC.c_5_4_1_runs_crude,))) == []
    assert set(CM.NOT_MAPPED) == {"5.4.1-runsAB", "5.4.1-runsAB-crude"}
    assert CM.CODE == {True: 1, False: 0, None: -1}


def test_region_sentences():
    lams, sg = [0.5, 1.0], ["a", "b", "c"]
    assert CM.region(np.zeros((2, 3), int), lams, sg) == "confirmed nowhere on the grid (6 points; no verdict at 0)"
    c = np.full((2, 3), -1)
    c[0, 0] = 0
    assert CM.region(c, lams, sg) == "confirmed nowhere on the grid (6 points; no verdict at 5)"
    assert CM.region(np.ones((2, 3), int), lams, sg) == "confirmed at every point of the grid (6)"
    c = np.array([[1, 1, 1], [0, 1, 1]])
    assert CM.region(c, lams, sg) == "confirmed at 5 of 6 points: λ 0.5: every σ; λ 1: σ b, c"
    c = np.array([[0, 0, 0], [1, 0, 1]])
    assert CM.region(c, lams, sg) == "confirmed at 2 of 6 points: λ 1: σ a, c"
    c = np.array([[-1, 1, 0], [0, -1, 0]])
    assert CM.region(c, lams, sg) == "confirmed at 1 of 6 points: λ 0.5: σ b (no verdict at 2)"


def test_three_valued_logic():
    assert TC.all_of() is True and TC.all_of(False, None) is False and TC.all_of(None, None) is None
    assert TC.less(-math.inf, 0.0) is True and TC.less(1.0, math.nan) is None
    assert [TC.Claim("k", "s", "c", "cr", "m", ok).verdict for ok in (True, False, None)] == \
        ["confirmed", "NOT confirmed", "no verdict"]


def test_thesis_scenario_refuses_an_unknown_variant_naming_the_file_and_the_variants():
    from ijc_rt import scenario as S
    from ijc_rt.studies import thesis_runs as R
    with pytest.raises(S.ScenarioError) as ei:
        R.scenario("5.2", "bogus")
    path = str(S.SCENARIO_DIR / "thesis_5_2.toml")
    assert str(ei.value) == (f"{path}: [scenario.variant] = 'bogus': no such variant "
                             "(variants: fixed, control1, control2, control3)")


def test_adaptive_overrides_reach_the_adaptive_variants_only():
    """An override of controller.adaptive is dropped for the fixed-gain variant (it has no adaptive
    table) while the rest of [controller] still applies; the adaptive variants take it."""
    from ijc_rt import scenario as S
    from ijc_rt.studies import thesis_runs as R
    over = {"controller": {"adaptive": {"lam": 0.5}, "omega_n": 7.0}}
    f = R.scenario("5.2", "fixed", over)
    assert f.controller.adaptive is None and list(f.controller.omega_n) == [7.0, 7.0, 7.0]
    assert R.scenario("5.2", "fixed", {"controller": {"adaptive": {"lam": 0.5}}}).controller.adaptive is None
    c = R.scenario("5.2", "control1", {"controller": {"adaptive": {"lam": 0.5}}})
    assert c.controller.adaptive.lam == 0.5 and c.variant == "control1"
    assert c.source == str(S.SCENARIO_DIR / "thesis_5_2.toml")


def test_claim_map_section_text_on_a_synthetic_grid(monkeypatch, tmp_path):
    """The report section from the rows of a 1 x 2 grid (the sweep replaced by those rows): one
    table line per mapped claim with its region sentence, the not-mapped claims, no pictures
    without plots.  5.4.1-learn is judged too (its runs are the same 5.4.1 rows): constant traces
    never settle, so no verdict at both points."""
    rows = _disc_rows(0.9, "a", 1, 2, 1) + _disc_rows(0.9, "b", 3, 2, 1)
    monkeypatch.setattr(CM, "load", lambda out, run=True: (rows, [0.9], ["a", "b"]))
    assert CM.section(tmp_path, plots=False) == (
        "| claim | the source says | where it holds (λ; σ) |\n|---|---|---|\n"
        "| 5.4.1-disc | control 2 deviates sharply at t = 0.4 s; controls 1 and 3 give superior disturbance "
        "rejection | confirmed at 1 of 2 points: λ 0.9: σ a |\n"
        "| 5.4.1-learn | longer learning times of controls 1 and 3 than control 2 | confirmed nowhere on the "
        "grid (2 points; no verdict at 2) |\n\n"
        "Not mapped: 5.4.1-runsAB (starts from the vector an earlier run learned (two runs in sequence)).\n"
        "Not mapped: 5.4.1-runsAB-crude (Fig. 5.10's runs are not part of the grid).\n\n")


def test_claim_map_section_without_the_sweep_engine_says_what_to_install(monkeypatch, tmp_path):
    import sys
    monkeypatch.setitem(sys.modules, "pyarrow", None)          # import pyarrow -> ImportError
    assert CM.section(tmp_path) == "(the claim map needs the sweep engine: pip install 'ijc_rt[sweep]')"


class _Src:
    """A claim source of given (n, 3) error traces, T = 10 ms."""

    def __init__(self, traces):
        self.traces = traces

    def errors(self, exp, variant):
        e = np.asarray(self.traces[(exp, variant)], float)
        return Errors(np.arange(e.shape[0]) * 0.01, e, 0.01)


def _ab_trace(early, late, disc, n=101):
    """Joint-3 |e|: `early` on 0-0.3 s, `disc` on 0.4-0.6 s, `late` elsewhere (larger than both)."""
    e = np.zeros((n, 3))
    e[:31, 2], e[31:40, 2], e[40:61, 2], e[61:, 2] = early, late, disc, late
    return e


def test_runs_A_B_claims_read_their_windows_and_say_so():
    """Fig. 5.10: run B worse than A on 0-0.3 s and below control 2 on 0.4-0.6 s; the larger error
    between the windows (0.31-0.39 s, after 0.6 s) must not count."""
    tr = {"A": _ab_trace(1e-3, 5e-3, 2e-3), "B": _ab_trace(2e-3, 5e-3, 1e-3), "c2": _ab_trace(0.0, 0.0, 3e-3)}
    src = _Src({("5.4.1", "learned_A"): tr["A"], ("5.4.1", "learned_B"): tr["B"], ("5.4.1", "control2"): tr["c2"],
                ("5.4.1", "control1_runA"): tr["A"], ("5.4.1", "control1_runB"): tr["B"]})
    c = TC.c_5_4_1_runs(src)
    assert (c.key, c.source, c.ok) == ("5.4.1-runsAB", "thesis 5.4.1, Fig. 5.10", True)
    assert c.values == {"early": (0.001, 0.002), "disc": (0.002, 0.001, 0.003)}
    assert c.claim == ("run B (skewed θ̂3(0)): overall poor from slow convergence on 0-0.3 s, rejection at "
                       "0.4 s acceptable")
    assert c.criterion == ("θ̂3(0) = the vector control 1 learned, b̂0 / 1.2 (A) and / 4 (B): joint-3 max abs(e) "
                           "on 0-0.3 s strictly larger in run B than in run A, and on 0.4-0.6 s run B strictly "
                           "below control 2")
    assert c.measured == "learned θ̂: 0-0.3 s: A 0.001, B 0.002 m; 0.4-0.6 s: A 0.002, B 0.001, control 2 0.003 m"
    k = TC.c_5_4_1_runs_crude(src)
    assert (k.key, k.source, k.ok) == ("5.4.1-runsAB-crude", "variant of Fig. 5.10 (not the thesis's wording)", True)
    assert k.criterion.startswith("a different experiment, not the thesis's: the crude drive model's inertia "
                                  "x 1.2 (A) and x 4 (B), couplings starting at 0: joint-3 max abs(e)")
    assert k.measured.startswith("crude: 0-0.3 s: A 0.001, B 0.002 m")


def test_the_source_of_every_claim():
    """Where each claim is in the thesis (the report's first column), on one synthetic source."""
    flat = np.ones((181, 3))
    src = _Src({(x, v): flat for x in ("5.2", "5.3", "5.4.1", "5.4.2")
                for v in ("fixed", "control1", "control2", "control3", "learned_A", "learned_B",
                          "control1_runA", "control1_runB")})
    assert {c.key: c.source for c in TC.all_claims(src)} == {
        "5.2-best": "thesis 5.2, Figs. 5.4-5.6", "5.2-general": "thesis 5.2 (last paragraph), tested on 5.3",
        "5.3-recovery": "thesis 5.3, Fig. 5.8", "5.4.1-disc": "thesis 5.4.1, Fig. 5.11; 5.5",
        "5.4.1-runsAB": "thesis 5.4.1, Fig. 5.10", "5.4.1-runsAB-crude": "variant of Fig. 5.10 (not the thesis's wording)",
        "5.4.1-learn": "thesis 5.4.1, Fig. 5.11", "5.4.2-best": "thesis 5.4.2, Fig. 5.13",
        "5.4.2-learn": "thesis 5.4.2, Fig. 5.13", "5.5-order": "thesis 5.5, Figs. 5.11, 5.13",
        "5.5-model3": "thesis 5.5 (last paragraph)"}


def test_claim_map_heatmap_content(monkeypatch, tmp_path):
    """The heatmap of one claim, read from the figure before it is closed: codes drawn with the
    three verdict colours (no verdict grey, not confirmed red, confirmed green) on -1..1, the
    axes labelled, the thesis files' point (λ 0.98, σ 100) starred, the legend, 558 x 378 px."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_hex
    figs, close = [], plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: figs.append(fig))
    codes = np.array([[1, 0], [-1, 1]])
    cm = {"5.4.1-disc": {"claim": "c", "codes": codes}}
    files = CM.heatmaps(cm, [0.9, 0.98], ["1e-4", "100"], tmp_path)
    assert [f.name for f in files] == ["claim_map_5.4.1-disc.png"]
    assert plt.imread(files[0]).shape[:2] == (378, 558)                # 4.2 x 6.2 in at 90 dpi
    (fig,) = figs
    ax = fig.axes[0]
    im = ax.images[0]
    assert im.get_array().tolist() == codes.tolist() and im.get_clim() == (-1, 1)
    assert [to_hex(im.cmap(i)) for i in (0.0, 0.5, 1.0)] == ["#9a9a9a", "#c8423b", "#3a9a4a"]
    assert ax.get_xlabel() == "σ (F(0) = σ I)" and ax.get_ylabel() == "λ (forgetting factor)"
    assert ax.get_title() == "5.4.1-disc: c\n(★ the thesis files' λ 0.98, σ 100)"
    assert ax.title.get_fontsize() == 9
    (star,) = ax.lines
    assert (star.get_xdata().tolist(), star.get_ydata().tolist(), star.get_marker()) == ([1], [1], "*")
    assert star.get_color() == "white" and star.get_markersize() == 14
    leg = ax.get_legend()
    assert [t.get_text() for t in leg.get_texts()] == ["confirmed", "NOT confirmed", "no verdict"]
    assert [to_hex(h.get_facecolor()) for h in leg.legend_handles] == ["#3a9a4a", "#c8423b", "#9a9a9a"]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["1e-4", "100"]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["0.9", "0.98"]
    close(fig)


# Every thesis claim's text on two synthetic sources: "ranked" (constant |e| per variant: fixed 4,
# control 1 3, control 2 1, control 3 2; run A 1, run B 2) and "tie" (every trace 1).  Per claim:
# (claim, criterion, measured ranked, verdict ranked, measured tie, verdict tie, reason tie) --
# the lines of the report, pinned so that a change of wording or of a window shows as a diff.
CLAIM_TEXTS = {
    '5.2-best': ('control 2 gives the best performance',
        'control 2 has the strictly smallest max abs(e) on >= 2 of the 3 joints on 0.2-1.5 s (after an initial learning period; max errors of controls 1 / 2 / 3)',
        'joint 1: 3 / 1 / 2 rad; joint 2: 3 / 1 / 2 rad; joint 3: 3 / 1 / 2 m', 'confirmed',
        'joint 1: 1 / 1 / 1 rad; joint 2: 1 / 1 / 1 rad; joint 3: 1 / 1 / 1 m', 'no verdict', 'control 2 ties for the smallest error on a deciding joint'),
    '5.2-general': ('control 2 best also for other straight lines and loading conditions',
        'control 2 best (as 5.2-best) on the 5.3 out line 0.2-0.65 s and on its loaded return 0.85-1.5 s',
        '5.3 out (unloaded): control 2 strictly best on 3 joints; return (5.4 kg): on 3 joints', 'confirmed',
        '5.3 out (unloaded): control 2 strictly best on 0 joints; return (5.4 kg): on 0 joints', 'no verdict', 'control 2 ties for the smallest error on a deciding joint'),
    '5.3-recovery': ('link 2 droops after the grasp (0.75 s) but recovers very quickly (control 2)',
        "joint-2 recovery time (from the droop peak on 0.75-0.95 s back within 0.5 of the droop, judged to 1.5 s) of control 2 strictly below the fixed-gain scheme 3's",
        'recovery fixed / controls 1 / 2 / 3: nan / nan / nan / nan s; droop 0 / 0 / 0 / 0 rad', 'no verdict',
        'recovery fixed / controls 1 / 2 / 3: nan / nan / nan / nan s; droop 0 / 0 / 0 / 0 rad', 'no verdict', 'control 2 and the fixed gains recover equally (or neither recovers by 1.5 s)'),
    '5.4.1-disc': ('control 2 deviates sharply at t = 0.4 s; controls 1 and 3 give superior disturbance rejection',
        'joint-3 max abs(e) on 0.4-0.6 s: controls 1 and 3 strictly below control 2',
        '3 / 1 / 2 m', 'NOT confirmed',
        '1 / 1 / 1 m', 'no verdict', 'equal errors'),
    '5.4.1-runsAB': ('run B (skewed θ̂3(0)): overall poor from slow convergence on 0-0.3 s, rejection at 0.4 s acceptable',
        'θ̂3(0) = the vector control 1 learned, b̂0 / 1.2 (A) and / 4 (B): joint-3 max abs(e) on 0-0.3 s strictly larger in run B than in run A, and on 0.4-0.6 s run B strictly below control 2',
        'learned θ̂: 0-0.3 s: A 1, B 2 m; 0.4-0.6 s: A 1, B 2, control 2 1 m', 'NOT confirmed',
        'learned θ̂: 0-0.3 s: A 1, B 1 m; 0.4-0.6 s: A 1, B 1, control 2 1 m', 'no verdict', 'equal errors'),
    '5.4.1-runsAB-crude': ('run B (skewed θ̂3(0)): overall poor from slow convergence on 0-0.3 s, rejection at 0.4 s acceptable',
        "a different experiment, not the thesis's: the crude drive model's inertia x 1.2 (A) and x 4 (B), couplings starting at 0: joint-3 max abs(e) on 0-0.3 s strictly larger in run B than in run A, and on 0.4-0.6 s run B strictly below control 2",
        'crude: 0-0.3 s: A 1, B 2 m; 0.4-0.6 s: A 1, B 2, control 2 1 m', 'NOT confirmed',
        'crude: 0-0.3 s: A 1, B 1 m; 0.4-0.6 s: A 1, B 1, control 2 1 m', 'no verdict', 'equal errors'),
    '5.4.1-learn': ('longer learning times of controls 1 and 3 than control 2',
        'joint 3 on 0.2-0.4 s (learning time = time from the window start after which abs(e) stays below 0.5 of its peak on the window): controls 1 and 3 strictly longer than control 2',
        '> 0.2 / > 0.2 / > 0.2 s', 'no verdict',
        '> 0.2 / > 0.2 / > 0.2 s', 'no verdict', 'equal learning times (or none settles in the window)'),
    '5.4.2-best': ('controls 2 and 3 superior to control 1',
        'joint-1 max abs(e) on 0.2-1.2 s of controls 2 and 3 strictly below control 1',
        '3 / 1 / 2 rad', 'confirmed',
        '1 / 1 / 1 rad', 'no verdict', 'equal errors'),
    '5.4.2-learn': ('learning time of control 1 longer than control 2',
        'joint 1 on 0.2-1.2 s (learning time = time from the window start after which abs(e) stays below 0.5 of its peak on the window): control 1 strictly longer than control 2',
        '> 1 / > 1 / > 1 s', 'no verdict',
        '> 1 / > 1 / > 1 s', 'no verdict', 'equal learning times (or neither settles in the window)'),
    '5.5-order': ('convergence slower with more parameters (learning time control 2 < 3 < 1)',
        'learning times (as 5.4.1-learn / 5.4.2-learn) strictly ordered 2 < 3 < 1 in 5.4.1 (joint 3) and 5.4.2 (joint 1)',
        '5.4.1: > 0.2 / > 0.2 / > 0.2 s; 5.4.2: > 1 / > 1 / > 1 s', 'no verdict',
        '5.4.1: > 0.2 / > 0.2 / > 0.2 s; 5.4.2: > 1 / > 1 / > 1 s', 'no verdict', 'two learning times are equal (or both never settle) and no pair is reversed'),
    '5.5-model3': ('model 3 in between: good performance for a wide variety of trajectories',
        'control 3 is strictly not the worst of the three in any experiment (5.2/5.3: max joint errors normalised per joint and summed; 5.4.1 joint 3; 5.4.2 joint 1)',
        'worst: 5.2 control1, 5.3 control1, 5.4.1 control1, 5.4.2 control1', 'confirmed',
        'worst: 5.2 control1, 5.3 control1, 5.4.1 control1, 5.4.2 control1', 'no verdict', 'control 3 ties for the worst score'),
}


def test_every_thesis_claim_text_and_verdict_on_ranked_and_tied_errors():
    n = 181
    ranked = {"fixed": 4, "control1": 3, "control2": 1, "control3": 2, "learned_A": 1, "learned_B": 2,
              "control1_runA": 1, "control1_runB": 2}
    exps = ("5.2", "5.3", "5.4.1", "5.4.2")
    src = _Src({(x, v): np.full((n, 3), float(e)) for x in exps for v, e in ranked.items()})
    tie = _Src({(x, v): np.ones((n, 3)) for x in exps for v in ranked})
    got = {}
    for c, t in zip(TC.all_claims(src), TC.all_claims(tie)):
        assert c.reason == ("" if c.ok is not None else t.reason)
        got[c.key] = (c.claim, c.criterion, c.measured, c.verdict, t.measured, t.verdict, t.reason)
    assert got == CLAIM_TEXTS


def _lin_rows(peaks=(0.3, 0.2, 0.1)):
    """Rows of the paper's linear study: controllers 1-3 (X_R, peaks), 4-6 vs 7-9 (the nested
    schemes with ff and their regulators: commands 0 / 1e-7 / 2e-7 apart, tracking 0 / 1 / 2 %)."""
    from ijc_rt.studies import compare_claims as CC
    L = CC.L
    rows = {lab: {} for lab in L}
    for i, (x, p) in enumerate(zip((10.0, 20.0, 40.0), peaks)):
        rows[L[i]].update(X_R_meas=x, peak_dist_err=p)
    for i in range(3):
        rows[L[i + 3]].update(u_dist=np.array([0.0, 1.0, -2.0]), max_track_err=0.01)
        rows[L[i + 6]].update(u_dist=np.array([0.0, 1.0, -2.0 + 1e-7 * i]), max_track_err=0.01 * (1 + 0.01 * i))
    return {"rows": rows}


def test_paper_claims_on_synthetic_study_results():
    from ijc_rt.studies import compare_claims as CC
    c = CC.c_rejects_best(_lin_rows())
    assert (c.key, c.source, c.ok) == ("P-reject", "paper [P] §3.3, §5", True)
    assert c.measured == "X_R 10 / 20 / 40; peak 0.3 / 0.2 / 0.1 rad"
    assert c.criterion == ("measured X_R ordered 1 < 2 < 3 and peak disturbance error 1 > 2 > 3 (main table, "
                           "equal ω_n for 2 and 3)")
    assert CC.c_rejects_best(_lin_rows((0.3, 0.2, 0.2))).ok is False           # strict: a tie does not confirm
    e = CC.c_equivalent(_lin_rows())
    assert (e.key, e.source, e.ok) == ("P-equiv", "paper [P] §4, Figs. 11-13", True)
    assert e.claim == ("the equivalent position-only regulators are equivalent in disturbance rejection and "
                       "trajectory tracking")
    assert e.measured == ("command difference 1e-07 of the peak; max tracking errors with ff differ by 0 %, 1 %, "
                          "2 % (the regulator's voltage ff (θ̇_d + T θ̈_d)/k_m against the nested form's discrete "
                          "integral of θ̈_d)")
    L = CC.L
    arm = {L[2]: {"gripper_err": 0.004}, L[5]: {"gripper_err": 0.002}, L[9]: {"gripper_err": 0.001},
           L[7]: {"gripper_err": 0.003}}
    ff, pid, ct = CC.c_arm(arm)
    assert [(x.key, x.measured, x.ok) for x in (ff, pid, ct)] == [
        ("P-arm-ff", "0.004 -> 0.002 m", True), ("P-arm-pid", "0.003 (PID) vs 0.002 m (scheme 3)", True),
        ("P-arm-ct", "0.002 vs 0.001 m (ratio 2)", True)]                         # a factor 2 exactly is within
    assert pid.claim == ("improved performance of the scheme with acceleration feedback over the conventional "
                         "PID scheme")
    rec = {"data": {0.01: {"scheme 1": {"t_recovery": 0.5}, "scheme 2": {"t_recovery": 0.2}},
                    0.001: {"scheme 1": {"t_recovery": 0.3}, "scheme 2": {"t_recovery": 0.3}}}}
    r = CC.c_recovery_2_vs_1(rec)
    assert (r.measured, r.ok) == ("T = 10 ms: 0.5 -> 0.2 s; T = 1 ms: 0.3 -> 0.3 s", False)
    assert CC.claims_table([r]) == (
        "| claim | source | criterion | measured | verdict |\n|---|---|---|---|---|\n"
        "| T_R = max(T_m, 1/(ζω_n)): an improvement over scheme 1 since T_m < T_P | paper [P] §3.2, eq. 19 | "
        "measured recovery of scheme 2 below scheme 1's at every period | T = 10 ms: 0.5 -> 0.2 s; T = 1 ms: "
        "0.3 -> 0.3 s | **NOT confirmed** |")


def test_gripper_error_is_the_distance_between_actual_and_desired_gripper_points():
    """gripper_max = max over samples from k(t0) of |fkine(q) - fkine(q_d)|, q = motor position /
    gear (written out here per sample); a few mm on the 5.2 path with control 1 (thesis scale)."""
    from ijc_rt.studies import thesis_runs as R
    r = R.run("5.2", "control1")
    g = np.asarray(r.scenario.drives.gear, float)
    arm = r.scenario.arm
    d = [np.linalg.norm(arm.fkine(r.log.pos[k, 0, :] / g) - arm.fkine(r.built.q_d[k])) for k in range(len(r.log.t))]
    assert R.gripper_max(r) == pytest.approx(max(d), rel=1e-12) and 1e-4 < max(d) < 1e-2
    k0 = 100                                                   # t0 = 1.0 s at T = 10 ms
    assert R.gripper_max(r, 1.0) == pytest.approx(max(d[k0:]), rel=1e-12)
    assert R.faults(r) == 0


def test_paper_perfect_tracking_and_scheme_3_recovery_texts():
    """§4 perfect tracking: ff orders 1.02 / 0.97 (within 0.1 of 1), no-ff errors 2 % apart (< 5 %):
    confirmed, one order 1.2 is not; §3.3 recovery: scheme 3 tied with scheme 2 (T_A = T_m) is not
    below both, with T_A = 0.5 T_m it is."""
    from ijc_rt.studies import compare_claims as CC

    def ideal(order=(1.02, 0.97)):
        return {"periods": [0.01, 0.001],
                "data": {k: {"order": list(order), "ff": [1e-3, 1e-4], "no_ff": [0.05, 0.051]} for k in (1, 2, 3)}}
    c = CC.c_perfect_tracking(ideal())
    assert (c.key, c.source, c.ok) == ("P-perfect", "paper [P] §4, eqs. 27-29", True)
    assert c.claim == "perfect tracking of the desired trajectory within the linear model"
    assert c.criterion == ("ideal linear drive, T = 10 / 1 ms: the feedforward error vanishes with T at first order "
                           "(the ZOH/sampling residual; order within 0.1 of 1) while the error without feedforward "
                           "does not change with T (< 5 %)")
    assert c.measured == "; ".join(f"S{k}: ff 0.001 / 0.0001 rad (order 1.02 / 0.97), no ff 0.05 / 0.051 rad"
                                   for k in (1, 2, 3))
    assert CC.c_perfect_tracking(ideal((1.2, 1.0))).ok is False
    lt = "scheme 3, T_A = 0.5 T_m"
    rec = {"lt": lt, "ta_fraction": 0.5, "data": {0.01: {
        "scheme 1": {"t_recovery": 0.5}, "scheme 2": {"t_recovery": 0.3},
        "scheme 3, T_A = T_m": {"t_recovery": 0.3, "T_R_pole": 0.1},
        lt: {"t_recovery": 0.2, "T_R_pole": 0.05, "g": 4.0, "gTA_over_Tm": 2.0}}}}
    eq, below = CC.c_recovery_3(rec, 0.01, True), CC.c_recovery_3(rec, 0.01, False)
    assert [(x.key, x.source, x.ok) for x in (eq, below)] == [
        ("P-rec3-eq-10ms", "paper [P] §3.3, eq. 23", False), ("P-rec3-lt-10ms", "paper [P] §3.3, eq. 23", True)]
    assert eq.claim == ("T_R = max(T_A, 1/(ζω_n)) where T_A can be made less than T_m: scheme 3 recovers fastest")
    assert eq.criterion == ("T = 10 ms, T_A = T_m (the main table's design): eq. 23 then predicts the same T_R as "
                            "eq. 19 for scheme 2, so this is not the paper's argument: measured recovery of scheme 3 "
                            "below schemes 1 and 2")
    assert below.criterion == ("T = 10 ms, T_A = 0.5 T_m < T_m with g = k_m K_A k_TA = 4, g T_A = 2 T_m > T_m (the "
                               "paper's condition), same ω_n, ζ: measured recovery of scheme 3 below schemes 1 and 2")
    assert below.measured == ("recovery 0.5 / 0.3 / 0.2 s (schemes 1/2/3); T_R of scheme 3 from its disturbance "
                              "pole 0.05 s")


def test_claim_map_scale_is_the_three_codes_and_the_legend_sits_right_of_the_axes(monkeypatch, tmp_path):
    """A map with no confirmed point (codes -1, 0 only) keeps the colour scale -1..1 (green stays
    'confirmed'), and the legend is anchored outside the axes at (1.01, 1.0) of the axes box."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figs, close = [], plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: figs.append(fig))
    CM.heatmaps({"5.4.2-best": {"claim": "c", "codes": np.array([[0, -1], [-1, 0]])}},
                [0.9, 0.98], ["1e-4", "100"], tmp_path)
    (fig,) = figs
    ax = fig.axes[0]
    assert ax.images[0].get_clim() == (-1, 1)
    leg = ax.get_legend()
    anchor = ax.transAxes.inverted().transform(leg.get_bbox_to_anchor().get_points())
    # a point, not the axes box; 1e-9: the display round trip in float64 (errors ~1e-16 x 558 px)
    assert np.allclose(anchor, [[1.01, 1.0], [1.01, 1.0]], rtol=0, atol=1e-9)
    close(fig)


def test_claim_map_load_runs_its_sweep_quietly_in_one_process(monkeypatch, tmp_path):
    """load(run=True) runs the claim-map sweep with one worker and no progress bar, then reads
    the results; the grid's λ values and σ names come from the shipped sweep file."""
    import pyarrow as pa
    import ijc_rt.sweep as SW
    calls = []
    monkeypatch.setattr(SW, "run_sweep", lambda spec, out, **kw: calls.append((spec.name, out, kw)))
    monkeypatch.setattr(SW, "load_results", lambda out: pa.Table.from_pylist([{"point": 0}]))
    rows, lams, sigmas = CM.load(tmp_path)
    spec = SW.load_spec(CM.SPEC)
    assert calls == [(spec.name, tmp_path, {"workers": 1, "progress": False})]
    assert rows == [{"point": 0}]
    axes = {a.name: a for a in spec.axes}
    assert lams == [float(x) for x in axes["controller.adaptive.lam"].values] and len(lams) >= 2
    assert sigmas == [v["name"] for v in axes["sigma"].values] and "100" in sigmas
    calls.clear()
    CM.load(tmp_path, run=False)
    assert calls == []


def test_paper_claim_texts_of_the_arm_and_the_xr_formulas():
    """The criterion lines of P-arm-pid and P-XR, and P-XR's measured line (ideal sensors, 10 ms:
    the measured X_R equal the formula to 3 digits; verdict pinned: confirmed)."""
    from ijc_rt.studies import compare_claims as CC
    L = CC.L
    arm = {L[2]: {"gripper_err": 0.004}, L[5]: {"gripper_err": 0.002}, L[9]: {"gripper_err": 0.001},
           L[7]: {"gripper_err": 0.003}}
    pid = CC.c_arm(arm)[1]
    assert pid.criterion == ("gripper error of scheme 3 + ff (controller 6) below PID + ff (controller 8), "
                             "Stanford arm")
    xr = CC.c_xr_formulas()
    assert xr.criterion == ("measured X_R = V_d/(T Σe) within 1 % of the formula for schemes 1/2/3 (T = 10 ms, "
                            "no quantisation, step disturbance at rest)")
    assert xr.measured == "predicted 0.711 / 40.4 / 80.8; measured 0.711 / 40.4 / 80.8"
    assert xr.ok is True


def _reference_bus(mode, precision):
    """An independent servo bank with the documented bus alternatives (thesis_runs.BUS_ALTERNATIVES):
    'delay' hands the servos the previous sample's bus position/velocity (the first sample as is),
    'noise' adds N(0, 1) x one quantum (encoder 2π/4096 rad, 14-bit tach over ±1000 rad/s) drawn
    from numpy.random.default_rng(20) at every reset."""
    from ijc_rt.core.constants import MAX_JOINTS
    from ijc_rt.core.servo import BUS_POS, BUS_VEL, ServoBank
    cols = np.r_[BUS_POS:BUS_POS + MAX_JOINTS, BUS_VEL:BUS_VEL + MAX_JOINTS]
    quantum = np.r_[[2 * np.pi / 4096] * MAX_JOINTS, [2 * 1000.0 / 2 ** 14] * MAX_JOINTS]

    class Bus(ServoBank):
        def reset(self, pos0=0.0):
            super().reset(pos0)
            self.prev, self.rng = None, np.random.default_rng(20)

        def step(self, inputs=None):
            assert inputs is None                              # the rig fills self.inputs in place
            now = self.inputs[:, cols].copy()
            if mode == "delay":
                if self.prev is not None:
                    self.inputs[:, cols] = self.prev
                self.prev = now
            else:
                self.inputs[:, cols] = now + quantum * self.rng.standard_normal(now.shape)
            return super().step()

    return lambda cfgs: Bus(cfgs, precision=precision)


@pytest.mark.parametrize("variant", ["control1", "control3"])
@pytest.mark.parametrize("mode", ["delay", "noise"])
def test_bus_alternatives_equal_an_independent_bus(mode, variant):
    """run(.., bus=mode) of 5.2 controls 1 and 3 (model 1 regresses on the bus position, model 3
    also on its velocity) gives bit for bit the errors of the same scenario run with the reference
    bus above, and differs from the plain run.  The
    override names this process: run() is cached per process and a run made before the code under
    test changed (mutmut forks from a warmed process) must not answer."""
    import os
    from ijc_rt import scenario as S
    from ijc_rt.studies import thesis_runs as R
    ov = {"scenario": {"description": f"bus test, pid {os.getpid()}"}}
    got = R.errors(R.run("5.2", variant, ov, bus=mode)).e
    s = R.scenario("5.2", variant, ov)
    ref = S.run(s, progress=False, record_theta=True, servo_factory=_reference_bus(mode, s.controller.precision))
    assert got.shape == (150, 3)
    assert np.array_equal(got, R.errors(ref).e)
    assert not np.array_equal(got, R.errors(R.run("5.2", variant, ov)).e)
