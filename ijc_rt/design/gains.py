"""Gain design for the three independent-joint schemes (docs/theory.md §2).

Given the drive (k_m, T_m) and what the user wants -- natural frequency
omega_n [rad/s], damping zeta [-], disturbance rejection factor X_R (scheme 3)
and the transducer constants -- return the gains, the predicted figures, and a
ready ServoConfig.  Infeasible requests raise DesignError naming the violated
inequality and by how much.

Scheme 1 (PI position).  The closed loop  T_m s^3 + s^2 + k_m X s T_P + k_m X
(X = K_P k_TP) is matched to T_m (s^2 + 2 zeta wn s + wn^2)(s + p):
    p = 1/T_m - 2 zeta wn            (needs 2 zeta wn T_m < 1)
    X_R = K_P k_TP = T_m wn^2 p / k_m
    T_P = (wn^2 + 2 zeta wn p) / (wn^2 p)    (> T_m always)
so (wn, zeta) are placed exactly and X_R, the real pole -p follow.
Scheme 2 (B6.16-17):  K_V k_TV = 2 zeta wn / k_m,  K_P k_TP K_V = wn^2/k_m, T_V = T_m.
Scheme 3 (P24-26):    2 K_P k_TP / k_TV = wn/zeta,  k_m K_A k_TA = k_m X_R/wn^2 - 1,
                      K_P k_TP K_V K_A = X_R,  T_A = T_m  (needs X_R > wn^2/k_m).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from firmware_sim.drives import drive_constants
from firmware_sim.linear_joint import LinearDrive

from ..core.config import Limit, ServoConfig, scheme_name


class DesignError(ValueError):
    """An infeasible design request; ``condition`` states the violated inequality.

    Parameters
    ----------
    condition : str
        The inequality that must hold, e.g. ``X_R > omega_n^2 / k_m``.
    detail : str
        The numbers that violate it and by how much.
    """

    def __init__(self, condition: str, detail: str) -> None:
        self.condition = condition
        self.detail = detail
        super().__init__(f"infeasible design: {condition} is violated ({detail})")


def _pos(name: str, v: float) -> float:
    if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
        raise DesignError(f"{name} > 0", f"{name} = {v!r}")
    return float(v)


def _finite_gains(scheme: str, wn: float, z: float, **gains: float) -> None:
    """Gains that overflow or vanish in floating point (an extreme omega_n, zeta or drive) are infeasible."""
    bad = {k: v for k, v in gains.items() if not (math.isfinite(v) and v > 0)}
    if bad:
        raise DesignError("finite, positive gains (representable in floating point)",
                          f"{scheme} at omega_n = {wn:g} rad/s, zeta = {z:g} gives "
                          + ", ".join(f"{k} = {v:g}" for k, v in bad.items()))


#: The first-order drive the design assumes, ``M(s) = k_m / (s (1 + s T_m))`` motor side, with the
#: disturbance gain ``R_a/k_t``: one type shared with the simulated linear joint
#: (:class:`firmware_sim.linear_joint.LinearDrive`).  ``DriveParams.first_order`` and
#: :func:`drive_from_motor` derive it from motor data.
Drive = LinearDrive


@dataclass(frozen=True)
class Gains:
    """Designed gains and predicted figures for one scheme (returned by :func:`design`).

    Angles motor side; gain units as in :class:`~ijc_rt.core.config.ServoConfig` for the scheme.

    Parameters
    ----------
    scheme : str
        ``scheme1``, ``scheme2`` or ``scheme3``.
    omega_n : float
        Natural frequency placed [rad/s].
    zeta : float
        Damping placed [-].
    X_R : float
        Disturbance rejection factor (the product of the loop gains, docs/theory.md §2).
    T_R : float
        Recovery-time estimate [s] of a disturbance.
    k_tp, k_tv, k_ta : float
        Transducer constants [-] the gains assume.
    K_P, T_P, K_V, T_V, K_A, T_A : float
        The gains and PI time constants [s] (0 where the scheme has no such gain).
    real_pole : float or None
        Scheme 1: the third closed-loop pole -p [rad/s]; else None.
    drive : Drive or None
        The drive designed for (not compared).
    """

    scheme: str
    omega_n: float
    zeta: float
    X_R: float           # disturbance rejection factor [V/rad for X_R of the design formulas]
    T_R: float           # recovery-time estimate [s]
    k_tp: float = 1.0
    k_tv: float = 1.0
    k_ta: float = 1.0
    K_P: float = 0.0
    T_P: float = 0.0
    K_V: float = 0.0
    T_V: float = 0.0
    K_A: float = 0.0
    T_A: float = 0.0
    real_pole: float | None = None   # scheme 1: the third closed-loop pole -p [rad/s]
    drive: Drive | None = field(default=None, compare=False)

    def as_dict(self) -> dict[str, Any]:
        """The fields as a plain dict, without the drive.

        Returns
        -------
        dict
        """
        d = asdict(self)
        d.pop("drive", None)
        return d

    def equivalent_coefficients(self) -> dict[str, float]:
        """The equivalent position-only regulator (docs/theory.md §5) in standard form.

        ``R(s) = Ki/s + Kp + Kd s + Kdd s^2`` on ``e = theta_d - theta``: scheme 1 -> PI,
        scheme 2 -> PID, scheme 3 -> PIDD2 (expanded products).

        Returns
        -------
        dict
            ``Ki``, ``Kp``, ``Kd``, ``Kdd`` [V/(rad s), V/rad, V s/rad, V s^2/rad].
        """
        if self.scheme == "scheme1":
            X = self.K_P * self.k_tp
            return {"Ki": X, "Kp": X * self.T_P, "Kd": 0.0, "Kdd": 0.0}
        if self.scheme == "scheme2":
            a, b = self.K_P * self.k_tp, self.k_tv           # K_V (1 + s T_V)(a + b s)/s
            return {"Ki": self.K_V * a, "Kp": self.K_V * (a * self.T_V + b),
                    "Kd": self.K_V * b * self.T_V, "Kdd": 0.0}
        a = self.K_V * self.K_P * self.k_tp                   # K_A (1 + s T_A)(a + b s + c s^2)/s
        b, c = self.K_V * self.k_tv, self.k_ta
        return {"Ki": self.K_A * a, "Kp": self.K_A * (a * self.T_A + b),
                "Kd": self.K_A * (b * self.T_A + c), "Kdd": self.K_A * c * self.T_A}

    def servo_config(self, **overrides: Any) -> ServoConfig:
        """A ServoConfig carrying these gains (and the drive model for feedforward).

        Parameters
        ----------
        **overrides
            ServoConfig fields to set as well (e.g. ``T``, ``sat_u``, ``ff``).

        Returns
        -------
        ServoConfig
        """
        kw: dict[str, Any] = dict(
            scheme=self.scheme, k_tp=self.k_tp, k_tv=self.k_tv, k_ta=self.k_ta,
            K_P=self.K_P, T_P=self.T_P if self.T_P > 0 else 1.0,
            K_V=self.K_V if self.K_V > 0 else 1.0, T_V=self.T_V,
            K_A=self.K_A if self.K_A > 0 else 1.0, T_A=self.T_A,
        )
        if self.drive is not None:
            kw.update(ff_k_m=self.drive.k_m, ff_T_m=self.drive.T_m)
        kw.update(overrides)
        return ServoConfig(**kw)


def design(scheme: str | int, drive: Drive, omega_n: float, zeta: float,
           X_R: float | None = None, k_tp: float = 1.0, k_tv: float = 1.0,
           k_ta: float = 1.0, cancel: str = "pole") -> Gains:
    """Design ``scheme`` ('scheme1'|'scheme2'|'scheme3') for the asked (omega_n, zeta[, X_R]).

    Parameters
    ----------
    scheme : str or int
        ``scheme1``, ``scheme2`` or ``scheme3``.
    drive : Drive
        The first-order drive (k_m [rad/(V s)], T_m [s]).
    omega_n : float
        Wanted natural frequency [rad/s], > 0.
    zeta : float
        Wanted damping [-], > 0.
    X_R : float or None
        Disturbance rejection factor, scheme 3 only (required there, > omega_n^2/k_m).
    k_tp, k_tv, k_ta : float
        Transducer constants [-], > 0.
    cancel : {'pole', 'high_gain'}
        Scheme 3: 'pole' puts the PI zero on the motor pole, T_A = T_m (P24-26 exact);
        'high_gain' is the alternative of docs/theory.md §2: T_A chosen so that
        k_m K_A k_TA T_A = 10 T_m, needing k_m K_A k_TA >> 1 -- then P20/P25 hold only
        approximately, and :func:`predict` gives the exact poles.

    Returns
    -------
    Gains

    Raises
    ------
    DesignError
        Naming the violated inequality (e.g. ``2 zeta omega_n T_m < 1`` for scheme 1) and by how much.
    """
    name = scheme_name(scheme)
    wn, z = _pos("omega_n", omega_n), _pos("zeta", zeta)
    k_tp, k_tv, k_ta = _pos("k_tp", k_tp), _pos("k_tv", k_tv), _pos("k_ta", k_ta)
    km, Tm = drive.k_m, drive.T_m
    km, Tm = _pos("k_m", km), _pos("T_m", Tm)
    if not (math.isfinite(wn * wn / km) and wn * wn / km > 0):
        raise DesignError("omega_n^2 / k_m representable in floating point (neither 0 nor inf)",
                          f"omega_n = {wn:g} rad/s, k_m = {km:g}")
    if name == "scheme1":
        # the feasibility boundary 2 zeta omega_n T_m = 1 is p = 1/T_m - 2 zeta omega_n = 0: test p
        # itself (not 1 - 2 zeta omega_n T_m, which rounds differently), so that p > 0 below
        p = 1.0 / Tm - 2.0 * z * wn
        if not p > 0:
            raise DesignError(
                "2 zeta omega_n T_m < 1 (dominant poles no faster than -1/(2 T_m))",
                f"2*{z:g}*{wn:g}*{Tm:g} = {2*z*wn*Tm:.4g} >= 1; largest omega_n for this zeta is "
                f"{1/(2*z*Tm):.4g} rad/s (exclusive)")
        X = Tm * wn * wn * p / km
        T_P = (wn * wn + 2.0 * z * wn * p) / (wn * wn * p) if X > 0 else math.inf
        _finite_gains("scheme1", wn, z, K_P=X / k_tp, T_P=T_P)
        return Gains("scheme1", wn, z, X, max(T_P, 1.0 / (z * wn)), k_tp, k_tv, k_ta,
                     K_P=X / k_tp, T_P=T_P, real_pole=-p, drive=drive)
    if name == "scheme2":
        K_V = 2.0 * z * wn / (km * k_tv)
        K_P = wn * wn / (km * k_tp * K_V)
        _finite_gains("scheme2", wn, z, K_P=K_P, K_V=K_V)
        X = K_P * k_tp * K_V
        return Gains("scheme2", wn, z, X, max(Tm, 1.0 / (z * wn)), k_tp, k_tv, k_ta,
                     K_P=K_P, K_V=K_V, T_V=Tm, drive=drive)
    if name == "scheme3":
        if X_R is None:
            raise DesignError("X_R given for scheme 3", "scheme 3 sets X_R independently: pass X_R")
        X = _pos("X_R", X_R)
        need = wn * wn / km
        if X <= need:
            raise DesignError(
                "X_R > omega_n^2 / k_m (else K_A k_TA <= 0, P25)",
                f"X_R = {X:.6g} <= {need:.6g}; short by {need - X:.6g}")
        K_P = wn * k_tv / (2.0 * z * k_tp)
        K_A = (km * X / (wn * wn) - 1.0) / (km * k_ta)
        K_V = X / (K_P * k_tp * K_A) if K_P * k_tp * K_A > 0 else math.inf
        _finite_gains("scheme3", wn, z, K_P=K_P, K_V=K_V, K_A=K_A)
        if cancel == "pole":
            T_A = Tm
        elif cancel == "high_gain":
            g = km * K_A * k_ta
            if g < 10.0:
                raise DesignError("k_m K_A k_TA >> 1 for the high-gain alternative (here >= 10)",
                                  f"k_m K_A k_TA = {g:.4g}; raise X_R above {11 * wn * wn / km:.4g}")
            T_A = 10.0 * Tm / g
        else:
            raise DesignError("cancel in {'pole', 'high_gain'}", f"got {cancel!r}")
        return Gains("scheme3", wn, z, X, max(T_A, 1.0 / (z * wn)), k_tp, k_tv, k_ta,
                     K_P=K_P, K_V=K_V, K_A=K_A, T_A=T_A, drive=drive)
    raise DesignError("scheme in {scheme1, scheme2, scheme3}", f"got {scheme!r}")


def drive_from_motor(R_a: float, K_t: float, K_B: float, J_m: float, B_v: float, gear: float,
                     b_ii: float, G_v: float = 1.0, friction: bool = True) -> Drive:
    """docs/theory.md §1 (B6.8) drive constants of one joint from motor data, motor side.

    ``b_ii`` [kg m^2 or kg] is the link inertia seen by the joint (a
    configuration value or an average b_bar_ii); I = J_m + b_ii/n^2.  With
    ``friction`` the viscous friction B_v that (B6.8) neglects is kept:
    k_m = G_v K_t/(R_a B_v + K_B K_t), T_m = R_a I/(R_a B_v + K_B K_t).

    Parameters
    ----------
    R_a : float
        Armature resistance [Ohm].
    K_t : float
        Torque constant [N m/A].
    K_B : float
        Back-emf constant [V s/rad].
    J_m : float
        Rotor inertia [kg m^2].
    B_v : float
        Motor-side viscous friction [N m s/rad].
    gear : float
        Gear ratio n [-] (rad/m for a prismatic joint).
    b_ii : float
        Link inertia seen by the joint [kg m^2, or kg for a prismatic joint].
    G_v : float
        Amplifier voltage gain [-].
    friction : bool
        Keep B_v in the formula (True) or neglect it as (B6.8) does.

    Returns
    -------
    Drive
        (k_m [rad/(V s)], T_m [s]).

    Raises
    ------
    DesignError
        When a value is not positive (``R_a``, ``K_t``, ``K_B``, ``gear``, ``G_v``) or negative
        (``J_m``, ``B_v``, ``b_ii``).
    """
    for name, v in (("R_a", R_a), ("K_t", K_t), ("K_B", K_B), ("gear", gear), ("G_v", G_v)):
        _pos(name, v)
    if not (math.isfinite(J_m) and J_m >= 0 and math.isfinite(B_v) and B_v >= 0 and math.isfinite(b_ii) and b_ii >= 0):
        raise DesignError("J_m, B_v, b_ii >= 0", f"J_m={J_m!r}, B_v={B_v!r}, b_ii={b_ii!r}")
    k_m, T_m = drive_constants(R_a, K_t, K_B, J_m, B_v, gear, b_ii, G_v=G_v, friction=friction)
    return Drive(float(k_m), float(T_m))


@dataclass(frozen=True)
class Prediction:
    """Continuous-time predictions of a design on its linear drive.

    Transfer functions as (num, den) in descending powers of s:
    ``ref_to_pos`` is Theta/Theta_d with the decentralized feedforward OFF
    (regulation form, Theta/Theta_r of docs/theory.md), ``dist_to_pos`` Theta/V_d with
    V_d = (R_a/k_t) d the disturbance voltage.

    Parameters
    ----------
    poles : numpy.ndarray
        Closed-loop poles [rad/s].
    ref_to_pos : (numpy.ndarray, numpy.ndarray)
        (num, den) of Theta/Theta_d.
    dist_to_pos : (numpy.ndarray, numpy.ndarray)
        (num, den) of Theta/V_d [rad/V].
    X_R : float
        Disturbance rejection factor of the design.
    T_R : float
        Recovery-time estimate [s].
    bandwidth : float
        -3 dB frequency of ``ref_to_pos`` [rad/s] (:func:`bandwidth`; inf when not found).
    """

    poles: np.ndarray
    ref_to_pos: tuple[np.ndarray, np.ndarray]
    dist_to_pos: tuple[np.ndarray, np.ndarray]
    X_R: float
    T_R: float
    bandwidth: float          # -3 dB frequency of ref_to_pos [rad/s]

    def to_control(self) -> dict[str, Any]:
        """python-control TransferFunctions (requires ``pip install control``).

        Returns
        -------
        dict
            ``ref_to_pos`` and ``dist_to_pos`` as ``control.TransferFunction``.
        """
        from .linear import to_control
        return {"ref_to_pos": to_control(*self.ref_to_pos), "dist_to_pos": to_control(*self.dist_to_pos)}


def predict(g: Gains, drive: Drive | None = None) -> Prediction:
    """Closed-loop poles and transfer functions of the nested scheme ``g`` on the linear drive.

    docs/theory.md §2 (B6.10/B6.11), B6.14/B6.18, P20/P21, with the controller zeros kept (no cancellation
    assumed: T_V, T_A as designed).

    Parameters
    ----------
    g : Gains
        A design (any gains in the Gains form).
    drive : Drive or None
        The drive to predict on; None: ``g.drive``.

    Returns
    -------
    Prediction

    Raises
    ------
    DesignError
        When neither ``drive`` nor ``g.drive`` is given.
    """
    drv = drive or g.drive
    if drv is None:
        raise DesignError("a drive is given", "predict() needs the drive (k_m, T_m)")
    km, Tm = drv.k_m, drv.T_m
    M_num, M_den = np.array([km]), np.array([Tm, 1.0, 0.0])       # k_m / (s (1 + s T_m))
    if g.scheme == "scheme1":
        # open loop L = K_P k_TP (1 + s T_P)/s * M ;  Theta/Theta_d = L/(1+L) (k_TP folded)
        C_num, C_den = g.K_P * g.k_tp * np.array([g.T_P, 1.0]), np.array([1.0, 0.0])
        Lnum, Lden = np.polymul(C_num, M_num), np.polymul(C_den, M_den)
        char = np.polyadd(Lden, Lnum)
        ref = (Lnum, char)
        dist = (np.polymul(-M_num, C_den), char)
    elif g.scheme == "scheme2":
        # inner: K_V (1 + s T_V)/s on (u_P - k_TV s theta); outer K_P k_TP
        Cv_num, Cv_den = g.K_V * np.array([g.T_V, 1.0]), np.array([1.0, 0.0])
        # theta = M (Cv (K_P k_TP (r - theta) - k_TV s theta) - V_d)
        num_r = np.polymul(np.polymul(M_num, Cv_num), [g.K_P * g.k_tp])
        char = np.polyadd(np.polymul(M_den, Cv_den),
                          np.polymul(np.polymul(M_num, Cv_num), [g.k_tv, g.K_P * g.k_tp]))
        ref = (num_r, char)
        dist = (np.polymul(-M_num, Cv_den), char)
    else:
        Ca_num, Ca_den = g.K_A * np.array([g.T_A, 1.0]), np.array([1.0, 0.0])
        # u = Ca (K_V (K_P k_TP (r - th) - k_TV s th) - k_TA s^2 th)
        fb = np.array([g.k_ta, g.K_V * g.k_tv, g.K_V * g.K_P * g.k_tp])
        num_r = np.polymul(np.polymul(M_num, Ca_num), [g.K_V * g.K_P * g.k_tp])
        char = np.polyadd(np.polymul(M_den, Ca_den), np.polymul(np.polymul(M_num, Ca_num), fb))
        ref = (num_r, char)
        dist = (np.polymul(-M_num, Ca_den), char)
    p = np.roots(char)
    return Prediction(p, (np.trim_zeros(ref[0], "f"), ref[1]), (np.trim_zeros(dist[0], "f"), dist[1]),
                      g.X_R, g.T_R, bandwidth(ref[0], ref[1], p))


def bandwidth(num: np.ndarray, den: np.ndarray, poles: np.ndarray | None = None) -> float:
    """The -3 dB frequency of ``num(s)/den(s)``: the first ``w`` with ``|H(jw)| < |H(0)|/sqrt(2)``.

    The scan covers 1e-3 to 1e3 times the slowest and fastest pole magnitudes (a fixed range
    would floor a slow loop's bandwidth at its lower end), then bisects the crossing on log w
    to a relative 1e-9.

    Parameters
    ----------
    num, den : numpy.ndarray
        Coefficients in descending powers of s.
    poles : numpy.ndarray, optional
        The roots of ``den`` when already known [rad/s].

    Returns
    -------
    float
        The bandwidth [rad/s]; inf when ``|H|`` stays above the level over the scanned range.
    """
    pl = np.abs(np.roots(den) if poles is None else np.asarray(poles))
    pl = pl[pl > 0]
    if pl.size == 0:
        return float("inf")
    dc = abs(np.polyval(num, 0.0) / np.polyval(den, 0.0))
    level = dc / math.sqrt(2.0)

    def mag(w: np.ndarray | float) -> np.ndarray:
        return np.abs(np.polyval(num, 1j * np.asarray(w)) / np.polyval(den, 1j * np.asarray(w)))

    w = np.logspace(math.log10(pl.min()) - 3, math.log10(pl.max()) + 3, 4000)
    below = np.nonzero(mag(w) < level)[0]
    if not below.size:
        return float("inf")
    i = int(below[0])
    if i == 0:
        return float(w[0])
    lo, hi = math.log(w[i - 1]), math.log(w[i])
    while hi - lo > 1e-9:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mag(math.exp(mid)) >= level else (lo, mid)
    return math.exp(hi)


def max_omega_scheme1(drive: Drive, zeta: float) -> float:
    """Largest omega_n scheme 1 can place for this zeta: 1/(2 zeta T_m) (exclusive).

    Parameters
    ----------
    drive : Drive
        The drive (its T_m [s] matters).
    zeta : float
        Damping [-], > 0.

    Returns
    -------
    float
        The bound [rad/s].

    Raises
    ------
    DesignError
        When ``zeta`` is not > 0.
    """
    return 1.0 / (2.0 * _pos("zeta", zeta) * drive.T_m)


__all__ = ["Drive", "Gains", "DesignError", "Prediction", "design", "predict", "drive_from_motor",
           "max_omega_scheme1", "Limit"]
