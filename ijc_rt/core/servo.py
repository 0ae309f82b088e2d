"""Batched joint servos: one C call steps every servo (joints x scenarios).

Buffers are allocated once; ``step`` crosses into C exactly once per call.
"""
from __future__ import annotations

import enum
from typing import Any, Sequence

import numpy as np

from ._lib import backend
from .config import ServoConfig, config_list, scheme_code
from .constants import MAX_JOINTS, SERVO_IN_N, SERVO_OUT_N, RlsFact, Scheme, St
from .errors import raise_for_code

IN_BASE = ("pos", "vel", "pos_d", "vel_d", "acc_d", "jerk_d", "v_ff")
#: input columns of ``ijc_servo_in_t`` (csrc/ijc_rt.h): the 7 base signals, then the bus
IN_FIELDS = IN_BASE + tuple(f"bus_pos{j}" for j in range(MAX_JOINTS)) + tuple(
    f"bus_vel{j}" for j in range(MAX_JOINTS))
#: output columns of ``ijc_servo_out_t``
OUT_FIELDS = ("u", "pos_est", "vel_est", "acc_est", "ref_v", "ref_a", "u_unsat",
              "b0_est", "eps", "trace_f")
IN = enum.IntEnum("IN", {name: k for k, name in enumerate(IN_FIELDS)})    #: input column index by name
OUT = enum.IntEnum("OUT", {name: k for k, name in enumerate(OUT_FIELDS)})  #: output column index by name
IN.__doc__ = ("Input column index by name (``IN.pos`` = 0 ... ``IN.bus_vel5``), the columns of "
              "``ijc_servo_in_t``: pos, pos_d [rad], vel, vel_d [rad/s], acc_d [rad/s^2], jerk_d "
              "[rad/s^3], v_ff [V], then bus_pos0.. [rad] and bus_vel0.. [rad/s] (motor side).")
OUT.__doc__ = ("Output column index by name (``OUT.u`` = 0 ...), the columns of ``ijc_servo_out_t``: "
               "u, u_unsat [V], pos_est [rad], vel_est, ref_v [rad/s], acc_est, ref_a [rad/s^2], "
               "b0_est [rad/(s V)], eps [rad/s], trace_f [-] (the last three adaptive only, else 0).")
BUS_POS = int(IN.bus_pos0)    # first bus_pos column
BUS_VEL = int(IN.bus_vel0)    # first bus_vel column
if len(IN_FIELDS) != SERVO_IN_N or len(OUT_FIELDS) != SERVO_OUT_N:  # pragma: no cover - build mismatch
    raise ImportError(f"ijc_rt.core.servo columns ({len(IN_FIELDS)} in, {len(OUT_FIELDS)} out) do not match the "
                      f"compiled core (IJC_SERVO_IN_N = {SERVO_IN_N}, IJC_SERVO_OUT_N = {SERVO_OUT_N})")

#: status-bit names reported by :func:`decode_status` (single bits of :class:`St`, masks excluded)
_STATUS_NAMES = {St.SAT_V_HI: "sat_v_hi", St.SAT_V_LO: "sat_v_lo", St.SAT_A_HI: "sat_a_hi",
                 St.SAT_A_LO: "sat_a_lo", St.SAT_U_HI: "sat_u_hi", St.SAT_U_LO: "sat_u_lo",
                 St.RATE: "rate", St.AD_LEARN: "ad_learn", St.AD_PROJ: "ad_projected",
                 St.AD_COV: "ad_cov_reset", St.AD_DEADZONE: "ad_deadzone", St.AD_REJECT: "ad_rejected",
                 St.FAULT_INPUT: "fault_input", St.FAULT_NUMERIC: "fault_numeric",
                 St.FAULT_CONFIG: "fault_config", St.FAULT: "fault"}


def decode_status(word: int) -> list[str]:
    """Names of the bits set in a servo status word.

    Parameters
    ----------
    word : int
        A status word (``IJC_ST_*`` bits) as returned by :meth:`ServoBank.step`.

    Returns
    -------
    list of str
        ``sat_*``, ``rate``, ``ad_*`` and ``fault*`` names of the set bits.
    """
    return [n for b, n in _STATUS_NAMES.items() if int(word) & b]


class ServoBank:
    """``n`` independent joint servos (``ijc_servo_t``) stepped together by one C call.

    The input buffer ``inputs`` is an (n, 19) real array with columns IN_FIELDS
    (motor-side rad, rad/s, ... the feedforward voltage, then the shared bus:
    positions and velocities of all joints); fill it in place (or pass an
    (n, 19) or (n, 7) array to ``step``; with 7 columns the bus columns are
    left as they are) and read ``outputs`` (n, 10), ``status`` (n,).

    ``bus``: None (the caller fills the bus columns) or the number of joints J
    per scenario: before every step the bus columns of each consecutive group
    of J servos (scenario-major, as run_loop orders them) are filled from the
    group's own ``pos``/``vel`` columns -- what a shared bus would deliver.

    Parameters
    ----------
    configs : ServoConfig or sequence of ServoConfig
        One configuration (replicated ``n`` times) or one per servo.
    n : int or None
        Number of servos when ``configs`` is a single config (None: 1); with a sequence it must
        equal its length.
    precision : {'double', 'float'}
        Which build of the C core runs the servos.
    bus : int or None
        Joints per scenario J (1..``MAX_JOINTS``, dividing ``n``) whose bus columns the bank fills
        itself; None: the caller fills them.

    Raises
    ------
    IjcConfigError
        Naming the first rejected field of a config (``where`` = ``servo i``).
    ValueError
        When ``n`` and the configs disagree, there are no configs, or ``bus`` is out of range.
    """

    #: names of the output columns (what the rig records beyond the first 7)
    out_fields = OUT_FIELDS

    def __init__(self, configs: ServoConfig | Sequence[ServoConfig], n: int | None = None,
                 precision: str = "double", bus: int | None = None) -> None:
        cfg_list = config_list(configs, n, "ServoBank")
        self._be = be = backend(precision)
        self.n = len(cfg_list)
        if bus is not None:
            bus = int(bus)
            if not (1 <= bus <= MAX_JOINTS) or self.n % bus:
                raise ValueError(f"bus={bus}: must be 1..{MAX_JOINTS} and divide n={self.n}")
        self.bus = bus
        self.configs = cfg_list
        self._servos = be.ffi.new("ijc_servo_t[]", self.n)
        # adaptive servos get their RLS block as separate caller-owned storage
        schemes: dict[int, int] = {}          # scheme code per distinct config object
        for c in cfg_list:
            if id(c) not in schemes:
                schemes[id(c)] = scheme_code(c.scheme)
        n_ad = sum(1 for c in cfg_list if schemes[id(c)] == Scheme.adaptive)
        self._adapt = be.ffi.new("ijc_adapt_t[]", n_ad) if n_ad else None
        cache: dict[int, Any] = {}
        k_ad = 0
        for i, cfg in enumerate(cfg_list):
            c = cache.get(id(cfg))
            if c is None:
                c = cfg.to_c(be)
                cache[id(cfg)] = c
            if schemes[id(cfg)] == Scheme.adaptive:
                be.lib.ijc_servo_attach_adaptive(self._servos + i, self._adapt + k_ad)
                k_ad += 1
            code = int(be.lib.ijc_servo_init(self._servos + i, c))
            if code:                         # values() only to quote a refused field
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
        """Build of the C core in use ('double' or 'float')."""
        return self._be.precision

    def __len__(self) -> int:
        return self.n

    def __repr__(self) -> str:
        schemes = sorted({str(c.scheme) for c in self.configs})
        return f"ServoBank(n={self.n}, schemes={schemes}, precision={self.precision!r})"

    def reset(self, pos0: Any = 0.0) -> None:
        """Reset every servo (integrators, filters, rate limiters, latched faults).

        Parameters
        ----------
        pos0 : float or array_like of shape (n,)
            Position [rad, motor side] the filters start at rest at.
        """
        self._pos0[:] = np.broadcast_to(np.asarray(pos0, dtype=self._be.dtype), (self.n,))
        self._be.lib.ijc_servo_reset_batch(self._servos, self.n, self._pos0_c)

    def step(self, inputs: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """One control period for all servos (one C call).

        Parameters
        ----------
        inputs : array_like or None
            (n, 19) inputs (columns :data:`IN_FIELDS`), or (n, 7) base inputs (the bus columns are
            left as they are); one row ((19,), (7,), (1, 19) or (1, 7)) is given to every servo;
            None: use :attr:`inputs` as filled in place.  Any other shape, or values that are not
            numbers, raise ValueError naming the shape.

        Returns
        -------
        outputs : numpy.ndarray
            (n, 10) outputs, columns :data:`OUT_FIELDS` (see :class:`OUT` for units).
        status : numpy.ndarray of uint32
            (n,) status words (:class:`ijc_rt.core.constants.St` bits; :func:`decode_status` names them).

        Notes
        -----
        Both are views of internal buffers, overwritten by the next call (copy to keep).
        """
        if inputs is not None:
            try:
                a = np.asarray(inputs, dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"ServoBank.step: inputs must be numbers ({exc})") from None
            rows_ok = a.ndim == 1 or (a.ndim == 2 and a.shape[0] in (1, self.n))
            if rows_ok and a.shape[-1] == len(IN_BASE):
                self.inputs[:, :len(IN_BASE)] = a
            elif rows_ok and a.shape[-1] == len(IN_FIELDS):
                self.inputs[...] = a
            else:
                raise ValueError(f"ServoBank.step: inputs of shape {a.shape}: expected ({self.n}, {len(IN_FIELDS)}) "
                                 f"or ({self.n}, {len(IN_BASE)}) for n = {self.n} servos (or one such row for all)")
        if self.bus is not None:
            J = self.bus
            x = self.inputs.reshape(-1, J, len(IN_FIELDS))
            x[:, :, BUS_POS:BUS_POS + J] = x[:, np.newaxis, :, 0]
            x[:, :, BUS_VEL:BUS_VEL + J] = x[:, np.newaxis, :, 1]
        self._be.lib.ijc_servo_step_batch(self._servos, self.n, self._in_c, self._out_c, self._st_c)
        return self.outputs, self.status

    def set_gains(self, configs: ServoConfig | Sequence[ServoConfig]) -> None:
        """Bumpless gain change of every servo (``ijc_servo_set_gains``), all or nothing.

        Call between two steps with :attr:`inputs` holding the next period's input (the rig
        fills them just before :meth:`step`): each integrator is re-scaled so that this next
        period gives the same command before the voltage limit as the old gains would.

        Parameters
        ----------
        configs : ServoConfig or sequence of ServoConfig
            The running configs with new gains (K_P, T_P, K_V, T_V, K_A, T_A, ff_k_m, ff_T_m);
            one, or one per servo.

        Raises
        ------
        IjcConfigError
            Naming the servo and the rejected field (``IJC_E_GAINS``: more than the gains
            changed, or an adaptive servo); then no servo was changed.
        """
        be = self._be
        cfg_list = config_list(configs, self.n, "set_gains")
        if len(cfg_list) != self.n:
            raise ValueError(f"set_gains: {len(cfg_list)} configs for {self.n} servos")
        trial = be.ffi.new("ijc_servo_t[]", self.n)
        be.ffi.memmove(trial, self._servos, be.ffi.sizeof("ijc_servo_t") * self.n)
        for i, cfg in enumerate(cfg_list):
            code = int(be.lib.ijc_servo_set_gains(trial + i, cfg.to_c(be), self._in_c + i))
            if code:
                raise_for_code(code, cfg.values(), where=f"servo {i} (set_gains)")
        be.ffi.memmove(self._servos, trial, be.ffi.sizeof("ijc_servo_t") * self.n)
        self.configs = cfg_list

    def reinit(self, configs: ServoConfig | Sequence[ServoConfig], pos0: Any) -> None:
        """Plain re-initialisation with new configs (``ijc_servo_init`` + reset at ``pos0``): the
        comparison for :meth:`set_gains` -- integrators restart at 0, so the command jumps.

        Parameters
        ----------
        configs : ServoConfig or sequence of ServoConfig
            New configs (fixed-gain schemes).
        pos0 : float or array_like of shape (n,)
            Measured position [rad, motor side] the filters restart at.

        Raises
        ------
        IjcConfigError
            Naming the servo and the rejected field.
        """
        be = self._be
        cfg_list = config_list(configs, self.n, "reinit")
        for i, cfg in enumerate(cfg_list):
            code = int(be.lib.ijc_servo_init(self._servos + i, cfg.to_c(be)))
            if code:
                raise_for_code(code, cfg.values(), where=f"servo {i}")
        self.configs = cfg_list
        self.reset(pos0)

    def batch_step_pointer(self) -> tuple[int, int, int]:
        """Addresses for a C caller that steps this bank itself.

        The caller passes :attr:`inputs`, :attr:`outputs`, :attr:`status` (and fills the bus
        columns itself); both addresses stay valid while the bank lives.  Used by the fused rig
        period (``firmware_sim.fused``), which must not import this package.

        Returns
        -------
        function : int
            Address of this build's ``ijc_servo_step_batch``
            (``void (*)(void *, size_t, const void *, void *, uint32_t *)``).
        servos : int
            Address of the bank's ``ijc_servo_t`` array.
        size : int
            ``sizeof(ijc_servo_t)`` in this build [B]: servo i is at ``servos + i * size`` (a caller
            may step a contiguous range of servos).
        """
        ffi, lib = self._be.ffi, self._be.lib
        fn = ffi.cast("uintptr_t", ffi.addressof(lib, "ijc_servo_step_batch"))
        return int(fn), int(ffi.cast("uintptr_t", self._servos)), int(ffi.sizeof("ijc_servo_t"))

    @property
    def faults(self) -> np.ndarray:
        """Latched fault bits per servo."""
        return np.array([int(self._servos[i].st.fault) for i in range(self.n)], dtype=np.uint32)

    def state_snapshot(self, i: int = 0) -> dict[str, float]:
        """Internal state of servo ``i``, for tests and debugging.

        Parameters
        ----------
        i : int
            Servo index, 0..n-1.

        Returns
        -------
        dict
            ``I`` (integrator [V]), ``e_prev`` (previous PI input), ``svf_x0``, ``svf_x1`` (filter
            states), ``u_last`` (last good command [V]) and ``fault`` (latched fault bits).
        """
        st = self._servos[i].st
        return {"I": float(st.pi.I), "e_prev": float(st.pi.e_prev), "svf_x0": float(st.svf.x[0]),
                "svf_x1": float(st.svf.x[1]), "u_last": float(st.u_last), "fault": int(st.fault)}

    # ---------------------------------------------------------------- adaptive
    def adaptive_state(self, i: int = 0) -> dict[str, Any]:
        """Estimator state of an adaptive servo.

        Parameters
        ----------
        i : int
            Servo index, 0..n-1; its scheme must be 'adaptive'.

        Returns
        -------
        dict
            ``theta`` (np,) and ``F`` (np, np) of the RLS estimator, ``fact`` ('ud' or 'full') and
            for U-D its factors ``ud`` = (U, d) (else None), ``eps`` [rad/s], the counters
            ``n_updates``, ``n_deadzone``, ``n_rejected``, ``n_projected``, ``n_resets``, the crude
            model ``a1_crude`` [-], ``b0_crude`` [rad/(s V)] it started from, the projection interval
            ``b0_min``, ``b0_max`` [rad/(s V)] and ``learn_n`` (learning samples left).

        Raises
        ------
        ValueError
            When servo ``i`` is not adaptive.
        """
        s = self._servos[i]
        if int(s.p.scheme) != Scheme.adaptive or s.ad == self._be.ffi.NULL or int(s.ad.np) == 0:
            raise ValueError(f"servo {i} is not adaptive")
        n = int(s.ad.np)
        st = s.ad.rls.st
        theta = np.array([float(st.theta[k]) for k in range(n)])
        F = np.zeros((n, n), self._be.dtype)
        self._be.lib.ijc_rls_covariance(self._be.ffi.addressof(s.ad.rls), self._be.ptr(F))
        fact = RlsFact(int(s.ad.rls.cfg.fact)).name
        S = np.array([float(st.F[k]) for k in range(n * n)]).reshape(n, n)
        ud = (np.triu(S, 1) + np.eye(n), np.diag(S).copy()) if fact == "ud" else None
        return {"theta": theta, "F": F.astype(float), "fact": fact, "ud": ud, "eps": float(st.eps), "n_updates": int(st.n_updates),
                "n_deadzone": int(st.n_deadzone), "n_rejected": int(st.n_rejected),
                "n_projected": int(st.n_projected), "n_resets": int(st.n_resets),
                "a1_crude": float(s.ad.a1), "b0_crude": float(s.ad.b0),
                "b0_min": float(s.ad.rls.cfg.b0_min), "b0_max": float(s.ad.rls.cfg.b0_max),
                "learn_n": int(s.ad.learn_n)}

    def set_adaptive_theta(self, i: int, theta: Any) -> None:
        """Overwrite the parameter estimate θ̂ of adaptive servo ``i`` (after :meth:`reset`): a
        run that starts from a vector an earlier run has learned (thesis Fig. 5.10).

        Parameters
        ----------
        i : int
            Servo index, 0..n-1; its scheme must be 'adaptive'.
        theta : array_like of shape (np,)
            Finite estimates; ``theta[0]`` (b̂0) within the servo's ``[b0_min, b0_max]``.

        Raises
        ------
        ValueError
            When servo ``i`` is not adaptive, or ``theta`` has the wrong size, a non-finite
            entry or b̂0 outside its interval (naming the value).
        """
        st = self.adaptive_state(i)
        th = np.asarray(theta, float).ravel()
        if th.size != st["theta"].size:
            raise ValueError(f"theta has {th.size} entries, servo {i} estimates {st['theta'].size}")
        if not np.all(np.isfinite(th)):
            raise ValueError(f"theta = {th.tolist()!r}: every entry must be finite")
        if not st["b0_min"] <= th[0] <= st["b0_max"]:
            raise ValueError(f"theta[0] (b0) = {th[0]!r}: must be within [{st['b0_min']}, {st['b0_max']}]")
        dst = self._servos[i].ad.rls.st.theta
        for k, x in enumerate(th):
            dst[k] = float(x)
