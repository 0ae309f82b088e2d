"""The firmware side of the loop: a fixed-rate tick around any plant.

Each control period k (t_k = k T):

1. read the plant's motor-side position/velocity at t_k through the quantised
   sensors (encoder, tachometer ADC, optional seeded noise);
2. one batched C servo step for every joint of every scenario;
3. quantise the commands (DAC) and, with ``delay=True``, hold them one period
   (the command computed at t_k is applied on [t_{k+1}, t_{k+2}));
4. advance the plant over [t_k, t_{k+1}) with the applied voltages held (ZOH).

Everything is recorded into arrays of shape (steps, batch, joints) (``signals=`` picks which).
Where no Python has to run inside the period, :func:`run_loop` runs the same steps in C, a chunk
of periods per call (:mod:`firmware_sim.fused`); the numpy loop here is the reference.  The plant
only has to offer ``batch``, ``n_joints``, ``motor_state() -> (pos, vel)`` of
shape (batch, joints) and ``step(v, d)`` (v [V], d an extra disturbance torque
[N m] or None, both (batch, joints)).
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol, Sequence

import numpy as np

from .sensors import Encoder, Noise, Quantizer


class Plant(Protocol):
    """What the rig needs of a plant: ``batch`` scenarios of ``n_joints`` motor-side joints."""

    batch: int
    n_joints: int

    def motor_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Motor positions [rad] and velocities [rad/s], each (batch, n_joints)."""

    def step(self, v: np.ndarray, d: np.ndarray | None) -> None:
        """Advance one control period with voltages ``v`` [V] and disturbance torques ``d`` [N m] held."""


@dataclass
class SensorSuite:
    """Quantised sensors/actuators.  ``None`` switches a stage off (ideal)."""

    encoder_cpr: float | Sequence[float] | None = None   # counts per motor rev, per joint
    tach: Quantizer | Sequence[Quantizer] | None = None    # tachometer ADC [rad/s]
    dac: Quantizer | Sequence[Quantizer] | None = None     # command DAC [V]
    pos_noise: float = 0.0     # encoder-side noise sigma [rad] (before quantisation)
    vel_noise: float = 0.0     # tachometer noise sigma [rad/s]
    seed: int | None = 0       # noise seed
    delay: bool = False        # one-sample computation delay

    def build(self, n_joints: int) -> "_Sensors":
        """The sensors of ``n_joints`` joints (encoders, tachometers, DACs) built from this suite."""
        return _Sensors(self, n_joints)


def _per_joint(x: Any, n: int, what: str) -> list[Any]:
    if x is None:
        return [None] * n
    if isinstance(x, (list, tuple)):
        if len(x) != n:
            raise ValueError(f"{what}: {len(x)} entries for {n} joints")
        return list(x)
    return [x] * n


class _Sensors:
    def __init__(self, cfg: SensorSuite, n: int) -> None:
        self.cfg = cfg
        enc = _per_joint(cfg.encoder_cpr, n, "encoder_cpr")
        self.enc = [Encoder(float(c)) if c else None for c in enc]
        self.tach = _per_joint(cfg.tach, n, "tach")
        self.dac = _per_joint(cfg.dac, n, "dac")
        self.pos_noise = Noise(cfg.pos_noise, cfg.seed)
        self.vel_noise = Noise(cfg.vel_noise, None if cfg.seed is None else cfg.seed + 1)
        # precomputed vector forms (None = ideal)
        self._enc_q = None if all(e is None for e in self.enc) else np.array(
            [e.resolution if e else 0.0 for e in self.enc])
        self._dac_ok = any(d is not None for d in self.dac)
        self._tach_ok = any(t is not None for t in self.tach)
        self._enc_div = None if self._enc_q is None else np.where(self._enc_q > 0, self._enc_q, 1.0)
        self._enc_all = self._enc_q is not None and bool(np.all(self._enc_q > 0))
        # every joint quantised: one vectorized pass, elementwise identical to Quantizer.read
        self._tach_vec = self._vec(self.tach)
        self._dac_vec = self._vec(self.dac)

    @staticmethod
    def _vec(qs: list[Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        if not qs or any(x is None for x in qs):
            return None
        fs = np.array([float(x.full_scale) for x in qs])
        return -fs, fs, np.array([x.lsb for x in qs])

    @staticmethod
    def _quantize(x: np.ndarray, vec: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
        lo, hi, lsb = vec            # np.clip's values, without its per-call dispatch overhead
        x = np.minimum(np.maximum(np.asarray(x, dtype=float), lo), hi)
        np.divide(x, lsb, out=x)
        np.round(x, out=x)
        np.multiply(x, lsb, out=x)
        return np.minimum(np.maximum(x, lo, out=x), hi, out=x)

    def encoder_resolutions(self) -> np.ndarray | None:
        """One count [rad] per joint (0: that joint reads its angle ideally); None: no encoder."""
        return None if self._enc_q is None else self._enc_q.copy()

    def quantizer_arrays(self, stage: str) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``(lo, hi, lsb)`` per joint of the ``'tach'`` or ``'dac'`` converters (lsb 0: that
        joint ideal), the values :meth:`read`/:meth:`write` use; None: the stage is ideal."""
        qs = {"tach": self.tach, "dac": self.dac}[stage]
        if all(x is None for x in qs):
            return None
        fs = np.array([float(x.full_scale) if x is not None else 0.0 for x in qs])
        lsb = np.array([x.lsb if x is not None else 0.0 for x in qs])
        return -fs, fs, lsb

    def read(self, pos: np.ndarray, vel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pos = self.pos_noise(pos)
        vel = self.vel_noise(vel)
        if self._enc_q is not None:
            q = self._enc_q
            if self._enc_all:
                pos = np.round(pos / q) * q
            else:
                pos = np.where(q > 0, np.round(pos / self._enc_div) * q, pos)
        if self._tach_vec is not None:
            vel = self._quantize(vel, self._tach_vec)
        elif self._tach_ok:
            vel = vel.copy()
            for j, t in enumerate(self.tach):
                if t is not None:
                    vel[..., j] = t.read(vel[..., j])
        return pos, vel

    def write(self, v: np.ndarray) -> np.ndarray:
        if not self._dac_ok:
            return v
        if self._dac_vec is not None:
            return self._quantize(v, self._dac_vec)
        v = v.copy()
        for j, d in enumerate(self.dac):
            if d is not None:
                v[..., j] = d.read(v[..., j])
        return v


@dataclass
class Reference:
    """Desired motor-side trajectory samples, arrays (steps, batch, joints)."""

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    jerk: np.ndarray | None = None

    @property
    def steps(self) -> int:
        """Number of control periods of the reference."""
        return self.pos.shape[0]


@dataclass
class RunLog:
    """Every recorded signal, arrays of shape (steps, batch, joints) unless noted.

    A signal left out of ``run_loop(signals=...)`` is None.  ``path`` names the loop that ran:
    ``'fused'`` (one C call per chunk of periods, :mod:`firmware_sim.fused`) or ``'reference'``
    (the numpy loop of :func:`run_loop`).
    """

    t: np.ndarray            # (steps,) control instants t_k [s]
    pos_d: np.ndarray
    vel_d: np.ndarray
    acc_d: np.ndarray
    pos: np.ndarray | None          # true motor position at t_k [rad]
    vel: np.ndarray | None          # true motor velocity at t_k [rad/s]
    pos_meas: np.ndarray | None     # quantised measurement [rad]
    vel_meas: np.ndarray | None     # quantised tachometer [rad/s]
    pos_est: np.ndarray | None
    vel_est: np.ndarray | None
    acc_est: np.ndarray | None
    ref_v: np.ndarray | None
    ref_a: np.ndarray | None
    u_cmd: np.ndarray | None        # servo command [V]
    u_unsat: np.ndarray | None      # command before sat_u [V]
    u_applied: np.ndarray | None    # what reached the motor on [t_k, t_k+1) [V]
    v_ff: np.ndarray         # feedforward voltage fed to the servo [V]
    status: np.ndarray | None       # servo status words (uint32)
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    path: str = "reference"

    @property
    def err(self) -> np.ndarray:
        """Tracking error pos_d - pos [rad, motor side]."""
        if self.pos is None:
            raise ValueError("the run did not record 'pos' (run_loop(signals=...))")
        return self.pos_d - self.pos


#: the signals :func:`run_loop` can record (``signals=`` picks some; the default records all):
#: RunLog fields of shape (steps, batch, joints), and ``'extra'`` for the servo output columns
#: beyond the seven standard ones (adaptive diagnostics, into ``RunLog.extra`` by column name)
SIGNALS = ("pos", "vel", "pos_meas", "vel_meas", "pos_est", "vel_est", "acc_est", "ref_v", "ref_a",
           "u_cmd", "u_unsat", "u_applied", "status", "extra")
#: RunLog field of each standard servo output column
_OUT_SIGNAL = {"u": "u_cmd", "pos_est": "pos_est", "vel_est": "vel_est", "acc_est": "acc_est",
               "ref_v": "ref_v", "ref_a": "ref_a", "u_unsat": "u_unsat"}


class LogBuffers:
    """Recording arrays kept between :func:`run_loop` calls (``buffers=``): a run of the same
    shape writes into the arrays of the previous one instead of allocating (and first-touching)
    fresh ones -- for benchmarks and sweeps that read each run's metrics before the next run.
    A :class:`RunLog` recorded into a pool is overwritten by the next run using the pool."""

    def __init__(self) -> None:
        self._arrays: dict[str, np.ndarray] = {}

    def get(self, name: str, shape: tuple[int, ...], dtype: Any = np.float64) -> np.ndarray:
        """The pool's array ``name`` of ``shape`` and ``dtype`` (allocated when new or resized)."""
        a = self._arrays.get(name)
        if a is None or a.shape != tuple(shape) or a.dtype != np.dtype(dtype):
            a = self._arrays[name] = np.empty(shape, dtype)
        return a


class Progress:
    """A minimal terminal progress bar, shown only for runs > 1 s: on a given ``stream`` always,
    on the default (stderr) only when it is a terminal (a log file gets no ``\\r`` debris)."""

    def __init__(self, total: int, label: str = "", stream: Any = None, min_time: float = 1.0):
        self.total, self.label = total, label
        self.stream = stream or sys.stderr
        self.enabled = stream is not None or bool(getattr(sys.stderr, "isatty", lambda: False)())
        self.t0 = time.perf_counter()
        self.min_time = min_time
        self.shown = False
        self._last = 0.0

    def update(self, k: int) -> None:
        """Show progress after step ``k`` (at most every 0.1 s, only for runs longer than ``min_time``)."""
        now = time.perf_counter()
        if not self.enabled or now - self.t0 < self.min_time or now - self._last < 0.1:
            return
        self._last = now
        self.shown = True
        frac = (k + 1) / self.total
        bar = "#" * int(30 * frac)
        eta = (now - self.t0) * (1 - frac) / max(frac, 1e-9)
        self.stream.write(f"\r{self.label} [{bar:<30}] {100*frac:5.1f}%  eta {eta:5.1f}s")
        self.stream.flush()

    def close(self) -> None:
        """Finish the bar with the elapsed time (if it was shown)."""
        if self.shown:
            self.stream.write(f"\r{self.label} [{'#'*30}] 100.0%  {time.perf_counter()-self.t0:.1f}s\n")
            self.stream.flush()


#: The servo interface the rig drives: the first input columns it writes and the output columns it
#: reads, by name (the layout of ``ijc_servo_in_t`` / ``ijc_servo_out_t`` in csrc/ijc_rt.h; the rig
#: imports no controller, so ``tests/test_constants.py`` proves these equal ``ijc_rt.core.servo.IN/OUT``).
#: Input columns beyond these are the shared bus: ``bus_pos0..`` then ``bus_vel0..``.
RIG_IN = ("pos", "vel", "pos_d", "vel_d", "acc_d", "jerk_d", "v_ff")
RIG_OUT = ("u", "pos_est", "vel_est", "acc_est", "ref_v", "ref_a", "u_unsat")
_IN = {n: k for k, n in enumerate(RIG_IN)}
_OUT = {n: k for k, n in enumerate(RIG_OUT)}
_NI, _NO = len(RIG_IN), len(RIG_OUT)


#: float64 values kept per step, scenario copy and joint by :func:`run_loop` and the scenario build
#: around it: the reference (pos, vel, acc, jerk: 4), the RunLog signals (12 measured/estimated/
#: commanded + v_ff + status: 14), the precomputed input block (5), the servo outputs (up to 10)
#: and their adaptive columns (3), the joint-side desired path (3) and a disturbance (1).
RECORDED_SIGNALS = 40


def log_bytes(steps: float, batch: int, joints: int) -> float:
    """Memory [B] a :func:`run_loop` of ``steps`` periods records: steps x batch x joints x
    :data:`RECORDED_SIGNALS` x 8 B (a float, so that absurd step counts do not overflow)."""
    return float(steps) * float(batch) * float(joints) * RECORDED_SIGNALS * 8.0


def run_loop(servos: Any, plant: Plant, ref: Reference, T: float,
             sensors: SensorSuite | None = None, v_ff: np.ndarray | None = None,
             disturbance: np.ndarray | Callable[[int], np.ndarray | None] | None = None,
             on_tick: Callable[[int], None] | None = None, progress: Any = False,
             record_extra: Callable[[int], dict[str, np.ndarray]] | None = None,
             arms: Sequence[tuple[int, Any]] = (), mode: str = "auto",
             signals: Sequence[str] | None = None, buffers: LogBuffers | None = None) -> RunLog:
    """Run the fixed-rate loop for ``ref.steps`` control periods.

    ``servos``: a ServoBank (or anything with ``inputs``/``step``/``reset``) of
    ``batch * joints`` servos, row-major (scenario-major).  ``v_ff``: optional
    feedforward voltages (steps, batch, joints).  ``disturbance``: torque
    array (steps, batch, joints) or a callable k -> (batch, joints) | None.
    ``on_tick(k)`` runs before each tick (e.g. payload change); ``arms``: ``(k, arm)`` pairs,
    ``plant.set_arm(arm)`` before period k (a payload grasp, without a Python callback).

    ``mode``: ``'auto'`` runs the fused C period (:mod:`firmware_sim.fused`) when the loop allows
    it (compiled Stanford plant, a servo bank with a C batch step, no callbacks) and this numpy
    loop otherwise; ``'fused'`` insists (``ValueError`` naming why not); ``'reference'`` always
    runs this loop.  Both give the same bits.  ``signals``: record only these (:data:`SIGNALS`;
    default all); ``buffers``: a :class:`LogBuffers` pool to record into.
    """
    B, J = plant.batch, plant.n_joints
    N = ref.steps
    if ref.pos.shape[1:] != (B, J):
        raise ValueError(f"reference shape {ref.pos.shape} does not match (steps, {B}, {J})")
    if len(servos) != B * J:
        raise ValueError(f"{len(servos)} servos for {B} scenarios x {J} joints")
    if not (math.isfinite(T) and T > 0):
        raise ValueError(f"control period T must be finite and > 0, got {T!r}")
    if mode not in ("auto", "fused", "reference"):
        raise ValueError(f"mode must be 'auto', 'fused' or 'reference', got {mode!r}")
    want = set(SIGNALS if signals is None else ((signals,) if isinstance(signals, str) else signals))
    unknown = sorted(want - set(SIGNALS))
    if unknown:
        raise ValueError(f"unknown signal {unknown[0]!r}; choose from {', '.join(SIGNALS)}")
    sens = (sensors or SensorSuite()).build(J)
    shape = (N, B, J)
    f = np.float64
    pool = buffers if buffers is not None else LogBuffers()

    def buf(name: str, dtype: Any = f) -> np.ndarray | None:
        return pool.get(name, shape, dtype) if name in want else None

    log = RunLog(
        t=np.arange(N) * T, pos_d=ref.pos, vel_d=ref.vel, acc_d=ref.acc,
        pos=buf("pos"), vel=buf("vel"), pos_meas=buf("pos_meas"), vel_meas=buf("vel_meas"),
        pos_est=buf("pos_est"), vel_est=buf("vel_est"), acc_est=buf("acc_est"), ref_v=buf("ref_v"),
        ref_a=buf("ref_a"), u_cmd=buf("u_cmd"), u_unsat=buf("u_unsat"), u_applied=buf("u_applied"),
        v_ff=np.zeros(shape, f) if v_ff is None else np.asarray(v_ff, f),
        status=buf("status", np.uint32))
    jerk = ref.jerk if ref.jerk is not None else np.zeros(shape)
    inp = servos.inputs.reshape(B, J, -1)
    # servos with a shared bus (adaptive models: other joints' signals) get the
    # measured positions/velocities of every joint of their own arm
    bus_max = (inp.shape[-1] - _NI) // 2 if inp.shape[-1] > _NI else 0
    if bus_max and J > bus_max:
        raise ValueError(f"{J} joints exceed the servo bus size {bus_max}")
    dist_arr = disturbance if isinstance(disturbance, np.ndarray) else None
    # ``progress``: True / a label for the rig's own bar, or a caller's object with ``update(k)``
    # (kept open: its owner closes it)
    own_bar = not hasattr(progress, "update")
    bar = (Progress(N, progress if isinstance(progress, str) else "run") if progress else None) if own_bar \
        else progress
    # adaptive diagnostics beyond the 7 standard output columns (b0_est, eps, trace_f)
    # (the servo object names its output columns: ServoBank.out_fields; the rig knows no controller)
    out_names = tuple(getattr(servos, "out_fields", ()) or ())
    n_extra_out = max(servos.outputs.shape[-1] - _NO, 0)
    extra_out_names = tuple(out_names[_NO:_NO + n_extra_out]) if len(out_names) >= _NO + n_extra_out else tuple(
        f"out{_NO + i}" for i in range(n_extra_out))
    why = None
    if mode != "reference":
        from . import fused
        why = fused.why_not_fused(servos, plant, on_tick, disturbance, record_extra)
        if why is None and dist_arr is not None and not np.all(np.isfinite(dist_arr)):
            why = "the disturbance is not finite (the reference path names the period)"
        if why is not None and mode == "fused":
            raise ValueError(f"mode='fused' cannot run this loop: {why}")
    if mode != "reference" and why is None:
        out_dest: list[np.ndarray | None] = [buf(_OUT_SIGNAL[n]) if n in _OUT_SIGNAL else None for n in RIG_OUT]
        for name in extra_out_names:
            out_dest.append(pool.get(f"extra:{name}", shape, f) if "extra" in want else None)
        fused.run_fused(servos, plant, sens, N, ref, jerk, log.v_ff, dist_arr,
                        {n: getattr(log, n) for n in ("pos", "vel", "pos_meas", "vel_meas", "u_applied", "status")},
                        out_dest, bus_max, arms=arms, bar=bar)
        for name, dest in zip(extra_out_names, out_dest[_NO:]):
            if dest is not None:
                log.extra[name] = dest
        log.path = "fused"
        if bar is not None and own_bar:
            bar.close()
        return log
    _reference_loop(servos, plant, ref, sens, log, jerk, inp, bus_max, disturbance, on_tick, record_extra,
                    arms, bar, pool, want, extra_out_names)
    if bar is not None and own_bar:
        bar.close()
    return log


def _reference_loop(servos: Any, plant: Plant, ref: Reference, sens: "_Sensors", log: RunLog, jerk: np.ndarray,
                    inp: np.ndarray, bus_max: int, disturbance: Any, on_tick: Any, record_extra: Any,
                    arms: Sequence[tuple[int, Any]], bar: "Progress | None", pool: LogBuffers, want: set[str],
                    extra_out_names: tuple[str, ...]) -> None:
    """The numpy loop of :func:`run_loop`: one Python iteration per control period."""
    N = ref.steps
    B, J = plant.batch, plant.n_joints
    f = np.float64
    held = np.zeros((B, J))
    dist_arr = disturbance if isinstance(disturbance, np.ndarray) else None
    dist_fn = disturbance if callable(disturbance) else None
    switch = {int(k): arm for k, arm in arms}
    # the reference columns of the servo input: copied from their sources step by step
    # (no (N, B, J, 5) staging block: that cost more than the 5 small copies per step)
    ref_cols = tuple((_IN[col], val) for col, val in zip(("pos_d", "vel_d", "acc_d", "jerk_d", "v_ff"),
                                                           (ref.pos, ref.vel, ref.acc, jerk, log.v_ff)))
    keep_out = bool(want & (set(_OUT_SIGNAL.values()) | {"extra"}))
    out_log: np.ndarray | None = None      # every servo output, one copy per step, split at the end
    delay = sens.cfg.delay
    for k in range(N):
        if k in switch:
            plant.set_arm(switch[k])  # type: ignore[attr-defined]
        if on_tick is not None:
            on_tick(k)
        pos, vel = plant.motor_state()
        pm, vm = sens.read(pos, vel)
        for dest, val in ((log.pos, pos), (log.vel, vel), (log.pos_meas, pm), (log.vel_meas, vm)):
            if dest is not None:
                dest[k] = val
        inp[..., _IN["pos"]] = pm
        inp[..., _IN["vel"]] = vm
        for col, val in ref_cols:
            inp[..., col] = val[k]
        if bus_max:
            inp[..., _NI:_NI + J] = pm[:, None, :]
            inp[..., _NI + bus_max:_NI + bus_max + J] = vm[:, None, :]
        out, st = servos.step()
        if keep_out:
            if out_log is None:
                out_log = pool.get("servo_out", (N,) + np.shape(out), np.asarray(out).dtype)
            out_log[k] = out
        if log.status is not None:
            log.status[k] = st.reshape(B, J)
        u = out[:, _OUT["u"]].reshape(B, J).astype(f)
        uq = sens.write(u)
        if delay:
            applied, held = held, uq
        else:
            applied = uq
        if log.u_applied is not None:
            log.u_applied[k] = applied
        d = dist_arr[k] if dist_arr is not None else (dist_fn(k) if dist_fn is not None else None)
        plant.step(applied, d)
        if record_extra is not None:
            for name, val in record_extra(k).items():
                buf = log.extra.get(name)
                if buf is None:
                    buf = log.extra[name] = np.empty((N,) + np.shape(val))
                buf[k] = val
        if bar is not None:
            bar.update(k)
    if out_log is not None:
        o = out_log.reshape(N, B, J, -1)
        for col, name in _OUT_SIGNAL.items():
            dest = getattr(log, name)
            if dest is not None:
                dest[...] = o[..., _OUT[col]]
        if "extra" in want:
            for i, name in enumerate(extra_out_names[:max(o.shape[-1] - _NO, 0)]):
                log.extra[name] = o[..., _NO + i].astype(f)
