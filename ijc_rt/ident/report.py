"""``identify``: a checked log -> the drive model, its intervals, and how well it predicts.

The first ``1 - holdout`` of the log estimates the model (:func:`ijc_rt.ident.model.fit`); the
rest is held out: the model, started from the measured increment at the split, simulates the
held-out position increments from the held-out voltage, and the percent fit (NRMSE) and the
residual whiteness are computed there.  When the regressor is badly conditioned (the input does
not excite the model, e.g. a closed-loop log whose reference stood still) the report says so.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .logs import JointLog
from .model import DriveFit, Z95, fit, percent_fit, simulate_increments, whiteness

#: condition number of the scaled ARX regressor above which the data are said not to excite
#: the model (the intervals then mean little)
COND_POOR = 1e6
#: relative half-width of the 95 % interval of k_m or T_m above which the estimate is said to be
#: undetermined: the information matrix (the regressor's conditioning against the noise) is too
#: small.  A still closed-loop log gives +-35 %, a PRBS experiment under 0.5 % (tests/test_ident.py)
REL_INTERVAL_POOR = 0.10
#: held-out fit [%] below which the model is said not to explain the data
FIT_POOR = 50.0


@dataclass
class MotorData:
    """Datasheet constants that let ``k_m, T_m`` be split into inertia and viscous friction.

    Attributes
    ----------
    R_a : float
        Armature resistance [Ohm].
    K_t : float
        Torque constant [N m/A].
    K_B : float
        Back-emf constant [V s/rad].
    G_v : float
        Amplifier gain [-].
    """

    R_a: float
    K_t: float
    K_B: float
    G_v: float = 1.0


def identify(log: JointLog, holdout: float = 0.3, coulomb: bool = False,
             motor: MotorData | None = None) -> dict[str, Any]:
    """Identify the drive from ``log`` and judge the model on held-out data.

    Returns
    -------
    dict
        ``T``, ``n``, ``parameters`` (name -> value, 95 % interval, unit), ``derived`` (inertia
        and viscous friction when ``motor`` is given), ``fit_percent`` (held-out Δq),
        ``whiteness``, ``cond``, ``warnings`` and ``fit`` (the :class:`DriveFit`).
    """
    if not (0.05 <= holdout <= 0.6):
        raise ValueError(f"holdout must be in [0.05, 0.6], got {holdout!r}")
    n = len(log.u)
    split = int(n * (1 - holdout))
    f = fit(log.u[:split], log.q[:split + 1], log.T, coulomb=coulomb)
    # held out: simulate from the measured increment at the split
    uv = log.u[split:-1]
    qv = log.q[split:]
    th = f.theta.copy()
    th[f.names.index("dq0")] = float(log.q[split] - log.q[split - 1])
    sgn = np.sign(np.concatenate(([th[-1]], np.diff(qv)[:-1]))) if coulomb else None
    dq_sim = simulate_increments(th, f.names, uv, sgn, log.T)[1:]
    dq_meas = np.diff(qv)
    res = dq_meas - dq_sim
    units = {"T_m": "s", "k_m": "rad/(V s)", "u_0": "V", "u_c": "V", "dq0": "rad"}
    params = {nm: {"value": f.value(nm), "interval95": list(f.interval(nm)), "unit": units[nm]}
              for nm in f.names if nm != "dq0"}
    warn = []
    if f.cond > COND_POOR:
        warn.append(f"the regressor is badly conditioned (cond {f.cond:.3g} > {COND_POOR:g}): the input does "
                    "not excite the drive enough to tell its parameters apart; in closed loop, excite the "
                    "reference or add the excitation to the command (ijc-rt excite)")
    rel = {nm: (params[nm]["interval95"][1] - params[nm]["interval95"][0]) / 2 / abs(params[nm]["value"])
           for nm in ("k_m", "T_m")}
    worst = max(rel, key=rel.get)
    if rel[worst] > REL_INTERVAL_POOR:
        warn.append(f"the data do not determine the drive: {worst} is known only to +-{100 * rel[worst]:.0f} % "
                    f"(95 %); the input does not excite it. In closed loop the reference must excite (or add "
                    "the excitation to the command, ijc-rt excite); a servo holding a still reference is not "
                    "an experiment")
    derived: dict[str, Any] = {}
    if motor is not None:
        derived = _derived(f, motor)
    wh = whiteness(np.cumsum(res))
    fp = percent_fit(dq_meas, dq_sim)
    if fp < FIT_POOR:
        warn.append(f"the model explains only {fp:.0f} % of the held-out data (fit below {FIT_POOR:g} %)")
    return {"T": log.T, "n": n, "estimation_rows": split, "parameters": params, "derived": derived,
            "fit_percent": fp, "residual_rms": float(np.sqrt(np.mean(res ** 2))),
            "whiteness": wh, "cond": f.cond, "warnings": warn, "fit": f,
            "validation": {"t": log.t[split + 1:], "dq_meas": dq_meas, "dq_sim": dq_sim}}


def _derived(f: DriveFit, m: MotorData) -> dict[str, Any]:
    """Motor-side inertia and viscous friction from ``k_m = G_v K_t / (R_a B_v + K_B K_t)`` and
    ``T_m = R_a I / (R_a B_v + K_B K_t)`` (docs/theory.md §1), intervals by the delta method."""
    from firmware_sim.drives import drive_split

    i_k, i_T = f.names.index("k_m"), f.names.index("T_m")
    k, T = f.k_m, f.T_m
    B_v, I = (float(x) for x in drive_split(k, T, m.R_a, m.K_t, m.K_B, m.G_v))
    C = f.cov[np.ix_([i_T, i_k], [i_T, i_k])]
    gB = np.array([0.0, -m.G_v * m.K_t / (k * k * m.R_a)])
    gI = np.array([m.G_v * m.K_t / (k * m.R_a), -T * m.G_v * m.K_t / (k * k * m.R_a)])
    sB, sI = (math.sqrt(max(float(g @ C @ g), 0.0)) for g in (gB, gI))
    return {"B_v": {"value": B_v, "interval95": [B_v - Z95 * sB, B_v + Z95 * sB], "unit": "N m s/rad"},
            "inertia": {"value": I, "interval95": [I - Z95 * sI, I + Z95 * sI], "unit": "kg m^2"}}


def format_report(r: dict[str, Any]) -> str:
    """The text report of :func:`identify`."""
    lines = [f"drive model k_m / (s (1 + s T_m)) + offset, ZOH at T = {r['T']:g} s; "
             f"{r['estimation_rows']} rows to estimate, {r['n'] - r['estimation_rows']} held out"]
    for nm, p in list(r["parameters"].items()) + list(r["derived"].items()):
        lo, hi = p["interval95"]
        lines.append(f"  {nm:>8} = {p['value']:.6g} {p['unit']}   95 % interval [{lo:.6g}, {hi:.6g}]")
    w = r["whiteness"]
    lines.append(f"  held-out fit of the position increments: {r['fit_percent']:.2f} % (NRMSE; 100 = exact)")
    lines.append(f"  residual (held-out position): largest autocorrelation |rho| {w['max_abs_rho']:.3f}, "
                 f"{100 * w['outside_fraction']:.0f} % of lags 1..20 outside the 99 % band {w['band']:.3f}")
    lines.append(f"  regressor condition number {r['cond']:.3g}")
    for wmsg in r["warnings"]:
        lines.append(f"warning: {wmsg}")
    return "\n".join(lines)


def plot(r: dict[str, Any], path: str) -> None:
    """Measured vs predicted held-out increments and the residual, to ``path`` (PNG/PDF/SVG)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v = r["validation"]
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    ax[0].plot(v["t"], v["dq_meas"] / r["T"], label="measured", lw=0.8)
    ax[0].plot(v["t"], v["dq_sim"] / r["T"], label="model (simulated)", lw=0.8)
    ax[0].set_ylabel("Δq / T [rad/s]")
    ax[0].set_title(f"held-out data: fit {r['fit_percent']:.1f} %")
    ax[0].legend()
    ax[1].plot(v["t"], np.cumsum(v["dq_meas"] - v["dq_sim"]), lw=0.8)
    ax[1].set_ylabel("position residual [rad]")
    ax[1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
