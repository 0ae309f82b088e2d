"""Antagonistic variable-stiffness joint (docs/theory.md §9, the soft-robots lecture [S]): a single-joint test bench.

    I q̈ + F_v q̇ + m g l sin q = τ_s1 + τ_s2 + τ_ext
    J_i θ̈_i + N_i θ̇_i + τ_si = τ_mi          (i = 1, 2; the seed's J θ̈ + N θ̇ + f_i = τ_i)

τ_si is the torque spring i exerts on the link (its reaction −τ_si acts on motor unit i;
an earlier digest printed the motor equation with ``− τ_si``; the source's own form has ``+ f_i``,
which is what energy conservation requires).  θ_i are gearbox-output positions; each
motor unit is a DC drive (:class:`~firmware_sim.drives.DriveParams` with 2 entries), so
the rig servos the two motors (``n_joints = 2``, ``motor_state() = (n θ, n θ̇)``).

Spring laws (deflection ``x_i = q − θ_i``):

* :class:`SinhSpring` (qbmove Advanced): ``τ_si = −k sinh(a x_i)``, potential
  ``(k/a)(cosh(a x_i) − 1)``; references θ1 = q̄ + p, θ2 = q̄ − p.
* :class:`ExpSpring` (the seed): ``τ_s1 = −α(e^{β(x_1 + η q̇)} − 1)``,
  ``τ_s2 = +α(e^{β(−x_2 − η q̇)} − 1)``; potentials (η = 0)
  ``(α/β)(e^{β x_1} − 1) − α x_1`` and ``(α/β)(e^{−β x_2} − 1) + α x_2``;
  references θ1 = q̄ − p, θ2 = q̄ + p.

The deflection limit ``|q − θ_i| <= defl_max`` is a mechanical stop the model does not
include: the plant records the largest deflection per scenario and warns once when it is
exceeded (never clipped), like the arm's joint limits.  The static external torque at
``q = q̄ + x`` is ``A(p) sinh(c x)`` for both laws (:meth:`SinhSpring.load_torque`).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .drives import DriveParams
from .elastic import RK4_OSC_LIMIT, as_batch, drive_input, drive_output_torque, rk4_zoh
from .plant import PlantLimitWarning, validate_substeps

__all__ = ["SinhSpring", "ExpSpring", "VsaJointPlant", "VsaDeflectionWarning", "vsa_bench_drives", "bench_summary",
           "BENCH_LINK_INERTIA", "QBMOVE_K", "QBMOVE_A", "QBMOVE_DEFL_MAX"]

#: qbmove Advanced spring law (per motor unit), as published with a public simulation plugin.
QBMOVE_K = 0.0222        # N·m
QBMOVE_A = 6.7328        # 1/rad
QBMOVE_DEFL_MAX = 0.8    # rad
#: test-bench link inertia about the joint axis (kg·m²), docs/decisions.md "Soft joints".
BENCH_LINK_INERTIA = 3.75e-3
#: the seed's exponential law on the bench: α = QBMOVE_K, β = QBMOVE_A, η (s), decisions.md.
EXP_ETA = 0.01


class VsaDeflectionWarning(PlantLimitWarning):
    """A spring deflection |q − θ_i| exceeded the spring's travel (never clipped)."""


def _column(value: ArrayLike | None, batch: int, what: str) -> NDArray:
    """(batch,) float copy of a scalar or (batch,) value; zeros for None."""
    if value is None:
        return np.zeros(batch)
    return as_batch(np.reshape(np.asarray(value, float), (-1, 1)), batch, 1, what)[:, 0]


def _positive(name: str, value: float) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")


@dataclass(frozen=True)
class SinhSpring:
    """Bidirectional springs ``τ_si = −k sinh(a (q − θ_i))``; k [N·m], a [1/rad], defl_max [rad]."""

    k: float = QBMOVE_K
    a: float = QBMOVE_A
    defl_max: float = QBMOVE_DEFL_MAX

    def __post_init__(self) -> None:
        for name in ("k", "a", "defl_max"):
            _positive(name, getattr(self, name))

    law = "sinh"

    def torques(self, q: NDArray, qd: NDArray, th1: NDArray, th2: NDArray) -> tuple[NDArray, NDArray]:
        """Torques (τ_s1, τ_s2) the springs exert on the link [N·m]."""
        return -self.k * np.sinh(self.a * (q - th1)), -self.k * np.sinh(self.a * (q - th2))

    def local_stiffness(self, q: NDArray, qd: NDArray, th1: NDArray, th2: NDArray) -> NDArray:
        """Actual stiffness ``−∂(τ_s1 + τ_s2)/∂q`` at the current state [N·m/rad]."""
        return self.k * self.a * (np.cosh(self.a * (q - th1)) + np.cosh(self.a * (q - th2)))

    def potential(self, q: NDArray, th1: NDArray, th2: NDArray) -> NDArray:
        """Spring potential energy of both springs [J]."""
        c = self.k / self.a
        return c * (np.cosh(self.a * (q - th1)) - 1.0) + c * (np.cosh(self.a * (q - th2)) - 1.0)

    def references(self, qbar: ArrayLike, p: ArrayLike) -> tuple[NDArray, NDArray]:
        """Motor references (θ1, θ2) [rad] for equilibrium qbar and preset p [rad]."""
        qb, pp = np.asarray(qbar, float), np.asarray(p, float)
        return qb + pp, qb - pp

    def growth(self, p: ArrayLike) -> NDArray:
        """A(p) [N·m] of the static load torque A(p) sinh(a x)."""
        return 2.0 * self.k * np.cosh(self.a * np.asarray(p, float))

    def stiffness(self, p: ArrayLike) -> NDArray:
        """Closed-form stiffness at equilibrium, ``2 k a cosh(a p)`` [N·m/rad]."""
        return self.a * self.growth(p)

    def load_torque(self, x: ArrayLike, p: ArrayLike) -> NDArray:
        """Static external torque holding the link at q̄ + x [N·m] (η q̇ = 0)."""
        return self.growth(p) * np.sinh(self.a * np.asarray(x, float))


@dataclass(frozen=True)
class ExpSpring(SinhSpring):
    """The seed's one-sided exponential springs; α [N·m], β [1/rad], η [s], defl_max [rad].

    ``k``/``a`` of the base class are α/β (the C block's ``k``/``a``)."""

    eta: float = EXP_ETA

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (np.isfinite(self.eta) and self.eta >= 0):
            raise ValueError(f"eta must be finite and >= 0, got {self.eta!r}")

    law = "exp"

    def torques(self, q: NDArray, qd: NDArray, th1: NDArray, th2: NDArray) -> tuple[NDArray, NDArray]:
        """Torques (τ_s1, τ_s2) the springs exert on the link [N·m]."""
        s = self.eta * qd
        t1 = -self.k * (np.exp(self.a * (q - th1 + s)) - 1.0)
        t2 = self.k * (np.exp(self.a * (th2 - q - s)) - 1.0)
        return t1, t2

    def local_stiffness(self, q: NDArray, qd: NDArray, th1: NDArray, th2: NDArray) -> NDArray:
        """Actual stiffness ``−∂(τ_s1 + τ_s2)/∂q`` at the current state [N·m/rad]."""
        s = self.eta * qd
        return self.k * self.a * (np.exp(self.a * (q - th1 + s)) + np.exp(self.a * (th2 - q - s)))

    def potential(self, q: NDArray, th1: NDArray, th2: NDArray) -> NDArray:
        """Spring potential energy of both springs (η = 0) [J]."""
        x1, x2 = q - th1, th2 - q
        c = self.k / self.a
        return c * (np.exp(self.a * x1) - 1.0) - self.k * x1 + c * (np.exp(self.a * x2) - 1.0) - self.k * x2

    def references(self, qbar: ArrayLike, p: ArrayLike) -> tuple[NDArray, NDArray]:
        """Motor references (θ1, θ2) [rad] for equilibrium qbar and preset p [rad]."""
        qb, pp = np.asarray(qbar, float), np.asarray(p, float)
        return qb - pp, qb + pp

    def growth(self, p: ArrayLike) -> NDArray:
        """A(p) [N·m] of the static load torque A(p) sinh(a x)."""
        return 2.0 * self.k * np.exp(self.a * np.asarray(p, float))


def vsa_bench_drives(**overrides: object) -> DriveParams:
    """The two motor units of the bench (docs/decisions.md "Soft joints"): small DC motors,
    gear 100, 12 V supply."""
    params: dict[str, object] = dict(R_a=4.0, K_t=0.0145, K_B=0.0145, J_m=1.0e-6, B_v=1.0e-6,
                                     gear=(100.0, 100.0), v_supply=12.0)
    params.update(overrides)
    return DriveParams(**params)  # type: ignore[arg-type]


class VsaJointPlant:
    """Batched single VSA joint: link + two spring/motor units (module docstring).

    spring: :class:`SinhSpring` or :class:`ExpSpring`.  drives: two units, or ``None``
    (motor torque input, then ``motor_inertia`` [kg·m²] per unit is required).
    link_inertia I [kg·m²] > 0, link_viscous F_v [N·m·s/rad] >= 0, gravity_torque m g l
    [N·m] >= 0 (pendulum, q = 0 hanging), ``q0`` (B,) / scalar, ``theta0`` (2,) or (B, 2)
    (default: both at q0, i.e. preset 0 at equilibrium).  ``external_torque`` (B,) [N·m]
    is a persistent load applied in every step (the rig calls ``step(v, d)`` only).
    """

    def __init__(self, spring: SinhSpring, drives: DriveParams | None,
                 link_inertia: float = BENCH_LINK_INERTIA, link_viscous: float = 0.0,
                 gravity_torque: float = 0.0, motor_inertia: ArrayLike | None = None,
                 batch: int = 1, dt_control: float = 0.001, substep: float = 0.00025,
                 q0: ArrayLike | None = None, qd0: ArrayLike | None = None,
                 theta0: ArrayLike | None = None, thetad0: ArrayLike | None = None,
                 warn_limits: bool = True) -> None:
        _positive("link_inertia", link_inertia)
        for name, val in (("link_viscous", link_viscous), ("gravity_torque", gravity_torque)):
            if not (np.isfinite(val) and val >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {val!r}")
        if drives is not None and drives.n != 2:
            raise ValueError(f"a VSA joint has 2 motor units, drives have {drives.n}")
        if int(batch) != batch or batch < 1:
            raise ValueError(f"batch must be a positive integer, got {batch!r}")
        if drives is not None:
            self.J = np.asarray(drives.reflected_inertia, float)
        elif motor_inertia is not None:
            self.J = np.broadcast_to(np.asarray(motor_inertia, float), (2,)).copy()
            if np.any(~(self.J > 0)) or not np.all(np.isfinite(self.J)):
                raise ValueError(f"motor_inertia must be finite and > 0, got {motor_inertia!r}")
        else:
            raise ValueError("motor_inertia is required when drives is None")
        self.spring, self.drives = spring, drives
        self.I, self.Fv, self.mgl = float(link_inertia), float(link_viscous), float(gravity_torque)
        self.batch, self.n_joints = int(batch), 2
        self.dt_control, self.substep = float(dt_control), float(substep)
        self._k = validate_substeps(self.dt_control, self.substep)
        self.warn_limits = warn_limits
        self.external_torque: NDArray | None = None
        self.reset(q0, qd0, theta0, thetad0)

    def reset(self, q0: ArrayLike | None = None, qd0: ArrayLike | None = None,
              theta0: ArrayLike | None = None, thetad0: ArrayLike | None = None) -> None:
        """Set the state, time 0 (θ default: both motors at q0, preset 0)."""
        B = self.batch
        self.q = _column(q0, B, "q0")
        self.qd = _column(qd0, B, "qd0")
        self.theta = (np.repeat(self.q[:, None], 2, axis=1) if theta0 is None
                      else as_batch(theta0, B, 2, "theta0"))
        self.thetad = as_batch(thetad0, B, 2, "thetad0")
        self.current = np.zeros((B, 2))
        self.t = 0.0
        self.max_deflection = np.abs(self.q[:, None] - self.theta)
        self._warned = False
        self._check_stability()

    def _check_stability(self) -> None:
        """Largest local spring slope (at the deflection limit) against RK4's oscillation limit."""
        sp = self.spring
        slope = sp.k * sp.a * np.cosh(sp.a * sp.defl_max) if sp.law == "sinh" else sp.k * sp.a * np.exp(sp.a * sp.defl_max)
        omega = float(np.sqrt(2.0 * slope / self.I + slope / float(self.J.min())))
        if omega * self.substep >= RK4_OSC_LIMIT:
            raise ValueError(f"substep = {self.substep} s too large for the stiffest spring mode "
                             f"({omega:.4g} rad/s): needs substep < {RK4_OSC_LIMIT / omega:.3g} s")

    # ------------------------------------------------------------------ dynamics
    def _rhs(self, drive_in: NDArray, ext: NDArray, load: NDArray) -> Callable[..., tuple[NDArray, ...]]:
        sp, drives, J = self.spring, self.drives, self.J

        def f(q: NDArray, qd: NDArray, th: NDArray, thd: NDArray, cur: NDArray) -> tuple[NDArray, ...]:
            t1, t2 = sp.torques(q, qd, th[:, 0], th[:, 1])
            ts = np.stack((t1, t2), axis=-1)
            qdd = (t1 + t2 + ext - self.Fv * qd - self.mgl * np.sin(q)) / self.I
            tau_m, _, di = drive_output_torque(drives, drive_in, thd, cur)
            return qd, qdd, thd, (tau_m + load - ts) / J, di

        return f

    def step(self, u: ArrayLike, d: ArrayLike | None = None, *, tau_ext: ArrayLike | None = None) -> tuple[NDArray, NDArray]:
        """One control period, ``u`` (2,) or (B, 2) held (voltage / current / torque);
        ``d`` motor-shaft load torques [N·m] (opposing); ``tau_ext`` (B,) link torque [N·m]
        added to ``external_torque``.  Returns copies of the link ``(q, q̇)``, each (B,)."""
        B = self.batch
        drive_in = drive_input(self.drives, as_batch(u, B, 2, "u"))
        ext = _column(self.external_torque, B, "external_torque") + _column(tau_ext, B, "tau_ext")
        gear = 1.0 if self.drives is None else self.drives.gear
        load = -gear * as_batch(d, B, 2, "d")
        h = self.dt_control / self._k
        state = (self.q, self.qd, self.theta, self.thetad, self.current)
        q, qd, th, thd, cur = rk4_zoh(self._rhs(drive_in, ext, load), state, self._k, h)
        self.q, self.qd, self.theta, self.thetad = q, qd, th, thd
        if self.drives is not None and self.drives.inductive:
            self.current = cur
        self.t += h * self._k
        self.max_deflection = np.maximum(self.max_deflection, np.abs(self.q[:, None] - self.theta))
        if self.warn_limits and not self._warned and np.any(self.max_deflection > self.spring.defl_max):
            self._warned = True
            warnings.warn(f"t={self.t:.4f} s: spring deflection {self.max_deflection.max():.4g} rad beyond "
                          f"defl_max = {self.spring.defl_max} rad (not clipped)", VsaDeflectionWarning, stacklevel=2)
        return self.q.copy(), self.qd.copy()

    # ------------------------------------------------------------------ outputs
    def motor_state(self) -> tuple[NDArray, NDArray]:
        """Motor-shaft ``(n θ_i, n θ̇_i)``, each (B, 2): the rig's sensor interface."""
        gear = 1.0 if self.drives is None else self.drives.gear
        return gear * self.theta, gear * self.thetad

    def spring_torques(self) -> NDArray:
        """(B, 2) torques the springs exert on the link [N·m]."""
        return np.stack(self.spring.torques(self.q, self.qd, self.theta[:, 0], self.theta[:, 1]), axis=-1)

    def energy(self) -> NDArray:
        """Link kinetic + gravity + rotor kinetic + spring potential energy (B,) [J]."""
        kin = 0.5 * self.I * self.qd**2 + 0.5 * np.sum(self.J * self.thetad**2, axis=-1)
        grav = self.mgl * (1.0 - np.cos(self.q))
        return kin + grav + self.spring.potential(self.q, self.theta[:, 0], self.theta[:, 1])


def bench_summary(link_inertia: float = BENCH_LINK_INERTIA) -> dict[str, float]:
    """The bench's derived numbers quoted in docs/decisions.md (``python -c "from
    firmware_sim.vsa import bench_summary; print(bench_summary())"``)."""
    d = vsa_bench_drives()
    out = {"stall_torque_Nm": float(d.v_supply[0] / d.R_a[0] * d.K_t[0] * d.gear[0]),
           "no_load_speed_rad_s": float(d.v_supply[0] / d.K_B[0] / d.gear[0]),
           "reflected_inertia": float(d.reflected_inertia[0])}
    sinh = SinhSpring()
    out["max_spring_torque_Nm"] = float(sinh.k * np.sinh(sinh.a * sinh.defl_max))
    for name, sp in (("sinh", sinh), ("exp", ExpSpring())):
        lo, hi = float(sp.stiffness(0.0)), float(sp.a * sp.growth(sp.defl_max))
        out[f"{name}_sigma_min"], out[f"{name}_sigma_max"] = lo, hi
        out[f"{name}_omega_a_min"] = float(np.sqrt(lo / link_inertia))
        out[f"{name}_omega_a_max"] = float(np.sqrt(hi / link_inertia))
    eta = ExpSpring().eta
    out["exp_zeta_min"] = eta * out["exp_omega_a_min"] / 2
    out["exp_zeta_max"] = eta * out["exp_omega_a_max"] / 2
    return out
