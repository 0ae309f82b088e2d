"""Armature-controlled DC motors driving the joints through gears (docs/theory.md §1, thesis 2.1).

Per joint ``i`` (all parameters are arrays of shape (n,); motor-side quantities)::

    motor angle      θ_m = n q                 (n: gear ratio; rad/rad, or rad/m for a prismatic joint)
    armature         v_a = R_a i + L_a di/dt + K_B θ̇_m        (L_a = 0: inductance neglected)
    motor shaft      J_m θ̈_m + B_v θ̇_m + F_c σ(θ̇_m) = K_t i − τ_J / n
    joint side       τ_J = n K_t i − n² J_m q̈ − n² B_v q̇ − n F_c σ(n q̇)

so the arm sees the reflected rotor inertia ``n² J_m`` added to the diagonal of ``B(q)``
and the reflected viscous friction ``n² B_v``.  The gyroscopic coupling of the spinning
rotors is neglected (as in docs/theory.md §1 and the thesis).

* Coulomb friction (optional, default 0 — the thesis simulated viscous friction only) is
  regularised, ``σ(ω) = tanh(ω / ω_c)`` with ``coulomb_speed`` ``ω_c`` (motor rad/s), so the
  right-hand side stays smooth and fixed-step RK4 keeps its order; its slope
  ``n² F_c / ω_c`` is an extra viscous term for stability purposes (see
  :meth:`DriveParams.stiffness_rate`).
* Amplifier: voltage-controlled (default) ``v_a = sat_{±v_supply}(G_v v_c)``, or
  current-controlled ``i = sat_{±i_max}(G_i v_c)`` (docs/theory.md §1 last line: torque control).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["DriveParams", "mean_effective_inertia"]

_VECTOR_FIELDS = (
    "R_a", "K_t", "K_B", "J_m", "B_v", "gear", "L_a", "G_v", "v_supply", "G_i", "i_max", "coulomb", "coulomb_speed",
)


@dataclass(frozen=True)
class DriveParams:
    """Motor, gear and amplifier data of every joint (the full drive the plant simulates);
    scalars broadcast to the joint count of ``gear``.  :meth:`first_order` reduces it, at a link
    inertia, to the first-order :class:`~firmware_sim.linear_joint.LinearDrive` (k_m, T_m) that
    the gain design assumes.

    Parameters
    ----------
    R_a : array_like
        Armature resistance [Ohm], > 0.
    K_t : array_like
        Torque constant [N m/A], > 0.
    K_B : array_like
        Back-emf constant [V s/rad], > 0.
    J_m : array_like
        Rotor inertia [kg m^2], >= 0.
    B_v : array_like
        Motor-side viscous friction [N m s/rad], >= 0.
    gear : array_like
        Gear ratio n [-] (rad/m for a prismatic joint), > 0; its size is the joint count.
    L_a : array_like
        Armature inductance [H], >= 0 (0: neglected; zero for all joints or positive for all).
    G_v : array_like
        Voltage-amplifier gain [-], > 0.
    v_supply : array_like
        Supply limit of the armature voltage [V], > 0 (inf: none).
    control : {'voltage', 'current'}
        Amplifier kind.
    G_i : array_like
        Current-amplifier gain [A/V], > 0.
    i_max : array_like
        Current limit [A], > 0 (inf: none).
    coulomb : array_like
        Coulomb friction F_c [N m], motor side, >= 0.
    coulomb_speed : array_like
        Regularisation speed omega_c of the Coulomb term [rad/s, motor side], > 0.

    Raises
    ------
    ValueError
        Naming a parameter of the wrong shape or out of its range.
    """

    R_a: ArrayLike
    K_t: ArrayLike
    K_B: ArrayLike
    J_m: ArrayLike
    B_v: ArrayLike
    gear: ArrayLike
    L_a: ArrayLike = 0.0
    G_v: ArrayLike = 1.0
    v_supply: ArrayLike = np.inf
    control: Literal["voltage", "current"] = "voltage"
    G_i: ArrayLike = 1.0
    i_max: ArrayLike = np.inf
    coulomb: ArrayLike = 0.0
    coulomb_speed: ArrayLike = 1.0

    def __post_init__(self) -> None:
        n = int(np.size(self.gear))
        for name in _VECTOR_FIELDS:
            raw = np.asarray(getattr(self, name), dtype=float)
            if raw.ndim > 1 or (raw.ndim == 1 and raw.size not in (1, n)):
                raise ValueError(f"drive parameter {name} must be a scalar or have {n} entries, got {raw!r}")
            arr = np.broadcast_to(raw.reshape(-1) if raw.ndim else raw, (n,)).copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.control not in ("voltage", "current"):
            raise ValueError(f"control must be 'voltage' or 'current', got {self.control!r}")
        positive = ("R_a", "K_t", "K_B", "gear", "G_v", "v_supply", "G_i", "i_max", "coulomb_speed")
        for name in positive:
            arr = getattr(self, name)
            if np.any(~(arr > 0)):
                raise ValueError(f"drive parameter {name} must be > 0, got {arr!r}")
        for name in ("J_m", "B_v", "L_a", "coulomb"):
            arr = getattr(self, name)
            if np.any(~(arr >= 0)) or not np.all(np.isfinite(arr)):
                raise ValueError(f"drive parameter {name} must be finite and >= 0, got {arr!r}")
        if np.any(self.L_a > 0) and not np.all(self.L_a > 0):
            raise ValueError(f"L_a must be zero for all joints or positive for all joints, got {self.L_a!r}")

    # ------------------------------------------------------------------ basics
    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.gear.size)

    @property
    def inductive(self) -> bool:
        """True when the armature current is a state (L_a > 0, voltage control)."""
        return bool(self.control == "voltage" and np.all(self.L_a > 0))

    @property
    def reflected_inertia(self) -> NDArray:
        """``n² J_m`` (joint side), added to the diagonal of B(q)."""
        return self.gear**2 * self.J_m  # type: ignore[operator]

    @property
    def reflected_viscous(self) -> NDArray:
        """``n² B_v`` (joint side)."""
        return self.gear**2 * self.B_v  # type: ignore[operator]

    @property
    def back_emf_damping(self) -> NDArray:
        """Joint-side electrical damping ``n² K_t K_B / R_a`` of a voltage drive (L_a = 0)."""
        return self.gear**2 * self.K_t * self.K_B / self.R_a  # type: ignore[operator]

    # ------------------------------------------------------------------ electrical
    def armature_voltage(self, v_cmd: ArrayLike) -> NDArray:
        """``sat(G_v v_c)`` to ±v_supply.

        Parameters
        ----------
        v_cmd : array_like
            Command voltages v_c [V], (..., n).

        Returns
        -------
        numpy.ndarray
            Armature voltages [V].
        """
        v = self.G_v * np.asarray(v_cmd, float)
        return np.clip(v, -self.v_supply, self.v_supply)

    def commanded_current(self, v_cmd: ArrayLike) -> NDArray:
        """Current-controlled amplifier: ``sat(G_i v_c)`` to ±i_max.

        Parameters
        ----------
        v_cmd : array_like
            Command voltages v_c [V], (..., n).

        Returns
        -------
        numpy.ndarray
            Armature currents [A].
        """
        i = self.G_i * np.asarray(v_cmd, float)
        return np.clip(i, -self.i_max, self.i_max)

    def current_quasi_static(self, v_a: ArrayLike, qd: ArrayLike) -> NDArray:
        """Armature current with inductance neglected, ``(v_a − K_B n q̇) / R_a``.

        Parameters
        ----------
        v_a : array_like
            Armature voltages [V].
        qd : array_like
            Joint velocities [rad/s or m/s].

        Returns
        -------
        numpy.ndarray
            Currents [A].
        """
        return (np.asarray(v_a, float) - self.K_B * self.gear * np.asarray(qd, float)) / self.R_a

    def current_rate(self, v_a: ArrayLike, current: ArrayLike, qd: ArrayLike) -> NDArray:
        """``di/dt = (v_a − R_a i − K_B n q̇) / L_a`` (needs L_a > 0).

        Parameters
        ----------
        v_a : array_like
            Armature voltages [V].
        current : array_like
            Armature currents [A].
        qd : array_like
            Joint velocities [rad/s or m/s].

        Returns
        -------
        numpy.ndarray
            Current rates [A/s].

        Raises
        ------
        ValueError
            When some L_a is 0.
        """
        if not np.all(self.L_a > 0):
            raise ValueError(f"current_rate needs L_a > 0 for all joints, got {self.L_a!r}")
        return (np.asarray(v_a, float) - self.R_a * current - self.K_B * self.gear * qd) / self.L_a

    # ------------------------------------------------------------------ mechanical
    def motor_joint_torque(self, current: ArrayLike) -> NDArray:
        """Electromagnetic torque seen at the joint, ``n K_t i``.

        Parameters
        ----------
        current : array_like
            Armature currents [A].

        Returns
        -------
        numpy.ndarray
            Joint torques [N m] (force [N] for a prismatic joint).
        """
        return self.gear * self.K_t * np.asarray(current, float)

    def friction_torque(self, qd: ArrayLike) -> NDArray:
        """Joint-side friction ``n² B_v q̇ + n F_c tanh(n q̇ / ω_c)``.

        Parameters
        ----------
        qd : array_like
            Joint velocities [rad/s or m/s].

        Returns
        -------
        numpy.ndarray
            Friction torques [N m] (or forces [N]).
        """
        qd_ = np.asarray(qd, float)
        out = self.reflected_viscous * qd_
        if np.any(self.coulomb > 0):
            out = out + self.gear * self.coulomb * np.tanh(self.gear * qd_ / self.coulomb_speed)
        return out

    def stiffness_rate(self, joint_inertia: ArrayLike) -> NDArray:
        """Largest velocity-decay rate (1/s) per joint: ``(damping) / (total inertia)``.

        Fixed-step RK4 on ``ẋ = −λ x`` is stable for ``λ h < 2.785``; the plant checks this,
        and for ``L_a > 0`` also the electrical rate ``R_a / L_a``.

        Parameters
        ----------
        joint_inertia : array_like
            Link inertia seen by each joint [kg m^2 or kg] (without the rotor).

        Returns
        -------
        numpy.ndarray
            Decay rates [1/s].
        """
        inertia = np.asarray(joint_inertia, float) + self.reflected_inertia
        damping = self.reflected_viscous + self.gear**2 * self.coulomb / self.coulomb_speed
        if self.control == "voltage":
            damping = damping + self.back_emf_damping
        return damping / inertia

    # ------------------------------------------------------------------ design helpers
    def first_order(self, b_ii: ArrayLike, friction: bool = True) -> tuple[NDArray, NDArray]:
        """Motor-side first-order drive constants ``(k_m, T_m)`` per joint: :func:`drive_constants`
        of this drive's motor data at link inertia ``b_ii`` [kg m² or kg].

        Parameters
        ----------
        b_ii : array_like
            Link inertia seen by each joint [kg m² or kg].
        friction : bool
            Keep the viscous friction B_v (see :func:`drive_constants`).

        Returns
        -------
        k_m : numpy.ndarray
            Drive gains [rad/(V s)].
        T_m : numpy.ndarray
            Drive time constants [s].
        """
        return drive_constants(self.R_a, self.K_t, self.K_B, self.J_m, self.B_v, self.gear, b_ii,
                               G_v=self.G_v, friction=friction)

    def subsystem_alpha_beta(self, b_ii: ArrayLike) -> tuple[NDArray, NDArray]:
        """Thesis (4.2.6–7): ``α = K_t/(n J R)``, ``β = (B_v + K_t K_B / R)/J``, ``J = J_m + d_ii/n²``.

        Parameters
        ----------
        b_ii : array_like
            Link inertia d_ii seen by each joint [kg m² or kg].

        Returns
        -------
        alpha : numpy.ndarray
            Input gains [rad/(s² V)] (joint side).
        beta : numpy.ndarray
            Velocity decay rates [1/s].
        """
        inertia = self.J_m + np.asarray(b_ii, float) / self.gear**2
        alpha = self.K_t / (self.gear * inertia * self.R_a)
        beta = (self.B_v + self.K_t * self.K_B / self.R_a) / inertia
        return alpha, beta

    def required_voltage(
        self, tau: ArrayLike, qd: ArrayLike, qdd: ArrayLike, current_rate: ArrayLike | None = None
    ) -> tuple[NDArray, NDArray]:
        """Armature voltage and current realising joint torque ``tau`` at (q̇, q̈).

        ``i = (τ + n² J_m q̈ + friction(q̇)) / (n K_t)``, ``v_a = R_a i + K_B n q̇ (+ L_a di/dt)``.

        Parameters
        ----------
        tau : array_like
            Joint torques [N m] (forces [N]).
        qd, qdd : array_like
            Joint velocities and accelerations.
        current_rate : array_like or None
            di/dt [A/s] for the inductive term; None: neglected.

        Returns
        -------
        v_a : numpy.ndarray
            Armature voltages [V] (before the amplifier gain and saturation).
        i : numpy.ndarray
            Armature currents [A].
        """
        qd_ = np.asarray(qd, float)
        current = (np.asarray(tau, float) + self.reflected_inertia * qdd + self.friction_torque(qd_)) / (
            self.gear * self.K_t
        )
        volts = self.R_a * current + self.K_B * self.gear * qd_
        if current_rate is not None:
            volts = volts + self.L_a * np.asarray(current_rate, float)
        return volts, current


def drive_constants(R_a: ArrayLike, K_t: ArrayLike, K_B: ArrayLike, J_m: ArrayLike, B_v: ArrayLike,
                    gear: ArrayLike, b_ii: ArrayLike, G_v: ArrayLike = 1.0,
                    friction: bool = True) -> tuple[NDArray, NDArray]:
    """docs/theory.md §1 (B6.8): the motor-side first-order drive ``M(s) = k_m / (s (1 + s T_m))``.

    ``k_m = G_v K_t / (R_a B_v + K_B K_t)``, ``T_m = R_a I / (R_a B_v + K_B K_t)``,
    ``I = J_m + b_ii / n²``.  (B6.8) itself neglects the viscous friction ``B_v``
    (``friction=False``: ``k_m = G_v / K_B``, ``T_m = R_a I / (K_B K_t)``); by default it is kept
    (on joint 3 of the Stanford arm ``R_a B_v`` is 36 % of ``K_B K_t``).  The one implementation of
    this formula: :meth:`DriveParams.first_order`, ``ijc_rt.design.drive_from_motor`` and the
    scenario design glue call it.  Element-wise over joints (scalars or arrays).

    Parameters
    ----------
    R_a : array_like
        Armature resistance [Ohm].
    K_t : array_like
        Torque constant [N m/A].
    K_B : array_like
        Back-emf constant [V s/rad].
    J_m : array_like
        Rotor inertia [kg m²].
    B_v : array_like
        Motor-side viscous friction [N m s/rad].
    gear : array_like
        Gear ratio n [-].
    b_ii : array_like
        Link inertia seen by the joint [kg m² or kg].
    G_v : array_like
        Amplifier voltage gain [-].
    friction : bool
        Keep ``B_v`` (default) or neglect it as (B6.8) does.

    Returns
    -------
    k_m : numpy.ndarray
        Drive gain [rad/(V s)].
    T_m : numpy.ndarray
        Drive time constant [s].
    """
    R, kt, kb, jm, bv, n, gv, b = (np.asarray(x, float) for x in (R_a, K_t, K_B, J_m, B_v, gear, G_v, b_ii))
    den = (R * bv if friction else 0.0) + kb * kt
    inertia = jm + b / n**2
    return gv * kt / den, R * inertia / den


def drive_split(k_m: ArrayLike, T_m: ArrayLike, R_a: ArrayLike, K_t: ArrayLike, K_B: ArrayLike,
                G_v: ArrayLike = 1.0) -> tuple[NDArray, NDArray]:
    """The inverse of :func:`drive_constants` for a known motor: ``(B_v, I)`` from ``(k_m, T_m)``.

    ``B_v = (G_v K_t / k_m - K_B K_t) / R_a`` [N m s/rad], ``I = T_m G_v K_t / (k_m R_a)`` [kg m²]
    (the motor-side inertia; an identified drive gives both once the datasheet gives R_a, K_t, K_B).
    """
    k, T, R, kt, kb, gv = (np.asarray(x, float) for x in (k_m, T_m, R_a, K_t, K_B, G_v))
    return (gv * kt / k - kb * kt) / R, T * gv * kt / (k * R)


def mean_effective_inertia(
    arm: "object",
    q_low: ArrayLike,
    q_high: ArrayLike,
    samples: int = 2000,
    seed: int = 0,
) -> NDArray:
    """``b̄_ii``: mean of diag B(q) over ``samples`` configurations uniform in [q_low, q_high].

    Parameters
    ----------
    arm : object
        Anything with ``mass_matrix(q)`` for q of shape (samples, n).
    q_low, q_high : array_like
        Box of joint configurations [rad or m], (n,).
    samples : int
        Number of random configurations, >= 1.
    seed : int
        Seed of the generator.

    Returns
    -------
    numpy.ndarray
        (n,) mean inertias [kg m² or kg].

    Raises
    ------
    ValueError
        For an empty, non-finite or inverted box, or ``samples < 1``.
    """
    low, high = np.asarray(q_low, float), np.asarray(q_high, float)
    if low.shape != high.shape or not np.all(np.isfinite(low)) or not np.all(np.isfinite(high)):
        raise ValueError(f"q_low/q_high must be finite and of equal shape, got {low!r}, {high!r}")
    if np.any(high < low):
        raise ValueError(f"q_high must be >= q_low, got {low!r} .. {high!r}")
    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    rng = np.random.default_rng(seed)
    q = rng.uniform(low, high, size=(samples, low.size))
    mass = arm.mass_matrix(q)  # type: ignore[attr-defined]
    return np.diagonal(mass, axis1=-2, axis2=-1).mean(axis=0)
