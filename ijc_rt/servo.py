"""Batched joint servos: one C call steps every servo (joints x scenarios).

Buffers are allocated once; ``step`` crosses into C exactly once per call.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ._lib import backend
from .config import ServoConfig
from .errors import raise_for_code

IN_FIELDS = ("pos", "vel", "pos_d", "vel_d", "acc_d", "jerk_d", "v_ff")
OUT_FIELDS = ("u", "pos_est", "vel_est", "acc_est", "ref_v", "ref_a", "u_unsat")

ST_SAT_V_HI, ST_SAT_V_LO = 0x1, 0x2
ST_SAT_A_HI, ST_SAT_A_LO = 0x4, 0x8
ST_SAT_U_HI, ST_SAT_U_LO = 0x10, 0x20
ST_RATE = 0x40
ST_SAT_ANY = 0x7F
ST_FAULT_INPUT, ST_FAULT_NUMERIC, ST_FAULT_CONFIG, ST_FAULT = 0x10000, 0x20000, 0x40000, 0x80000
ST_FAULT_ANY = 0xF0000


def decode_status(word: int) -> list[str]:
    """Names of the bits set in a status word."""
    names = {ST_SAT_V_HI: "sat_v_hi", ST_SAT_V_LO: "sat_v_lo", ST_SAT_A_HI: "sat_a_hi",
             ST_SAT_A_LO: "sat_a_lo", ST_SAT_U_HI: "sat_u_hi", ST_SAT_U_LO: "sat_u_lo",
             ST_RATE: "rate", ST_FAULT_INPUT: "fault_input", ST_FAULT_NUMERIC: "fault_numeric",
             ST_FAULT_CONFIG: "fault_config", ST_FAULT: "fault"}
    return [n for b, n in names.items() if int(word) & b]


class ServoBank:
    """``n`` independent joint servos stepped together.

    ``configs``: one ServoConfig (replicated ``n`` times) or a sequence of them.
    The input buffer ``inputs`` is an (n, 7) real array with columns IN_FIELDS
    (motor-side rad, rad/s, ... and the feedforward voltage); fill it in place
    (or pass an array to ``step``) and read ``outputs`` (n, 7), ``status`` (n,).
    """

    def __init__(self, configs: ServoConfig | Sequence[ServoConfig], n: int | None = None,
                 precision: str = "double") -> None:
        if isinstance(configs, ServoConfig):
            if n is None:
                n = 1
            cfg_list = [configs] * int(n)
        else:
            cfg_list = list(configs)
            if n is not None and n != len(cfg_list):
                raise ValueError(f"n={n} does not match {len(cfg_list)} configs")
        if not cfg_list:
            raise ValueError("ServoBank needs at least one config")
        self._be = be = backend(precision)
        self.n = len(cfg_list)
        self.configs = cfg_list
        self._servos = be.ffi.new("ijc_servo_t[]", self.n)
        cache: dict[int, Any] = {}
        for i, cfg in enumerate(cfg_list):
            c = cache.get(id(cfg))
            if c is None:
                c = cfg.to_c(be)
                cache[id(cfg)] = c
            code = int(be.lib.ijc_servo_init(self._servos + i, c))
            raise_for_code(code, cfg.values(), where=f"servo {i}")
        self.inputs = np.zeros((self.n, len(IN_FIELDS)), dtype=be.dtype)
        self.outputs = np.zeros((self.n, len(OUT_FIELDS)), dtype=be.dtype)
        self.status = np.zeros(self.n, dtype=np.uint32)
        self._in_c = be.ffi.cast("ijc_servo_in_t *", be.ffi.from_buffer(self.inputs))
        self._out_c = be.ffi.cast("ijc_servo_out_t *", be.ffi.from_buffer(self.outputs))
        self._st_c = be.ffi.cast("uint32_t *", be.ffi.from_buffer(self.status))
        self._pos0 = np.zeros(self.n, dtype=be.dtype)
        self._pos0_c = be.ffi.cast("real_t *", be.ffi.from_buffer(self._pos0))

    @property
    def precision(self) -> str:
        return self._be.precision

    def __len__(self) -> int:
        return self.n

    def __repr__(self) -> str:
        schemes = sorted({str(c.scheme) for c in self.configs})
        return f"ServoBank(n={self.n}, schemes={schemes}, precision={self.precision!r})"

    def reset(self, pos0: Any = 0.0) -> None:
        """Reset every servo; the filters start at rest at ``pos0`` [rad] (scalar or (n,))."""
        self._pos0[:] = np.broadcast_to(np.asarray(pos0, dtype=self._be.dtype), (self.n,))
        self._be.lib.ijc_servo_reset_batch(self._servos, self.n, self._pos0_c)

    def step(self, inputs: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """One control period for all servos.  Returns (outputs, status) -- views
        of internal buffers, overwritten by the next call (copy to keep)."""
        if inputs is not None:
            self.inputs[...] = inputs
        self._be.lib.ijc_servo_step_batch(self._servos, self.n, self._in_c, self._out_c, self._st_c)
        return self.outputs, self.status

    @property
    def faults(self) -> np.ndarray:
        """Latched fault bits per servo."""
        return np.array([int(self._servos[i].st.fault) for i in range(self.n)], dtype=np.uint32)

    def integrators(self) -> np.ndarray:
        return np.array([float(self._servos[i].st.pi.I) for i in range(self.n)])

    def state_snapshot(self, i: int = 0) -> dict[str, float]:
        st = self._servos[i].st
        return {"I": float(st.pi.I), "e_prev": float(st.pi.e_prev), "svf_x0": float(st.svf.x[0]),
                "svf_x1": float(st.svf.x[1]), "u_last": float(st.u_last), "fault": int(st.fault)}
