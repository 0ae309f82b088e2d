"""Identification of a joint drive from a log: the ZOH model of ``k_m / (s (1 + s T_m))``.

The drive of one joint, seen from the voltage ``u`` [V] to the motor position ``q`` [rad], is
the first-order drive of docs/theory.md §1 plus a constant voltage-equivalent offset ``u_0`` (a
gravity or bias torque reflected to the armature) and, when the data tell it apart, a Coulomb
term ``u_c sign(q̇)``.  Sampled with a zero-order hold at the log's period ``T``
(docs/theory.md §12), the position increments ``Δq[k] = q[k] - q[k-1]`` obey the stable
first-order recursion

    Δq[k+1] = a Δq[k] + k_m (β1 (u[k] + o[k]) + β2 (u[k-1] + o[k-1])),
    a = exp(-T/T_m),  β1 = T - T_m (1 - a),  β2 = T_m (1 - a) - a T,

with ``o[k] = u_0 + u_c sign(Δq[k])``.  :func:`fit` estimates ``(T_m, k_m, u_0[, u_c])`` and the
initial increment by output-error least squares on ``Δq`` (the simulated increments of the model
against the measured ones: consistent when the measurement noise is independent of the input,
the case of an encoder's quantisation), started from the equation-error (ARX) solution, with a
Gauss–Newton/Levenberg–Marquardt refinement.  The covariance of the estimate is the sandwich
``(JᵀJ)⁻¹ JᵀΩJ (JᵀJ)⁻¹`` with the residuals' autocovariance in ``Ω`` (Newey–West, a few lags):
the increments of a quantised position are not white, and the plain ``σ² (JᵀJ)⁻¹`` would
understate the interval.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: the 95 % two-sided normal quantile of the confidence intervals
Z95 = 1.959963984540054


class IdentificationError(ValueError):
    """The data cannot give the model (named reason)."""


def zoh_coefficients(T_m: float, T: float) -> tuple[float, float, float]:
    """``(a, β1, β2)`` of the ZOH model of ``1 / (s (1 + s T_m))`` at period ``T``.

    Parameters
    ----------
    T_m : float
        Drive time constant [s], > 0.
    T : float
        Sample period [s], > 0.

    Returns
    -------
    (float, float, float)
        ``a = exp(-T/T_m)``, ``β1``, ``β2`` [s] (multiply by ``k_m`` for the input coefficients).
    """
    a = math.exp(-T / T_m)
    om = -math.expm1(-T / T_m)           # 1 - a without cancellation
    return a, T - T_m * om, T_m * om - a * T


def _filter1(a: float, x: np.ndarray, y0: np.ndarray) -> np.ndarray:
    """``y[k+1] = a y[k] + x[k]`` for every column of ``x`` (n, m) from ``y[0] = y0`` (m,).

    Returns y[0..n] (n+1, m).  Blocked closed form: within a block of ``L`` samples
    ``y[k0+i] = a^i y[k0] + Σ_j a^(i-1-j) x[k0+j]``, evaluated as a small matrix product, with
    ``L`` chosen so that the powers of ``a`` stay far above underflow.
    """
    n, m = x.shape
    out = np.empty((n + 1, m))
    out[0] = y0
    if a < 1e-12:                         # T_m << T: each increment is its input
        out[1:] = x
        return out
    L = int(max(1, min(256, 600.0 / max(-math.log(a), 1e-300))))
    powers = a ** np.arange(L + 1)                    # a^0..a^L
    pw = powers[1:]
    # M[i, j] = a^(i-j) for j <= i (row i gives y[k0+i+1])
    e = np.arange(L)[:, None] - np.arange(L)[None, :]
    M = np.where(e >= 0, powers[np.maximum(e, 0)], 0.0)
    y = np.asarray(y0, float).copy()
    k = 0
    while k < n:
        l = min(L, n - k)
        blk = pw[:l, None] * y[None, :] + M[:l, :l] @ x[k:k + l]
        out[k + 1:k + 1 + l] = blk
        y = blk[-1]
        k += l
    return out


@dataclass
class DriveFit:
    """The identified drive and how well it explains the data.

    Attributes
    ----------
    T : float
        Sample period of the log [s].
    names : tuple of str
        Parameter names, in the order of :attr:`theta` and :attr:`cov`.
    theta : ndarray
        Estimate: ``T_m`` [s], ``k_m`` [rad/(V s)], ``u_0`` [V] (and ``u_c`` [V]), ``dq0`` [rad].
    cov : ndarray
        Covariance of :attr:`theta`.
    residual_rms : float
        RMS of the output-error residual of ``Δq`` on the estimation data [rad].
    cond : float
        Condition number of the scaled regressor (how well the data excite the model).
    iterations : int
        Gauss–Newton iterations used.
    """

    T: float
    names: tuple[str, ...]
    theta: np.ndarray
    cov: np.ndarray
    residual_rms: float
    cond: float
    iterations: int
    residual: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))

    def value(self, name: str) -> float:
        """The estimate of parameter ``name``."""
        return float(self.theta[self.names.index(name)])

    def interval(self, name: str) -> tuple[float, float]:
        """The 95 % confidence interval of parameter ``name``."""
        i = self.names.index(name)
        s = math.sqrt(max(float(self.cov[i, i]), 0.0))
        return float(self.theta[i] - Z95 * s), float(self.theta[i] + Z95 * s)

    @property
    def k_m(self) -> float:
        """Drive gain [rad/(V s)]."""
        return self.value("k_m")

    @property
    def T_m(self) -> float:
        """Drive time constant [s]."""
        return self.value("T_m")


def simulate_increments(theta: np.ndarray, names: tuple[str, ...], u: np.ndarray, sgn: np.ndarray | None,
                        T: float) -> np.ndarray:
    """The model's ``Δq[1..n]`` for input ``u[0..n-1]`` (and the sign sequence of the Coulomb term).

    Parameters
    ----------
    theta : ndarray
        Parameters in the order ``names``.
    names : tuple of str
        ``('T_m', 'k_m', 'u_0', ['u_c',] 'dq0')``.
    u : ndarray
        Applied voltage u[0..n-1] [V].
    sgn : ndarray or None
        ``sign(Δq[k])`` for the Coulomb term (required when ``'u_c'`` is a parameter).
    T : float
        Sample period [s].

    Returns
    -------
    ndarray
        Δq[0..n] (n+1 values, Δq[0] = dq0) [rad].
    """
    p = dict(zip(names, theta))
    a, b1, b2 = zoh_coefficients(p["T_m"], T)
    o = u + p["u_0"] + (p["u_c"] * sgn if "u_c" in p and sgn is not None else 0.0)
    prev = np.concatenate(([o[0]], o[:-1]))          # u[k-1]; the first sample holds u[0]
    x = p["k_m"] * (b1 * o + b2 * prev)
    return _filter1(a, x[:, None], np.array([p["dq0"]]))[:, 0]


def _arx(dq: np.ndarray, u: np.ndarray, sgn: np.ndarray | None) -> tuple[np.ndarray, float]:
    """Equation-error fit ``Δq[k+1] = a Δq[k] + b1 u[k] + b2 u[k-1] + c (+ d sign)``: (coefs, cond)."""
    cols = [dq[1:-1], u[1:], u[:-1], np.ones(len(u) - 1)]
    if sgn is not None:
        cols.append(sgn[1:])
    A = np.column_stack(cols)
    y = dq[2:]
    scale = np.linalg.norm(A, axis=0)
    scale[scale == 0] = 1.0
    coef, *_ = np.linalg.lstsq(A / scale, y, rcond=None)
    sv = np.linalg.svd(A / scale, compute_uv=False)
    return coef / scale, float(sv[0] / max(sv[-1], 1e-300))


def fit(u: np.ndarray, q: np.ndarray, T: float, coulomb: bool = False, max_iter: int = 50) -> DriveFit:
    """Output-error fit of the drive model to ``u[0..n-1]`` and ``q[0..n]`` (see the module text).

    Parameters
    ----------
    u : ndarray
        Applied voltage, held over each period [V] (``n`` samples).
    q : ndarray
        Measured motor position at the sample instants [rad] (``n + 1`` samples, or ``n``: then
        the last input is dropped).
    T : float
        Sample period [s].
    coulomb : bool
        Also estimate a Coulomb term ``u_c sign(q̇)``.
    max_iter : int
        Gauss–Newton iterations at most.

    Returns
    -------
    DriveFit

    Raises
    ------
    IdentificationError
        When the data do not determine a stable first-order drive.
    """
    u = np.asarray(u, float)
    q = np.asarray(q, float)
    if len(q) == len(u):
        u = u[:-1]
    if len(q) != len(u) + 1 or len(u) < 20:
        raise IdentificationError(f"need n inputs and n + 1 positions with n >= 20, got {len(u)} and {len(q)}")
    dq_full = np.diff(q)                                 # Δq[1..n]
    dq = np.concatenate(([dq_full[0]], dq_full))         # Δq[0] ≈ Δq[1] (initial value estimated)
    # model index: input u[k] drives Δq[k+1]; data pairs (u[0..n-1], Δq[1..n])
    sgn = np.sign(dq[:-1]) if coulomb else None
    coef, cond = _arx(dq, u, sgn)
    a0 = float(coef[0])
    if not (0.0 < a0 < 1.0):
        a0 = min(max(a0, 1e-6), 1 - 1e-6)
    T_m0 = -T / math.log(a0)
    _, b1, b2 = zoh_coefficients(T_m0, T)
    k_m0 = float(coef[1] + coef[2]) / (b1 + b2)
    u00 = float(coef[3]) / (k_m0 * (b1 + b2)) if k_m0 else 0.0
    names: tuple[str, ...] = ("T_m", "k_m", "u_0") + (("u_c",) if coulomb else ()) + ("dq0",)
    th = [T_m0, k_m0, u00] + ([float(coef[4]) / (k_m0 * (b1 + b2)) if k_m0 else 0.0] if coulomb else []) \
        + [float(dq_full[0])]
    theta = np.array(th, float)
    y = dq_full

    def resid(th_: np.ndarray) -> np.ndarray:
        return y - simulate_increments(th_, names, u, sgn, T)[1:]

    def jac(th_: np.ndarray) -> np.ndarray:
        J = np.empty((len(y), len(th_)))
        for i in range(len(th_)):
            h = 1e-6 * max(abs(th_[i]), 1e-6 if names[i] in ("u_0", "u_c", "dq0") else 1e-9)
            tp, tm = th_.copy(), th_.copy()
            tp[i] += h
            tm[i] -= h
            J[:, i] = -(resid(tp) - resid(tm)) / (2 * h)      # d(model)/dθ
        return J

    r = resid(theta)
    cost = float(r @ r)
    lam = 1e-3
    it = 0
    for it in range(1, max_iter + 1):
        J = jac(theta)
        g = J.T @ r
        H = J.T @ J
        d = np.diag(H).copy()
        d[d == 0] = 1.0
        improved = False
        for _ in range(12):
            try:
                step = np.linalg.solve(H + lam * np.diag(d), g)
            except np.linalg.LinAlgError:
                lam *= 10
                continue
            cand = theta + step
            if cand[0] <= 0:
                lam *= 10
                continue
            rc = resid(cand)
            c2 = float(rc @ rc)
            if c2 <= cost:
                theta, r, improved = cand, rc, True
                small = abs(cost - c2) <= 1e-14 * max(cost, 1e-300) or np.all(np.abs(step) <= 1e-12 * (np.abs(theta) + 1e-12))
                cost = c2
                lam = max(lam / 10, 1e-12)
                break
            lam *= 10
        if not improved or small:
            break
    J = jac(theta)
    if not (theta[0] > 0 and math.isfinite(theta[0]) and theta[1] > 0):
        raise IdentificationError(f"the data give no stable drive (T_m = {theta[0]:.4g} s, k_m = {theta[1]:.4g}): "
                                  "check the sign and units of the voltage and position columns")
    cov = _sandwich(J, r)
    return DriveFit(T, names, theta, cov, float(math.sqrt(cost / len(y))), cond, it, r)


def _sandwich(J: np.ndarray, r: np.ndarray, lags: int = 5) -> np.ndarray:
    """Newey–West covariance of a least-squares estimate with autocorrelated residuals."""
    n, p = J.shape
    Hi = np.linalg.pinv(J.T @ J)
    S = (J * r[:, None]).T @ (J * r[:, None])
    for lag in range(1, min(lags, n - 1) + 1):
        w = 1 - lag / (lags + 1)
        G = (J[lag:] * r[lag:, None]).T @ (J[:-lag] * r[:-lag, None])
        S += w * (G + G.T)
    return Hi @ S @ Hi * n / max(n - p, 1)


def percent_fit(measured: np.ndarray, predicted: np.ndarray) -> float:
    """NRMSE fit [%]: ``100 (1 - ‖y - ŷ‖ / ‖y - mean y‖)`` (100 is a perfect fit)."""
    y = np.asarray(measured, float)
    den = float(np.linalg.norm(y - y.mean()))
    return float(100.0 * (1.0 - np.linalg.norm(y - np.asarray(predicted, float)) / den)) if den else float("nan")


def whiteness(res: np.ndarray, max_lag: int = 20) -> dict[str, float]:
    """Residual autocorrelation at lags 1..max_lag against the 99 % band ``2.58/√n``.

    Returns the largest |ρ| and the fraction of lags outside the band.
    """
    e = np.asarray(res, float) - float(np.mean(res))
    n = len(e)
    c0 = float(e @ e)
    if n < max_lag + 2 or c0 == 0:
        return {"max_abs_rho": float("nan"), "outside_fraction": float("nan"), "band": float("nan")}
    rho = np.array([float(e[k:] @ e[:-k]) / c0 for k in range(1, max_lag + 1)])
    band = 2.58 / math.sqrt(n)
    return {"max_abs_rho": float(np.max(np.abs(rho))), "outside_fraction": float(np.mean(np.abs(rho) > band)),
            "band": band}
