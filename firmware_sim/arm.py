"""Rigid-body dynamics of a generic serial arm (revolute / prismatic joints).

Frame convention (the ONE place it is defined; ``docs/decisions.md`` refers here)
-------------------------------------------------------------------------------
* **Standard (distal) Denavit–Hartenberg.**  Frame ``i`` is fixed to link ``i`` and
  joint ``i`` moves link ``i`` relative to link ``i-1`` about / along the axis
  ``z_{i-1}``.  The homogeneous transform from frame ``i-1`` to frame ``i`` is::

      A_i = Rot_z(theta_i) · Trans_z(d_i) · Trans_x(a_i) · Rot_x(alpha_i)

  with, for joint variable ``q_i``::

      revolute  ('R'):  theta_i = theta_offset_i + q_i ,  d_i = d_const_i
      prismatic ('P'):  theta_i = theta_offset_i       ,  d_i = d_const_i + q_i

* Frame 0 is the base frame.  Angles are in rad, lengths in m, masses in kg,
  inertias in kg·m², torques in N·m (revolute) or N (prismatic).
* Link ``i`` inertial data (mass, centre of mass ``com`` and 3x3 inertia tensor) are
  expressed in the axes of frame ``i``.  The inertia tensor is either about the COM
  (``inertia_ref='com'``) or about the origin of frame ``i`` (``inertia_ref='origin'``;
  it is then shifted to the COM with the parallel-axis theorem
  ``I_com = I_O - m (|c|² E - c cᵀ)``).  Internally everything is stored about the COM.
* Gravity is a constant vector in the base frame (default ``(0, 0, -9.81)`` m/s²).
* The *tool point* (gripper point) is a fixed point ``tool`` expressed in frame ``n``
  (default its origin).  ``fkine``/``jacobian`` refer to it.
* Batching: every method accepts joint arrays of shape ``(..., n)`` (any number of
  leading batch axes, typically ``(B, n)`` or ``(n,)``) and returns arrays with the same
  leading axes.  Inertial parameters of a link may themselves carry batch axes (see
  :meth:`SerialArm.with_payload`), which broadcast against the joint arrays.

Algorithms
----------
* Inverse dynamics: recursive Newton–Euler (Luh, Walker & Paul 1980), written in the
  base frame, Python loop over the links only.
* ``mass_matrix``: ``n`` unit-acceleration RNEA evaluations stacked into ONE call.
* ``coriolis``: the Christoffel-symbol matrix
  ``C_ij = Σ_k ½ (∂B_ij/∂q_k + ∂B_ik/∂q_j − ∂B_jk/∂q_i) q̇_k`` — the unique choice with
  ``Ḃ − 2C`` skew-symmetric.  ``∂B/∂q_k`` is computed by the **complex-step** derivative
  ``Im B(q + i h e_k) / h`` with ``h = 1e-30``: it has no subtractive cancellation, so it is
  exact to rounding (the RNEA is written to be complex-analytic for that purpose).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Link", "SerialArm", "combine_bodies", "cube_inertia"]

FloatArray = NDArray[np.float64]
_COMPLEX_STEP = 1e-30


def _as_vec3(value: ArrayLike, what: str) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.shape[-1:] != (3,):
        raise ValueError(f"{what} must have trailing shape (3,), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite, got {arr!r}")
    return arr


def _as_inertia(value: ArrayLike, what: str) -> FloatArray:
    """Accept (3,) principal moments or a full (..., 3, 3) tensor."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1 and arr.shape == (3,):
        arr = arr[:, None] * np.eye(3)
    if arr.shape[-2:] != (3, 3):
        raise ValueError(f"{what} must be (3,) moments or a (3, 3) tensor, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite, got {arr!r}")
    if not np.allclose(arr, np.swapaxes(arr, -1, -2), atol=1e-12):
        raise ValueError(f"{what} must be symmetric, got {arr!r}")
    return arr


def _shift_matrix(r: FloatArray) -> FloatArray:
    """``|r|² E − r rᵀ`` for (..., 3) vectors → (..., 3, 3)."""
    return np.einsum("...k,...k->...", r, r)[..., None, None] * np.eye(3) - r[..., :, None] * r[..., None, :]


def _check_physical(mass: FloatArray, inertia_com: FloatArray, what: str) -> None:
    if np.any(mass < 0):
        raise ValueError(f"{what}: mass must be >= 0, got {mass!r}")
    eig = np.linalg.eigvalsh(inertia_com)
    tol = 1e-9 * np.maximum(1.0, np.max(np.abs(eig), axis=-1, keepdims=True))
    if np.any(eig < -tol):
        raise ValueError(f"{what}: COM inertia has a negative principal moment {eig!r}")
    s = eig.sum(axis=-1, keepdims=True)
    if np.any(eig > s - eig + tol):  # triangle inequality I_a <= I_b + I_c
        raise ValueError(f"{what}: COM principal moments {eig!r} violate the triangle inequality")


def _cross(a: NDArray, b: NDArray) -> NDArray:
    """Cross product over the trailing axis (3,), broadcasting; ~4x faster than np.cross."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    c0 = a1 * b2 - a2 * b1
    out = np.empty(c0.shape + (3,), dtype=c0.dtype)
    out[..., 0] = c0
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def _matvec(m: NDArray, v: NDArray) -> NDArray:
    """(..., 3, 3) @ (..., 3) → (..., 3), broadcasting."""
    return (m @ v[..., None])[..., 0]


def cube_inertia(mass: float, side: float) -> FloatArray:
    """Inertia (3x3, about its centroid) of a homogeneous cube: ``m s² / 6`` on the diagonal."""
    if mass < 0 or side <= 0:
        raise ValueError(f"cube needs mass >= 0 and side > 0, got mass={mass}, side={side}")
    return np.eye(3) * (mass * side**2 / 6.0)


def combine_bodies(
    m1: ArrayLike, c1: ArrayLike, i1: ArrayLike, m2: ArrayLike, c2: ArrayLike, i2: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Rigidly join two bodies (inertias about their own COMs, common axes).

    Returns ``(mass, com, inertia_about_new_com)``; all inputs may carry batch axes.
    """
    m1a, m2a = np.asarray(m1, float), np.asarray(m2, float)
    c1a, c2a = _as_vec3(c1, "c1"), _as_vec3(c2, "c2")
    i1a, i2a = _as_inertia(i1, "i1"), _as_inertia(i2, "i2")
    m = m1a + m2a
    if np.any(m <= 0):
        raise ValueError(f"combined mass must be > 0, got {m!r}")
    c = (m1a[..., None] * c1a + m2a[..., None] * c2a) / m[..., None]
    inertia = (
        i1a + m1a[..., None, None] * _shift_matrix(c1a - c) + i2a + m2a[..., None, None] * _shift_matrix(c2a - c)
    )
    return m, c, inertia


@dataclass(frozen=True)
class Link:
    """One DH row plus the inertial data of the link it moves.

    ``theta``: constant part of the DH angle (offset for 'R'); ``d``: constant part of the DH
    offset (offset for 'P'); ``a``, ``alpha``: DH length and twist; ``mass``; ``com`` (3,)
    in frame i; ``inertia``: (3,) principal moments or (3, 3) tensor in frame-i axes, about the
    point given by the arm's ``inertia_ref``; ``qlim``: optional (low, high) joint limits.
    """

    joint: Literal["R", "P"] = "R"
    theta: float = 0.0
    d: float = 0.0
    a: float = 0.0
    alpha: float = 0.0
    mass: float = 0.0
    com: Sequence[float] = (0.0, 0.0, 0.0)
    inertia: ArrayLike = field(default_factory=lambda: np.zeros(3))
    qlim: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.joint not in ("R", "P"):
            raise ValueError(f"joint type must be 'R' or 'P', got {self.joint!r}")
        for name in ("theta", "d", "a", "alpha"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"DH parameter {name} must be finite, got {getattr(self, name)!r}")
        if self.qlim is not None and not (self.qlim[0] < self.qlim[1]):
            raise ValueError(f"qlim must be (low, high) with low < high, got {self.qlim!r}")


class SerialArm:
    """Serial manipulator with standard-DH kinematics and RNEA dynamics (see module docstring)."""

    def __init__(
        self,
        links: Sequence[Link],
        gravity: ArrayLike = (0.0, 0.0, -9.81),
        inertia_ref: Literal["origin", "com"] = "com",
        tool: ArrayLike = (0.0, 0.0, 0.0),
        name: str = "arm",
    ) -> None:
        if len(links) == 0:
            raise ValueError("a SerialArm needs at least one link")
        if inertia_ref not in ("origin", "com"):
            raise ValueError(f"inertia_ref must be 'origin' or 'com', got {inertia_ref!r}")
        self.links: tuple[Link, ...] = tuple(links)
        self.n: int = len(self.links)
        self.name = name
        self.inertia_ref = inertia_ref
        self.gravity_vector: FloatArray = _as_vec3(gravity, "gravity")
        self.tool: FloatArray = _as_vec3(tool, "tool")
        self.is_prismatic = np.array([lk.joint == "P" for lk in self.links])
        self._theta0 = np.array([lk.theta for lk in self.links], float)
        self._d0 = np.array([lk.d for lk in self.links], float)
        self._a = np.array([lk.a for lk in self.links], float)
        self._ca = np.cos([lk.alpha for lk in self.links])
        self._sa = np.sin([lk.alpha for lk in self.links])
        self.masses: list[FloatArray] = []
        self.coms: list[FloatArray] = []
        self.inertias_com: list[FloatArray] = []  # about COM, frame-i axes
        for i, lk in enumerate(self.links):
            m = np.asarray(lk.mass, float)
            c = _as_vec3(lk.com, f"link {i + 1} com")
            inertia = _as_inertia(lk.inertia, f"link {i + 1} inertia")
            if inertia_ref == "origin":
                inertia = inertia - m[..., None, None] * _shift_matrix(c)
            _check_physical(m, inertia, f"link {i + 1} (inertia_ref={inertia_ref!r})")
            self.masses.append(m)
            self.coms.append(c)
            self.inertias_com.append(inertia)
        self.qlim = np.array(
            [lk.qlim if lk.qlim is not None else (-np.inf, np.inf) for lk in self.links], float
        )

    def fingerprint(self) -> tuple:
        """A hashable key of everything the dynamics depend on (DH geometry, joint types,
        gravity, tool, limits, every link's mass, centroid and inertia, batched or not): two arms
        with equal keys have equal kinematics and dynamics.  Computed from the current values each
        call (a few microseconds), so per-process caches keyed by it (the closed form of
        :func:`firmware_sim.stanford.closed_form_dynamics`) never see a stale arm."""
        def b(x: ArrayLike) -> tuple:
            a = np.asarray(x, float)
            return a.shape, a.tobytes()
        geom = tuple(b(x) for x in (self._theta0, self._d0, self._a, self._ca, self._sa, self.gravity_vector,
                                     self.tool, self.qlim))
        body = tuple(b(x) for i in range(self.n) for x in (self.masses[i], self.coms[i], self.inertias_com[i]))
        return (self.n, tuple(bool(x) for x in self.is_prismatic)) + geom + body

    # ------------------------------------------------------------------ helpers
    def _check_q(self, q: ArrayLike, what: str = "q") -> NDArray:
        arr = np.asarray(q)
        if not np.iscomplexobj(arr):
            arr = arr.astype(float, copy=False)
        if arr.shape[-1:] != (self.n,):
            raise ValueError(f"{what} must have trailing dimension n={self.n}, got shape {arr.shape}")
        return arr

    def _frames(self, q: NDArray) -> tuple[list[NDArray], list[NDArray]]:
        """Rotation matrices R_0..R_n (..., 3, 3) and origins p_0..p_n (..., 3) in the base frame."""
        batch = q.shape[:-1]
        dtype = q.dtype
        rot = np.broadcast_to(np.eye(3, dtype=dtype), batch + (3, 3))
        pos = np.zeros(batch + (3,), dtype=dtype)
        rots, poss = [rot], [pos]
        for i in range(self.n):
            if self.is_prismatic[i]:
                theta = np.full(batch, self._theta0[i], dtype=dtype)
                d = self._d0[i] + q[..., i]
            else:
                theta = self._theta0[i] + q[..., i]
                d = np.full(batch, self._d0[i], dtype=dtype)
            ct, st = np.cos(theta), np.sin(theta)
            ca, sa, a = self._ca[i], self._sa[i], self._a[i]
            zero = np.zeros_like(ct)
            local = np.stack(
                [
                    np.stack([ct, -st * ca, st * sa], -1),
                    np.stack([st, ct * ca, -ct * sa], -1),
                    np.stack([zero, zero + sa, zero + ca], -1),
                ],
                -2,
            )
            p_local = np.stack([a * ct, a * st, d], -1)
            pos = pos + _matvec(rot, p_local)
            rot = rot @ local
            rots.append(rot)
            poss.append(pos)
        return rots, poss

    def _forward_pass(
        self, q: NDArray, qd: NDArray, qdd: NDArray, base_acc: NDArray
    ) -> tuple[list[NDArray], list[NDArray], list[NDArray], list[NDArray], list[NDArray], list[NDArray]]:
        """Velocities/accelerations of all link frames (base-frame vectors)."""
        rots, poss = self._frames(q)
        batch = np.broadcast_shapes(q.shape[:-1], qd.shape[:-1], qdd.shape[:-1], base_acc.shape[:-1])
        dtype = np.result_type(q, qd, qdd, base_acc)
        w = np.zeros(batch + (3,), dtype)
        dw = np.zeros(batch + (3,), dtype)
        acc = np.broadcast_to(base_acc, batch + (3,)).astype(dtype)
        ws, dws, accs = [], [], []
        for i in range(self.n):
            z = rots[i][..., :, 2]
            r = poss[i + 1] - poss[i]
            qdi, qddi = qd[..., i, None], qdd[..., i, None]
            if self.is_prismatic[i]:
                acc = (
                    acc
                    + _cross(dw, r)
                    + _cross(w, _cross(w, r))
                    + 2.0 * qdi * _cross(w, z)
                    + qddi * z
                )
            else:
                dw = dw + qddi * z + qdi * _cross(w, z)
                w = w + qdi * z
                acc = acc + _cross(dw, r) + _cross(w, _cross(w, r))
            ws.append(w)
            dws.append(dw)
            accs.append(acc)
        return rots, poss, ws, dws, accs, [rots[i][..., :, 2] for i in range(self.n)]

    # ------------------------------------------------------------------ dynamics
    def rne(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, gravity: ArrayLike | None = None) -> NDArray:
        """Inverse dynamics ``τ = B(q) q̈ + C(q, q̇) q̇ + g(q)`` by recursive Newton–Euler.

        Parameters
        ----------
        q, qd, qdd : array_like
            Joint positions [rad or m], velocities and accelerations, shape (..., n).
        gravity : array_like of 3, optional
            Gravitational acceleration in the base frame [m/s²], as in the Robotics Toolbox;
            None (default): the arm's own :attr:`gravity_vector`; ``(0, 0, 0)``: no gravity term.

        Returns
        -------
        numpy.ndarray
            Joint torques/forces [N m or N], shape (..., n).
        """
        q_, qd_, qdd_ = self._check_q(q), self._check_q(qd, "qd"), self._check_q(qdd, "qdd")
        if gravity is None:
            g = self.gravity_vector
        else:
            g = np.asarray(gravity, float)
            if g.shape != (3,) or not np.all(np.isfinite(g)):
                raise ValueError(f"gravity must be a finite 3-vector [m/s^2], got {gravity!r}")
        return self._rne(q_, qd_, qdd_, -g)

    def _rne(self, q: NDArray, qd: NDArray, qdd: NDArray, base_acc: NDArray) -> NDArray:
        rots, poss, ws, dws, accs, zs = self._forward_pass(q, qd, qdd, base_acc)
        f_next = None
        n_next = None
        tau = []
        for i in reversed(range(self.n)):
            rot = rots[i + 1]
            rc = _matvec(rot, self.coms[i])  # COM offset from p_i
            inertia = rot @ self.inertias_com[i] @ np.swapaxes(rot, -1, -2)
            w, dw = ws[i], dws[i]
            a_c = accs[i] + _cross(dw, rc) + _cross(w, _cross(w, rc))
            force = self.masses[i][..., None] * a_c
            moment = _matvec(inertia, dw) + _cross(
                w, _matvec(inertia, w)
            )
            r_link = poss[i + 1] - poss[i]
            f = force
            nm = moment + _cross(r_link + rc, force)
            if f_next is not None:
                f = f + f_next
                nm = nm + n_next + _cross(r_link, f_next)
            f_next, n_next = f, nm
            comp = f if self.is_prismatic[i] else nm
            tau.append(np.einsum("...k,...k->...", comp, zs[i]))
        return np.stack(tau[::-1], axis=-1)

    def mass_matrix(self, q: ArrayLike) -> NDArray:
        """Joint-space inertia matrix ``B(q)``, shape (..., n, n)."""
        q_ = self._check_q(q)
        return self._mass_matrix(q_)

    def _mass_matrix(self, q: NDArray) -> NDArray:
        n = self.n
        eye = np.eye(n).reshape((n,) + (1,) * (q.ndim - 1) + (n,))
        qs = np.broadcast_to(q, (n,) + q.shape)
        cols = self._rne(qs, np.zeros(n), eye, np.zeros(3))  # (n_j, ..., n_i)
        return np.moveaxis(cols, 0, -1)

    def dynamics_terms(self, q: ArrayLike, qd: ArrayLike) -> tuple[NDArray, NDArray]:
        """``(B(q), h(q, q̇))`` with ``h = C q̇ + g`` from ONE stacked RNEA call of size (n+1)·batch."""
        q_, qd_ = self._check_q(q), self._check_q(qd, "qd")
        n = self.n
        batch = np.broadcast_shapes(q_.shape[:-1], qd_.shape[:-1])
        qs = np.broadcast_to(q_, (n + 1,) + batch + (n,))
        qds = np.zeros((n + 1,) + batch + (n,))
        qds[n] = qd_
        qdds = np.zeros((n + 1,) + batch + (n,))
        qdds[:n] = np.eye(n).reshape((n,) + (1,) * len(batch) + (n,))
        base = np.zeros((n + 1,) + (1,) * len(batch) + (3,))
        base[n] = -self.gravity_vector
        out = self._rne(qs, qds, qdds, base)
        return np.moveaxis(out[:n], 0, -1), out[n]

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> NDArray:
        """Joint accelerations ``q̈ = B⁻¹ (τ − C q̇ − g)``."""
        tau_ = self._check_q(tau, "tau")
        mass, bias = self.dynamics_terms(q, qd)
        return np.linalg.solve(mass, (tau_ - bias)[..., None])[..., 0]

    def gravity(self, q: ArrayLike) -> NDArray:
        """Gravity torques ``g(q)``."""
        q_ = self._check_q(q)
        return self._rne(q_, np.zeros(self.n), np.zeros(self.n), -self.gravity_vector)

    def coriolis_vector(self, q: ArrayLike, qd: ArrayLike) -> NDArray:
        """Centrifugal/Coriolis torques ``C(q, q̇) q̇`` (RNEA, q̈ = 0, no gravity)."""
        q_, qd_ = self._check_q(q), self._check_q(qd, "qd")
        return self._rne(q_, qd_, np.zeros(self.n), np.zeros(3))

    def mass_matrix_derivatives(self, q: ArrayLike) -> NDArray:
        """``∂B/∂q_k`` as (..., k, n, n), by complex step (exact to rounding)."""
        q_ = self._check_q(q).real.astype(float)
        n = self.n
        # perturbation axis k goes FIRST so batched link parameters still broadcast
        qc = q_[None] + 1j * _COMPLEX_STEP * np.eye(n).reshape((n,) + (1,) * (q_.ndim - 1) + (n,))
        return np.moveaxis(self._mass_matrix(qc).imag / _COMPLEX_STEP, 0, -3)

    def coriolis(self, q: ArrayLike, qd: ArrayLike) -> NDArray:
        """Christoffel-form Coriolis matrix ``C(q, q̇)`` (``Ḃ − 2C`` skew-symmetric), (..., n, n)."""
        qd_ = self._check_q(qd, "qd")
        dB = self.mass_matrix_derivatives(q)  # dB[..., k, i, j] = ∂B_ij/∂q_k
        # c_ijk = ½(∂_k B_ij + ∂_j B_ik − ∂_i B_jk)
        term1 = np.einsum("...kij,...k->...ij", dB, qd_)
        term2 = np.einsum("...jik,...k->...ij", dB, qd_)
        term3 = np.einsum("...ijk,...k->...ij", dB, qd_)
        return 0.5 * (term1 + term2 - term3)

    # ------------------------------------------------------------------ energy
    def _com_positions(self, q: NDArray) -> tuple[list[NDArray], list[NDArray]]:
        rots, poss = self._frames(q)
        coms = [poss[i + 1] + _matvec(rots[i + 1], self.coms[i]) for i in range(self.n)]
        return coms, rots

    def potential_energy(self, q: ArrayLike) -> NDArray:
        """Gravitational potential energy ``−Σ m_i gᵀ p_ci`` (zero at the base origin)."""
        q_ = self._check_q(q)
        coms, _ = self._com_positions(q_)
        return -sum(self.masses[i] * (coms[i] @ self.gravity_vector) for i in range(self.n))

    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> NDArray:
        """Kinetic energy from the link twists (independent of ``mass_matrix``)."""
        q_, qd_ = self._check_q(q), self._check_q(qd, "qd")
        rots, poss = self._frames(q_)
        batch = np.broadcast_shapes(q_.shape[:-1], qd_.shape[:-1])
        w = np.zeros(batch + (3,))
        v = np.zeros(batch + (3,))
        energy = np.zeros(batch)
        for i in range(self.n):
            z = rots[i][..., :, 2]
            r = poss[i + 1] - poss[i]
            qdi = qd_[..., i, None]
            if self.is_prismatic[i]:
                v = v + _cross(w, r) + qdi * z
            else:
                w = w + qdi * z
                v = v + _cross(w, r)
            rc = _matvec(rots[i + 1], self.coms[i])
            vc = v + _cross(w, rc)
            w_local = np.einsum("...ji,...j->...i", rots[i + 1], w)
            energy = energy + 0.5 * self.masses[i] * np.einsum("...k,...k->...", vc, vc)
            energy = energy + 0.5 * np.einsum("...i,...ij,...j->...", w_local, self.inertias_com[i], w_local)
        return energy

    # ------------------------------------------------------------------ kinematics
    def fkine(self, q: ArrayLike) -> NDArray:
        """Tool (gripper) point in the base frame, (..., 3)."""
        rots, poss = self._frames(self._check_q(q))
        return poss[-1] + _matvec(rots[-1], self.tool)

    def jacobian(self, q: ArrayLike) -> NDArray:
        """Linear-velocity Jacobian of the tool point, (..., 3, n)."""
        rots, poss = self._frames(self._check_q(q))
        tip = poss[-1] + _matvec(rots[-1], self.tool)
        cols = []
        for i in range(self.n):
            z = rots[i][..., :, 2]
            cols.append(z if self.is_prismatic[i] else _cross(z, tip - poss[i]))
        return np.stack(cols, -1)

    def jacobian_dot_qd(self, q: ArrayLike, qd: ArrayLike) -> NDArray:
        """``J̇(q, q̇) q̇``: tool-point acceleration at ``q̈ = 0`` (so ``ẍ = J q̈ + J̇ q̇``)."""
        q_, qd_ = self._check_q(q), self._check_q(qd, "qd")
        rots, poss, ws, dws, accs, _ = self._forward_pass(q_, qd_, np.zeros(self.n), np.zeros(3))
        r = _matvec(rots[-1], self.tool)
        return accs[-1] + _cross(dws[-1], r) + _cross(ws[-1], _cross(ws[-1], r))

    # ------------------------------------------------------------------ variants
    def check_limits(self, q: ArrayLike) -> NDArray:
        """Boolean mask (..., n) of joints outside their ``qlim`` (no warning here)."""
        q_ = self._check_q(q)
        return (q_ < self.qlim[:, 0]) | (q_ > self.qlim[:, 1])

    def with_link_inertia(self, index: int, mass: ArrayLike, com: ArrayLike, inertia_com: ArrayLike) -> "SerialArm":
        """Copy with link ``index`` (0-based) inertial data replaced; inertia is about the COM.

        Parameters may carry batch axes (e.g. shape (B,) mass) for per-scenario loads.
        """
        if not 0 <= index < self.n:
            raise ValueError(f"link index must be in [0, {self.n}), got {index}")
        m = np.asarray(mass, float)
        c = _as_vec3(com, "com")
        inertia = _as_inertia(inertia_com, "inertia_com")
        _check_physical(m, inertia, f"link {index + 1} replacement")
        new = object.__new__(SerialArm)
        new.__dict__.update(self.__dict__)
        new.masses = list(self.masses)
        new.coms = list(self.coms)
        new.inertias_com = list(self.inertias_com)
        new.masses[index], new.coms[index], new.inertias_com[index] = m, c, inertia
        return new

    def with_payload(
        self,
        mass: ArrayLike,
        inertia: ArrayLike | None = None,
        com: ArrayLike | None = None,
    ) -> "SerialArm":
        """Copy with a rigid payload attached to the last link.

        ``inertia`` is about the payload's own centroid (frame-n axes, default point mass);
        ``com`` is the payload centroid in frame n (default: the tool point).  ``mass`` (and
        the others) may carry batch axes; a zero mass leaves the link unchanged.
        """
        m2 = np.asarray(mass, float)
        if np.any(m2 < 0):
            raise ValueError(f"payload mass must be >= 0, got {m2!r}")
        c2 = self.tool if com is None else _as_vec3(com, "payload com")
        i2 = np.zeros((3, 3)) if inertia is None else _as_inertia(inertia, "payload inertia")
        k = self.n - 1
        m, c, inertia_new = combine_bodies(self.masses[k], self.coms[k], self.inertias_com[k], m2, c2, i2)
        return self.with_link_inertia(k, m, c, inertia_new)

    def __repr__(self) -> str:
        joints = "".join(lk.joint for lk in self.links)
        return f"SerialArm(name={self.name!r}, joints={joints!r}, inertia_ref={self.inertia_ref!r})"

