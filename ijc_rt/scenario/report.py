"""Text and plot reports of a scenario run."""
from __future__ import annotations

import numpy as np

from ..design.metrics import FAULT_MASK, SAT_MASK
from ..core.servo import decode_status
from .runner import JOINT_UNITS, Result
from .schema import N_JOINTS


def format_metrics(r: Result) -> str:
    """The per-joint metrics of ``r`` as a text table with a one-line header."""
    if hasattr(r, "format"):          # soft-joint results (issue 14) format themselves
        return str(r.format())
    s = r.scenario
    c = s.controller
    head = (f"scenario {s.name!r}: {s.duration} s at T = {s.T} s, controller {c.type}"
            + (f" {c.scheme} ff={c.ff} ct={c.computed_torque}" if c.type == "decentralized"
               else f" ct={c.computed_torque}"))
    lines = [head, f"{'joint':>5} {'unit':>4} {'max|e|':>11} {'rms e':>11} {'final e':>11} "
                   f"{'peak V':>8} {'t_sat[s]':>8} {'faults':>6}"]
    for m in r.metrics:
        lines.append(f"{m['joint']:>5} {m['unit']:>4} {m['max_abs_err']:>11.3e} {m['rms_err']:>11.3e} "
                     f"{m['final_err']:>11.3e} {m['peak_voltage']:>8.2f} {m['time_in_saturation']:>8.2f} "
                     f"{m['faults']:>6d}")
    if r.cartesian_max_err is not None:
        lines.append(f"gripper: max position error {r.cartesian_max_err:.3e} m")
    return "\n".join(lines)


def faults(r: Result) -> list[dict[str, object]]:
    """The servos of batch copy 0 that latched a fault: one entry per joint with ``joint``
    (1-based), ``t`` [s] of the first faulted sample and ``bits`` (its fault bit names,
    :func:`ijc_rt.core.servo.decode_status`)."""
    st = r.log.status[:, 0, :]
    out: list[dict[str, object]] = []
    for j in range(st.shape[1]):
        hit = np.flatnonzero(st[:, j] & FAULT_MASK)
        if hit.size:
            k = int(hit[0])
            bits = [b for b in decode_status(int(st[k, j])) if b.startswith("fault")]
            out.append({"joint": j + 1, "t": float(r.log.t[k]), "bits": bits})
    return out


def format_faults(fl: list[dict[str, object]]) -> str:
    """One line per faulted joint: ``joint 2 latched a fault at t = 0.51 s: fault_input``."""
    return "\n".join(f"joint {f['joint']} latched a fault at t = {f['t']:.3g} s: "
                     f"{', '.join(f['bits']) or 'fault'}" for f in fl)  # type: ignore[arg-type]


def events(r: Result) -> list[tuple[float, str]]:
    """(time [s], label) of the scenario's events: the grasp and each disturbance step."""
    s = r.scenario
    ev: list[tuple[float, str]] = []
    if s.payload is not None:
        ev.append((s.payload.time, f"grasp {s.payload.mass:g} kg"))
    for d in s.disturbances:
        unit = "N" if d.joint == 2 else "N m"
        ev.append((d.time, f"disturbance {d.torque:g} {unit} on joint {d.joint + 1}"))
    return ev


def plot(r: Result, path: str) -> None:
    """Write a PNG of ``r`` to ``path``: per joint (columns), the reference and the actual
    position on the same axes, the tracking error, and the applied voltage with the samples
    where a limit was active shaded; events (grasp, disturbances) marked and labelled."""
    if hasattr(r, "plot"):            # soft-joint results (issue 14) plot themselves
        r.plot(path)
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log, s = r.log, r.scenario
    assert s.drives is not None
    gear = np.asarray(s.drives.gear, float)
    q = log.pos[:, 0, :] / gear
    q_d = log.pos_d[:, 0, :] / gear
    err = q_d - q
    sat = (log.status[:, 0, :] & SAT_MASK) != 0
    small = {"rad": ("mrad", 1e3), "m": ("mm", 1e3)}
    evs = events(r)
    fig, ax = plt.subplots(3, N_JOINTS, figsize=(14, 8.5), sharex=True, squeeze=False)
    for j in range(N_JOINTS):
        unit = JOINT_UNITS[j]
        su, sf = small[unit]
        a0, a1, a2 = ax[0, j], ax[1, j], ax[2, j]
        a0.plot(log.t, q_d[:, j], "k--", lw=1.2, label="reference")
        a0.plot(log.t, q[:, j], "C0", lw=1.0, label="actual")
        a0.set_title(f"joint {j + 1}")
        a0.set_ylabel(f"q{j + 1} [{unit}]")
        a1.plot(log.t, sf * err[:, j], "C3", lw=1.0, label="reference - actual")
        a1.set_ylabel(f"tracking error [{su}]")
        a2.plot(log.t, log.u_applied[:, 0, j], "C2", lw=1.0, label="applied voltage")
        if sat[:, j].any():
            lo, hi = a2.get_ylim()
            a2.fill_between(log.t, lo, hi, where=sat[:, j], step="post", color="C1", alpha=0.25,
                            label=f"limit active ({sat[:, j].mean() * s.duration:.2g} s)")
            a2.set_ylim(lo, hi)
        a2.set_ylabel("voltage [V]")
        a2.set_xlabel("time [s]")
        for a in (a0, a1, a2):
            for te, lab in evs:
                a.axvline(te, color="grey", lw=0.8, ls=":", label=lab)
            a.grid(True, alpha=0.3)
            if len(a.get_legend_handles_labels()[0]) > 1:
                a.legend(fontsize=7, loc="best")
    title = f"{s.name}: {s.description}" if s.description else s.name
    fig.suptitle(title[:140], fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
