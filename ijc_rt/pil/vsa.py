"""``PilVsaCommand``: the VSA command block ``ijc_vsa_*`` executed on the emulated Cortex-M4F.

Same interface as :class:`ijc_rt.core.vsa.VsaCommand` (float precision implied): ``step`` and
``reset`` run on the target, one VSA_STEP frame per call for all ``n`` blocks; the
configuration is validated on the target (VSA_CONFIG, transactional: a rejected config
leaves the running blocks as they were).  The closed forms (``stiffness``, ``preset``,
``split``, ``merge``, ``load_torque``) and ``sigma_range`` are analysis functions and are
computed by the host float build of the same sources and configuration.

Frames (``firmware_sim/mcu/vsa_fw.h``; little-endian, f32 = IEEE-754 binary32)::

    VSA_CONFIG 0x08  u8 n | u8 law | u8 cmd | u8 0 | f32 k a defl_max preset_max gear
                                                           -> 0x88 u8 n | u8 0 | u16 ijc_err_t
    VSA_STEP   0x09  u8 n | u8 op (0 step, 1 reset) | u16 0 | n x (f32 qbar, f32 cmd)
                     -> 0x89 u8 n | u8 op | u16 0 | n x (f32 theta1 theta2 motor1 motor2 qbar p sigma,
                                                        u32 flags)
"""
from __future__ import annotations

import struct
from dataclasses import asdict
from typing import Any

import numpy as np

from ..core._lib import backend
from ..core.errors import IjcConfigError, raise_for_code
from ..core.vsa import OUT_FIELDS, VsaCommand, VsaConfig, cfg_to_c
from .bank import PilServoBank
from .errors import PilError
from .wire import Msg

__all__ = ["PilVsaCommand", "VSA_CFG_BYTES", "VSA_OUT_BYTES", "VSA_VERSION", "pack_vsa_config"]

VSA_VERSION = 1
"""Layout version of the VSA frames (``FW_VSA_VERSION``, HELLO byte 27)."""
VSA_CFG_BYTES = 24
"""VSA_CONFIG payload (``FW_VSA_CFG_BYTES``)."""
VSA_IN_BYTES = 8
"""Bytes per block of a VSA_STEP request (``FW_VSA_IN_BYTES``)."""
VSA_OUT_BYTES = 32
"""Bytes per block of a VSA_STEP reply (``FW_VSA_OUT_BYTES``)."""
OP_STEP, OP_RESET = 0, 1
"""VSA_STEP operations (``FW_VSA_OP_*``)."""


def pack_vsa_config(config: VsaConfig, n: int) -> bytes:
    """The VSA_CONFIG payload for ``n`` blocks, from the host float build's ``ijc_vsa_cfg_t``.

    Parameters
    ----------
    config : VsaConfig
        The configuration (enum names and value types checked here, ranges on the target).
    n : int
        Number of blocks.

    Returns
    -------
    bytes
        :data:`VSA_CFG_BYTES` bytes.

    Raises
    ------
    ijc_rt.core.errors.IjcConfigError
        An unknown law / cmd name or a non-real value, naming the field.
    """
    c = cfg_to_c(config, backend("float"))
    return struct.pack("<BBBx5f", n, int(c.law), int(c.cmd), float(c.k), float(c.a), float(c.defl_max),
                       float(c.preset_max), float(c.gear))


class PilVsaCommand:
    """``n`` VSA command blocks on the emulated Cortex-M4F (one configuration).

    Parameters
    ----------
    config : VsaConfig or None, optional
        The configuration (None: the default).
    n : int, optional
        Number of blocks, 1 .. the firmware's ``vsa_max`` (HELLO).
    precision : {"float"}, optional
        Only "float" (the target's real_t); present for the VsaCommand signature.
    bank : PilServoBank or None, optional
        Run on this bank's target (the one servoing the motors; closed with the bank).
        None: open an emulator of its own (no servos), closed by :meth:`close`.
    transport : {"semihost", "uart"}, optional
        Link of an own emulator.
    timeout : float, optional
        Seconds to wait for each reply of an own emulator [s].

    Raises
    ------
    ijc_rt.core.errors.IjcConfigError
        A config rejected by ``ijc_vsa_validate`` on the target, naming the field and code.
    ValueError
        ``n`` not a positive integer, more than the firmware holds, or a precision other
        than "float".
    PilError
        The emulator did not boot or answer, or its firmware has no VSA frames.
    """

    def __init__(self, config: VsaConfig | None = None, n: int = 1, precision: str = "float", *,
                 bank: PilServoBank | None = None, transport: str = "semihost", timeout: float = 10.0) -> None:
        if precision != "float":
            raise ValueError(f"precision: the target's real_t is float, got {precision!r}")
        if isinstance(n, bool) or int(n) != n or n < 1:
            raise IjcConfigError(0, "n", n, "number of blocks must be a positive integer")
        cfg = config or VsaConfig()
        self.n = int(n)
        payload = pack_vsa_config(cfg, self.n)          # Python-side errors first
        self._own = bank is None
        self.bank = PilServoBank([], transport=transport, timeout=timeout) if bank is None else bank
        try:
            info = self.bank.info
            if info.get("vsa_max", 0) == 0 or info.get("vsa_version") != VSA_VERSION:
                raise PilError(f"firmware has no VSA frames of layout {VSA_VERSION} (vsa_max "
                               f"{info.get('vsa_max')}, version {info.get('vsa_version')}): make cross-fw")
            if self.n > info["vsa_max"]:
                raise ValueError(f"n={self.n} VSA blocks > the firmware's {info['vsa_max']}")
            self.config = cfg
            self._configure(cfg, payload)
        except BaseException:
            self.close()
            raise
        self._rec = np.empty((self.n, VSA_OUT_BYTES), np.uint8)

    def _configure(self, cfg: VsaConfig, payload: bytes) -> None:
        pl = self.bank.request(Msg.VSA_CONFIG, payload)
        n, _, code = struct.unpack("<BBH", pl)
        if n != self.n:
            raise PilError(f"VSA_CONFIG ack for {n} blocks, sent {self.n}")
        raise_for_code(code, asdict(cfg), "VsaCommand (on target)")
        self.config = cfg
        self._host = VsaCommand(cfg, 1, precision="float")   # the closed forms (analysis, host)

    def configure(self, config: VsaConfig) -> None:
        """Reconfigure every block (VSA_CONFIG); the blocks restart at qbar = 0, p = 0.

        Transactional: a config rejected on the target raises and leaves the running blocks
        (and :attr:`config`) exactly as they were.

        Parameters
        ----------
        config : VsaConfig
            The new configuration.

        Raises
        ------
        ijc_rt.core.errors.IjcConfigError
            Rejected (by the Python-side checks or ``ijc_vsa_validate`` on the target).
        """
        self._configure(config, pack_vsa_config(config, self.n))

    def __repr__(self) -> str:
        return f"PilVsaCommand({self.config!r}, n={self.n}, alive={self.bank.alive})"

    @property
    def sigma_range(self) -> tuple[float, float]:
        """Achievable stiffness at equilibrium [N·m/rad], (at p = 0, at p = preset_max)."""
        return self._host.sigma_range

    def _frame(self, op: int, qbar: Any, cmd: Any) -> tuple[dict[str, np.ndarray], np.ndarray]:
        x = np.empty((self.n, 2), "<f4")
        x[:, 0] = np.broadcast_to(np.asarray(qbar, float), (self.n,))
        x[:, 1] = np.broadcast_to(np.asarray(cmd, float), (self.n,))
        pl = self.bank.request(Msg.VSA_STEP, struct.pack("<BBH", self.n, op, 0) + x.tobytes())
        if len(pl) != 4 + VSA_OUT_BYTES * self.n or pl[0] != self.n or pl[1] != op:
            raise PilError(f"VSA_STEP reply of {len(pl)} bytes for {self.n} blocks, op {op}")
        rec = np.frombuffer(pl, np.uint8, offset=4).reshape(self.n, VSA_OUT_BYTES)
        out = rec[:, :-4].copy().view("<f4").astype(np.float32)
        flags = rec[:, -4:].copy().view("<u4")[:, 0].astype(np.uint32)
        return {name: out[:, i] for i, name in enumerate(OUT_FIELDS)}, flags

    def reset(self, qbar0: Any = 0.0) -> None:
        """Reset every block on the target, output held at ``qbar0`` [rad] with preset 0.

        Parameters
        ----------
        qbar0 : float or array_like
            Equilibrium [rad], scalar or (n,); a non-finite value becomes 0 (the C rule).
        """
        self._frame(OP_RESET, qbar0, 0.0)

    def step(self, qbar: Any, cmd: Any) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """One sample of every block on the target (one VSA_STEP frame).

        Parameters
        ----------
        qbar : float or array_like
            Equilibrium [rad], broadcast to (n,).
        cmd : float or array_like
            Preset [rad] or stiffness [N·m/rad] (``config.cmd``), broadcast to (n,).

        Returns
        -------
        out : dict of str to ndarray
            (n,) float32 theta1, theta2, motor1, motor2, qbar, p, sigma.
        flags : ndarray
            (n,) uint32, bit-or of VSA_LO / VSA_HI / VSA_FAULT.
        """
        return self._frame(OP_STEP, qbar, cmd)

    # ---------------------------------------------------- closed forms (host float build)
    def stiffness(self, p: Any) -> np.ndarray:
        """Closed-form stiffness at equilibrium [N·m/rad] (host float build)."""
        return self._host.stiffness(p)

    def preset(self, sigma: Any) -> np.ndarray:
        """Preset [rad] for a stiffness in ``sigma_range`` (host float build)."""
        return self._host.preset(sigma)

    def split(self, qbar: Any, p: Any) -> tuple[np.ndarray, np.ndarray]:
        """(qbar, p) -> (theta1, theta2) [rad] (host float build)."""
        return self._host.split(qbar, p)

    def merge(self, theta1: Any, theta2: Any) -> tuple[np.ndarray, np.ndarray]:
        """(theta1, theta2) -> (qbar, p) [rad] (host float build)."""
        return self._host.merge(theta1, theta2)

    def load_torque(self, x: Any, p: Any) -> np.ndarray:
        """Static external torque [N·m] at qbar + x for preset p (host float build)."""
        return self._host.load_torque(x, p)

    def close(self) -> None:
        """Stop an own emulator (a shared bank is left to its owner); idempotent."""
        if self._own:
            self.bank.close()

    def __enter__(self) -> "PilVsaCommand":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
