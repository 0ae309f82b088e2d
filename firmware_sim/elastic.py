"""Series-elastic joints (Spong's model, docs/theory.md §9, the soft-robots lecture [S]) and the reduced model.

Full model, any joint of a :class:`~firmware_sim.arm.SerialArm` elastic (the others rigid)::

    B(q) q̈ + C(q, q̇) q̇ + F_v q̇ + g(q) = K (θ − q) + D (θ̇ − q̇) + τ_ext     (elastic joints)
    J θ̈ + N θ̇ + K (θ − q) + D (θ̇ − q̇) = τ_m                              (their motor units)

θ is the motor-gearbox OUTPUT position (link side of the gear, rad or m), ``J = n² J_m``
and ``τ_m`` is the project's DC drive (:class:`~firmware_sim.drives.DriveParams`: voltage
or current control, back-EMF, viscous and Coulomb friction, optional inductance) acting on
θ̇ instead of q̇.  A rigid joint is the drive of :class:`~firmware_sim.plant.ManipulatorPlant`:
its rotor inertia joins the diagonal of B(q) and the drive torque acts on q directly.
The rig servos the MOTOR: ``motor_state()`` returns ``n θ`` (elastic) or ``n q`` (rigid).

Reduced model (motor loop fast enough to neglect, the seed's ``u`` as the input)::

    B(q) q̈ + C q̇ + F_v q̇ + g(q) = K (u − q) + D (u̇ − q̇)

:func:`reduction_check` gives the analytic criterion (motor-loop bandwidth against the
link anti-resonance ``√(K/B)``); :func:`reduction_error` measures the reduction on
simulations (full model with a motor position loop of a given bandwidth vs reduced model).

Both plants integrate B scenarios at once, classical RK4 with the inputs held over
``dt_control`` (ZOH), ``dt_control / substep`` steps, like ``ManipulatorPlant``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .arm import SerialArm
from .drives import DriveParams
from .plant import validate_substeps
from .stanford import closed_form_dynamics

__all__ = [
    "ElasticParams", "ElasticJointPlant", "ReducedElasticPlant", "as_batch", "rk4_zoh",
    "drive_output_torque", "reduction_check", "reduction_error", "RK4_OSC_LIMIT",
    "STANFORD_JOINT_STIFFNESS", "STANFORD_PRISMATIC_STIFFNESS", "stanford_elastic_params",
]

#: RK4 is stable for an undamped oscillation while ``ω h < 2√2``; the plants refuse
#: ``ω h >= RK4_OSC_LIMIT`` (some margin, and accuracy is poor long before).
RK4_OSC_LIMIT = 2.5
#: Stanford arm, elastic joints 1 and 2 (N·m/rad) -- see docs/decisions.md "Soft joints".
STANFORD_JOINT_STIFFNESS = (1.0e4, 1.0e4)
#: optional linear spring of the prismatic joint (N/m) -- see docs/decisions.md.
STANFORD_PRISMATIC_STIFFNESS = 1.0e5


def as_batch(value: ArrayLike | None, batch: int, n: int, what: str) -> NDArray:
    """(batch, n) float copy of ``value`` (shape (n,) broadcast, or (batch, n)); zeros for None."""
    if value is None:
        return np.zeros((batch, n))
    arr = np.asarray(value, float)
    if arr.shape == (n,) or arr.shape == ():
        arr = np.broadcast_to(arr, (batch, n))
    if arr.shape != (batch, n):
        raise ValueError(f"{what} must have shape ({n},) or ({batch}, {n}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite, got {arr!r}")
    return np.array(arr, dtype=float)


def rk4_zoh(f: Callable[..., tuple[NDArray, ...]], state: tuple[NDArray, ...], k: int,
            h: float) -> tuple[NDArray, ...]:
    """``k`` classical RK4 steps of ``ẋ = f(*x)`` (inputs held by ``f``'s closure)."""
    x = state
    for _ in range(k):
        k1 = f(*x)
        k2 = f(*(xi + 0.5 * h * di for xi, di in zip(x, k1)))
        k3 = f(*(xi + 0.5 * h * di for xi, di in zip(x, k2)))
        k4 = f(*(xi + h * di for xi, di in zip(x, k3)))
        x = tuple(xi + (h / 6.0) * (a + 2.0 * b + 2.0 * c + d)
                  for xi, a, b, c, d in zip(x, k1, k2, k3, k4))
    return x


def drive_input(drives: DriveParams | None, u: NDArray) -> NDArray:
    """Amplifier output: armature voltage or commanded current (or ``u`` without drives)."""
    if drives is None:
        return u
    return drives.commanded_current(u) if drives.control == "current" else drives.armature_voltage(u)


def drive_output_torque(drives: DriveParams | None, drive_in: NDArray, w: NDArray,
                        current: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Torque at the gearbox output driven at speed ``w``: ``(τ_m, i, di/dt)``.

    ``τ_m = n K_t i − n² B_v w − n F_c tanh(n w/ω_c)``; ``i`` from the amplifier (current
    control), ``(v − K_B n w)/R_a`` (voltage, L_a = 0) or the state ``current`` (L_a > 0).
    Without drives ``drive_in`` is the torque itself."""
    zero = np.zeros_like(w)
    if drives is None:
        return drive_in, zero, zero
    di = zero
    if drives.control == "current":
        cur = drive_in
    elif drives.inductive:
        cur = current
        di = drives.current_rate(drive_in, current, w)
    else:
        cur = drives.current_quasi_static(drive_in, w)
    return drives.motor_joint_torque(cur) - drives.friction_torque(w), cur, di


def _vector(value: ArrayLike, n: int, what: str) -> NDArray:
    arr = np.asarray(value, float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.size not in (1, n)):
        raise ValueError(f"{what} must be a scalar or have {n} entries, got {arr!r}")
    out = np.broadcast_to(arr.reshape(-1) if arr.ndim else arr, (n,)).copy()
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class ElasticParams:
    """Joint elasticity, per joint (scalars broadcast to ``n``).

    stiffness: K [N·m/rad, N/m for a prismatic joint], > 0; ``inf`` = rigid joint.
    damping: spring damping D [N·m·s/rad | N·s/m], finite >= 0 (0 on rigid joints).
    link_viscous: link-side viscous friction F_v [N·m·s/rad | N·s/m], finite >= 0.
    motor_inertia: J = n² J_m [kg·m² | kg] of the elastic joints' motor units, used only
        when the plant has no drives (``drives=None``, torque input); > 0 there.
    """

    stiffness: ArrayLike
    damping: ArrayLike = 0.0
    link_viscous: ArrayLike = 0.0
    motor_inertia: ArrayLike | None = None
    n: int = 0

    def __post_init__(self) -> None:
        n = self.n or int(np.size(self.stiffness))
        object.__setattr__(self, "n", n)
        for name in ("stiffness", "damping", "link_viscous"):
            object.__setattr__(self, name, _vector(getattr(self, name), n, name))
        if np.any(~(self.stiffness > 0)):
            raise ValueError(f"stiffness must be > 0 (inf = rigid), got {self.stiffness!r}")
        for name in ("damping", "link_viscous"):
            arr = getattr(self, name)
            if np.any(~(arr >= 0)) or not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite and >= 0, got {arr!r}")
        if np.any(self.damping[~self.elastic] != 0):
            raise ValueError(f"damping must be 0 on rigid joints, got {self.damping!r}")
        if self.motor_inertia is not None:
            mi = _vector(self.motor_inertia, n, "motor_inertia")
            if np.any(~(mi[self.elastic] > 0)) or not np.all(np.isfinite(mi)):
                raise ValueError(f"motor_inertia must be finite and > 0 on elastic joints, got {mi!r}")
            object.__setattr__(self, "motor_inertia", mi)

    @property
    def elastic(self) -> NDArray:
        """Boolean mask (n,) of the elastic joints."""
        return np.isfinite(self.stiffness)


def stanford_elastic_params(prismatic_spring: bool = False, damping: float = 0.0) -> ElasticParams:
    """Stanford arm with elastic joints 1 and 2 (and optionally a linear spring on joint 3)."""
    k3 = STANFORD_PRISMATIC_STIFFNESS if prismatic_spring else np.inf
    damp = (damping, damping, damping if prismatic_spring else 0.0)
    return ElasticParams(stiffness=STANFORD_JOINT_STIFFNESS + (k3,), damping=damp)


class _ArmTerms:
    """B(q) and h = C q̇ + g, closed form for the Stanford structure, RNE otherwise."""

    def __init__(self, arm: SerialArm) -> None:
        self.arm = arm
        self._cf = closed_form_dynamics(arm)

    def __call__(self, q: NDArray, qd: NDArray) -> tuple[NDArray, NDArray]:
        return (self._cf if self._cf is not None else self.arm).dynamics_terms(q, qd)


class ElasticJointPlant:
    """Batched arm with series-elastic joints + DC drives (module docstring).

    Parameters as :class:`~firmware_sim.plant.ManipulatorPlant`, plus ``elastic`` and the
    initial motor state ``theta0``/``thetad0`` ((n_e,) or (B, n_e), elastic joints only;
    default: at rest with the static spring deflection, ``θ = q + K⁻¹ g(q)``).
    """

    def __init__(self, arm: SerialArm, drives: DriveParams | None, elastic: ElasticParams,
                 batch: int = 1, dt_control: float = 0.01, substep: float = 0.0025,
                 q0: ArrayLike | None = None, qd0: ArrayLike | None = None,
                 theta0: ArrayLike | None = None, thetad0: ArrayLike | None = None) -> None:
        if elastic.n != arm.n:
            raise ValueError(f"elastic parameters have {elastic.n} joints but the arm has {arm.n}")
        if drives is not None and drives.n != arm.n:
            raise ValueError(f"drives have {drives.n} joints but the arm has {arm.n}")
        if int(batch) != batch or batch < 1:
            raise ValueError(f"batch must be a positive integer, got {batch!r}")
        self.arm, self.drives, self.params = arm, drives, elastic
        self.n = self.n_joints = arm.n
        self.batch = int(batch)
        self.dt_control, self.substep = float(dt_control), float(substep)
        self._k = validate_substeps(self.dt_control, self.substep)
        self.e = elastic.elastic
        self.ne = int(self.e.sum())
        if drives is not None:
            inertia = drives.reflected_inertia
        elif elastic.motor_inertia is not None:
            inertia = np.where(self.e, elastic.motor_inertia, 0.0)
        elif self.ne:
            raise ValueError("motor_inertia is required in ElasticParams when drives is None")
        else:
            inertia = np.zeros(arm.n)
        self.J = np.asarray(inertia, float)[self.e]               # motor units of elastic joints
        self._rigid_inertia = np.where(self.e, 0.0, inertia)      # joins B(q) on rigid joints
        self.K = elastic.stiffness[self.e]
        self.D = elastic.damping[self.e]
        self.Fv = elastic.link_viscous
        self._terms = _ArmTerms(arm)
        self.external_torque: NDArray | None = None   # persistent τ_ext (B, n), e.g. a static load
        self.reset(q0, qd0, theta0, thetad0)

    # ------------------------------------------------------------------ state
    def reset(self, q0: ArrayLike | None = None, qd0: ArrayLike | None = None,
              theta0: ArrayLike | None = None, thetad0: ArrayLike | None = None,
              current0: ArrayLike | None = None) -> None:
        """Set the state, time 0 (θ default: static deflection ``q + K⁻¹ g(q)``)."""
        B, n, ne = self.batch, self.n, self.ne
        self.q = as_batch(q0, B, n, "q0")
        self.qd = as_batch(qd0, B, n, "qd0")
        if theta0 is None:
            self.theta = self.q[:, self.e] + self.arm.gravity(self.q)[:, self.e] / self.K
        else:
            self.theta = as_batch(theta0, B, ne, "theta0")
        self.thetad = as_batch(thetad0, B, ne, "thetad0")
        self.current = as_batch(current0, B, n, "current0")
        self._last_input = np.zeros((B, n))
        self.t = 0.0
        self._check_stability()

    def _check_stability(self) -> None:
        if not self.ne:
            return
        b_ii = np.diagonal(self.arm.mass_matrix(self.q), axis1=-2, axis2=-1)[:, self.e].min(axis=0)
        omega = np.sqrt(self.K * (1.0 / self.J + 1.0 / b_ii))
        worst = int(np.argmax(omega))
        if omega[worst] * self.substep >= RK4_OSC_LIMIT:
            j = int(np.flatnonzero(self.e)[worst])
            raise ValueError(
                f"stiffness[{j}] = {self.K[worst]!r}: the joint resonance {omega[worst]:.4g} rad/s needs "
                f"substep < {RK4_OSC_LIMIT / omega[worst]:.3g} s (got {self.substep} s)")

    def motor_positions(self) -> NDArray:
        """Gearbox-output positions (B, n): θ on elastic joints, q on rigid ones."""
        out = self.q.copy()
        out[:, self.e] = self.theta
        return out

    def motor_speeds(self) -> NDArray:
        """Gearbox-output speeds (B, n): θ̇ on elastic joints, q̇ on rigid ones."""
        out = self.qd.copy()
        out[:, self.e] = self.thetad
        return out

    def motor_state(self) -> tuple[NDArray, NDArray]:
        """Motor-shaft ``(n θ, n θ̇)`` (rigid joints: ``n q``), each (B, n): the rig's sensors."""
        gear = 1.0 if self.drives is None else self.drives.gear
        return gear * self.motor_positions(), gear * self.motor_speeds()

    def spring_torque(self) -> NDArray:
        """Spring torque on the link ``K (θ − q) + D (θ̇ − q̇)`` (B, n_e) [N·m | N]."""
        e = self.e
        return self.K * (self.theta - self.q[:, e]) + self.D * (self.thetad - self.qd[:, e])

    # ------------------------------------------------------------------ dynamics
    def _derivatives(self, drive_in: NDArray, ext_link: NDArray,
                     ext_motor: NDArray) -> Callable[..., tuple[NDArray, ...]]:
        e, drives = self.e, self.drives
        rigid_inertia = np.diag(self._rigid_inertia)

        def f(q: NDArray, qd: NDArray, th: NDArray, thd: NDArray, cur: NDArray) -> tuple[NDArray, ...]:
            w = qd.copy()
            w[:, e] = thd
            tau_m, _, di = drive_output_torque(drives, drive_in, w, cur)
            tau_m = tau_m + ext_motor
            spring = self.K * (th - q[:, e]) + self.D * (thd - qd[:, e])
            mass, bias = self._terms(q, qd)
            tau = np.where(e, 0.0, tau_m) - self.Fv * qd - bias + ext_link
            tau[:, e] += spring
            qdd = np.linalg.solve(mass + rigid_inertia, tau[..., None])[..., 0]
            thdd = (tau_m[:, e] - spring) / self.J
            return qd, qdd, thd, thdd, di

        return f

    def step(self, u: ArrayLike, d: ArrayLike | None = None, *, tau_ext: ArrayLike | None = None) -> tuple[NDArray, NDArray]:
        """One control period with ``u`` held (ZOH); the rig's ``step(v, d)``.

        ``u``: control voltage / current command / motor torque (no drives), (n,) or (B, n).
        ``d``: load torque at the motor shafts [N·m], opposing (enters as ``−n d`` at the
        gearbox output).  ``tau_ext``: external link-side torque [N·m | N], aiding, added to
        ``self.external_torque``.  Returns copies of the link ``(q, q̇)``."""
        B, n = self.batch, self.n
        drive_in = drive_input(self.drives, as_batch(u, B, n, "u"))
        self._last_input = drive_in
        ext = as_batch(self.external_torque, B, n, "external_torque")
        if tau_ext is not None:
            ext = ext + as_batch(tau_ext, B, n, "tau_ext")
        gear = 1.0 if self.drives is None else self.drives.gear
        load = -gear * as_batch(d, B, n, "d")
        h = self.dt_control / self._k
        state = (self.q, self.qd, self.theta, self.thetad, self.current)
        q, qd, th, thd, cur = rk4_zoh(self._derivatives(drive_in, ext, load), state, self._k, h)
        self.q, self.qd, self.theta, self.thetad = q, qd, th, thd
        if self.drives is not None and self.drives.inductive:
            self.current = cur
        self.t += h * self._k
        return self.q.copy(), self.qd.copy()

    # ------------------------------------------------------------------ outputs
    def energy(self) -> NDArray:
        """Total mechanical energy (B,): link kinetic + gravity + rotor kinetic + spring."""
        e = self.e
        rigid = 0.5 * np.sum(self._rigid_inertia * self.qd**2, axis=-1)
        motors = 0.5 * np.sum(self.J * self.thetad**2, axis=-1)
        spring = 0.5 * np.sum(self.K * (self.theta - self.q[:, e]) ** 2, axis=-1)
        return (self.arm.kinetic_energy(self.q, self.qd) + self.arm.potential_energy(self.q)
                + rigid + motors + spring)


class ReducedElasticPlant:
    """The seed's reduced model: link dynamics driven by the motor positions ``u``.

    ``step(u, ud=None)``: ``u`` (B, n) is the gearbox-output position θ [rad | m] on elastic
    joints and the joint torque [N·m | N] on rigid ones; ``ud`` the optional motor speed
    (enters through the spring damping D).  Same ZOH/RK4 scheme as the full plant.
    """

    def __init__(self, arm: SerialArm, elastic: ElasticParams, batch: int = 1,
                 dt_control: float = 0.01, substep: float = 0.0025,
                 q0: ArrayLike | None = None, qd0: ArrayLike | None = None) -> None:
        if elastic.n != arm.n:
            raise ValueError(f"elastic parameters have {elastic.n} joints but the arm has {arm.n}")
        self.arm, self.params = arm, elastic
        self.n = self.n_joints = arm.n
        self.batch = int(batch)
        self.dt_control, self.substep = float(dt_control), float(substep)
        self._k = validate_substeps(self.dt_control, self.substep)
        self.e = elastic.elastic
        self._terms = _ArmTerms(arm)
        self.reset(q0, qd0)

    def reset(self, q0: ArrayLike | None = None, qd0: ArrayLike | None = None) -> None:
        """Set the link state, time 0."""
        self.q = as_batch(q0, self.batch, self.n, "q0")
        self.qd = as_batch(qd0, self.batch, self.n, "qd0")
        self.t = 0.0

    def step(self, u: ArrayLike, ud: ArrayLike | None = None) -> tuple[NDArray, NDArray]:
        """One control period with ``u`` (and ``ud``) held; returns copies of ``(q, q̇)``."""
        B, n, e = self.batch, self.n, self.e
        u_ = as_batch(u, B, n, "u")
        ud_ = as_batch(ud, B, n, "ud")
        K = np.where(e, self.params.stiffness, 0.0)
        D = self.params.damping
        Fv = self.params.link_viscous

        def f(q: NDArray, qd: NDArray) -> tuple[NDArray, NDArray]:
            mass, bias = self._terms(q, qd)
            tau = np.where(e, K * (u_ - q) + D * (ud_ - qd), u_) - Fv * qd - bias
            return qd, np.linalg.solve(mass, tau[..., None])[..., 0]

        h = self.dt_control / self._k
        self.q, self.qd = rk4_zoh(f, (self.q, self.qd), self._k, h)
        self.t += h * self._k
        return self.q.copy(), self.qd.copy()

    def energy(self, u: ArrayLike) -> NDArray:
        """Link kinetic + gravity + spring energy for motor positions ``u`` held fixed."""
        u_ = as_batch(u, self.batch, self.n, "u")
        e = self.e
        spring = 0.5 * np.sum(np.where(e, self.params.stiffness, 0.0) * np.where(e, u_ - self.q, 0.0) ** 2, axis=-1)
        return self.arm.kinetic_energy(self.q, self.qd) + self.arm.potential_energy(self.q) + spring


# ---------------------------------------------------------------------- reduction
#: the reduced model is declared valid when the motor-loop bandwidth is at least this
#: multiple of the link anti-resonance √(K/B): the smallest tested ratio whose step-converged
#: gap is within 2 % of the motion (10 ω_a: 1.04 %; 5 ω_a: 2.09 %) -- docs/decisions.md, measured
#: by tests/test_elastic.py::test_reduced_model_converges_to_full_as_the_motor_loop_gets_fast.
REDUCTION_RATIO = 10.0


def reduction_check(arm: SerialArm, q: ArrayLike, elastic: ElasticParams, motor_inertia: ArrayLike,
                    motor_bandwidth: ArrayLike, ratio: float = REDUCTION_RATIO) -> dict[str, NDArray]:
    """Analytic criterion for the reduced model, per joint at configuration ``q``.

    Returns ``omega_a = √(K/b_ii)`` (anti-resonance, rad/s), ``omega_r = omega_a √(1 + b_ii/J)``
    (resonance), ``ratio = motor_bandwidth / omega_a`` and ``holds = ratio >= ratio``
    (``nan``/False on rigid joints)."""
    b_ii = np.diagonal(arm.mass_matrix(np.asarray(q, float)), axis1=-2, axis2=-1)
    K = np.where(elastic.elastic, elastic.stiffness, np.nan)
    J = np.asarray(motor_inertia, float)
    wa = np.sqrt(K / b_ii)
    wr = wa * np.sqrt(1.0 + b_ii / J)
    r = np.asarray(motor_bandwidth, float) / wa
    return {"omega_a": wa, "omega_r": wr, "ratio": r, "holds": np.nan_to_num(r, nan=0.0) >= ratio}


def reduction_error(arm: SerialArm, elastic: ElasticParams, motor_bandwidths: Sequence[float],
                    u_of_t: Callable[[float], NDArray], duration: float, q0: ArrayLike,
                    step: float = 5e-4, zeta: float = 1.0,
                    ud_of_t: Callable[[float], NDArray] | None = None) -> NDArray:
    """Measured: max link-position difference ((B, n), one row per bandwidth) between
    the full model, its motor units held by a PD position loop of bandwidth ω_m
    (``τ = J(ω_m² (u − θ) − 2ζ ω_m θ̇)``, one sample per ``step``, torque input), and the
    reduced model ``K (u − q) + D (u̇ − q̇)`` driven by the same ``u(t)`` and ``u̇(t)``
    (``ud_of_t``; required when the spring damping D is not zero, since without u̇ the
    reduced model would run ``K (u − q) − D q̇``).  ``motor_bandwidths``: (B,) rad/s for
    every joint, or (B, n) per joint.  All joints must be elastic; ``motor_inertia`` must be
    set.  One scenario per bandwidth row, in one batch; the motor units start at ``u(0)``.
    Both models hold the inputs over ``step`` (ZOH), so the result depends on ``step``:
    halve it until the entries stop moving (``tests/test_elastic.py``)."""
    if ud_of_t is None and np.any(np.asarray(elastic.damping, float) != 0.0):
        raise ValueError("reduction_error needs ud_of_t (the motor speed u̇) when the spring damping is not zero")
    if not np.all(elastic.elastic):
        raise ValueError("reduction_error needs every joint elastic (stiffness finite)")
    if elastic.motor_inertia is None:
        raise ValueError("reduction_error needs ElasticParams.motor_inertia")
    w = np.asarray(motor_bandwidths, float)
    w = w[:, None] if w.ndim == 1 else w
    B = w.shape[0]
    full = ElasticJointPlant(arm, None, elastic, batch=B, dt_control=step, substep=step, q0=q0)
    red = ReducedElasticPlant(arm, elastic, batch=B, dt_control=step, substep=step, q0=q0)
    u0 = np.asarray(u_of_t(0.0), float)
    full.theta = np.broadcast_to(u0, full.theta.shape).copy()
    J = full.J
    worst = np.zeros((B, arm.n))
    for i in range(int(round(duration / step))):
        u = np.asarray(u_of_t(i * step), float)
        tau = J * (w**2 * (u - full.theta) - 2.0 * zeta * w * full.thetad)
        full.step(tau)
        ud = np.zeros(arm.n) if ud_of_t is None else np.asarray(ud_of_t(i * step), float)
        red.step(np.broadcast_to(u, (B, arm.n)), np.broadcast_to(ud, (B, arm.n)))
        worst = np.maximum(worst, np.abs(full.q - red.q))
    return worst
