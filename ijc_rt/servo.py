"""Batched joint servos: one C call steps every servo (joints x scenarios).

Buffers are allocated once; ``step`` crosses into C exactly once per call.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ._lib import backend
from .config import ServoConfig, config_list, scheme_code
from .errors import raise_for_code

MAX_JOINTS = 6  # IJC_MAX_JOINTS of csrc/ijc_rt.h (checked against the build)
IN_BASE = ("pos", "vel", "pos_d", "vel_d", "acc_d", "jerk_d", "v_ff")
IN_FIELDS = IN_BASE + tuple(f"bus_pos{j}" for j in range(MAX_JOINTS)) + tuple(
    f"bus_vel{j}" for j in range(MAX_JOINTS))
OUT_FIELDS = ("u", "pos_est", "vel_est", "acc_est", "ref_v", "ref_a", "u_unsat",
              "b0_est", "eps", "trace_f")
BUS_POS = len(IN_BASE)                 # first bus_pos column
BUS_VEL = len(IN_BASE) + MAX_JOINTS    # first bus_vel column

ST_SAT_V_HI, ST_SAT_V_LO = 0x1, 0x2
ST_SAT_A_HI, ST_SAT_A_LO = 0x4, 0x8
ST_SAT_U_HI, ST_SAT_U_LO = 0x10, 0x20
ST_RATE = 0x40
ST_SAT_ANY = 0x7F
ST_AD_LEARN, ST_AD_PROJ, ST_AD_COV, ST_AD_DEADZONE, ST_AD_REJECT = 0x100, 0x200, 0x400, 0x800, 0x1000
ST_AD_ANY = 0x1F00
ST_FAULT_INPUT, ST_FAULT_NUMERIC, ST_FAULT_CONFIG, ST_FAULT = 0x10000, 0x20000, 0x40000, 0x80000
ST_FAULT_ANY = 0xF0000


def decode_status(word: int) -> list[str]:
    """Names of the bits set in a status word."""
    names = {ST_SAT_V_HI: "sat_v_hi", ST_SAT_V_LO: "sat_v_lo", ST_SAT_A_HI: "sat_a_hi",
             ST_SAT_A_LO: "sat_a_lo", ST_SAT_U_HI: "sat_u_hi", ST_SAT_U_LO: "sat_u_lo",
             ST_RATE: "rate", ST_AD_LEARN: "ad_learn", ST_AD_PROJ: "ad_projected",
             ST_AD_COV: "ad_cov_reset", ST_AD_DEADZONE: "ad_deadzone", ST_AD_REJECT: "ad_rejected",
             ST_FAULT_INPUT: "fault_input", ST_FAULT_NUMERIC: "fault_numeric",
             ST_FAULT_CONFIG: "fault_config", ST_FAULT: "fault"}
    return [n for b, n in names.items() if int(word) & b]


class ServoBank:
    """``n`` independent joint servos stepped together.

    ``configs``: one ServoConfig (replicated ``n`` times) or a sequence of them.
    The input buffer ``inputs`` is an (n, 19) real array with columns IN_FIELDS
    (motor-side rad, rad/s, ... the feedforward voltage, then the shared bus:
    positions and velocities of all joints); fill it in place (or pass an
    (n, 19) or (n, 7) array to ``step``; with 7 columns the bus columns are
    left as they are) and read ``outputs`` (n, 10), ``status`` (n,).

    ``bus``: None (the caller fills the bus columns) or the number of joints J
    per scenario: before every step the bus columns of each consecutive group
    of J servos (scenario-major, as run_loop orders them) are filled from the
    group's own ``pos``/``vel`` columns -- what a shared bus would deliver.
    """

    def __init__(self, configs: ServoConfig | Sequence[ServoConfig], n: int | None = None,
                 precision: str = "double", bus: int | None = None) -> None:
        cfg_list = config_list(configs, n, "ServoBank")
        self._be = be = backend(precision)
        if int(be.lib.IJC_MAX_JOINTS) != MAX_JOINTS or int(be.lib.IJC_SERVO_IN_N) != len(IN_FIELDS) \
                or int(be.lib.IJC_SERVO_OUT_N) != len(OUT_FIELDS):
            raise RuntimeError("ijc_rt.servo field tables do not match the compiled core")
        self.n = len(cfg_list)
        if bus is not None:
            bus = int(bus)
            if not (1 <= bus <= MAX_JOINTS) or self.n % bus:
                raise ValueError(f"bus={bus}: must be 1..{MAX_JOINTS} and divide n={self.n}")
        self.bus = bus
        self.configs = cfg_list
        self._servos = be.ffi.new("ijc_servo_t[]", self.n)
        # adaptive servos get their RLS block as separate caller-owned storage
        n_ad = sum(1 for c in cfg_list if scheme_code(c.scheme) == 20)
        self._adapt = be.ffi.new("ijc_adapt_t[]", n_ad) if n_ad else None
        cache: dict[int, Any] = {}
        k_ad = 0
        for i, cfg in enumerate(cfg_list):
            c = cache.get(id(cfg))
            if c is None:
                c = cfg.to_c(be)
                cache[id(cfg)] = c
            if scheme_code(cfg.scheme) == 20:
                be.lib.ijc_servo_attach_adaptive(self._servos + i, self._adapt + k_ad)
                k_ad += 1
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
            a = np.asarray(inputs)
            if a.ndim >= 1 and a.shape[-1] == len(IN_BASE):
                self.inputs[:, :len(IN_BASE)] = a
            else:
                self.inputs[...] = a
        if self.bus is not None:
            J = self.bus
            x = self.inputs.reshape(-1, J, len(IN_FIELDS))
            x[:, :, BUS_POS:BUS_POS + J] = x[:, np.newaxis, :, 0]
            x[:, :, BUS_VEL:BUS_VEL + J] = x[:, np.newaxis, :, 1]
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

    # ---------------------------------------------------------------- adaptive
    def adaptive_state(self, i: int = 0) -> dict[str, Any]:
        """Estimator state of servo ``i`` (scheme 'adaptive'): theta (np,), F (np, np),
        eps, counters, and the crude model (a1, b0) it started from."""
        s = self._servos[i]
        if int(s.p.scheme) != 20 or s.ad == self._be.ffi.NULL or int(s.ad.np) == 0:
            raise ValueError(f"servo {i} is not adaptive")
        n = int(s.ad.np)
        st = s.ad.rls.st
        theta = np.array([float(st.theta[k]) for k in range(n)])
        F = np.array([float(st.F[k]) for k in range(n * n)]).reshape(n, n)
        return {"theta": theta, "F": F, "eps": float(st.eps), "n_updates": int(st.n_updates),
                "n_deadzone": int(st.n_deadzone), "n_rejected": int(st.n_rejected),
                "n_projected": int(st.n_projected), "n_resets": int(st.n_resets),
                "a1_crude": float(s.ad.a1), "b0_crude": float(s.ad.b0),
                "b0_min": float(s.ad.rls.cfg.b0_min), "b0_max": float(s.ad.rls.cfg.b0_max),
                "learn_n": int(s.ad.learn_n)}

    def adaptive_theta(self) -> np.ndarray:
        """theta^ of every (adaptive) servo, (n, np) -- all must have the same model size."""
        return np.stack([self.adaptive_state(i)["theta"] for i in range(self.n)])
