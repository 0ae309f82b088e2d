"""Response metrics computed from recorded runs (numpy in, floats out)."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from firmware_sim.timing import sample_index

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
    # the window as integer sample indices on the uniform grid t = t[0] + k T (docs/theory.md §10)
    T = float(t[1] - t[0]) if t.size > 1 else 1.0
    k0 = min(sample_index(t_step - float(t[0]), T), t.size)
    k1 = min(sample_index(t_end - float(t[0]), T), t.size)
    tt, yy = t[k0:k1], y[k0:k1]
    y0 = float(y[k0]) if k0 < t.size else 0.0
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
        ts = float((last + 1) * T)           # from the first sample at or after t_step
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



#: learning time: |e| must stay below this fraction of its peak on the learning window (docs/theory.md §7).
#: Not 0.1: the error floor after learning (encoder quantisation, the coupling still acting) is 20-50 %
#: of the peak in every thesis run, so a 10 % band is reached by no control and decides nothing.
LEARN_FRACTION = 0.5
#: recovery time: the droop |e − e_before| must come back below this fraction of its peak (docs/theory.md §7).
#: Not 0.2: from 0.85 s the return line adds its own tracking error, above 20 % of the droop for 3 of the 4
#: controls in 5.3, so a 20 % band would measure the return motion, not the recovery.
RECOVERY_BAND = 0.5


def learning_time(e: np.ndarray, T: float, k0: int, k1: int, fraction: float = LEARN_FRACTION) -> np.ndarray:
    """Learning time [s] measured on the tracking error, as the thesis reads it from the
    position-error plots (docs/theory.md §7, "learning time").

    On the learning window (samples ``[k0, k1)``), with ``peak`` the largest ``|e|`` there,
    the learning time is ``(k − k0) T`` for the first sample ``k`` after which ``|e|`` stays
    below ``fraction * peak`` to the end of the window.  ``inf`` when ``|e|`` is still at or
    above the band at the window's last sample (it has not learned within the window); NaN
    when the peak is 0 (no transient to learn from).

    Parameters
    ----------
    e : ndarray
        Tracking error (steps, ...) [joint unit]; the trailing axes are independent runs/joints.
    T : float
        Sample period [s].
    k0, k1 : int
        The learning window, sample indices (``0 <= k0 < k1 <= steps``).
    fraction : float
        The band, a fraction of the peak, in (0, 1).

    Returns
    -------
    ndarray
        Learning times [s], shape ``e.shape[1:]``.
    """
    a = np.abs(np.asarray(e, float))
    if not (0 <= k0 < k1 <= a.shape[0]):
        raise ValueError(f"need 0 <= k0 ({k0}) < k1 ({k1}) <= steps ({a.shape[0]})")
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"fraction = {fraction!r}: must be in (0, 1)")
    w = a[k0:k1]
    peak = w.max(axis=0)
    above = w >= fraction * peak
    k = w.shape[0] - np.argmax(above[::-1], axis=0)      # one past the last sample at or above the band
    out = np.where(k >= w.shape[0], np.inf, k * float(T))
    return np.where(peak > 0, out, np.nan)


def recovery_time(e: np.ndarray, T: float, k_event: int, k_peak: int, k_end: int,
                  band: float = RECOVERY_BAND) -> tuple[np.ndarray, np.ndarray]:
    """Recovery after a step load (thesis Fig. 5.8; docs/theory.md §7, "recovery time").

    The droop is ``d = |e − e[k_event − 1]|`` (the error's change since the last sample
    before the event); its peak on ``[k_event, k_peak)`` is at sample ``p``.  The recovery
    time is ``(k − p) T`` for the first ``k > p`` after which ``d`` stays below
    ``band * d[p]`` up to ``k_end``; ``inf`` when it has not recovered by ``k_end``, NaN
    when there is no droop.

    Returns
    -------
    (recovery, droop) : ndarray, ndarray
        Recovery times [s] and droop peaks [joint unit], shape ``e.shape[1:]``.
    """
    x = np.asarray(e, float)
    if not (0 < k_event < k_peak <= k_end <= x.shape[0]):
        raise ValueError(f"need 0 < k_event ({k_event}) < k_peak ({k_peak}) <= k_end ({k_end}) <= steps "
                         f"({x.shape[0]})")
    if not 0.0 < band < 1.0:
        raise ValueError(f"band = {band!r}: must be in (0, 1)")
    d = np.abs(x[k_event:k_end] - x[k_event - 1])
    p = np.argmax(d[:k_peak - k_event], axis=0)
    peak = np.take_along_axis(d, p[None], axis=0)[0]
    idx = np.arange(d.shape[0]).reshape((-1,) + (1,) * (d.ndim - 1))
    above = (d >= band * peak) & (idx >= p)
    k = d.shape[0] - np.argmax(above[::-1], axis=0)      # one past the last sample at or above the band
    rec = np.where(k >= d.shape[0], np.inf, (k - p) * float(T))
    return np.where(peak > 0, rec, np.nan), peak
