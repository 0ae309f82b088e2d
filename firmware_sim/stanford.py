"""The first three links (R, R, P) of the Stanford arm, thesis Appendix B.

Geometry (standard DH, frame convention of :mod:`firmware_sim.arm`; choices and evidence in
``docs/decisions.md``)::

    link  joint  theta   d            a   alpha
    1     R      q1      0            0   -pi/2
    2     R      q2      d2 (0.1007)  0   +pi/2
    3     P      0       q3           0   0

* Base frame at the shoulder: the intersection of joint axes 1 (vertical, ``z0``) and 2.
* ``q2 = 0`` points the boom straight up, ``q2 = pi/2`` horizontal (no gravity on joint 3,
  as in thesis 5.4.1).  ``q3`` (m) is the distance from the boom axis foot (frame-2 origin)
  to frame 3 at the boom tip; the gripper point is ``tool_offset`` further along ``z3``
  (default 0: the boom tip).
* Forward kinematics of the gripper point, ``L = q3 + tool_offset``::

      p = d2 (-sin q1, cos q1, 0) + L (cos q1 sin q2, sin q1 sin q2, cos q2)
"""

from __future__ import annotations

import warnings
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._stanford_closed import _CF_GENS, _CF_OUTPUTS, _CF_TERMS
from .arm import Link, SerialArm, cube_inertia
from .drives import DriveParams
from .inplace_kernel import InplaceKernel, compile_inplace

__all__ = [
    "D2_THESIS",
    "D2_CLASSIC",
    "STROKE_DEFAULT",
    "CUBE_MASS",
    "CUBE_SIDE",
    "LINK_MASS",
    "LINK_COM",
    "LINK_INERTIA",
    "MOTOR_TABLE",
    "R_A_DEFAULT",
    "V_SUPPLY_DEFAULT",
    "JointLimitWarning",
    "stanford_arm",
    "stanford_drives",
    "stanford_cube_payload",
    "ikine",
    "fkine",
    "check_limits",
    "ClosedFormDynamics",
    "closed_form_dynamics",
    "solve3_sym",
]

#: Shoulder offset that reproduces the thesis's d31 = -0.428 kg·m at q2 = 90° (= 0.428 / m3).
D2_THESIS = 0.428 / 4.25
#: Classic Stanford-arm value (Paul 1981 / AIM-177); not in the thesis sources.
D2_CLASSIC = 0.154
#: Prismatic stroke (m).  Upper end: the commonly quoted 1.27 m ("fully extended", 5.4.2);
#: lower end 0.1 m instead of the quoted 0.3048 m because the thesis's own 5.2 line needs
#: q3 down to 0.137 m with D2_THESIS.  Configurable; limits warn, never clip.
STROKE_DEFAULT = (0.10, 1.27)
#: Thesis 5.3 payload: a 5.4 kg cube; its side is not given.  0.1 m (5.4 g/cm³) is chosen.
CUBE_MASS = 5.4
CUBE_SIDE = 0.10

LINK_MASS = (9.29, 5.01, 4.25)
LINK_COM = ((0.0, 0.0175, -0.1105), (0.0, -0.1054, 0.0), (0.0, 0.0, -0.64))
LINK_INERTIA = ((0.276, 0.255, 0.071), (0.108, 0.018, 0.100), (2.51, 2.51, 0.006))

#: Appendix B motors: J_m (kg·m²), B_v (N·m·s/rad, motor side), gear n (joint 3: rad/m),
#: K_t (N·m/A), K_B (V·s/rad).
MOTOR_TABLE = {
    "J_m": (5.65e-5, 2.33e-4, 2.05e-4),
    "B_v": (8.09e-5, 3.03e-4, 3.11e-2),
    "gear": (100.0, 100.0, 82.9),
    "K_t": (4.3e-2, 1.02e-1, 2.83e-1),
    "K_B": (4.2e-2, 1.01e-1, 3.03e-1),
}
#: Armature resistance (Ω): NOT in the sources (OCR page ends after K_B).  See decisions.md.
R_A_DEFAULT = (1.0, 1.0, 1.0)
#: Amplifier supply / armature voltage limit (V).  See decisions.md.
V_SUPPLY_DEFAULT = 150.0


class JointLimitWarning(UserWarning):
    """A joint coordinate is outside its configured (soft) limits."""


def stanford_arm(
    d2: float = D2_THESIS,
    inertia_ref: Literal["origin", "com"] = "origin",
    stroke: tuple[float, float] = STROKE_DEFAULT,
    tool_offset: float = 0.0,
    gravity: ArrayLike = (0.0, 0.0, -9.81),
) -> SerialArm:
    """Stanford arm links 1–3 with Appendix-B inertial data.

    ``inertia_ref='origin'`` (default) reads the Appendix-B inertias as taken about each
    link-frame origin (shifted to the COM internally); ``'com'`` reads them about the COM.
    Joint 1 and 2 limits are ±pi (soft); ``stroke`` is the q3 range in m.
    """
    if not np.isfinite(d2):
        raise ValueError(f"d2 must be finite, got {d2!r}")
    if not (0.0 <= stroke[0] < stroke[1]):
        raise ValueError(f"stroke must be (low, high) with 0 <= low < high, got {stroke!r}")
    links = [
        Link("R", 0.0, 0.0, 0.0, -np.pi / 2, LINK_MASS[0], LINK_COM[0], LINK_INERTIA[0], (-np.pi, np.pi)),
        Link("R", 0.0, d2, 0.0, np.pi / 2, LINK_MASS[1], LINK_COM[1], LINK_INERTIA[1], (-np.pi, np.pi)),
        Link("P", 0.0, 0.0, 0.0, 0.0, LINK_MASS[2], LINK_COM[2], LINK_INERTIA[2], tuple(stroke)),
    ]
    arm = SerialArm(links, gravity=gravity, inertia_ref=inertia_ref, tool=(0.0, 0.0, tool_offset), name="stanford")
    arm.d2 = float(d2)  # type: ignore[attr-defined]
    arm.tool_offset = float(tool_offset)  # type: ignore[attr-defined]
    return arm


def stanford_cube_payload(arm: SerialArm, mass: ArrayLike = CUBE_MASS, side: float = CUBE_SIDE) -> SerialArm:
    """Arm grasping a homogeneous cube centred on the gripper point (thesis 5.3)."""
    m = np.asarray(mass, float)
    inertia = np.eye(3) * (m[..., None, None] * side**2 / 6.0) if m.ndim else cube_inertia(float(m), side)
    return arm.with_payload(m, inertia=inertia, com=arm.tool)


def stanford_drives(
    R_a: ArrayLike = R_A_DEFAULT,
    v_supply: ArrayLike = V_SUPPLY_DEFAULT,
    **overrides: object,
) -> DriveParams:
    """Appendix-B motors with the chosen armature resistance and supply voltage."""
    params: dict[str, object] = dict(MOTOR_TABLE)
    params.update(R_a=R_a, v_supply=v_supply)
    params.update(overrides)
    return DriveParams(**params)  # type: ignore[arg-type]


def _geometry(arm: SerialArm | None, d2: float | None, tool_offset: float | None) -> tuple[float, float]:
    if arm is not None:
        return float(getattr(arm, "d2")), float(getattr(arm, "tool_offset", 0.0))
    return (D2_THESIS if d2 is None else float(d2)), (0.0 if tool_offset is None else float(tool_offset))


def fkine(q: ArrayLike, d2: float = D2_THESIS, tool_offset: float = 0.0) -> NDArray:
    """Closed-form gripper position (..., 3) — independent of :class:`SerialArm`."""
    q_ = np.asarray(q, float)
    if q_.shape[-1:] != (3,):
        raise ValueError(f"q must have trailing dimension 3, got shape {q_.shape}")
    q1, q2, q3 = q_[..., 0], q_[..., 1], q_[..., 2]
    length = q3 + tool_offset
    return np.stack(
        [
            -d2 * np.sin(q1) + length * np.cos(q1) * np.sin(q2),
            d2 * np.cos(q1) + length * np.sin(q1) * np.sin(q2),
            length * np.cos(q2),
        ],
        -1,
    )


def ikine(
    p: ArrayLike,
    arm: SerialArm | None = None,
    *,
    d2: float | None = None,
    tool_offset: float | None = None,
    continuous: bool = False,
    min_radius_margin: float = 1e-9,
) -> NDArray:
    """Analytic inverse kinematics of the gripper point, (..., 3) → (..., 3).

    Branch: ``q2 ∈ [0, pi]`` (boom in front of the shoulder, ``q3 + tool_offset > 0``);
    ``q1 ∈ (-pi, pi]``.  With ``continuous=True`` and a (B, 3) path, q1 is unwrapped along
    the path (axis 0) so it has no 2·pi jumps.  Geometry comes from ``arm`` (a
    :func:`stanford_arm`) or from ``d2``/``tool_offset``.

    Raises ``ValueError`` naming the point if it lies inside the singular cylinder
    ``x² + y² <= d2²`` around the joint-1 axis (no boom direction reaches it).
    """
    d2_, tool = _geometry(arm, d2, tool_offset)
    p_ = np.asarray(p, float)
    if p_.shape[-1:] != (3,):
        raise ValueError(f"p must have trailing dimension 3, got shape {p_.shape}")
    if not np.all(np.isfinite(p_)):
        raise ValueError(f"p must be finite, got {p_!r}")
    x, y, z = p_[..., 0], p_[..., 1], p_[..., 2]
    rho2 = x * x + y * y - d2_ * d2_
    bad = rho2 <= min_radius_margin * max(d2_ * d2_, 1e-12)
    if np.any(bad):
        pt = p_[bad][0] if p_.ndim > 1 else p_
        r = float(np.hypot(pt[0], pt[1]))
        raise ValueError(
            f"point ({pt[0]:.6g}, {pt[1]:.6g}, {pt[2]:.6g}) is unreachable: its distance {r:.6g} m from the joint-1 "
            f"axis is not larger than the shoulder offset d2={d2_:.6g} m (singular cylinder)"
        )
    rho = np.sqrt(rho2)
    q1 = np.arctan2(y, x) - np.arctan2(d2_, rho)
    q1 = (q1 + np.pi) % (2 * np.pi) - np.pi
    if continuous and q1.ndim >= 1:
        q1 = np.unwrap(q1, axis=0)
    q2 = np.arctan2(rho, z)
    q3 = np.hypot(rho, z) - tool
    return np.stack([q1, q2, q3], -1)


def check_limits(q: ArrayLike, arm: SerialArm, stacklevel: int = 2) -> NDArray:
    """Warn (:class:`JointLimitWarning`) if any joint is outside ``arm.qlim``; never clips.

    Returns the boolean (..., n) violation mask.
    """
    q_ = np.asarray(q, float)
    mask = arm.check_limits(q_)
    if np.any(mask):
        joints = np.flatnonzero(mask.reshape(-1, arm.n).any(axis=0))
        details = ", ".join(
            f"q{j + 1} in [{q_[..., j].min():.4g}, {q_[..., j].max():.4g}] vs limits "
            f"[{arm.qlim[j, 0]:.4g}, {arm.qlim[j, 1]:.4g}]"
            for j in joints
        )
        warnings.warn(f"joint limits exceeded: {details}", JointLimitWarning, stacklevel=stacklevel)
    return mask


# ----------------------------------------------------------------------------
# closed-form dynamics of the RRP structure (the fast path of ManipulatorPlant)
# ----------------------------------------------------------------------------
# the term table is generated: firmware_sim/_stanford_closed.py (by gen_stanford_closed.py)



def _cf_structure_ok(arm: SerialArm) -> bool:
    """True when ``arm`` has the DH structure the closed form was derived for:
    R(theta=q1, d=0, a=0, alpha=-pi/2), R(q2, d2, 0, +pi/2), P(0, q3, 0, 0)."""
    lk = getattr(arm, "links", None)
    if lk is None or len(lk) != 3 or tuple(x.joint for x in lk) != ("R", "R", "P"):
        return False
    if any(x.theta != 0.0 or x.a != 0.0 for x in lk) or lk[0].d != 0.0 or lk[2].d != 0.0:
        return False
    return (abs(lk[0].alpha + np.pi / 2) < 1e-15 and abs(lk[1].alpha - np.pi / 2) < 1e-15
            and lk[2].alpha == 0.0)


class ClosedFormDynamics:
    """``B(q)`` and ``h(q, q̇) = C q̇ + g`` of a Stanford-structure arm in closed form.

    Derived symbolically (``firmware_sim/gen_stanford_closed.py`` writes the term table
    ``firmware_sim/_stanford_closed.py``) for GENERIC inertial
    data, so payloads (also per-scenario, batched) and any gravity vector are covered;
    equal to the generic RNE of :class:`~firmware_sim.arm.SerialArm` to rounding
    (``tests/test_batch_identity.py``).  The parameter-only coefficients are evaluated
    once here; terms whose coefficient is exactly zero for this arm are dropped (adding
    an exact 0 changes nothing).  The generated kernel uses only ``+ - *`` so the same
    code runs on Python floats (one scenario) or on (B,) arrays (a batch) with
    bit-identical results per scenario.  ``extra_diag`` (n,) is added to the diagonal of
    B (the reflected rotor inertia of the drives).

    Attributes
    ----------
    consts : list of float or numpy.ndarray
        The non-zero parameter-only coefficients ``k0, k1, ...`` of the kept terms (floats, or (B,)
        arrays for per-scenario parameters): the trailing arguments of the kernels
        :meth:`accel_kernel` and :meth:`accel_kernel_inplace` return.
    coeff_rows : numpy.ndarray
        Every term's coefficient, zeros kept, (n_terms,) or (B, n_terms): the compiled kernel's input.
    uses_q1 : bool
        Whether sin/cos q1 enter (gravity off the joint-1 axis).
    """

    def __init__(self, arm: SerialArm, extra_diag: ArrayLike | None = None) -> None:
        if not _cf_structure_ok(arm):
            raise ValueError(f"{arm!r} does not have the Stanford R-R-P structure")
        ns: dict[str, object] = {"d2": float(arm.links[1].d)}   # the shoulder offset (DH d of link 2)
        gx, gy, gz = (float(v) for v in arm.gravity_vector)
        ns.update(gx=gx, gy=gy, gz=gz)
        comp = {"Ixx": (0, 0), "Iyy": (1, 1), "Izz": (2, 2), "Ixy": (0, 1), "Ixz": (0, 2), "Iyz": (1, 2)}
        for i in range(3):
            ns[f"m{i + 1}"] = np.asarray(arm.masses[i], float)
            c = np.asarray(arm.coms[i], float)
            for a, name in enumerate("xyz"):
                ns[f"c{name}{i + 1}"] = c[..., a]
            inertia = np.asarray(arm.inertias_com[i], float)
            for name, (r, s) in comp.items():
                ns[f"{name}{i + 1}"] = inertia[..., r, s]
        extra = np.zeros(3) if extra_diag is None else np.asarray(extra_diag, float)
        self.arm = arm
        self.batched = False
        consts: list[object] = []
        table: dict[str, list[tuple[tuple[int, ...], str]]] = {}
        full: list[NDArray] = []   # every term of the table, zeros kept: the C kernel's K
        for out in _CF_OUTPUTS:
            rows = []
            terms = list(_CF_TERMS[out])
            if out in ("B11", "B22", "B33") and extra[int(out[1]) - 1] != 0.0:
                zero, x = (0,) * 8, repr(float(extra[int(out[1]) - 1]))
                if terms and terms[0][0] == zero:
                    terms[0] = (zero, f"({terms[0][1]}) + {x}")
                else:
                    terms.insert(0, (zero, x))
            for mono, expr in terms:
                k = np.asarray(eval(expr, {"__builtins__": {}}, ns), float)  # noqa: S307 (our own table)
                full.append(k)
                if not np.any(k != 0.0):
                    continue
                if k.ndim == 0 or k.size == 1:
                    k = float(k.reshape(-1)[0]) if k.ndim else float(k)
                else:
                    self.batched = True
                consts.append(k)
                rows.append((mono, f"k{len(consts) - 1}"))
            table[out] = rows
        self.consts = consts
        self._table = table
        # coefficients of every table term, (n_terms,) or (B, n_terms) C-contiguous
        self.coeff_rows = np.ascontiguousarray(np.stack(np.broadcast_arrays(*full), axis=-1))
        self._kernel, self.source = self._compile(table, consts)
        # sin/cos q1 only enter through gravity components off the joint-1 axis
        self.uses_q1 = any(e[0] or e[1] for rows in table.values() for e, _ in rows)
        self._accel: dict[tuple[Any, ...], Any] = {}

    def accel_kernel(self, damping: tuple[float, float, float]):  # type: ignore[no-untyped-def]
        """Generated ``q̈ = (B + diag)⁻¹ (U − D q̇ − h)`` for fixed joint damping ``D`` with
        the structural zeros of this arm folded out of the cofactor solve; called as
        ``f(c1, s1, c2, s2, q3, w1, w2, w3, U1, U2, U3)``.  Only ``+ - * /``."""
        key = tuple(float(x) for x in damping)
        f = self._accel.get(key)
        if f is None:
            f = self._accel[key] = self._compile(self._table, self.consts, damping=key)[0]
        return f

    def accel_kernel_inplace(self, damping: tuple[float, float, float]) -> InplaceKernel:
        """:meth:`accel_kernel` rewritten to write into preallocated rows
        (:func:`firmware_sim.inplace_kernel.compile_inplace`): called as
        ``f.fn(c1, s1, c2, s2, q3, w1, w2, w3, U1, U2, U3, *consts, x1, x2, x3, *rows)``,
        element for element bit-identical to :meth:`accel_kernel`."""
        key = ("inplace",) + tuple(float(x) for x in damping)
        f = self._accel.get(key)
        if f is None:
            src = self._compile(self._table, self.consts, damping=key[1:])[1]
            f = self._accel[key] = compile_inplace(src)
        return f

    @staticmethod
    def _compile(table: dict[str, list[tuple[tuple[int, ...], str]]], consts: list[object],
                 damping: tuple[float, ...] | None = None):
        gens = _CF_GENS
        lines: list[str] = []
        names: dict[tuple[int, ...], str] = {}

        def mono(e: tuple[int, ...]) -> str:
            if sum(e) == 0:
                return ""
            if e in names:
                return names[e]
            if sum(e) == 1:
                names[e] = gens[e.index(1)]
                return names[e]
            i = max(j for j, x in enumerate(e) if x)        # peel off the last variable
            lower = list(e)
            lower[i] -= 1
            name = f"m{len(names)}"
            lines.append(f"    {name} = {mono(tuple(lower))} * {gens[i]}")
            names[e] = name
            return name

        outs = []
        for out in _CF_OUTPUTS:
            groups: dict[tuple[int, ...], list[str]] = {}
            for e, k in table[out]:
                pos, vel = e[:5] + (0, 0, 0), (0,) * 5 + e[5:]
                pm = mono(pos)
                groups.setdefault(vel, []).append(f"{k} * {pm}" if pm else k)
            parts = []
            for vel, ts in groups.items():
                inner = " + ".join(ts)
                vm = mono(vel)
                parts.append(f"{vm} * ({inner})" if vm else (f"({inner})" if len(ts) > 1 else inner))
            outs.append(f"    {out} = " + (" + ".join(parts) if parts else "0.0"))
        args = ", ".join(f"k{i}" for i in range(len(consts)))
        if damping is None:
            src = (f"def kernel(c1, s1, c2, s2, q3, w1, w2, w3, {args}):\n" + "\n".join(lines + outs)
                   + f"\n    return {', '.join(_CF_OUTPUTS)}\n")
        else:
            zero = {o for o, row in zip(_CF_OUTPUTS, outs) if row.endswith("= 0.0")}
            body = [row for o, row in zip(_CF_OUTPUTS, outs) if o not in zero]
            body += _solve_lines(zero, damping)
            src = (f"def kernel(c1, s1, c2, s2, q3, w1, w2, w3, U1, U2, U3, {args}):\n"
                   + "\n".join(lines + body) + "\n    return x1, x2, x3\n")
        glb: dict[str, object] = {}
        exec(compile(src, "<stanford closed form>", "exec"), glb)  # noqa: S102 (generated above)
        return glb["kernel"], src

    def terms(self, c1, s1, c2, s2, q3, w1, w2, w3):  # type: ignore[no-untyped-def]
        """(B11, B12, B13, B22, B23, B33, h1, h2, h3) from sines/cosines, q3 and q̇."""
        return self._kernel(c1, s1, c2, s2, q3, w1, w2, w3, *self.consts)

    def dynamics_terms(self, q: ArrayLike, qd: ArrayLike) -> tuple[NDArray, NDArray]:
        """``(B(q) [+ diag(extra)], h(q, q̇))`` like :meth:`SerialArm.dynamics_terms`."""
        q_, qd_ = np.asarray(q, float), np.asarray(qd, float)
        s, c = np.sin(q_[..., :2]), np.cos(q_[..., :2])
        out = self.terms(c[..., 0], s[..., 0], c[..., 1], s[..., 1], q_[..., 2],
                         qd_[..., 0], qd_[..., 1], qd_[..., 2])
        batch = np.broadcast_shapes(q_.shape[:-1], qd_.shape[:-1], *(np.shape(x) for x in out))
        b11, b12, b13, b22, b23, b33, h1, h2, h3 = (np.broadcast_to(x, batch) for x in out)
        mass = np.stack([np.stack([b11, b12, b13], -1), np.stack([b12, b22, b23], -1),
                         np.stack([b13, b23, b33], -1)], -2)
        return mass, np.stack([h1, h2, h3], -1)


def _solve_lines(zero: set[str], damping: tuple[float, ...]) -> list[str]:
    """Source of t = U - D w - h and the cofactor solve, structural zeros folded out."""
    Z = None
    ent = {n: (None if n in zero else n) for n in _CF_OUTPUTS}
    lines: list[str] = []

    def mul(x: str | None, y: str | None) -> str | None:
        return None if x is None or y is None else f"{x} * {y}"

    def comb(*terms: tuple[str, str | None]) -> str | None:
        out = ""
        for sign, t in terms:
            if t is None:
                continue
            out = (f"-({t})" if sign == "-" else t) if not out else f"{out} {sign} {t}"
        return out or None

    def let(name: str, expr: str | None) -> str | None:
        if expr is None:
            return Z
        lines.append(f"    {name} = {expr}")
        return name

    t = []
    for j in range(3):
        dj = damping[j]
        dw = None if dj == 0.0 else f"{dj!r} * w{j + 1}"
        t.append(let(f"t{j + 1}", comb(("+", f"U{j + 1}"), ("-", dw), ("-", ent[f"h{j + 1}"]))))
    a, b, c, d, e, f = (ent[n] for n in ("B11", "B12", "B13", "B22", "B23", "B33"))
    A11 = let("A11", comb(("+", mul(d, f)), ("-", mul(e, e))))
    A12 = let("A12", comb(("+", mul(c, e)), ("-", mul(b, f))))
    A13 = let("A13", comb(("+", mul(b, e)), ("-", mul(c, d))))
    A22 = let("A22", comb(("+", mul(a, f)), ("-", mul(c, c))))
    A23 = let("A23", comb(("+", mul(b, c)), ("-", mul(a, e))))
    A33 = let("A33", comb(("+", mul(a, d)), ("-", mul(b, b))))
    let("inv", "1.0 / (" + comb(("+", mul(a, A11)), ("+", mul(b, A12)), ("+", mul(c, A13))) + ")")
    for j, row in enumerate(((A11, A12, A13), (A12, A22, A23), (A13, A23, A33))):
        num = comb(*(("+", mul(r, tt)) for r, tt in zip(row, t)))
        lines.append(f"    x{j + 1} = " + ("0.0 * inv" if num is None else f"({num}) * inv"))
    return lines


#: closed forms built in this process, by (arm fingerprint, extra diagonal): building one costs
#: ~1 ms (126 coefficient evaluations and two kernel compilations), a lookup microseconds
_CF_CACHE: dict[tuple, ClosedFormDynamics] = {}
_CF_CACHE_MAX = 64


def closed_form_dynamics(arm: SerialArm, extra_diag: ArrayLike | None = None) -> ClosedFormDynamics | None:
    """The closed-form model of ``arm`` if it has the Stanford structure, else None.

    Cached per process, keyed by :meth:`SerialArm.fingerprint` and ``extra_diag``: an arm with the
    same parameters gets the same (read-only) :class:`ClosedFormDynamics` back."""
    if not _cf_structure_ok(arm):
        return None
    extra = np.zeros(3) if extra_diag is None else np.asarray(extra_diag, float)
    key = (arm.fingerprint(), extra.shape, extra.tobytes())
    cf = _CF_CACHE.get(key)
    if cf is None:
        cf = ClosedFormDynamics(arm, extra_diag)
        cf.coeff_rows.setflags(write=False)
        for k in cf.consts:
            if isinstance(k, np.ndarray):
                k.setflags(write=False)
        if len(_CF_CACHE) >= _CF_CACHE_MAX:
            _CF_CACHE.pop(next(iter(_CF_CACHE)))
        _CF_CACHE[key] = cf
    return cf


def solve3_sym(a, b, c, d, e, f, t1, t2, t3):  # type: ignore[no-untyped-def]
    """x = M⁻¹ t for the symmetric 3x3 M = [[a, b, c], [b, d, e], [c, e, f]] by cofactors
    (only ``+ - * /``: runs on floats or arrays with identical per-element results)."""
    A11 = d * f - e * e
    A12 = c * e - b * f
    A13 = b * e - c * d
    A22 = a * f - c * c
    A23 = b * c - a * e
    A33 = a * d - b * b
    inv = 1.0 / (a * A11 + b * A12 + c * A13)
    return ((A11 * t1 + A12 * t2 + A13 * t3) * inv, (A12 * t1 + A22 * t2 + A23 * t3) * inv,
            (A13 * t1 + A23 * t2 + A33 * t3) * inv)
