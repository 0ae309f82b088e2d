"""The comparison study, ideal linear tracking (paper §4, eqs. 27-29): "perfect tracking of the
desired joint position trajectory is achieved" within the linear model.

The setting isolates the claim: the linear drive M(s) = k_m/(s(1 + s T_m)) stepped exactly (ZOH),
no load, no disturbance, no encoder or DAC quantisation, no computation delay, the tachometer's
exact velocity for schemes 2 and 3 (the paper's transducers), the acceleration of scheme 3 from
the state variable filter at ω_f = 0.9 π/T.  What remains is the sampling: the controller sees
θ_d and its derivatives at the sample instants and holds its output (ZOH) for T, and the SVF lags
by O(1/ω_f) = O(T); so the tracking error with feedforward should be O(T) -- first order: ten
times smaller per decade of T -- while the error without feedforward does not depend on T.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..core.config import ServoConfig
from .compare_linear import Setup, config_for, run_linear
from .tables import md_table

PERIODS = (0.01, 0.001, 0.0001)


def ideal_setup(T: float, duration: float = 1.6) -> Setup:
    """The study's drive and design, ideal sensors, no load or disturbance, SVF ω_f = 0.9 π/T."""
    return Setup(T=T, load=0.0, dist=0.0, encoder_cpr=None, dac=None, duration=duration,
                 dist_time=duration, svf_wn=0.9 * math.pi / T)


def ideal_config(s: Setup, k: int, ff: bool, vel_source: str = "tach") -> ServoConfig:
    """Scheme ``k`` on the ideal setup; schemes 2, 3 feed back the measured (exact) velocity."""
    cfg = config_for(s, f"scheme{k}", ff)
    return dataclasses.replace(cfg, vel_source=vel_source) if k > 1 else cfg


def ideal_tracking_study(periods: tuple[float, ...] = PERIODS) -> dict[str, Any]:
    """Max abs(e) [rad] of schemes 1-3 with and without feedforward at each period; the order of
    convergence of the feedforward error between consecutive periods; Markdown table."""
    data: dict[int, dict[str, list[float]]] = {k: {"ff": [], "no_ff": [], "ff_svf": [], "t_sat": []}
                                              for k in (1, 2, 3)}
    for T in periods:
        s = ideal_setup(T)
        cases = []
        for k in (1, 2, 3):
            cases += [(f"S{k} ff", ideal_config(s, k, True), False), (f"S{k}", ideal_config(s, k, False), False),
                      (f"S{k} ff svf", ideal_config(s, k, True, "svf"), False)]
        log = run_linear(s, cases)["log"]
        e = np.max(np.abs(log.err[:, :, 0]), axis=0)
        sat = ((log.status[:, :, 0].astype(np.int64) & 0x7F) != 0).sum(axis=0) * T
        for k in (1, 2, 3):
            b = 3 * (k - 1)
            data[k]["ff"].append(float(e[b]))
            data[k]["no_ff"].append(float(e[b + 1]))
            data[k]["ff_svf"].append(float(e[b + 2]))
            data[k]["t_sat"].append(float(sat[b:b + 3].sum()))
    rows = []
    for k in (1, 2, 3):
        d = data[k]
        d["order"] = [math.log10(d["ff"][i] / d["ff"][i + 1]) / math.log10(periods[i] / periods[i + 1])
                      for i in range(len(periods) - 1)]
        d["C"] = [d["ff"][i] / periods[i] for i in range(len(periods))]
        for i, T in enumerate(periods):
            rows.append([f"scheme {k}", f"{T * 1e3:g}", d["no_ff"][i], d["ff"][i],
                         d["ff_svf"][i] if k > 1 else "(no velocity loop)", d["ff"][i] / d["no_ff"][i],
                         d["C"][i], f"{d['order'][i - 1]:.3f}" if i else "-", d["t_sat"][i]])
    head = ["scheme", "T [ms]", "max abs(e) no ff [rad]", "max abs(e) ff [rad]", "ff, SVF velocity [rad]",
            "ff / no ff", "ff error / T [rad/s]", "order vs previous T", "t_sat [s]"]
    return {"data": data, "periods": list(periods), "table": md_table(rows, head)}
