"""Response metrics computed from recorded runs (numpy in, floats out)."""
from __future__ import annotations

import numpy as np

SAT_MASK = 0x7F
FAULT_MASK = 0xF0000


def step_metrics(t: np.ndarray, y: np.ndarray, r_final: float, t_step: float, t_end: float,
                 band: float = 0.02) -> dict[str, float]:
    """Overshoot [%] and settling time [s] (to +-band of the step) of y on [t_step, t_end)."""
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


def tracking_metrics(t: np.ndarray, err: np.ndarray, u: np.ndarray, status: np.ndarray,
                     T: float) -> dict[str, np.ndarray]:
    """Per-joint metrics from (steps, joints) arrays."""
    sat = (status & SAT_MASK) != 0
    return {
        "max_abs_err": np.max(np.abs(err), axis=0),
        "rms_err": np.sqrt(np.mean(err ** 2, axis=0)),
        "final_err": err[-1],
        "peak_voltage": np.max(np.abs(u), axis=0),
        "time_in_saturation": sat.sum(axis=0) * T,
        "faults": ((status & FAULT_MASK) != 0).sum(axis=0),
    }
