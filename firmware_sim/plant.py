"""Complete manipulator plant: rigid arm + DC drives, ZOH input, fixed-step RK4.

Equations (joint side; see :mod:`firmware_sim.drives` for the drive derivation)::

    (B(q) + diag(n² J_m)) q̈ = n K_t i − n² B_v q̇ − n F_c σ(n q̇) − C(q, q̇) q̇ − g(q) + τ_ext
    voltage drive, L_a = 0:  i = (v_a − K_B n q̇) / R_a
    voltage drive, L_a > 0:  L_a di/dt = v_a − R_a i − K_B n q̇          (current is a state)
    current drive:           i = sat(G_i v_c)
    v_a = sat_{±v_supply}(G_v v_c)

Without drives (``drives=None``) the input is the joint torque itself (a pure-arm
integrator, used e.g. for energy-conservation checks).

The command is held constant (zero-order hold) over each control period ``dt_control``
(default 10 ms, thesis), integrated with ``k = dt_control / substep`` classical RK4 steps
(default substep 2.5 ms, thesis).  Every array carries a leading batch axis ``B``: one
plant simulates ``B`` independent scenarios in lock-step with no Python loop over them.

Fast path: for an arm with the Stanford R-R-P structure (any inertial data, payloads
per scenario, any gravity) and a static voltage/current drive without Coulomb friction,
``step`` integrates with the closed-form ``B(q)``/``h(q, q̇)`` of
:class:`firmware_sim.stanford.ClosedFormDynamics` and a cofactor 3x3 solve, on per-joint
columns: Python floats for a single scenario, (B,) arrays for a batch -- the same
arithmetic, so a scenario is bit-identical alone or in a batch.  It equals the generic
RNE path to rounding (tests/test_batch_identity.py).  Other arms, inductive drives,
Coulomb friction, or an instance hook on ``_derivatives`` use the generic path.
When the optional extension ``firmware_sim._stanford_c`` is built (:mod:`firmware_sim.ckernel`,
C generated from the same term table) the whole substep loop of one control period runs in one
C call for all scenarios instead (equal to the numpy path to ~1e-15 relative,
tests/test_compiled_kernel.py); ``use_compiled_kernel = False`` selects the numpy path.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import ckernel
from .arm import SerialArm
from .closed_rk4 import rk4_closed_form_rows, rk4_closed_form_scalar
from .drives import DriveParams
from .stanford import closed_form_dynamics

__all__ = ["ManipulatorPlant", "PeriodModel", "PlantLimitWarning", "validate_substeps", "motor_side_disturbance"]

_RK4_STABILITY = 2.785  # real-axis stability limit of classical RK4
#: least diagonal of B(q) over the batch, by (arm fingerprint, initial state): the stability check's input
_LEAST_INERTIA: dict[tuple, NDArray] = {}


class PlantLimitWarning(UserWarning):
    """The simulated state left the arm's soft joint limits (never clipped).

    ``str()`` is one clean line (``joint 3 left its stroke [0.10, 1.27] m by 4 µm at t = 1.12 s``);
    the structured fields are in :attr:`fields` (``joint`` 1-based, ``lo``/``hi`` the limits,
    ``unit``, ``excess`` how far beyond the nearer limit [unit], ``t`` [s]) and :attr:`kind`
    (one per joint), so that a front end can format or deduplicate them.
    """

    def __init__(self, message: str, kind: str = "", **fields: float | int | str) -> None:
        super().__init__(message)
        self.kind = kind
        self.fields = dict(fields)


def _si(x: float, unit: str) -> str:
    """``x`` with an SI prefix: 4e-6 m -> '4 µm', 0.012 rad -> '12 mrad'."""
    for f, p in ((1.0, ""), (1e-3, "m"), (1e-6, "µ"), (1e-9, "n")):
        if abs(x) >= f:
            return f"{x / f:.3g} {p}{unit}"
    return f"{x:.3g} {unit}"


def validate_substeps(dt_control: float, substep: float, tol: float = 1e-9) -> int:
    """Number of RK4 substeps per control period; ``ValueError`` unless an integer multiple.

    Accepted when ``|dt_control − k·substep| <= tol·dt_control`` for an integer ``k >= 1``
    (relative tolerance 1e-9); the step actually used is then ``dt_control / k`` exactly.
    """
    if not (np.isfinite(dt_control) and dt_control > 0):
        raise ValueError(f"dt_control must be a positive finite time, got {dt_control!r}")
    if not (np.isfinite(substep) and substep > 0):
        raise ValueError(f"substep must be a positive finite time, got {substep!r}")
    ratio = dt_control / substep
    k = int(round(ratio))
    if k < 1 or abs(dt_control - k * substep) > tol * dt_control:
        raise ValueError(
            f"dt_control={dt_control!r} s is not an integer multiple of substep={substep!r} s "
            f"(ratio {ratio!r}, relative tolerance {tol})"
        )
    return k


def motor_side_disturbance(
    arm: SerialArm, gear: ArrayLike, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, b_bar: ArrayLike
) -> NDArray:
    """docs/theory.md §1 disturbance at the motor shafts, ``d = K_r⁻¹ (ΔB q̈ + C q̇ + g)``, ΔB = B − diag(b̄)."""
    gear_ = np.asarray(gear, float)
    mass, bias = arm.dynamics_terms(q, qd)
    qdd_ = np.asarray(qdd, float)
    delta = mass - np.diag(np.asarray(b_bar, float))
    return (np.einsum("...ij,...j->...i", delta, qdd_) + bias) / gear_


@dataclass(frozen=True)
class PeriodModel:
    """One control period of the compiled fast path, as numbers (:meth:`ManipulatorPlant.period_model`).

    ``k`` RK4 substeps of ``h`` [s]; ``gear`` (3,) motor rad per joint unit (1 without drives);
    ``drive`` 0 none (the input is the joint torque), 1 voltage, 2 current amplifier, whose output
    is ``clip(amp_gain * u, -amp_lim, amp_lim)`` [V or A]; the joint torque is
    ``torque_gain * (amplifier output) - gear * d`` and ``damping`` (3,) the joint damping of the
    static drive [N m s/rad or N s/m]; ``coef`` the closed form's coefficient rows
    (:attr:`firmware_sim.stanford.ClosedFormDynamics.coeff_rows`), ``need_q1`` whether sin/cos q1
    enter; ``qlim`` (3, 2) the soft joint limits.
    """

    k: int
    h: float
    gear: NDArray
    drive: int
    amp_gain: NDArray
    amp_lim: NDArray
    torque_gain: NDArray
    damping: NDArray
    coef: NDArray
    need_q1: bool
    qlim: NDArray


class ManipulatorPlant:
    """Batched arm + drive plant (see module docstring).

    Parameters
    ----------
    arm: the rigid arm (its current payload is the "unloaded" reference for ``set_payload``).
    drives: drive parameters, or ``None`` for direct joint-torque input.
    batch: number of scenarios ``B``.
    dt_control, substep: ZOH period and RK4 step (s); ``dt_control`` must be an integer
        multiple of ``substep`` within 1e-9.
    q0, qd0: initial state, shape (n,) or (B, n).
    warn_limits: emit :class:`PlantLimitWarning` (once per joint) when ``arm.qlim`` is left.
    """

    #: integrate the fast path in the compiled kernel when it is built (False: numpy path)
    use_compiled_kernel: bool = ckernel.AVAILABLE

    def __init__(
        self,
        arm: SerialArm,
        drives: DriveParams | None,
        batch: int = 1,
        dt_control: float = 0.01,
        substep: float = 0.0025,
        q0: ArrayLike | None = None,
        qd0: ArrayLike | None = None,
        warn_limits: bool = True,
    ) -> None:
        if drives is not None and drives.n != arm.n:
            raise ValueError(f"drives have {drives.n} joints but the arm has {arm.n}")
        if int(batch) != batch or batch < 1:
            raise ValueError(f"batch must be a positive integer, got {batch!r}")
        self._extra_inertia = np.zeros(arm.n) if drives is None else drives.reflected_inertia
        self._drive_coeffs: tuple | None = None
        self._cf_cache: dict[int, tuple[SerialArm, object, object]] = {}
        self._rk_rows: tuple | None = None
        self.base_arm = arm
        self.arm = arm
        self.drives = drives
        self.n = arm.n
        self.batch = int(batch)
        self.dt_control = float(dt_control)
        self.substep = float(substep)
        self._k = validate_substeps(self.dt_control, self.substep)
        self.warn_limits = warn_limits
        self._warned: set[int] = set()
        self.t = 0.0
        self.q = np.zeros((self.batch, self.n))
        self.qd = np.zeros((self.batch, self.n))
        self.current = np.zeros((self.batch, self.n))
        self._last_input = np.zeros((self.batch, self.n))
        self.reset(q0, qd0)

    # ------------------------------------------------------------------ fast path
    @property
    def arm(self) -> SerialArm:
        """The rigid-body model in use (assigning it also selects the dynamics path)."""
        return self._arm

    @arm.setter
    def arm(self, value: SerialArm) -> None:
        self._arm = value
        entry = self._cf_cache.get(id(value))
        if entry is None or entry[0] is not value:
            plain = closed_form_dynamics(value)
            fast = None
            if plain is not None:
                fast = closed_form_dynamics(value, self._extra_inertia)
            if len(self._cf_cache) > 16:
                self._cf_cache.clear()
            entry = (value, plain, fast)
            self._cf_cache[id(value)] = entry
        self._cf_plain, self._cf_fast = entry[1], entry[2]

    def _fast_terms(self) -> tuple | None:
        """(closed form incl. rotor inertia, A, D): joint torque ``A u - D q̇`` from the
        drive input u, or None when the general path is needed (inductive drive, Coulomb
        friction, a non-Stanford arm, or a user hook on ``_derivatives``)."""
        cf = self._cf_fast
        if cf is None or "_derivatives" in self.__dict__ or type(self)._derivatives is not ManipulatorPlant._derivatives:
            return None
        d = self.drives
        if d is None:
            return cf, (1.0, 1.0, 1.0), (0.0, 0.0, 0.0)
        if d.inductive or np.any(d.coulomb > 0):
            return None
        if self._drive_coeffs is None or self._drive_coeffs[0] is not d:
            if d.control == "current":
                a = d.gear * d.K_t
                damp = d.reflected_viscous
            else:
                a = d.gear * d.K_t / d.R_a
                damp = d.gear * d.K_t * d.K_B * d.gear / d.R_a + d.reflected_viscous
            self._drive_coeffs = (d, tuple(float(x) for x in a), tuple(float(x) for x in damp))
        return (cf,) + self._drive_coeffs[1:]

    def _rk4_fast(self, fast: tuple, drive_in: NDArray, ext: NDArray | None, k: int, h: float) -> None:
        """Fixed-step RK4 of the rigid arm + static drive on per-joint columns.

        One scenario without per-scenario parameters runs on Python floats (no numpy call
        overhead); a batch runs the same expression tree in place on (3, B) rows
        (:meth:`_rk4_rows`).  Only ``+ - * /`` and numpy's sin/cos, so a scenario's
        trajectory is bit-identical alone or inside a batch."""
        cf, (A1, A2, A3), damping = fast
        u = drive_in * np.array((A1, A2, A3))
        if ext is not None:
            u = u + ext
        if self.use_compiled_kernel:
            res = ckernel.rk4_stanford(cf, damping, u, self.q, self.qd, k, h)
            if res is not None:
                self.q, self.qd = res
                return
        if self.batch != 1 or cf.batched:
            self._rk4_rows(cf, damping, u, k, h)
            return
        self.q, self.qd = rk4_closed_form_scalar(cf, damping, u, self.q, self.qd, k, h)

    def _rk4_rows(self, cf: object, damping: tuple, u: NDArray, k: int, h: float) -> None:
        """The batched branch of :meth:`_rk4_fast` (:func:`firmware_sim.closed_rk4.rk4_closed_form_rows`)."""
        B = self.batch
        kern = cf.accel_kernel_inplace(damping)  # type: ignore[attr-defined]
        buf = self._rk_rows
        if buf is None or buf[0] is not kern or buf[1] != B:
            buf = self._rk_rows = (kern, B, np.empty((14, 3, B)), kern.rows(B))
        self.q, self.qd = rk4_closed_form_rows(cf, kern, buf[2], buf[3], u, self.q, self.qd, k, h)

    # ------------------------------------------------------------------ state
    @property
    def inductive(self) -> bool:
        """True when the drives model the armature inductance (current states integrated)."""
        return self.drives is not None and self.drives.inductive

    def _batched(self, value: ArrayLike | None, what: str) -> NDArray:
        if value is None:
            return np.zeros((self.batch, self.n))
        arr = np.asarray(value, float)
        if arr.shape == (self.n,):
            arr = np.broadcast_to(arr, (self.batch, self.n))
        if arr.shape != (self.batch, self.n):
            raise ValueError(f"{what} must have shape ({self.n},) or ({self.batch}, {self.n}), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{what} must be finite, got {arr!r}")
        return np.array(arr, dtype=float)

    def reset(self, q0: ArrayLike | None = None, qd0: ArrayLike | None = None, current0: ArrayLike | None = None) -> None:
        """Set the state (zeros where omitted), time 0; keeps the current payload."""
        self.q = self._batched(q0, "q0")
        self.qd = self._batched(qd0, "qd0")
        self.current = self._batched(current0, "current0")
        self._last_input = np.zeros((self.batch, self.n))
        self.t = 0.0
        self._warned.clear()
        self._check_stability()

    def _check_stability(self) -> None:
        if self.drives is None:
            return
        key = (self.arm.fingerprint(), self.q.shape, self.q.tobytes())
        diag = _LEAST_INERTIA.get(key)
        if diag is None:             # RNE over the batch: ~1 ms; a rebuilt scenario asks again
            diag = np.diagonal(self.arm.mass_matrix(self.q), axis1=-2, axis2=-1).min(axis=0)
            if len(_LEAST_INERTIA) >= 64:
                _LEAST_INERTIA.pop(next(iter(_LEAST_INERTIA)))
            _LEAST_INERTIA[key] = diag
        rate = float(np.max(self.drives.stiffness_rate(diag)))
        if self.inductive:
            rate = max(rate, float(np.max(self.drives.R_a / self.drives.L_a)))
        if rate * self.substep >= _RK4_STABILITY:
            raise ValueError(
                f"substep={self.substep} s is too large for the stiffest drive mode ({rate:.4g} 1/s): "
                f"RK4 needs rate*substep < {_RK4_STABILITY}"
            )

    # ------------------------------------------------------------------ payload
    def set_arm(self, arm: SerialArm) -> None:
        """Swap the rigid-body model (same joint count) between steps."""
        if arm.n != self.n:
            raise ValueError(f"replacement arm has {arm.n} joints, plant has {self.n}")
        self.arm = arm

    def set_payload(
        self,
        mass: ArrayLike,
        inertia: ArrayLike | None = None,
        com: ArrayLike | None = None,
        mask: ArrayLike | None = None,
    ) -> None:
        """Attach a payload to the last link of the *unloaded* arm (replaces any previous one).

        ``mask`` (shape (B,), bool) applies it to selected scenarios only.  The loaded
        parameters are computed here once; stepping costs nothing extra.
        """
        m = np.asarray(mass, float)
        if mask is not None:
            mask_ = np.asarray(mask, bool)
            if mask_.shape != (self.batch,):
                raise ValueError(f"mask must have shape ({self.batch},), got {mask_.shape}")
            m = np.where(mask_, np.broadcast_to(m, (self.batch,)), 0.0)
            if inertia is not None:
                inertia = np.where(mask_[:, None, None], np.asarray(inertia, float), 0.0)
        self.arm = self.base_arm.with_payload(m, inertia=inertia, com=com)

    def clear_payload(self) -> None:
        """Release the payload: the arm is the unloaded one again (a grasp is undone)."""
        self.arm = self.base_arm

    # ------------------------------------------------------------------ dynamics
    def _derivatives(
        self, q: NDArray, qd: NDArray, current: NDArray, drive_in: NDArray, tau_ext: NDArray | None
    ) -> tuple[NDArray, NDArray, NDArray]:
        cf = self._cf_plain
        mass, bias = (cf if cf is not None else self.arm).dynamics_terms(q, qd)
        drives = self.drives
        di = np.zeros_like(current)
        if drives is None:
            tau = drive_in - bias
        else:
            mass = mass + np.diag(self._extra_inertia)
            if drives.control == "current":
                current = drive_in
            elif drives.inductive:
                di = drives.current_rate(drive_in, current, qd)
            else:
                current = drives.current_quasi_static(drive_in, qd)
            tau = drives.motor_joint_torque(current) - drives.friction_torque(qd) - bias
        if tau_ext is not None:
            tau = tau + tau_ext
        qdd = np.linalg.solve(mass, tau[..., None])[..., 0]
        return qd, qdd, di

    def _drive_input(self, u: NDArray) -> NDArray:
        if self.drives is None:
            return u
        if self.drives.control == "current":
            return self.drives.commanded_current(u)
        return self.drives.armature_voltage(u)

    def step(
        self,
        u: ArrayLike,
        d: ArrayLike | None = None,
        *,
        tau_ext: ArrayLike | None = None,
        dt_control: float | None = None,
    ) -> tuple[NDArray, NDArray]:
        """Advance one control period with ``u`` (and the disturbances) held constant (ZOH).

        ``u``: control voltage v_c (voltage drive), current command (current drive) or joint
        torque (no drives), shape (n,) or (B, n).  ``d``: optional extra load torque at the
        motor shafts (N·m, opposing the motor, docs/theory.md §1 sign; enters the joint as ``−n d``),
        the ``step(v, d)`` protocol of :mod:`firmware_sim.rig`.  ``tau_ext``: optional
        external joint-side torque (N·m / N, aiding).  Returns copies of ``(q, qd)``.
        """
        k = self._k
        h = self.dt_control / k
        if dt_control is not None and dt_control != self.dt_control:
            k = validate_substeps(float(dt_control), self.substep)
            h = float(dt_control) / k
        u_ = self._batched(u, "u")
        ext = None if tau_ext is None else self._batched(tau_ext, "tau_ext")
        if d is not None:
            gear = 1.0 if self.drives is None else self.drives.gear
            load = -gear * self._batched(d, "d")
            ext = load if ext is None else ext + load
        drive_in = self._drive_input(u_)
        self._last_input = drive_in
        fast = self._fast_terms()
        if fast is not None:
            self._rk4_fast(fast, drive_in, ext, k, h)
            self.current = self.armature_current()
            self.t += h * k
            if self.warn_limits:
                self._warn_limits()
            return self.q.copy(), self.qd.copy()
        q, qd, cur = self.q, self.qd, self.current
        f = self._derivatives
        for _ in range(k):
            k1 = f(q, qd, cur, drive_in, ext)
            k2 = f(q + 0.5 * h * k1[0], qd + 0.5 * h * k1[1], cur + 0.5 * h * k1[2], drive_in, ext)
            k3 = f(q + 0.5 * h * k2[0], qd + 0.5 * h * k2[1], cur + 0.5 * h * k2[2], drive_in, ext)
            k4 = f(q + h * k3[0], qd + h * k3[1], cur + h * k3[2], drive_in, ext)
            q = q + (h / 6.0) * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
            qd = qd + (h / 6.0) * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
            if self.inductive:
                cur = cur + (h / 6.0) * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
        self.q, self.qd = q, qd
        self.current = cur if self.inductive else self.armature_current()
        self.t += h * k
        if self.warn_limits:
            self._warn_limits()
        return self.q.copy(), self.qd.copy()

    def run(self, controller: Callable[["ManipulatorPlant"], ArrayLike], steps: int) -> tuple[NDArray, NDArray]:
        """Convenience loop: ``u = controller(self)`` then ``step(u)``; returns (steps+1, B, n) q, qd."""
        qs, qds = [self.q.copy()], [self.qd.copy()]
        for _ in range(int(steps)):
            q, qd = self.step(controller(self))
            qs.append(q)
            qds.append(qd)
        return np.stack(qs), np.stack(qds)

    def _warn_limits(self) -> None:
        ql = self.arm.qlim
        q = self.q
        if not ((q < ql[:, 0]) | (q > ql[:, 1])).any():
            return
        mask = self.arm.check_limits(self.q).any(axis=0)
        for j in np.flatnonzero(mask):
            if int(j) not in self._warned:
                lo, hi = (float(v) for v in self.arm.qlim[j])
                excess = float(max(lo - self.q[:, j].min(), self.q[:, j].max() - hi))
                self.report_limit(int(j), excess, self.t, stacklevel=4)

    def limit_reported(self, j: int) -> bool:
        """True when joint ``j`` (0-based) has had its :class:`PlantLimitWarning` since the last reset."""
        return int(j) in self._warned

    def report_limit(self, j: int, excess: float, t: float, stacklevel: int = 3) -> None:
        """Emit joint ``j``'s :class:`PlantLimitWarning` (0-based; once per reset): it left its
        limits by ``excess`` [m or rad] at plant time ``t`` [s].  The step loop calls it, and so does
        the fused period (:mod:`firmware_sim.fused`), which detects the crossing in C."""
        j = int(j)
        if j in self._warned:
            return
        self._warned.add(j)
        lo, hi = (float(v) for v in self.arm.qlim[j])
        prism = bool(self.arm.is_prismatic[j])
        unit, what = ("m", "stroke") if prism else ("rad", "range")
        warnings.warn(PlantLimitWarning(
            f"joint {j + 1} left its {what} [{lo:.2f}, {hi:.2f}] {unit} by {_si(excess, unit)} "
            f"at t = {t:.3g} s (not clipped)",
            kind=f"joint {j + 1} limit", joint=j + 1, lo=lo, hi=hi, unit=unit,
            excess=float(excess), t=float(t)), stacklevel=stacklevel)

    # ------------------------------------------------------------------ fused period
    def period_model(self) -> "PeriodModel | None":
        """What the fused control period (:mod:`firmware_sim.fused`) needs to integrate this plant
        in C, for the arm in use; None unless :meth:`step` would take the compiled fast path
        (Stanford structure, static drive without Coulomb friction, compiled kernel built and
        selected, no hook on ``_derivatives``)."""
        if not (self.use_compiled_kernel and ckernel.AVAILABLE):
            return None
        fast = self._fast_terms()
        if fast is None:
            return None
        cf, a, damping = fast
        K = cf.coeff_rows
        if K.ndim > 2 or (K.ndim == 2 and K.shape[0] != self.batch) or self.n != 3:
            return None
        d = self.drives
        if d is None:
            drive, gain, lim, gear = 0, np.ones(3), np.full(3, np.inf), np.ones(3)
        elif d.control == "current":
            drive, gain, lim, gear = 2, np.asarray(d.G_i, float), np.asarray(d.i_max, float), d.gear
        else:
            drive, gain, lim, gear = 1, np.asarray(d.G_v, float), np.asarray(d.v_supply, float), d.gear
        k = self._k
        return PeriodModel(k=k, h=self.dt_control / k, gear=np.asarray(gear, float), drive=drive,
                           amp_gain=gain, amp_lim=lim, torque_gain=np.array(a, float),
                           damping=np.array(damping, float), coef=K, need_q1=bool(cf.uses_q1),
                           qlim=np.asarray(self.arm.qlim, float))

    def adopt_state(self, q: NDArray, qd: NDArray, drive_in: NDArray, t: float) -> None:
        """Take over the state a fused run ended in: joint state ``q``, ``qd`` (B, n), the last
        drive input (amplifier output, B x n) and the plant time ``t`` [s] -- what :meth:`step`
        leaves after the same periods (the armature current follows from them)."""
        self.q = np.array(q, float).reshape(self.batch, self.n)
        self.qd = np.array(qd, float).reshape(self.batch, self.n)
        self._last_input = np.array(drive_in, float).reshape(self.batch, self.n)
        self.t = float(t)
        self.current = self.armature_current()

    # ------------------------------------------------------------------ outputs
    @property
    def n_joints(self) -> int:
        """Number of joints n of the arm."""
        return self.n

    def motor_state(self) -> tuple[NDArray, NDArray]:
        """Motor-side ``(n q, n q̇)``, each (B, n): the sensor interface of :mod:`firmware_sim.rig`."""
        return self.motor_position(), self.motor_velocity()

    def armature_current(self) -> NDArray:
        """Armature current (B, n) at the present state and the last applied drive input."""
        if self.drives is None:
            return np.zeros((self.batch, self.n))
        if self.drives.control == "current":
            return self._last_input.copy()
        if self.inductive:
            return self.current.copy()
        return self.drives.current_quasi_static(self._last_input, self.qd)

    def joint_acceleration(self, u: ArrayLike | None = None) -> NDArray:
        """q̈ (B, n) at the present state for input ``u`` (default: the last applied input)."""
        drive_in = self._last_input if u is None else self._drive_input(self._batched(u, "u"))
        return self._derivatives(self.q, self.qd, self.current, drive_in, None)[1]

    def motor_position(self) -> NDArray:
        """Motor-shaft angles ``n q`` (rad), (B, n); joint angles when there are no drives."""
        gear = 1.0 if self.drives is None else self.drives.gear
        return gear * self.q

    def motor_velocity(self) -> NDArray:
        """Motor-shaft speeds ``n q̇`` (rad/s), (B, n)."""
        gear = 1.0 if self.drives is None else self.drives.gear
        return gear * self.qd

    def energy(self) -> NDArray:
        """Rigid-arm mechanical energy (B,) (kinetic + potential; excludes rotor kinetic energy)."""
        return self.arm.kinetic_energy(self.q, self.qd) + self.arm.potential_energy(self.q)
