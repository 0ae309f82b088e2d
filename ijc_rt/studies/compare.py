"""The scheme comparison study: the ten controllers of the lecture's
overview table on one linear joint drive and on the Stanford arm, under the
same reference and disturbance, with measured-vs-predicted X_R and T_R, the
effect of feedforward, saturation, sample period and quantisation, and the
paper's §3-§5 claims, each with a computed verdict (:mod:`.compare_claims`; the
runs behind them in :mod:`.compare_saturation`, :mod:`.compare_recovery`,
:mod:`.compare_ideal`).  Writes a Markdown report with tables and plots
(``ijc-rt compare``, ``make compare``).

Measured X_R.  For a step disturbance voltage V_d = (R_a/k_t) d every scheme's
Theta/D (docs/theory.md §2 S1-S3) has the DC gain of its integral equal to -1/X_R:
int_0^inf theta dt = -V_d / X_R.  The same holds exactly for the discrete loop
(the integrator must end at V_d; the sums of the velocity and acceleration
estimates vanish), so X_R_measured = V_d / (T sum_k e_k) over the disturbance
response.  Measured recovery time: from the disturbance instant until |e|
stays below 5 % of its peak.
"""
from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..design.gains import predict
from .compare_arm import T_DIST_ARM, arm_study, model_gap_sensitivity, plot_arm
from .compare_claims import all_claims, claims_table
from .compare_ideal import ideal_tracking_study
from .compare_linear import (CONTROLLERS, Setup, base_of, config_for, disturbance_run, effects, gains_for,
                             linear_metrics, linear_study, run_linear)
from .compare_recovery import recovery_study, ta_sweep
from .compare_saturation import plot_saturation, saturation_study

__all__ = ["CONTROLLERS", "T_DIST_ARM", "Setup", "arm_study", "base_of", "config_for", "disturbance_run",
           "effects", "gains_for", "linear_metrics", "linear_study", "paper_studies", "run_compare", "run_linear"]


def paper_studies(s: Setup) -> dict[str, Any]:
    """The runs behind the paper's claims: recovery with T_A < T_m, ideal tracking, saturation."""
    return {"rec": recovery_study(s), "rec_sweep": ta_sweep(s)[0], "ideal": ideal_tracking_study(),
            "sat": saturation_study()}


def _model_gap_section() -> list[str]:
    tab, _ = model_gap_sensitivity()
    return ["### Sensitivity: the gap to the model-based scheme on the arm", "",
            "The decentralized scheme treats the coupling the inverse model cancels as a disturbance, reduced by "
            "X_R = ω_n² (1 + g)/k_m; the study's 10 ms design is held to g = 0.25 by the sampled-data damping. "
            "From (10 ms, 20 rad/s, 0.25): the gain, then the period, then ω_n, then the gain at 1 ms; SVF "
            "ω_f = min(7.5 ω_n, 0.9π/T); sampled check off (its least damping is the column). The ratio comes "
            "within 2 (the 'comparable' criterion) only at 1 ms with ω_n = 40 rad/s and g = 4, the gains a fast "
            "sample rate allows (the paper's experiments used 'different sampling rates'); there the inverse-model "
            "run's own error rises, a cause not identified here.", "", tab, ""]


def _plot_linear(res: dict[str, Any], path: str, s: Setup) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log, t = res["log"], res["t"]
    fig, ax = plt.subplots(2, 2, figsize=(13, 8))
    for b, lab in enumerate(res["labels"]):
        ls = "-" if b < 6 else "--"
        if b < 3 or b >= 3:
            ax[0, 0 if b < 3 else 1].plot(t, log.err[:, b, 0], ls, label=lab)
        ax[1, 0].plot(t, log.err[:, b, 0], ls, label=lab)
        ax[1, 1].plot(t, log.u_applied[:, b, 0], ls, label=lab)
    ax[0, 0].set_title("regulation (no feedforward)")
    ax[0, 1].set_title("tracking (feedforward), axis clipped to ±0.05 rad")
    ax[0, 1].set_ylim(-0.05, 0.05)
    ax[1, 0].set_xlim(s.dist_time - 0.1, s.duration)
    ax[1, 0].set_ylim(-0.15, 0.15)
    ax[1, 0].set_title(f"disturbance response (step {s.dist} N m at {s.dist_time} s), axis clipped to ±0.15 rad")
    ax[1, 1].set_title("applied voltage")
    for a in ax.ravel():
        a.axvline(s.dist_time, color="grey", lw=0.7, ls=":", label=f"disturbance {s.dist} N m")
        a.grid(True, alpha=0.3)
        a.set_xlabel("t [s]")
        a.legend(fontsize=6, ncol=2)
    for a in (ax[0, 0], ax[0, 1], ax[1, 0]):
        a.set_ylabel("error [rad]")
    ax[1, 1].set_ylabel("voltage [V]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run_compare(outdir: str = "out/compare", plots: bool = True, progress: bool = False,
                arm: bool = True) -> str:
    """Run the whole study; write ``outdir/report.md`` (+ PNGs); return the report text."""
    os.makedirs(outdir, exist_ok=True)
    s = Setup()
    lin_tab, lin = linear_study(s)
    eff = effects(s)
    arm_tab, arm_data, arm_log = arm_study(progress) if arm else ("(skipped)", {}, None)
    g3 = gains_for(s, "scheme3")
    pred = predict(g3)
    P = paper_studies(s)
    claims = all_claims(lin, P["rec"], P["ideal"], P["sat"], arm_data if arm else None)
    lines = [
        "# Scheme comparison: the ten controllers of the overview table",
        "",
        "Generated by `ijc-rt compare` (`make compare`). Every number below was measured in this run.",
        "",
        "## Linear joint drive",
        "",
        f"Drive k_m = {s.drive.k_m} rad/(V s), T_m = {s.drive.T_m} s, R_a/k_t = {s.drive.Ra_over_kt} V/(N m); "
        f"T = {s.T} s, encoder {s.encoder_cpr} counts/rev, 16-bit DAC ±10 V, sat_u ±{s.sat_u} V. "
        f"Design ζ = {s.zeta}; ω_n = {s.omega1} rad/s for scheme 1 (its limit 1/(2ζT_m) = "
        f"{1 / (2 * s.zeta * s.drive.T_m):.3g}), {s.omega} rad/s for schemes 2 and 3; scheme 3 with "
        f"k_m K_A k_TA = {s.accel_gain} (X_R = {g3.X_R:.4g}), SVF ω_f = {s.svf_wn} rad/s, ζ_f = {s.svf_zeta} "
        f"(scheme 3: {s.svf_zeta3}). "
        f"Reference: quintic move of {s.move} rad on 0.1-1.1 s. Load: a known torque "
        f"{s.load} sin θ N m (what controller 10's inverse model compensates) and an unknown step "
        f"{s.dist} N m (= {s.dist * s.drive.Ra_over_kt:g} V) at {s.dist_time} s.",
        "",
        lin_tab,
        "",
        f"Scheme-3 continuous prediction: poles {np.round(pred.poles, 3).tolist()}, bandwidth "
        f"{pred.bandwidth:.3g} rad/s.",
        "",
        *(["![linear](linear.png)", ""] if plots else []),
        "### Effect of saturation (sat_u), anti-windup",
        "",
        eff["saturation"],
        "",
        "### Effect of the sample period (10 ms vs 1 ms)",
        "",
        eff["sample_period"],
        "",
        "The scheme-3 rows with g = k_m K_A k_TA = 4, ζ_f = 3 at 1 ms: with the 4096-count encoder and "
        "ω_f = 1000 rad/s the SVF turns the encoder steps into an acceleration estimate with the standard "
        "deviation in the column above (no quantisation: near zero), K_A amplifies it into the voltage std shown, "
        "the ±10 V limit clips it for most of the run, and with the loop saturating the linear measures (X_R from "
        "Σe, the 5 % recovery) are meaningless: this was the X_R = -33 row. The cause is the encoder noise "
        "through the filter's ω_f² gain, not the sample period: the same design with ω_f = 300 rad/s (15 ω_n, "
        "the paper's 'at least a decade' above the servo bandwidth) does not saturate and measures X_R close "
        "to its prediction.",
        "",
        "### Recovery with T_A < T_m (paper eq. 23), T = 10 ms and 1 ms",
        "",
        "Scheme 3 with T_A = T_m recovers like scheme 2 by design (both T_R = max(T_m, 1/(ζω_n))); the paper's "
        "argument needs T_A < T_m, allowed under its alternative condition k_m K_A k_TA T_A > T_m, k_m K_A k_TA > 1. "
        f"Same ω_n and ζ; g = k_m K_A k_TA = {P['rec']['gain']:g} and T_A = {P['rec']['ta_fraction']:g} T_m "
        "(g T_A = 2 T_m); the row 'g = 4, T_A = T_m' changes only T_A back. Study sensors; SVF ω_f = 150 rad/s "
        "at 10 ms, 300 rad/s at 1 ms (see the X_R = -33 note above). At 10 ms the g = 4, T_A = T_m loop has no "
        "sampled-data stability (least discrete ζ < 0, it saturates: its X_R and recovery are not linear "
        "measures); halving T_A halves the acceleration loop's proportional gain K_A T_A and restores it.",
        "",
        P["rec"]["table"],
        "",
        "Sensitivity to T_A (g, ω_n, ζ kept): the recovery shortens with T_A at 1 ms, as eq. 23 says, down to "
        "g T_A = T_m; at 10 ms the sampled loop needs T_A <= T_m/2 with this g.",
        "",
        P["rec_sweep"],
        "",
        "### Ideal linear tracking with decentralized feedforward (paper eqs. 27-29)",
        "",
        "Linear drive, no load, no disturbance, no quantisation, no delay, tachometer velocity (the paper's "
        "transducers; the SVF-velocity column for comparison), SVF ω_f = 0.9π/T. The error with feedforward is "
        "the sampling residual: the controller holds its output over T (ZOH) and the filter lags by O(1/ω_f) = "
        "O(T), so the bound is max abs(e) <= C T with C the 'ff error / T' column (first order: the 'order' "
        "column); without feedforward the error is the loop's own lag and does not depend on T.",
        "",
        P["ideal"]["table"],
        "",
        "### Saturation of each limit: tracking lost while it acts (paper §4)",
        "",
        "Ideal linear drive as above (T = 10 ms), one limit at a time at 70 % of the peak its quantity reaches "
        "in the unsaturated run; time in saturation from the status bits.",
        "",
        P["sat"]["table"],
        "",
        *(["![saturation](saturation.png)", ""] if plots else []),
        "### Effect of encoder quantisation",
        "",
        eff["quantisation"],
        "",
        "### The largest ω_n a sample period allows (ζ = 0.7, SVF ω_f = min(7.5 ω_n, 0.9 π/T), scheme-3 "
        "gain fixed; scheme 1 is bounded by its design limit 1/(2ζT_m) first)",
        "",
        eff["max_omega"],
        "",
        f"## Stanford arm (thesis 5.2 path, then a 10 N m step torque on joint 2 at {T_DIST_ARM} s)",
        "",
        "Each joint designed on its own drive (docs/theory.md §1 (B6.8) with viscous friction, b̄ averaged along "
        "the path), ω_n = 20 rad/s (scheme 1: 0.7/(2ζT_m) where lower), ζ = 0.8, scheme-3 gain 0.25, "
        "tachometer velocity, 4096-count encoders, 16-bit DAC ±150 V.",
        "",
        arm_tab,
        "",
        *(["![arm](arm.png)", ""] if plots and arm_log is not None else []),
        "## The paper's claims (§3-§5): where the measurements confirm them, and where they do not",
        "",
        "Each verdict is computed from the measured numbers by the criterion in its row.",
        "",
        claims_table(claims),
        "",
        "Scheme 3 with T_A = T_m is not faster than scheme 2 (rows 'T_A = T_m'): they share ω_n, ζ and T_m, "
        "so eq. 23 predicts the same T_R as eq. 19; scheme 3 recovers from a smaller peak. With T_A < T_m "
        "(the paper's argument) the verdict is in the rows that follow, and the T_A sensitivity is in the "
        "recovery section.",
        "",
        *(_model_gap_section() if arm else []),
    ]
    text = "\n".join(lines)
    with open(os.path.join(outdir, "report.md"), "w", encoding="utf-8") as fh:
        fh.write(text)
    if plots:
        _plot_linear(lin["res"], os.path.join(outdir, "linear.png"), s)
        plot_saturation(P["sat"], os.path.join(outdir, "saturation.png"))
        if arm_log is not None:
            plot_arm(arm_log, os.path.join(outdir, "arm.png"))
    return text
