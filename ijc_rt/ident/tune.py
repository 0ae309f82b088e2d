"""From an identified drive to a checked, exportable servo: ``ijc-rt tune``.

The scenario gives everything but the drive model of the tuned joint: the period, the sensors,
the limits, the scheme rules (docs/scenarios.md).  :func:`tune` designs the joint's servo on the
identified ``(k_m, T_m)`` with :func:`ijc_rt.scenario.build.fixed_config`, choosing ``omega_n`` as
the largest the sampled-data check (docs/theory.md §10) passes with the scenario's least damping
``controller.min_damping`` (the project's margin), unless the user gives one; then checks it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .model import DriveFit


@dataclass
class Tuned:
    """A tuned joint.

    Attributes
    ----------
    joint : int
        Joint index (from 0).
    scheme : str
    zeta : float
    omega_n : float
        Chosen natural frequency [rad/s].
    omega_max : float
        Largest omega_n the check passes with the least damping [rad/s].
    chosen_because : str
        Why this omega_n.
    config, gains, verdict, s_poles : the design and its discrete check
    k_m, T_m : float
        The identified drive designed on.
    """

    joint: int
    scheme: str
    zeta: float
    omega_n: float
    omega_max: float
    chosen_because: str
    config: Any
    gains: Any
    verdict: Any
    s_poles: Any
    k_m: float
    T_m: float


def _with_joint(s: Any, j: int, scheme: str, zeta: float, omega_n: float) -> Any:
    c = s.controller
    om = np.array(c.omega_n, float)
    om[j] = omega_n
    ze = np.array(c.zeta, float)
    ze[j] = zeta
    sch = list(c.scheme)
    sch[j] = scheme
    return s.replace(controller=c.replace(omega_n=om, zeta=ze, scheme=sch, sampled_check="off"))


def tune(s: Any, joint: int, fit: DriveFit, scheme: str | None = None, zeta: float | None = None,
         omega_n: float | None = None) -> Tuned:
    """Design joint ``joint`` (from 0) of scenario ``s`` on the identified drive ``fit``.

    Parameters
    ----------
    s : Scenario
        A decentralized rigid-arm scenario (period, sensors, limits, design rules).
    joint : int
    fit : DriveFit
        The identified drive (its ``T`` must be the scenario's period).
    scheme : str, optional
        ``scheme1/2/3`` (default: the scenario's for that joint).
    zeta : float, optional
        Damping (default: the scenario's).
    omega_n : float, optional
        Natural frequency [rad/s]; default the largest that passes the check.

    Raises
    ------
    ValueError
        Period mismatch, adaptive joint, or no omega_n passes.
    """
    from ..design.sampled import check, max_omega_n, sampled_loop
    from ..scenario.build import fixed_config

    if abs(fit.T - s.T) > 1e-9 * s.T:
        raise ValueError(f"the log's period {fit.T:g} s is not the scenario's T = {s.T:g} s: identify at the "
                         "control period the servo will run at")
    c = s.controller
    sch = scheme or c.scheme[joint]
    if sch == "adaptive":
        raise ValueError(f"joint {joint + 1} is adaptive in the scenario: tune designs fixed-gain schemes "
                         "(give --scheme scheme1/2/3)")
    z = float(zeta if zeta is not None else c.zeta[joint])
    k_m, T_m = fit.k_m, fit.T_m
    delay = bool(s.sensors.delay) if s.sensors is not None else False

    def make(w: float) -> Any:
        return fixed_config(_with_joint(s, joint, sch, z, w), joint, k_m, T_m)[0]

    w_max = max_omega_n(make, k_m, T_m, delay, min_damping=c.min_damping)
    if omega_n is None:
        if not np.isfinite(w_max) or w_max <= 0:
            raise ValueError(f"no omega_n passes the sampled-data check for {sch} with zeta {z:g} on the "
                             f"identified drive (k_m {k_m:.4g}, T_m {T_m:.4g} s) at T = {s.T:g} s")
        w = float(w_max)
        why = (f"the largest omega_n whose discrete loop keeps every oscillatory pole damped >= "
               f"{c.min_damping:g} (controller.min_damping) at T = {s.T:g} s")
    else:
        w = float(omega_n)
        why = "given (--omega-n)"
    cfg, g = fixed_config(_with_joint(s, joint, sch, z, w), joint, k_m, T_m)
    v = check(cfg, k_m, T_m, delay=delay, min_damping=c.min_damping, on_fail="ignore")
    poles = sampled_loop(cfg, k_m, T_m, delay).s_poles()
    return Tuned(joint, sch, z, w, float(w_max), why, cfg, g, v, poles, k_m, T_m)

