"""Sampled-data check of a motor servo on an ELASTIC joint (issue 14): the link mode.

The rigid drive of :mod:`ijc_rt.design.sampled` is ``T_m ω̇ + ω = k_m v`` (motor side, link
inertia included).  With a spring between the gearbox and the link, split that inertia
into the motor's own and the link's (ratio ``r = b/(n² J)``, link over reflected motor
inertia) and join them by the spring (anti-resonance ``ω_a = √(K/b)``, spring damping
ratio ``ζ_s``); in motor-side coordinates, per unit of the total inertia::

    θ̈ = (1 + r) (k_m v − θ̇)/T_m − r (ω_a² (θ − q) + 2 ζ_s ω_a (θ̇ − q̇))
    q̈ = ω_a² (θ − q) + 2 ζ_s ω_a (θ̇ − q̇)

(q the link position scaled to the motor side).  The motor-position transfer function has
its anti-resonance at ω_a and its resonance at ``ω_r = ω_a √(1 + r)``; r → ∞ or ω_a → ∞
gives back the rigid drive.  The plant is discretized exactly (ZOH) and closed with the
servo's own discrete law (:func:`ijc_rt.design.sampled.sampled_loop` with ``plant=``).

:func:`check_elastic` reports resonance, anti-resonance, the rigid motor loop's
bandwidth, the closed loop's least damping with the link mode, and warns when the
motor-loop bandwidth is within ``[APPROACH, REDUCTION_RATIO]`` × ω_a: too fast to treat
the joint as rigid, too slow for the reduced model (docs/decisions.md "Soft joints").
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from firmware_sim.elastic import REDUCTION_RATIO

from ..core.config import ServoConfig
from .sampled import SampledLoop, sampled_loop

__all__ = ["APPROACH", "ElasticVerdict", "LinkModeWarning", "elastic_plant", "elastic_loop", "bandwidth",
           "check_elastic"]

#: the motor loop "approaches the link resonance" from this bandwidth / ω_a on
APPROACH = 0.5


class LinkModeWarning(RuntimeWarning):
    """The motor-loop bandwidth is close to the link anti-resonance."""


def _expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential: scaling and squaring with a degree-16 Taylor series (small M)."""
    norm = float(np.abs(M).sum(axis=1).max())
    s = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    A = M / 2.0**s
    out, term = np.eye(len(M)), np.eye(len(M))
    for k in range(1, 17):
        term = term @ A / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def _positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")


def elastic_plant(k_m: float, T_m: float, omega_a: float, ratio: float, T: float,
                  zeta_s: float = 0.0) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """ZOH discretization (Ap (4, 4), Bp (4,), extra state names) of the elastic drive.

    k_m [rad/(V s)], T_m [s] of the rigid drive; omega_a [rad/s] link anti-resonance √(K/b);
    ratio r = b/(n² J) [-] > 0; T [s]; zeta_s [-] spring damping ratio >= 0."""
    for name, val in (("k_m", k_m), ("T_m", T_m), ("omega_a", omega_a), ("ratio", ratio), ("T", T)):
        _positive(name, float(val))
    if not (math.isfinite(zeta_s) and zeta_s >= 0):
        raise ValueError(f"zeta_s must be finite and >= 0, got {zeta_s!r}")
    w2, d = omega_a**2, 2.0 * zeta_s * omega_a
    r = ratio
    Ac = np.array([[0.0, 1.0, 0.0, 0.0],
                   [-r * w2, -(1 + r) / T_m - r * d, r * w2, r * d],
                   [0.0, 0.0, 0.0, 1.0],
                   [w2, d, -w2, -d]])
    Bc = np.array([0.0, (1 + r) * k_m / T_m, 0.0, 0.0])
    M = np.zeros((5, 5))
    M[:4, :4], M[:4, 4] = Ac * T, Bc * T
    E = _expm(M)
    return E[:4, :4], E[:4, 4], ("q_link", "qd_link")


def elastic_loop(cfg: ServoConfig, k_m: float, T_m: float, omega_a: float, ratio: float,
                 zeta_s: float = 0.0, delay: bool = False) -> SampledLoop:
    """The discrete closed loop of ``cfg`` on the elastic drive (states end with q, q̇)."""
    return sampled_loop(cfg, k_m, T_m, delay, plant=elastic_plant(k_m, T_m, omega_a, ratio, float(cfg.T), zeta_s))


def bandwidth(loop: SampledLoop, out: np.ndarray | None = None) -> float:
    """-3 dB bandwidth [rad/s] of position reference -> ``out · X`` (default the motor
    position), the first frequency below Nyquist where the gain drops under 1/√2 of its
    DC value (Nyquist when it never does)."""
    C = loop.C if out is None else out
    T = loop.T
    w = np.geomspace(1e-3, math.pi / T, 4000)
    z = np.exp(1j * w * T)
    n = len(loop.A)
    H = np.array([C @ np.linalg.solve(zi * np.eye(n) - loop.A, loop.B[:, 0]) for zi in z])
    g = np.abs(H) / max(abs(H[0]), 1e-300)
    below = np.flatnonzero(g < 1 / math.sqrt(2))
    return float(w[below[0]]) if below.size else float(w[-1])


@dataclass(frozen=True)
class ElasticVerdict:
    """Outcome of :func:`check_elastic` (frequencies in rad/s)."""

    omega_a: float            # anti-resonance √(K/b) of the motor-position transfer
    omega_r: float            # resonance ω_a √(1 + r)
    bandwidth: float          # motor-loop bandwidth on the rigid drive
    ratio: float              # bandwidth / ω_a
    stable: bool              # closed loop with the link mode
    min_damping: float        # least damping of its relevant poles
    link_bandwidth: float     # reference -> link position bandwidth with the spring
    regime: str               # 'rigid' (ratio < APPROACH), 'near' or 'reduced' (>= REDUCTION_RATIO)
    message: str


def check_elastic(cfg: ServoConfig, k_m: float, T_m: float, omega_a: float, ratio: float,
                  zeta_s: float = 0.0, delay: bool = False, warn: bool = True) -> ElasticVerdict:
    """Resonance, anti-resonance, bandwidths and damping of the motor loop on an elastic joint;
    warns (:class:`LinkModeWarning`) when the motor-loop bandwidth approaches the link
    anti-resonance (regime ``near``) or the closed loop with the spring is unstable."""
    rigid = sampled_loop(cfg, k_m, T_m, delay)
    bw = bandwidth(rigid)
    loop = elastic_loop(cfg, k_m, T_m, omega_a, ratio, zeta_s, delay)
    link_row = np.zeros(len(loop.A))
    link_row[loop.states.index("q_link")] = 1.0
    stable = loop.stable
    lbw = bandwidth(loop, link_row) if stable else float("nan")
    wr = omega_a * math.sqrt(1.0 + ratio)
    rr = bw / omega_a
    regime = "rigid" if rr < APPROACH else ("reduced" if rr >= REDUCTION_RATIO else "near")
    msg = (f"motor loop bandwidth {bw:.4g} rad/s, link anti-resonance {omega_a:.4g} rad/s "
           f"(ratio {rr:.3g}), resonance {wr:.4g} rad/s; with the spring: "
           f"{'stable' if stable else 'UNSTABLE'}, least damping {loop.min_damping:.3f}")
    if regime == "near":
        msg += (f"; the bandwidth approaches the link resonance (between {APPROACH} and "
                f"{REDUCTION_RATIO} x omega_a): neither rigid nor reduced model holds")
    if wr * float(cfg.T) >= math.pi:
        msg += f"; the resonance is beyond Nyquist ({math.pi / float(cfg.T):.4g} rad/s): aliased"
    if warn and (regime == "near" or not stable):
        warnings.warn(msg, LinkModeWarning, stacklevel=2)
    return ElasticVerdict(omega_a, wr, bw, rr, stable, loop.min_damping, lbw, regime, msg)
