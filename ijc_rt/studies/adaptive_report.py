"""Adaptive-control report (issues 5, 13): thesis chapter 5 (experiments 5.2, 5.3, 5.4.1 with
Fig. 5.10's runs A/B, 5.4.2 and the conclusions of 5.5) run from the shipped files
``firmware_sim/scenarios/thesis_*.toml`` and their variants ``fixed``, ``control1/2/3``
(``ijc-rt adaptive-report``, ``make adaptive-report``).

Every claim is measured by :mod:`.thesis_claims` on the signal, joint and window the thesis
uses and printed with its verdict (confirmed / NOT confirmed / no verdict, with the reason).
Where the claims hold is the claim map (:mod:`.claim_map`, the shipped sweep
``thesis_claim_map``: λ × σ); the structural alternatives that were tried are rows of
:func:`structural` (override documents merged over the files and printed in the report; none
makes control 2 best on 5.2).  Measurement is here and in :mod:`.thesis_claims`; plotting is in
:func:`plot_experiment` and :mod:`.claim_map` only.
"""
from __future__ import annotations

import os
from typing import Any

import numpy as np

from . import claim_map as CM
from . import thesis_runs as R
from .tables import md_table
from .thesis_claims import CLAIMS, LEARN_WINDOW, RECOVERY_WINDOW, Claim, Runs, all_claims, c_5_2_best

EXPERIMENTS = tuple(R.FILES)
VARIANTS = {"5.2": R.CONTROLS, "5.3": R.CONTROLS, "5.4.1": R.CONTROLS + ("control1_runA", "control1_runB"),
            "5.4.2": R.CONTROLS}
#: the identified joint and the window of interest of each experiment (thesis 5.2-5.4.2)
WINDOW = {"5.2": (None, 0.2, 1.5), "5.3": (2, 0.75, 1.8), "5.4.1": (3, 0.2, 0.6), "5.4.2": (1, 0.2, 1.2)}

#: structural alternatives (issue 20): modelling choices the thesis leaves open, one at a time, as override
#: documents merged over every file and variant, at the files' λ, σ (the report's table; none makes
#: control 2 best on 5.2).  "joint-side coordinates": the loop regresses on q = θ/n as the thesis writes
#: it, with F(0) = σ I in joint units -- σ D² in motor terms, a different prior (docs/theory.md §7)
STRUCTURAL: tuple[tuple[str, dict[str, Any]], ...] = (
    ("C_R = 1 - 0.5 z⁻¹ (c_R1 -0.5)", {"controller": {"adaptive": {"c_R1": -0.5}}}),
    ("b̂0 bounds x/÷ 2 (b0_range 2)", {"controller": {"adaptive": {"b0_range": 2.0}}}),
    ("b̂0 bounds x/÷ 100 (b0_range 100)", {"controller": {"adaptive": {"b0_range": 100.0}}}),
    ("R_a 0.5 Ω", {"drives": {"R_a": 0.5}}),
    ("R_a 2 Ω", {"drives": {"R_a": 2.0}}),
    ("ideal sensors", {"sensors": {"encoder_cpr": 0.0, "tach_bits": 24, "dac_bits": 0}}),
    ("initial J x 2", {"controller": {"adaptive": {"init_J_scale": 2.0}}}),
    ("learning signal 0.1 V", {"controller": {"adaptive": {"learn_amp": 0.1}}}),
    ("learning signal 1 V", {"controller": {"adaptive": {"learn_amp": 1.0}}}),
    ("learning signal open loop", {"controller": {"adaptive": {"learn_closed": False}}}),
    ("learning signal off", {"controller": {"adaptive": {"learn_amp": 0.0}}}),
    ("joint-side coordinates (q = θ/n, F(0) = σ I in joint units)",
     {"controller": {"adaptive": {"coordinates": "joint"}}}),
)
#: the lead for 5.2: the line passes 0.17 m from the shoulder axis; the same line
#: moved away from it, and the same line in twice the time (smoother accelerations)
LINES_5_2: tuple[tuple[str, dict[str, Any]], ...] = (
    ("line +0.3 m in x (0.45 m from the axis)",
     {"trajectory": {"start_cartesian": [0.3, -0.5, -0.5],
                     "segment": [{"kind": "line", "to": [0.625, 0.4, 0.5], "t0": 0.0, "t1": 1.5}]}}),
    ("line +0.4 m x, -0.1 m y (0.58 m from the axis)",
     {"trajectory": {"start_cartesian": [0.4, -0.6, -0.5],
                     "segment": [{"kind": "line", "to": [0.725, 0.3, 0.5], "t0": 0.0, "t1": 1.5}]}}),
    ("same line in 3 s", {"scenario": {"duration": 3.0},
                          "trajectory": {"segment": [{"kind": "line", "to": [0.325, 0.4, 0.5], "t0": 0.0,
                                                      "t1": 3.0}]}}),
)


def _adaptive_defaults() -> dict[str, Any]:
    a = R.scenario("5.4.1", "control1").controller.adaptive
    return {k: v for k, v in vars(a).items() if k not in ("model", "learn_amp", "learn_time")}


ADAPT_DEFAULTS: dict[str, Any] = _adaptive_defaults()
"""The adaptive settings of the shipped thesis files (read from ``thesis_5_4_1.toml``)."""


def run_experiment(name: str, control: int | None, learn: bool = True, **overrides: Any) -> Any:
    """Experiment ``name`` with control ``control`` (None: the fixed-gain variant) from the file;
    ``learn=False`` switches the learning signal off, ``overrides`` are ``[controller.adaptive]`` keys."""
    ad = dict(overrides)
    if not learn:
        ad["learn_amp"] = 0.0
    return R.run(name, "fixed" if control is None else f"control{control}",
                 {"controller": {"adaptive": ad}} if ad else None)


def experiment_table(exp: str) -> tuple[str, dict[str, Any]]:
    """Markdown table of every variant of ``exp``: max/RMS joint errors on the thesis window, gripper
    max error, learning time (5.4.1, 5.4.2) or recovery time (5.3) of the identified joint, faults;
    and the runs by variant."""
    joint, t0, t1 = WINDOW[exp]
    res = {v: R.run(exp, v) for v in VARIANTS[exp]}
    if exp == "5.4.1":
        res.update({n: R.run_learned(n) for n in R.LEARNED_PERTURBATION})
    rows = []
    for v, r in res.items():
        E = R.errors(r)
        w = E.e[E.k(t0):E.k(t1) + 1]
        rms = np.sqrt(np.mean(w ** 2, axis=0))
        if exp in LEARN_WINDOW:
            lj, l0, l1 = LEARN_WINDOW[exp]
            extra = E.learning_time(lj, l0, l1) if r.scenario.controller.adaptive is not None else float("nan")
        elif exp == "5.3":
            extra = E.recovery(*RECOVERY_WINDOW)[0]
        else:
            extra = float("nan")
        rows.append([R.LABELS[v]] + [x for j in range(3) for x in (E.max(j + 1, t0, t1), rms[j])] +
                    [R.gripper_max(r, t0) if r.scenario.cartesian else float("nan"), extra, R.faults(r)])
    what = {"5.4.1": "learning time j3 (0.2-0.4 s)", "5.4.2": "learning time j1 (0.2-1.2 s)",
            "5.3": "recovery time j2"}.get(exp, "learning time")
    head = ["controller", "max e1", "rms e1", "max e2", "rms e2", "max e3", "rms e3", "gripper max [m]",
            f"{what} [s]", "faults"]
    return md_table(rows, head, ".3g"), res


def claims_table(claims: list[Claim]) -> str:
    """Markdown table: claim, source, criterion, measured, verdict (with the reason of a no verdict)."""
    return md_table([[c.key, c.claim, c.source, c.criterion, c.measured,
                      f"**{c.verdict}**" + (f" ({c.reason})" if c.reason else "")] for c in claims],
                    ["claim", "the source says", "where", "criterion (measured)", "measured", "verdict"])


SYMBOL = {True: "✓", False: "✗", None: "–"}


def structural(base: list[Claim], cases: tuple[tuple[str, dict[str, Any]], ...] = STRUCTURAL) -> str:
    """Every claim's verdict under each structural alternative (✓ confirmed, ✗ not, – no verdict), with the
    5.2 joint-1 max errors of controls 1 / 2 / 3 as the row's numbers; the first row is the files as shipped."""
    keys = [c.key for c in base]
    rows = []
    bus = tuple((f"{lab} (servo-side, no scenario key)", {}, mode) for mode, lab in R.BUS_ALTERNATIVES.items())
    for lab, ov, mode in (("the files as shipped", {}, None),) + tuple((a, b, None) for a, b in cases) + bus:
        if mode is None:
            got: dict[str, Claim | None] = {c.key: c for c in (base if not ov else all_claims(ov))}
        else:
            got = {}
            src = Runs(None, bus=mode)
            for f, k in zip(CLAIMS, keys):
                try:
                    got[k] = f(src)
                except KeyError:            # Fig. 5.10's runs: not run with a bus alternative
                    got[k] = None
        c52 = got["5.2-best"]
        assert c52 is not None
        mx = c52.values["max"]
        e1 = " / ".join(f"{1e3 * mx[c][0]:.3g}" for c in ("control1", "control2", "control3"))
        rows.append([lab, f"`{ov}`" if ov else "-", e1] + [SYMBOL[g.ok] if g is not None else "n/a"
                                                            for g in (got[k] for k in keys)])
    return md_table(rows, ["case", "override (merged over every file and variant)",
                           "5.2 max abs(e1) controls 1 / 2 / 3 [mrad]"] + keys)


def lines_5_2() -> str:
    """The 5.2 lead: control 2 on lines away from the shoulder and on a slower line."""
    rows = []
    for lab, ov in (("the thesis line (0.17 m from the axis)", {}),) + LINES_5_2:
        c = c_5_2_best(ov or None)
        q = R.run("5.2", "control2", ov or None).built.q_d
        t = R.run("5.2", "control2", ov or None).log.t
        qd = np.gradient(q, t, axis=0)
        rows.append([lab, float(q[:, 2].min()), float(np.abs(qd[:, 1]).max()), c.measured, c.verdict])
    return md_table(rows, ["5.2 path", "min q3 [m]", "max abs(q̇2) [rad/s]", "max abs(e) controls 1 / 2 / 3", "verdict"],
                    ".3g")


def plot_experiment(exp: str, results: dict[str, Any], path: str) -> None:
    """Joint errors and the identified joint's b̂0 of every variant of ``exp`` (PNG at ``path``)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    joint = WINDOW[exp][0] or 2
    fig, ax = plt.subplots(5, 1, figsize=(10, 13), sharex=True)
    for i, (v, r) in enumerate(results.items()):
        E = R.errors(r)
        for j in range(3):
            ax[j].plot(E.t, E.e[:, j], color=f"C{i}", label=R.LABELS[v])
        th = r.log.extra.get(f"theta_j{joint}")
        b0 = r.log.extra.get("b0_est")
        if b0 is not None and th is not None:        # fixed-gain runs have no estimate
            ax[3].plot(E.t, b0[:, 0, joint - 1], color=f"C{i}", label=R.LABELS[v])
        if th is not None:
            # every estimate relative to its final value (1 = converged): one scale for all
            fin = th[-1]
            rel = th / np.where(np.abs(fin) > 1e-12, fin, 1.0)
            for k in range(th.shape[1]):
                ax[4].plot(E.t, rel[:, k], lw=0.7, alpha=0.8, color=f"C{i}",
                           label=f"{R.LABELS[v]} ({th.shape[1]} estimates)" if k == 0 else None)
    for j, u in enumerate(("rad", "rad", "m")):
        ax[j].set_ylabel(f"joint {j + 1} error [{u}]")
    ax[3].set_ylabel(f"$\\hat b_0$, joint {joint} [rad/(s V)]")
    ax[4].set_ylabel(f"joint {joint} estimates / final value [-]")
    ax[4].set_ylim(-1.0, 3.0)
    ax[4].set_title(f"every RLS estimate of joint {joint} relative to its final value (axis clipped to [-1, 3])",
                    fontsize=9)
    ax[4].set_xlabel("t [s]")
    from ..scenario.report import events

    for te, lab in events(next(iter(results.values()))):
        for a_ in ax:
            a_.axvline(te, color="grey", lw=0.8, ls=":", label=lab)
    for a_ in ax:
        a_.grid(True, alpha=0.3)
        if a_.get_legend_handles_labels()[0]:
            a_.legend(fontsize=8)
    ax[0].set_title(f"thesis experiment {exp}")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def lambda_table(out: str) -> str:
    """The λ table: the shipped sweep ``lambda_table`` run or resumed into ``out`` (synchronously,
    one process), read back with :func:`ijc_rt.sweep.load_results`; a Markdown table.

    Parameters
    ----------
    out : str
        Directory of the sweep's chunks and results (finished chunks are not recomputed).

    Returns
    -------
    str
        Rows λ, columns experiment x control [mm]; or one line naming the extra when the sweep
        engine (``ijc_rt[sweep]``: dask, pyarrow) is not installed.
    """
    try:
        from ..sweep import load_results, load_spec, run_sweep
        import pyarrow  # noqa: F401
    except ImportError:
        return "(the λ table needs the sweep engine: pip install 'ijc_rt[sweep]')"
    run_sweep(load_spec("lambda_table"), out, workers=1, progress=False)
    rows = [r for r in load_results(out).to_pylist() if r.get("status") == "ok"]
    cell: dict[tuple[float, str, int], float] = {}
    for r in rows:
        exp, model, lam = r["experiment"], int(r["controller.adaptive.model"]), float(r["controller.adaptive.lam"])
        metric = r["max_err_j3"] if exp == "5.4.1" else r["cart_max_err"]
        cell[(lam, exp, model)] = 1e3 * float(metric)
    exps = ("5.2", "5.3", "5.4.1")
    head = ["λ"] + [f"{e} control {m}" for e in exps for m in (1, 2, 3)]
    body = [[lam] + [cell.get((lam, e, m), float("nan")) for e in exps for m in (1, 2, 3)]
            for lam in sorted({k[0] for k in cell})]
    return md_table(body, head, ".3g")


def run_report(outdir: str = "out/adaptive", plots: bool = True, quick: bool = False) -> str:
    """Run every experiment; write ``outdir/report.md`` (+ PNGs with ``plots``); return the text.
    ``quick`` leaves out the claim map and the sensitivity studies (the claims and their verdicts are the
    same code)."""
    os.makedirs(outdir, exist_ok=True)
    lines = ["# Adaptive velocity loop: thesis chapter 5, claim by claim", "",
             "Generated by `ijc-rt adaptive-report`. Every run is a shipped file "
             "`firmware_sim/scenarios/thesis_*.toml` with one of its variants (`fixed`: fixed-gain scheme 3; "
             "`control1/2/3`: the adaptive loop of docs/theory.md §7 on models 1/2/3; 5.4.1 also Fig. 5.10's runs A/B, "
             "from the vector control 1 learned) -- `ijc-rt run FILE --variant NAME` runs the same. Errors are "
             "joint side (rad, rad, m) on the thesis's window. The learning time is read on the tracking error, "
             "as the thesis reads it from its position-error plots: on the first motion phase after the learning "
             f"signal, the time after which abs(e) stays below {R.LEARN_FRACTION:g} of its peak on that window "
             "(docs/theory.md §7); the 5.3 recovery time runs from the droop peak until the droop stays below "
             f"{R.RECOVERY_BAND:g} of it. Orderings are strict: a tie gives no verdict, with the reason.", ""]
    for exp in EXPERIMENTS:
        tab, res = experiment_table(exp)
        joint, t0, t1 = WINDOW[exp]
        lines += [f"## Experiment {exp}", "", f"Window {t0}-{t1} s.", "", tab, ""]
        lines += [f"![{exp}](exp_{exp}.png)", ""] if plots else []
        if plots:
            plot_experiment(exp, res, os.path.join(outdir, f"exp_{exp}.png"))
    base = all_claims()
    lines += ["## The thesis's conclusions, checked", "", claims_table(base), ""]
    if not quick:
        lines += ["## Where the claims hold: the claim map (λ × σ)", "",
                  "Every claim re-judged at each point of the shipped sweep `thesis_claim_map` (`ijc-rt sweep "
                  "thesis_claim_map`; forgetting factor λ 0.5-1 by initial covariance F(0) = σ I, σ 1e-4-1e6), "
                  f"results in `{os.path.join(outdir, 'claim_map')}`; ★ marks the files' point.", "",
                  CM.section(os.path.join(outdir, "claim_map"), plots=plots, plot_dir=outdir), "",
                  "## Structural alternatives at the files' λ, σ", "",
                  "Each row changes one modelling choice the thesis leaves open (docs/decisions.md) on every "
                  "run at the files' λ, σ; ✓ confirmed, ✗ not, – no verdict. Joint-side coordinates map the "
                  "position loop, the control law and the crude θ̂(0) exactly (b̂0 / n); F(0) = σ I in joint "
                  "units is σ D² in motor terms (D = diag(1, 1/n_i, 1/n_j, .., 1)), a prior 1/n² tighter on "
                  "the velocity and coupling parameters: a different estimator (docs/theory.md §7).", "",
                  structural(base), "",
                  "### 5.2: the path near the shoulder", "",
                  "The thesis expects model 1 to win where accelerations vary rapidly (5.5). The 5.2 line passes "
                  "0.17 m from the shoulder axis; moved away from it, or run in twice the time:", "",
                  lines_5_2(), ""]
        lines += ["## Sensitivity to the forgetting factor λ (the shipped sweep `lambda_table`)", "",
                  "Gripper max error [mm] of controls 1/2/3 on 5.2 and 5.3, joint-3 max error after the "
                  "learning signal on 5.4.1 [mm]; run (or resumed) by `ijc-rt sweep lambda_table`, "
                  f"results in `{os.path.join(outdir, 'lambda_table')}`.", "",
                  lambda_table(os.path.join(outdir, "lambda_table")), ""]
    text = "\n".join(lines) + "\n"
    with open(os.path.join(outdir, "report.md"), "w", encoding="utf-8") as fh:
        fh.write(text)
    return text
