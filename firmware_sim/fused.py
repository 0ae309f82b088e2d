"""The fused control period: :func:`firmware_sim.rig.run_loop` in C, chunk by chunk.

Where the loop has no Python in it -- a :class:`~firmware_sim.plant.ManipulatorPlant` on its
compiled fast path (Stanford structure, static drive, no Coulomb friction), a servo bank that
hands out its C batch step (``ServoBank.batch_step_pointer``), no per-tick callback -- one call of
``fused_run`` (``firmware_sim/_fused_period.c``, compiled into ``firmware_sim._stanford_c``) runs
a whole chunk of control periods for the whole batch: sensors, servo step, DAC and hold, drive,
RK4 substeps, limit detection and the log rows.  Python only draws the sensor noise of the chunk
(the same ``numpy.random.Generator`` calls, :meth:`firmware_sim.sensors.Noise.draw`), switches
the arm at a scheduled period (a payload grasp) and reports limit warnings.

Every operation is the reference path's (:mod:`firmware_sim.rig` with the compiled plant kernel),
in the same order, so the two give the same bits (``tests/test_fused_period.py``).
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from . import ckernel

__all__ = ["AVAILABLE", "why_not_fused", "run_fused"]

try:
    from ._stanford_c import ffi as _ffi, lib as _lib
    AVAILABLE = ckernel.AVAILABLE and hasattr(_lib, "fused_run")
except ImportError:  # pragma: no cover - only on a build without the extension
    _ffi = _lib = None
    AVAILABLE = False

#: noise samples drawn per chunk at most (bounds the chunk's scratch memory; 2 x 8 B each)
CHUNK_SAMPLES = 1 << 16
_MAX_OUT = 16


def why_not_fused(servos: Any, plant: Any, on_tick: Any, disturbance: Any, record_extra: Any) -> str | None:
    """None when :func:`run_fused` can run this loop, else the reason it cannot (one phrase)."""
    if not AVAILABLE:
        return "the compiled kernel firmware_sim._stanford_c is not built"
    if on_tick is not None or record_extra is not None:
        return "a Python callback runs every period (on_tick / record_extra)"
    if disturbance is not None and not isinstance(disturbance, np.ndarray):
        return "the disturbance is a Python callable"
    ptr = getattr(servos, "batch_step_pointer", None)
    if ptr is None:
        return f"{type(servos).__name__} has no C batch step (centralized controller, PIL bank)"
    model = getattr(plant, "period_model", None)
    if model is None or model() is None:
        return "the plant is not the compiled Stanford fast path (other arm, inductive drive, Coulomb friction)"
    if plant.n_joints != 3:
        return "the fused period is written for 3 joints"
    if servos.outputs.shape[-1] > _MAX_OUT:
        return f"more than {_MAX_OUT} servo output columns"
    return None


def _vec3(x: Any) -> np.ndarray:
    return np.ascontiguousarray(np.broadcast_to(np.asarray(x, float), (3,)), float)


def run_fused(servos: Any, plant: Any, sens: Any, N: int, ref: Any, jerk: np.ndarray, v_ff: np.ndarray,
              dist: np.ndarray | None, logs: dict[str, np.ndarray | None], out_dest: Sequence[np.ndarray | None],
              bus_max: int, arms: Sequence[tuple[int, Any]] = (), bar: Any = None) -> None:
    """Run the ``N`` periods of :func:`firmware_sim.rig.run_loop` in C (see the module docstring).

    ``sens``: the built sensors (``firmware_sim.rig._Sensors`` via :meth:`SensorSuite.build`);
    ``logs``: destination arrays (N, B, 3) of ``pos, vel, pos_meas, vel_meas, u_applied`` and
    ``status`` (uint32), None where not recorded; ``out_dest[c]``: (N, B, 3) float64 destination of
    servo output column c, or None; ``arms``: ``(k, arm)`` -- ``plant.set_arm(arm)`` before period k.
    Raises ``ValueError`` like ``ManipulatorPlant.step`` when an applied command is not finite.
    """
    ffi, lib = _ffi, _lib
    B = plant.batch
    keep: list[Any] = []                       # every buffer C points into stays alive here

    def p(a: np.ndarray | None, ctype: str = "double *") -> Any:
        if a is None:
            return ffi.NULL
        assert a.flags.c_contiguous
        keep.append(a)
        return ffi.cast(ctype, ffi.from_buffer(a))

    def c3(a: Any) -> Any:
        return p(_vec3(a))

    cfg = ffi.new("fused_cfg_t *")
    st = ffi.new("fused_state_t *")
    cfg.nb, cfg.n_steps = B, N
    # sensors (the vector forms the reference path uses; ideal joints have 0)
    enc = sens.encoder_resolutions()
    cfg.enc_q = ffi.NULL if enc is None else c3(enc)
    for name in ("tach", "dac"):
        q = sens.quantizer_arrays(name)
        lo, hi, lsb = (ffi.NULL,) * 3 if q is None else (c3(q[0]), c3(q[1]), c3(q[2]))
        setattr(cfg, f"{name}_lo", lo)
        setattr(cfg, f"{name}_hi", hi)
        setattr(cfg, f"{name}_lsb", lsb)
    cfg.delay = int(bool(sens.cfg.delay))
    # servo bank
    fn, state, size = servos.batch_step_pointer()
    inp, out, status = servos.inputs, servos.outputs, servos.status
    if not (inp.flags.c_contiguous and out.flags.c_contiguous and status.dtype == np.uint32):
        raise ValueError("servo buffers must be C-contiguous (inputs, outputs) and uint32 (status)")
    cfg.servo_step = ffi.cast("fused_servo_step_fn", fn)
    cfg.servos = ffi.cast("void *", state)
    cfg.servo_size = size
    cfg.inp, cfg.out = p(inp, "void *"), p(out, "void *")
    cfg.st = p(status, "uint32_t *")
    cfg.real_is_float = int(inp.dtype == np.float32)
    if inp.dtype not in (np.float32, np.float64) or out.dtype != inp.dtype:
        raise ValueError(f"servo buffers of dtype {inp.dtype}/{out.dtype}: float32 or float64 expected")
    cfg.in_cols, cfg.out_cols, cfg.bus_max = inp.shape[-1], out.shape[-1], bus_max
    # per-run inputs and logs
    for a, x in enumerate((ref.pos, ref.vel, ref.acc, jerk, v_ff, dist)):
        if x is None:
            cfg.src[a] = ffi.NULL
            continue
        x = np.asarray(x, float)
        if x.shape != (N, B, 3) or x.strides[2] != 8 or x.strides[0] % 8 or x.strides[1] % 8:
            x = np.ascontiguousarray(x)
        keep.append(x)
        # a (read-only, strided) broadcast view is only read: its data address, kept alive in ``keep``
        cfg.src[a] = ffi.cast("double *", x.__array_interface__["data"][0]) if x.size else ffi.NULL
        cfg.src_sk[a], cfg.src_sb[a] = x.strides[0] // 8, x.strides[1] // 8
    for name in ("pos", "vel", "pos_meas", "vel_meas", "u_applied"):
        setattr(cfg, f"log_{name}", p(logs.get(name)))
    cfg.log_status = p(logs.get("status"), "uint32_t *")
    for c, dest in enumerate(out_dest[:_MAX_OUT]):
        cfg.log_out[c] = p(dest)
    # plant state
    q = np.ascontiguousarray(plant.q, float).copy()
    qd = np.ascontiguousarray(plant.qd, float).copy()
    held = np.zeros((B, 3))
    drive_in = np.zeros((B, 3))
    torque = np.zeros((B, 3))
    st.q, st.qd, st.held, st.drive_in, st.torque = p(q), p(qd), p(held), p(drive_in), p(torque)
    st.t = float(plant.t)
    for j in range(3):
        st.warned[j] = int(plant.limit_reported(j))
        st.lim_k[j] = -1

    def set_model() -> None:
        m = plant.period_model()
        cfg.k, cfg.h, cfg.hk = m.k, m.h, m.h * m.k
        cfg.gear, cfg.drive = c3(m.gear), m.drive
        cfg.amp_gain, cfg.amp_lim = c3(m.amp_gain), c3(m.amp_lim)
        cfg.torque_gain, cfg.damp = c3(m.torque_gain), c3(m.damping)
        K = np.ascontiguousarray(m.coef, float)
        cfg.coef, cfg.coef_stride, cfg.need_q1 = p(K), (K.shape[-1] if K.ndim == 2 else 0), int(m.need_q1)
        cfg.qlo, cfg.qhi = c3(m.qlim[:, 0]), c3(m.qlim[:, 1])

    set_model()
    if not plant.warn_limits:
        for j in range(3):
            st.warned[j] = 1
    switch = {int(k): arm for k, arm in arms}
    bounds = sorted({0, N, *(k for k in switch if 0 < k < N)})
    per_chunk = max(1, CHUNK_SAMPLES // (3 * B))
    pn, vn = sens.pos_noise, sens.vel_noise
    for a, b in zip(bounds[:-1], bounds[1:]):
        if a in switch:
            plant.set_arm(switch[a])
            set_model()
        for k0 in range(a, b, per_chunk):
            k1 = min(b, k0 + per_chunk)
            shape = (k1 - k0, B, 3)
            nz_p = pn.draw(shape) if pn.active else None     # alive until fused_run returns
            nz_v = vn.draw(shape) if vn.active else None
            bad = lib.fused_run(cfg, st, k0, k1, _ptr(nz_p), _ptr(nz_v))
            if plant.warn_limits:
                _report_limits(plant, st)
            if bad:
                plant.adopt_state(q, qd, drive_in, st.t)
                raise ValueError(f"u must be finite, got a non-finite command at period {bad - 1}")
            if bar is not None:
                bar.update(k1 - 1)
    plant.adopt_state(q, qd, drive_in, st.t)


def _ptr(a: np.ndarray | None) -> Any:
    return _ffi.NULL if a is None else _ffi.cast("double *", _ffi.from_buffer(a))


def _report_limits(plant: Any, st: Any) -> None:
    """The limit warnings of the chunk, in the order the reference path emits them."""
    hits = sorted((int(st.lim_k[j]), j) for j in range(3) if st.lim_k[j] >= 0)
    for _, j in hits:
        plant.report_limit(j, float(st.lim_excess[j]), float(st.lim_t[j]))
        st.lim_k[j] = -1
