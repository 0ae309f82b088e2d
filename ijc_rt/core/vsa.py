"""Binding of the VSA command block ``ijc_vsa_*`` (csrc/ijc_vsa.c, docs/theory.md §9).

:class:`VsaCommand` holds ``n`` blocks (one per VSA joint or scenario) with one
configuration, and steps them all in one C call: equilibrium ``qbar`` [rad] and the
coactivation input (preset p [rad] or stiffness [N·m/rad]) in, the two motor references
out.  The closed forms (stiffness of a preset, preset of a stiffness, split, merge, static
load torque) refuse invalid requests with :class:`~ijc_rt.core.errors.IjcConfigError`
naming the argument and the ``ijc_err_t`` code.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np

from ._lib import backend
from .constants import VsaCmd, VsaFlag, VsaLaw, enum_value
from .errors import IjcConfigError, as_real, raise_for_code

__all__ = ["VsaConfig", "VsaCommand", "cfg_to_c", "VSA_LO", "VSA_HI", "VSA_FAULT"]

#: flags of :meth:`VsaCommand.step` (``IJC_VSA_*`` of csrc/ijc_rt.h)
VSA_LO, VSA_HI, VSA_FAULT = VsaFlag.LO, VsaFlag.HI, VsaFlag.FAULT
OUT_FIELDS = ("theta1", "theta2", "motor1", "motor2", "qbar", "p", "sigma")


def _raise(code: int, values: dict[str, Any], where: str) -> None:
    """IjcConfigError for a non-zero ``IJC_E_*`` code (the one error table, ijc_rt.core.errors)."""
    raise_for_code(code, values, where)


@dataclass(frozen=True)
class VsaConfig:
    """Configuration of the command block (units as in csrc/ijc_rt.h).

    law: 'sinh' (qbmove Advanced, ``τ = −k sinh(a x)``) or 'exp' (seed, k = α, a = β).
    k [N·m] > 0, a [1/rad] > 0, defl_max [rad] > 0, preset_max [rad] in [0, defl_max],
    gear [motor rad / output rad] > 0, cmd: 'preset' (second input in rad) or 'stiffness'
    (N·m/rad)."""

    law: Literal["sinh", "exp"] = "sinh"
    k: float = 0.0222
    a: float = 6.7328
    defl_max: float = 0.8
    preset_max: float = 0.8
    gear: float = 1.0
    cmd: Literal["preset", "stiffness"] = "preset"


def cfg_to_c(cfg: VsaConfig, be: Any) -> Any:
    """A new ``ijc_vsa_cfg_t *`` of backend ``be`` holding ``cfg`` (enum names and value
    types checked, :class:`~ijc_rt.core.errors.IjcConfigError` naming the field; ranges are C's)."""
    c = be.ffi.new("ijc_vsa_cfg_t *")
    c.law, c.cmd = enum_value(VsaLaw, cfg.law, "law"), enum_value(VsaCmd, cfg.cmd, "cmd")
    c.k, c.a = as_real(cfg.k, "k"), as_real(cfg.a, "a")
    c.defl_max, c.preset_max, c.gear = (as_real(cfg.defl_max, "defl_max"), as_real(cfg.preset_max, "preset_max"),
                                        as_real(cfg.gear, "gear"))
    return c


class VsaCommand:
    """``n`` VSA command blocks (one configuration), batched numpy in/out."""

    def __init__(self, config: VsaConfig | None = None, n: int = 1, precision: str = "double") -> None:
        cfg = config or VsaConfig()
        if int(n) != n or n < 1:
            raise IjcConfigError(0, "n", n, "number of blocks must be a positive integer")
        self._be = be = backend(precision)
        self.config, self.n = cfg, int(n)
        c = cfg_to_c(cfg, be)
        self._c = be.ffi.new("ijc_vsa_t[]", self.n)
        for i in range(self.n):
            code = int(be.lib.ijc_vsa_init(be.ffi.addressof(self._c, i), c))
            _raise(code, asdict(cfg), "VsaCommand")
        self._out = be.ffi.new("ijc_vsa_out_t[]", self.n)
        self._outbuf = np.frombuffer(be.ffi.buffer(self._out), dtype=be.dtype).reshape(self.n, len(OUT_FIELDS))

    def __repr__(self) -> str:
        return f"VsaCommand({self.config!r}, n={self.n}, precision={self._be.precision!r})"

    @property
    def sigma_range(self) -> tuple[float, float]:
        """Achievable stiffness at equilibrium [N·m/rad], (at p = 0, at p = preset_max)."""
        return float(self._c[0].sigma_min), float(self._c[0].sigma_max)

    def reset(self, qbar0: Any = 0.0) -> None:
        """Reset every block, output held at equilibrium ``qbar0`` [rad] with preset 0."""
        q = np.broadcast_to(np.asarray(qbar0, float), (self.n,))
        for i in range(self.n):
            self._be.lib.ijc_vsa_reset(self._be.ffi.addressof(self._c, i), float(q[i]))

    def step(self, qbar: Any, cmd: Any) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """One sample of every block: ``qbar`` and ``cmd`` broadcast to (n,).

        Returns ({field: (n,) array} for theta1, theta2, motor1, motor2, qbar, p, sigma;
        flags (n,) uint32, bit-or of VSA_LO / VSA_HI / VSA_FAULT)."""
        be = self._be
        qb = be.as_real_array(np.broadcast_to(np.asarray(qbar, float), (self.n,)))
        cm = be.as_real_array(np.broadcast_to(np.asarray(cmd, float), (self.n,)))
        flags = np.empty(self.n, dtype=np.uint32)
        be.lib.ijc_vsa_step_batch(self._c, self.n, be.ptr(qb), be.ptr(cm), self._out, be.ptr(flags, "uint32_t *"))
        out = self._outbuf.copy()
        return {name: out[:, i] for i, name in enumerate(OUT_FIELDS)}, flags

    # ------------------------------------------------------------------ closed forms
    def _scalar_call(self, fname: str, args: tuple[float, ...], names: tuple[str, ...], n_out: int) -> tuple[float, ...]:
        be = self._be
        outs = [be.ffi.new("real_t *") for _ in range(n_out)]
        code = int(getattr(be.lib, fname)(self._c, *args, *outs))
        _raise(code, dict(zip(names, args)), fname)
        return tuple(float(o[0]) for o in outs)

    def _map(self, fname: str, names: tuple[str, ...], n_out: int, *arrays: Any) -> tuple[np.ndarray, ...]:
        """Apply a closed form elementwise (not a hot path: one C call per element)."""
        b = np.broadcast_arrays(*(np.asarray(a, float) for a in arrays))
        res = np.empty((n_out,) + b[0].shape)
        for idx in np.ndindex(b[0].shape):
            res[(slice(None),) + idx] = self._scalar_call(fname, tuple(float(x[idx]) for x in b), names, n_out)
        return tuple(res)

    def stiffness(self, p: Any) -> np.ndarray:
        """Closed-form stiffness at equilibrium [N·m/rad] for presets p [rad] in [0, preset_max]."""
        return self._map("ijc_vsa_stiffness", ("p",), 1, p)[0]

    def preset(self, sigma: Any) -> np.ndarray:
        """Preset [rad] for a stiffness in ``sigma_range``; refuses others (code 210)."""
        return self._map("ijc_vsa_preset", ("sigma",), 1, sigma)[0]

    def split(self, qbar: Any, p: Any) -> tuple[np.ndarray, np.ndarray]:
        """(qbar, p) -> gearbox-output references (theta1, theta2) [rad]."""
        t1, t2 = self._map("ijc_vsa_split", ("qbar", "p"), 2, qbar, p)
        return t1, t2

    def merge(self, theta1: Any, theta2: Any) -> tuple[np.ndarray, np.ndarray]:
        """(theta1, theta2) -> (qbar, p) [rad]."""
        qb, p = self._map("ijc_vsa_merge", ("theta1", "theta2"), 2, theta1, theta2)
        return qb, p

    def load_torque(self, x: Any, p: Any) -> np.ndarray:
        """Static external torque [N·m] holding the link at qbar + x; refuses |x| + p > defl_max."""
        return self._map("ijc_vsa_load_torque", ("x", "p"), 1, x, p)[0]
