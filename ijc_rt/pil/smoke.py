"""Smoke configurations of the PIL runs: one servo per scheme, and adaptive models 1/2/3.

Every gain is for :data:`SMOKE_DRIVE`, the linear drive the PIL loop closes
around (:func:`ijc_rt.pil.compare.run_compare`).
"""
from __future__ import annotations

from typing import Any, Sequence

from firmware_sim.linear_joint import LinearDrive

from ..core.config import Limit, ServoConfig, SVFConfig, scheme_base, scheme_code
from ..core.constants import Scheme

SMOKE_DRIVE = LinearDrive(k_m=10.0, T_m=0.05)
"""Drive of the smoke loop: k_m = 10 rad/(V s), T_m = 0.05 s."""
SMOKE_SCHEMES = ("scheme1", "scheme2", "scheme3", "pi", "pid", "pidd2")
"""The six fixed-gain schemes of a smoke run (one joint each)."""
ADAPTIVE_MODELS = (1, 2, 3)
"""Adaptive subsystem models of the smoke run."""
CRUDE_INERTIA = 1.3
"""The adaptive servos' crude model: T_m (inertia) 30 % above :data:`SMOKE_DRIVE`'s."""

_GAINS: dict[int, dict[str, float]] = {1: dict(K_P=20.0, T_P=0.2), 2: dict(K_P=30.0, K_V=1.0, T_V=0.05),
                                       3: dict(K_P=30.0, K_V=60.0, K_A=0.01, T_A=0.05)}


def is_adaptive(c: ServoConfig) -> bool:
    """Whether ``c`` is an adaptive servo (:attr:`ijc_rt.core.constants.Scheme.adaptive`).

    Parameters
    ----------
    c : ServoConfig
        The config.

    Returns
    -------
    bool
    """
    return scheme_code(c.scheme) == Scheme.adaptive


def smoke_configs(variant: str = "base") -> list[ServoConfig]:
    """One servo per scheme of :data:`SMOKE_SCHEMES` (the six joints of a smoke run).

    Parameters
    ----------
    variant : {"base", "zoh"}, optional
        "base": Tustin SVF, clamping; "zoh": ZOH SVF, back-calculation,
        decentralized feedforward (of :data:`SMOKE_DRIVE`), rate-limited references.

    Returns
    -------
    list of ServoConfig
        Six configs, T = 1 ms.
    """
    T = 0.001
    common: dict[str, Any] = dict(T=T, sat_u=Limit(-10.0, 10.0), svf=SVFConfig(wn=400.0, zeta=0.8))
    if variant == "zoh":
        common.update(svf=SVFConfig(wn=400.0, zeta=0.8, disc="zoh"), aw="backcalc", Tt=0.01,
                      ff_mode="decentralized", ff_k_m=SMOKE_DRIVE.k_m, ff_T_m=SMOKE_DRIVE.T_m,
                      sat_u=Limit(-2.5, 2.5, rate=300.0))
    out = []
    for s in SMOKE_SCHEMES:
        base = scheme_base(s)
        kw = dict(common, scheme=s, **_GAINS[base])
        if variant == "zoh" and s in ("scheme2", "scheme3"):
            kw["sat_v"] = Limit(-10.0, 10.0, rate=4000.0)
        if variant == "zoh" and s == "scheme3":
            kw["sat_a"] = Limit(-3000.0, 3000.0)
        out.append(ServoConfig(**kw))
    return out


def adaptive_configs(model: int, n_joints: int = 3, T: float = 0.001, learn: bool = True) -> list[ServoConfig]:
    """``n_joints`` adaptive servos (joints 0..N-1 of one arm, all on one bus).

    Crude model of :data:`SMOKE_DRIVE` with T_m x :data:`CRUDE_INERTIA`, c = 30 1/s,
    lambda = 0.99, closed-loop PRBS learning signal (0.5 V) for the first 50 ms.

    Parameters
    ----------
    model : int
        Adaptive subsystem model 1, 2 or 3.
    n_joints : int, optional
        Joints on the bus.
    T : float, optional
        Sample period [s].
    learn : bool, optional
        Whether the learning signal is on.

    Returns
    -------
    list of ServoConfig
        One config per joint.
    """
    from ..core.adaptive import AdaptiveConfig, adaptive_servo

    out = []
    for j in range(n_joints):
        ad = AdaptiveConfig.from_linear_drive(SMOKE_DRIVE.k_m, SMOKE_DRIVE.T_m * CRUDE_INERTIA, model=model,
                                              n_joints=n_joints, joint=j, lam=0.99,
                                              learn_amp=0.5 if learn else 0.0,
                                              learn_time=0.05 if learn else 0.0, learn_hold=2,
                                              learn_closed=True, learn_seed=0xACE1 + 7 * j)
        out.append(adaptive_servo(ad, c=30.0, T=T, sat_u=Limit(-10.0, 10.0), sat_v=Limit(-40.0, 40.0)))
    return out


def label(c: ServoConfig) -> str:
    """Short name of a servo kind: the scheme, or ``adapt-m<model>``.

    Parameters
    ----------
    c : ServoConfig
        The config.

    Returns
    -------
    str
    """
    if is_adaptive(c):
        m = c.adaptive.model if c.adaptive is not None else 2
        return f"adapt-m{m if isinstance(m, int) else str(m)[-1]}"
    return str(c.scheme)


def bus_groups(configs: Sequence[ServoConfig]) -> list[tuple[int, int]]:
    """(first servo, N) of the bus each servo is on (N = 0: no bus).

    Adaptive servo i with own index ``joint`` and ``n_joints`` N shares the bus
    of servos i - joint .. i - joint + N - 1.

    Parameters
    ----------
    configs : sequence of ServoConfig
        The bank's configs.

    Returns
    -------
    list of (int, int)

    Raises
    ------
    ValueError
        If a bus reaches outside the bank.
    """
    out = []
    for i, c in enumerate(configs):
        a = c.adaptive if is_adaptive(c) else None
        if a is None:
            out.append((i, 0))
            continue
        first, N = i - int(a.joint), int(a.n_joints)
        if first < 0 or first + N > len(configs):
            raise ValueError(f"servo {i}: bus of joints {first}..{first + N - 1} outside the bank")
        out.append((first, N))
    return out
