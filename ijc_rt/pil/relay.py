"""``PilRelay``: the relay autotune block ``ijc_relay_*`` executed on the emulated Cortex-M4F.

Same interface as :class:`ijc_rt.core.relay.Relay` in the float build: ``step`` runs one
RELAY_STEP frame on the target, ``reset`` restarts the experiment, ``result`` the measured cycle.
The configuration is validated on the target (RELAY_CONFIG, transactional).

Frames (``firmware_sim/mcu/relay_fw.h``; little-endian, f32 = IEEE-754 binary32)::

    RELAY_CONFIG 0x0C  u8 n | u8 n_cycles | u8 skip_cycles | u8 0 | f32 d bias u_max hyst e_max tol
                       | u32 max_steps | f32 T                 -> 0x8C u8 n | u8 0 | u16 ijc_err_t
    RELAY_STEP   0x0D  u8 n | u8 op (0 step, 1 reset) | u16 0 | n x f32 e
                       -> 0x8D u8 n | u8 op | u16 0 | n x (f32 u period amplitude, u32 cycles, u32 flags)
"""
from __future__ import annotations

import struct
from dataclasses import asdict
from typing import Any

from ..core.errors import raise_for_code
from ..core.relay import RelayConfig, RelayFlag
from .bank import PilServoBank
from .errors import PilError
from .wire import Msg

__all__ = ["PilRelay", "RELAY_CFG_BYTES", "RELAY_OUT_BYTES", "pack_relay_config"]

RELAY_CFG_BYTES = 36
"""RELAY_CONFIG payload (``FW_RELAY_CFG_BYTES``)."""
RELAY_OUT_BYTES = 20
"""Bytes per block of a RELAY_STEP reply (``FW_RELAY_OUT_BYTES``)."""
OP_STEP, OP_RESET = 0, 1
"""RELAY_STEP operations (``FW_RELAY_OP_*``)."""


def pack_relay_config(cfg: RelayConfig, T: float, n: int = 1) -> bytes:
    """The RELAY_CONFIG payload: the float build's rounding of every value.

    Raises
    ------
    ValueError
        A count out of the wire's u8/u32 range (the C validation checks the rest on the target).
    """
    for k, v, hi in (("n_cycles", cfg.n_cycles, 255), ("skip_cycles", cfg.skip_cycles, 255),
                     ("max_steps", cfg.max_steps, 2**32 - 1)):
        if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= hi:
            raise ValueError(f"{k} = {v!r}: must be an integer in 0..{hi} on the wire")
    return struct.pack("<BBBx6fIf", n, cfg.n_cycles, cfg.skip_cycles, cfg.d, cfg.bias, cfg.u_max, cfg.hyst,
                       cfg.e_max, cfg.tol, cfg.max_steps, T)


class PilRelay:
    """One relay autotune block on the emulated Cortex-M4F.

    Parameters
    ----------
    cfg : RelayConfig
    T : float
        Sample period [s].
    count_instructions : bool
        Count the instructions of every ``ijc_relay_step`` (the "step" window); the counts are in
        :attr:`icounts` after :meth:`close`.

    Raises
    ------
    IjcConfigError
        A config ``ijc_relay_validate`` refuses on the target, naming the field.
    PilError
        The emulator did not boot or answer.
    """

    def __init__(self, cfg: RelayConfig, T: float, *, count_instructions: bool = False,
                 timeout: float = 10.0) -> None:
        payload = pack_relay_config(cfg, T)
        self.cfg, self.T = cfg, T
        self.bank = PilServoBank([], count_instructions=count_instructions, timeout=timeout)
        self.icounts: dict[str, Any] | None = None
        self._out = (0.0, 0.0, 0.0, 0)
        try:
            pl = self.bank.request(Msg.RELAY_CONFIG, payload)
            n, _, code = struct.unpack("<BBH", pl)
            if n != 1:
                raise PilError(f"RELAY_CONFIG ack for {n} blocks, sent 1")
            raise_for_code(code, {**asdict(cfg), "T": T}, "Relay (on target)")
        except BaseException:
            self.close()
            raise

    def _frame(self, op: int, e: float) -> tuple[float, RelayFlag]:
        pl = self.bank.request(Msg.RELAY_STEP, struct.pack("<BBHf", 1, op, 0, e))
        if len(pl) != 4 + RELAY_OUT_BYTES or pl[0] != 1 or pl[1] != op:
            raise PilError(f"RELAY_STEP reply of {len(pl)} bytes, op {op}")
        u, period, amp, cycles, flags = struct.unpack_from("<fffII", pl, 4)
        self._out = (u, period, amp, cycles)
        return u, RelayFlag(flags)

    def reset(self) -> None:
        """Start a new experiment on the target."""
        self._frame(OP_RESET, 0.0)

    def step(self, e: float) -> tuple[float, RelayFlag]:
        """One sample on the target: error ``e`` -> (command [V], flags)."""
        return self._frame(OP_STEP, float(e))

    @property
    def result(self) -> tuple[float, float, int]:
        """(period [s], amplitude, cycles) of the last reply."""
        return self._out[1], self._out[2], self._out[3]

    def close(self) -> None:
        """Stop the emulator (idempotent); instruction counts then in :attr:`icounts`."""
        self.bank.close()
        self.icounts = self.bank.icounts

    def __enter__(self) -> "PilRelay":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
