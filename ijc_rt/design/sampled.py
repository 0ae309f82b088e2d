"""Sampled-data check of a joint servo on the linear drive (issue 4).

The exact discrete closed loop at the control period T -- zero-order-hold drive
k_m/(s(1+sT_m)), the servo's own discretization (Tustin or backward-Euler
integrator, Tustin or ZOH state variable filter, its coefficients taken from
the C core), optional tachometer and one-sample computation delay, no
quantisation or saturation -- as a state-space model

    X(k+1) = A X(k) + B [theta_d(k), v_dist(k)],   theta(k) = C X(k)

with X = (theta, omega, svf x1, svf x2, PI integrator, PI e_prev[, held u]).
Its eigenvalues decide stability and damping; ``simulate`` reproduces the
C servo + plant sample for sample (tests/test_sampled.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.blocks import StateVariableFilter
from ..core.config import ServoConfig, scheme_base, scheme_name
from ..core.constants import Scheme


@dataclass(frozen=True)
class SampledLoop:
    """The discrete closed loop ``X(k+1) = A X + B w``, ``theta = C X``, ``u = Cu X + Du w``.

    Built by :func:`sampled_loop`; w = (theta_d [rad], v_dist [V], vel_d [rad/s],
    acc_d [rad/s^2], v_ff [V]).

    Parameters
    ----------
    A : numpy.ndarray
        (nX, nX) state matrix.
    B : numpy.ndarray
        (nX, 5) input matrix; v_dist is subtracted at the motor input, v_ff added to the command.
    C : numpy.ndarray
        (nX,) output row of theta [rad].
    Cu, Du : numpy.ndarray
        (nX,) and (5,) rows of the commanded voltage u(k) [V].
    T : float
        Sample period [s].
    states : tuple of str
        Names of the states (``theta``, ``omega``, ``svf1``, ``svf2``, ``I``, ``e_prev``[, ``u_held``]).
    """

    A: np.ndarray
    B: np.ndarray           # inputs w: theta_d [rad], v_dist [V] (subtracted at the motor input),
    #                         vel_d [rad/s], acc_d [rad/s^2], v_ff [V] (added to the command)
    C: np.ndarray           # theta
    Cu: np.ndarray          # commanded voltage u(k) = Cu X + Du w
    Du: np.ndarray
    T: float
    states: tuple[str, ...]

    @property
    def poles(self) -> np.ndarray:
        """Discrete poles: the eigenvalues of A."""
        return np.linalg.eigvals(self.A)

    @property
    def spectral_radius(self) -> float:
        """Largest pole magnitude [-]."""
        return float(np.max(np.abs(self.poles)))

    @property
    def stable(self) -> bool:
        """True when the spectral radius is below 1 (by more than 1e-12)."""
        return self.spectral_radius < 1.0 - 1e-12

    def relevant_poles(self, rel: float = 1e-8) -> np.ndarray:
        """Discrete poles of the modes that reach theta or u from the inputs.

        Parameters
        ----------
        rel : float
            Threshold on a mode's residue relative to the largest one [-]; modes below it (e.g.
            those of an unused filter) drop out.

        Returns
        -------
        numpy.ndarray
            The relevant eigenvalues of A.
        """
        lam, V = np.linalg.eig(self.A)
        try:
            W = np.linalg.inv(V)
        except np.linalg.LinAlgError:
            return lam
        Cs = np.vstack([self.C, self.Cu])
        res = np.abs(Cs @ V).max(axis=0) * np.abs(W @ self.B).max(axis=1)
        scale = max(float(res.max()), 1e-300)
        return lam[res > rel * scale]

    def s_poles(self) -> np.ndarray:
        """Equivalent continuous poles ln(z)/T of the relevant non-zero discrete poles.

        Returns
        -------
        numpy.ndarray
            Complex poles [rad/s].
        """
        z = self.relevant_poles()
        z = z[np.abs(z) > 1e-9]
        return np.log(z.astype(complex)) / self.T

    @property
    def min_damping(self) -> float:
        """Smallest damping ratio -Re(s)/|s| among the equivalent continuous poles
        (oscillatory ones; 1 when all are real); negative when unstable."""
        s = self.s_poles()
        osc = s[np.abs(s.imag) > 1e-9]
        if self.spectral_radius >= 1.0:
            return -1.0 if osc.size == 0 else float(min(-osc.real / np.abs(osc)))
        if osc.size == 0:
            return 1.0
        return float(np.min(-osc.real / np.abs(osc)))

    def simulate(self, w: np.ndarray, x0: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Simulate the loop sample for sample.

        Parameters
        ----------
        w : numpy.ndarray
            (n, 2..5) inputs [theta_d, v_dist, vel_d, acc_d, v_ff]; missing columns are zero.
        x0 : numpy.ndarray or None
            Initial state (nX,); None: rest at zero.

        Returns
        -------
        theta : numpy.ndarray
            (n,) position [rad].
        u : numpy.ndarray
            (n,) commanded voltage [V].
        """
        w = np.asarray(w, float)
        if w.shape[1] < self.B.shape[1]:
            w = np.hstack([w, np.zeros((w.shape[0], self.B.shape[1] - w.shape[1]))])
        x = np.zeros(self.A.shape[0]) if x0 is None else np.asarray(x0, float)
        th = np.empty(len(w))
        u = np.empty(len(w))
        for k, wk in enumerate(np.asarray(w, float)):
            th[k] = self.C @ x
            u[k] = self.Cu @ x + self.Du @ wk
            x = self.A @ x + self.B @ wk
        return th, u


def sampled_loop(cfg: ServoConfig, k_m: float, T_m: float, delay: bool = False,
                 plant: tuple[np.ndarray, np.ndarray, tuple[str, ...]] | None = None) -> SampledLoop:
    """Discrete closed loop of ``cfg`` (scheme 1/2/3 or its equivalent regulator) on the drive.

    Parameters
    ----------
    cfg : ServoConfig
        A fixed-gain servo configuration (validated first).
    k_m : float
        Drive gain [rad/(V s)].
    T_m : float
        Drive time constant [s].
    delay : bool
        Model a one-sample computation delay (the command is applied one period late).
    plant : (Ap, Bp, names), optional
        A discrete plant in place of the drive (:mod:`ijc_rt.design.sampled_elastic`): states
        (theta, omega, *names) with the motor position and speed first, ``Ap`` square,
        ``Bp`` its input column for the applied voltage [V].

    Returns
    -------
    SampledLoop

    Raises
    ------
    IjcConfigError
        When ``cfg`` is invalid.
    ValueError
        For the adaptive scheme.
    """
    cfg.validate()
    name = scheme_name(cfg.scheme)
    if Scheme[name] is Scheme.adaptive:
        raise ValueError(f"sampled_loop covers schemes 1-3 and their regulators, not {name!r}")
    base = scheme_base(name)
    T = float(cfg.T)
    states = ["theta", "omega", "svf1", "svf2", "I", "e_prev"] + (["u_held"] if delay else [])
    states += list(plant[2]) if plant is not None else []
    nX = len(states)
    m = nX + 5                     # expressions over [X, theta_d, v_dist, vel_d, acc_d, v_ff]
    E = np.eye(m)
    th, om, f1, f2, I, ep = (E[i] for i in range(6))
    r, vd, veld, accd, vff = (E[nX + i] for i in range(5))
    ff = cfg.ff_mode == "decentralized"
    km_ff, Tm_ff = cfg.ff_k_m, cfg.ff_T_m
    sp = 1.0 if ff else 0.0
    zero = np.zeros(m)
    svf = StateVariableFilter(cfg.svf.wn, cfg.svf.zeta, T, cfg.svf.disc, "position")
    Ad, Bd, Cd, Dd = svf.matrices
    # the filter is fed the position, or (input 'velocity') the measured velocity
    w_in = om if cfg.svf.input == "velocity" else th
    y = [Cd[i, 0] * f1 + Cd[i, 1] * f2 + Dd[i, 0] * w_in for i in range(3)]
    if cfg.svf.input == "velocity":
        vel_e, acc_e = om, y[1]
    else:
        vel_e = om if cfg.vel_source == "tach" else y[1]
        acc_e = y[2]
    e = r - th
    v_add = vff.copy()
    nested = name.startswith("scheme")
    if base == 1:
        x, K, Ti = cfg.k_tp * e, cfg.K_P, cfg.T_P
        if ff:
            v_add = v_add + (veld + Tm_ff * accd) / km_ff
    elif base == 2:
        K, Ti = cfg.K_V, cfg.T_V
        if nested:
            x = cfg.K_P * cfg.k_tp * e + sp * cfg.k_tv * veld - cfg.k_tv * vel_e
            x = x + (accd / (km_ff * cfg.K_V) if ff else zero)
        else:
            x = cfg.K_P * cfg.k_tp * e + cfg.k_tv * (sp * veld - vel_e)
            if ff:
                v_add = v_add + (veld + cfg.T_V * accd) / km_ff
    else:
        K, Ti = cfg.K_A, cfg.T_A
        if nested:
            uV = cfg.K_V * (cfg.K_P * cfg.k_tp * e + sp * cfg.k_tv * veld - cfg.k_tv * vel_e)
            if ff:
                uV = uV + (cfg.k_ta + 1.0 / (km_ff * cfg.K_A)) * accd
            x = uV - cfg.k_ta * acc_e
        else:
            x = (cfg.K_V * cfg.K_P * cfg.k_tp * e + cfg.K_V * cfg.k_tv * (sp * veld - vel_e)
                 + cfg.k_ta * (sp * accd - acc_e))
            if ff:
                v_add = v_add + (veld + cfg.T_A * accd) / km_ff
    tustin = cfg.disc == "tustin"
    ki = K * T * 0.5 if tustin else K * T
    inc = ki * (x + ep) if tustin else ki * x
    u = K * Ti * x + I + inc + v_add
    applied = E[6] if delay else u
    if plant is None:
        a = math.exp(-T / T_m)
        Ap = np.array([[1.0, T_m * (1 - a)], [0.0, a]])
        Bp = np.array([k_m * (T - T_m * (1 - a)), k_m * (1 - a)])
    else:
        Ap, Bp = np.asarray(plant[0], float), np.asarray(plant[1], float)
    P = [th, om] + [E[len(states) - len(Ap) + 2 + i] for i in range(len(Ap) - 2)]
    prow = [sum(Ap[i, j] * P[j] for j in range(len(P))) + Bp[i] * (applied - vd) for i in range(len(Ap))]
    nxt = [
        prow[0],
        prow[1],
        Ad[0, 0] * f1 + Ad[0, 1] * f2 + Bd[0, 0] * w_in,
        Ad[1, 0] * f1 + Ad[1, 1] * f2 + Bd[1, 0] * w_in,
        I + inc,
        x,
    ] + ([u] if delay else []) + prow[2:]
    M = np.vstack(nxt)
    return SampledLoop(A=M[:, :nX], B=M[:, nX:], C=th[:nX], Cu=u[:nX], Du=u[nX:], T=T,
                       states=tuple(states))


@dataclass(frozen=True)
class Verdict:
    """Outcome of :func:`check`.

    Parameters
    ----------
    ok : bool
        Stable and every relevant oscillatory mode damped at least as required.
    stable : bool
        Spectral radius < 1.
    spectral_radius : float
        Largest pole magnitude [-].
    min_damping : float
        Least damping ratio [-] of the equivalent continuous poles (negative when unstable).
    poles : numpy.ndarray
        The discrete poles.
    message : str
        A one-line human-readable summary.
    """

    ok: bool                 # stable AND every relevant mode damped >= min_damping
    stable: bool             # spectral radius < 1
    spectral_radius: float
    min_damping: float
    poles: np.ndarray
    message: str


class UnstableDesignError(ValueError):
    """The sampled-data loop of a design is unstable or badly damped.

    Parameters
    ----------
    verdict : Verdict
        The failed check (kept as ``self.verdict``; its message is the error's).
    """

    def __init__(self, verdict: Verdict) -> None:
        self.verdict = verdict
        super().__init__(verdict.message)


def check(cfg: ServoConfig, k_m: float, T_m: float, delay: bool = False,
          min_damping: float = 0.3, on_fail: str = "raise") -> Verdict:
    """Judge the discrete loop: stable with every oscillatory pole damped at least ``min_damping``.

    Parameters
    ----------
    cfg : ServoConfig
        A fixed-gain servo configuration.
    k_m : float
        Drive gain [rad/(V s)].
    T_m : float
        Drive time constant [s].
    delay : bool
        Model a one-sample computation delay.
    min_damping : float
        Required least damping ratio [-].
    on_fail : {'raise', 'warn', 'ignore'}
        What a failed check does: raise UnstableDesignError, warn (RuntimeWarning) or nothing.

    Returns
    -------
    Verdict

    Raises
    ------
    UnstableDesignError
        When the check fails and ``on_fail='raise'``.
    """
    loop = sampled_loop(cfg, k_m, T_m, delay)
    rho, zmin = loop.spectral_radius, loop.min_damping
    ok = loop.stable and zmin >= min_damping
    msg = (f"{scheme_name(cfg.scheme)} at T = {cfg.T} s{' with delay' if delay else ''}: "
           f"spectral radius {rho:.4f} ({'stable' if loop.stable else 'UNSTABLE'}), "
           f"least damping {zmin:.3f} (required {min_damping}"
           f"{'' if ok or not loop.stable else ': FAILS the damping requirement'})")
    v = Verdict(ok, loop.stable, rho, zmin, loop.poles, msg)
    if not ok:
        if on_fail == "raise":
            raise UnstableDesignError(v)
        if on_fail == "warn":
            import warnings
            warnings.warn(msg, RuntimeWarning, stacklevel=2)
    return v


def max_omega_n(make_cfg: Any, k_m: float, T_m: float, delay: bool = False,
                min_damping: float = 0.0, lo: float = 0.1, hi: float = 2000.0,
                tol: float = 1e-3) -> float:
    """Largest omega_n for which ``make_cfg(omega_n)`` gives a stable (or well damped) loop.

    Bisection on a monotone-feasible bracket: a geometric scan (x1.25) from ``lo`` finds the first
    failure, which bounds the search.

    Parameters
    ----------
    make_cfg : callable
        ``omega_n [rad/s] -> ServoConfig``; a ValueError counts as infeasible.
    k_m : float
        Drive gain [rad/(V s)].
    T_m : float
        Drive time constant [s].
    delay : bool
        Model a one-sample computation delay.
    min_damping : float
        Required least damping ratio [-]; 0: stability only.
    lo, hi : float
        Search range [rad/s].
    tol : float
        Relative width of the final bracket [-].

    Returns
    -------
    float
        The largest feasible omega_n [rad/s]; 0 when ``lo`` already fails, ``hi`` when nothing
        below it fails.
    """
    def ok(w: float) -> bool:
        try:
            loop = sampled_loop(make_cfg(w), k_m, T_m, delay)
        except ValueError:
            return False
        return loop.stable and loop.min_damping >= min_damping

    if not ok(lo):
        return 0.0
    # scan upward geometrically for the first failure
    w = lo
    while w < hi and ok(w * 1.25):
        w *= 1.25
    if w >= hi:
        return hi
    a, b = w, w * 1.25
    while (b - a) > tol * a:
        mid = 0.5 * (a + b)
        a, b = (mid, b) if ok(mid) else (a, mid)
    return a
