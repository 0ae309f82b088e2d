"""Response metrics computed from recorded runs (numpy in, floats out)."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from ..core.constants import St

#: status bits of any saturation block (``IJC_ST_SAT_ANY``) and of any latched fault (``IJC_ST_FAULT_ANY``)
SAT_MASK = int(St.SAT_ANY)
FAULT_MASK = int(St.FAULT_ANY)


def step_metrics(t: np.ndarray, y: np.ndarray, r_final: float, t_step: float, t_end: float,
                 band: float = 0.02) -> dict[str, float]:
    """Overshoot and settling time of a step response.

    Parameters
    ----------
    t, y : ndarray
        Time [s] and response (steps,).
    r_final : float
        The step's final value.
    t_step, t_end : float
        The window [t_step, t_end) [s].
    band : float
        Settling band, a fraction of the step.

    Returns
    -------
    dict
        ``overshoot_pct`` [%], ``settling_time`` [s] (inf when it never settles).
    """
    m = (t >= t_step) & (t < t_end)
    tt, yy = t[m], y[m]
    y0 = float(y[np.argmax(t >= t_step)]) if np.any(t >= t_step) else 0.0
    step = r_final - y0
    if step == 0:
        return {"overshoot_pct": 0.0, "settling_time": 0.0}
    overshoot = max(0.0, float(np.max((yy - r_final) * np.sign(step))) / abs(step) * 100.0)
    outside = np.abs(yy - r_final) > band * abs(step)
    if not outside.any():
        ts = 0.0
    elif outside[-1]:
        ts = float("inf")
    else:
        last = np.nonzero(outside)[0][-1]
        ts = float(tt[last + 1] - t_step)
    return {"overshoot_pct": overshoot, "settling_time": ts}


def tracking_metrics(err: np.ndarray, u: np.ndarray, status: np.ndarray, T: float,
                     units: Sequence[str] | None = None) -> list[dict[str, float | int | str]]:
    """Per-joint tracking metrics of one run.

    Parameters
    ----------
    err : ndarray
        Tracking error (steps, joints) [joint unit].
    u : ndarray
        Applied command (steps, joints) [V].
    status : ndarray
        Servo status words (steps, joints).
    T : float
        Control period [s].
    units : sequence of str, optional
        The unit of each joint's error (``"rad"``, ``"m"``), added as ``unit``.

    Returns
    -------
    list of dict
        Per joint: ``joint`` (from 1), ``unit``, ``max_abs_err``, ``rms_err``, ``final_err``
        [joint unit], ``peak_voltage`` [V], ``time_in_saturation`` [s] (a limit active),
        ``faults`` (samples with a fault bit).
    """
    sat = (status & SAT_MASK) != 0
    fault = (status & FAULT_MASK) != 0
    out: list[dict[str, float | int | str]] = []
    for j in range(err.shape[1]):
        m: dict[str, float | int | str] = {"joint": j + 1}
        if units is not None:
            m["unit"] = units[j]
        m.update(max_abs_err=float(np.max(np.abs(err[:, j]))), rms_err=float(np.sqrt(np.mean(err[:, j] ** 2))),
                 final_err=float(err[-1, j]), peak_voltage=float(np.max(np.abs(u[:, j]))),
                 time_in_saturation=float(sat[:, j].sum() * T), faults=int(fault[:, j].sum()))
        out.append(m)
    return out
