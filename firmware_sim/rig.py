"""The firmware side of the loop: a fixed-rate tick around any plant.

Each control period k (t_k = k T):

1. read the plant's motor-side position/velocity at t_k through the quantised
   sensors (encoder, tachometer ADC, optional seeded noise);
2. one batched C servo step for every joint of every scenario;
3. quantise the commands (DAC) and, with ``delay=True``, hold them one period
   (the command computed at t_k is applied on [t_{k+1}, t_{k+2}));
4. advance the plant over [t_k, t_{k+1}) with the applied voltages held (ZOH).

Everything is recorded into arrays of shape (steps, batch, joints).  The plant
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
    """Every recorded signal, arrays of shape (steps, batch, joints) unless noted."""

    t: np.ndarray            # (steps,) control instants t_k [s]
    pos_d: np.ndarray
    vel_d: np.ndarray
    acc_d: np.ndarray
    pos: np.ndarray          # true motor position at t_k [rad]
    vel: np.ndarray          # true motor velocity at t_k [rad/s]
    pos_meas: np.ndarray     # quantised measurement [rad]
    vel_meas: np.ndarray     # quantised tachometer [rad/s]
    pos_est: np.ndarray
    vel_est: np.ndarray
    acc_est: np.ndarray
    ref_v: np.ndarray
    ref_a: np.ndarray
    u_cmd: np.ndarray        # servo command [V]
    u_unsat: np.ndarray      # command before sat_u [V]
    u_applied: np.ndarray    # what reached the motor on [t_k, t_k+1) [V]
    v_ff: np.ndarray         # feedforward voltage fed to the servo [V]
    status: np.ndarray       # servo status words (uint32)
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def err(self) -> np.ndarray:
        """Tracking error pos_d - pos [rad, motor side]."""
        return self.pos_d - self.pos


class Progress:
    """A minimal terminal progress bar (stderr), shown only for runs > 1 s."""

    def __init__(self, total: int, label: str = "", stream: Any = None, min_time: float = 1.0):
        self.total, self.label = total, label
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self.min_time = min_time
        self.shown = False
        self._last = 0.0

    def update(self, k: int) -> None:
        """Show progress after step ``k`` (at most every 0.1 s, only for runs longer than ``min_time``)."""
        now = time.perf_counter()
        if now - self.t0 < self.min_time or now - self._last < 0.1:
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
             on_tick: Callable[[int], None] | None = None, progress: bool | str = False,
             record_extra: Callable[[int], dict[str, np.ndarray]] | None = None) -> RunLog:
    """Run the fixed-rate loop for ``ref.steps`` control periods.

    ``servos``: a ServoBank (or anything with ``inputs``/``step``/``reset``) of
    ``batch * joints`` servos, row-major (scenario-major).  ``v_ff``: optional
    feedforward voltages (steps, batch, joints).  ``disturbance``: torque
    array (steps, batch, joints) or a callable k -> (batch, joints) | None.
    ``on_tick(k)`` runs before each tick (e.g. payload change).
    """
    B, J = plant.batch, plant.n_joints
    N = ref.steps
    if ref.pos.shape[1:] != (B, J):
        raise ValueError(f"reference shape {ref.pos.shape} does not match (steps, {B}, {J})")
    if len(servos) != B * J:
        raise ValueError(f"{len(servos)} servos for {B} scenarios x {J} joints")
    if not (math.isfinite(T) and T > 0):
        raise ValueError(f"control period T must be finite and > 0, got {T!r}")
    sens = (sensors or SensorSuite()).build(J)
    shape = (N, B, J)
    f = np.float64
    log = RunLog(
        t=np.arange(N) * T, pos_d=ref.pos, vel_d=ref.vel, acc_d=ref.acc,
        pos=np.empty(shape, f), vel=np.empty(shape, f), pos_meas=np.empty(shape, f),
        vel_meas=np.empty(shape, f), pos_est=np.empty(shape, f), vel_est=np.empty(shape, f),
        acc_est=np.empty(shape, f), ref_v=np.empty(shape, f), ref_a=np.empty(shape, f),
        u_cmd=np.empty(shape, f), u_unsat=np.empty(shape, f), u_applied=np.empty(shape, f),
        v_ff=np.zeros(shape, f) if v_ff is None else np.asarray(v_ff, f),
        status=np.empty(shape, np.uint32))
    jerk = ref.jerk if ref.jerk is not None else np.zeros(shape)
    inp = servos.inputs.reshape(B, J, -1)
    # servos with a shared bus (adaptive models: other joints' signals) get the
    # measured positions/velocities of every joint of their own arm
    bus_max = (inp.shape[-1] - _NI) // 2 if inp.shape[-1] > _NI else 0
    if bus_max and J > bus_max:
        raise ValueError(f"{J} joints exceed the servo bus size {bus_max}")
    held = np.zeros((B, J))
    dist_arr = disturbance if isinstance(disturbance, np.ndarray) else None
    dist_fn = disturbance if callable(disturbance) else None
    bar = Progress(N, progress if isinstance(progress, str) else "run") if progress else None
    # adaptive diagnostics beyond the 7 standard output columns (b0_est, eps, trace_f)
    # (the servo object names its output columns: ServoBank.out_fields; the rig knows no controller)
    out_names = tuple(getattr(servos, "out_fields", ()) or ())
    n_extra_out = max(servos.outputs.shape[-1] - _NO, 0)
    extra_out_names = tuple(out_names[_NO:_NO + n_extra_out]) if len(out_names) >= _NO + n_extra_out else tuple(
        f"out{_NO + i}" for i in range(n_extra_out))
    # the reference columns of the servo input: copied from their sources step by step
    # (no (N, B, J, 5) staging block: that cost more than the 5 small copies per step)
    ref_cols = tuple((_IN[col], val) for col, val in zip(("pos_d", "vel_d", "acc_d", "jerk_d", "v_ff"),
                                                           (ref.pos, ref.vel, ref.acc, jerk, log.v_ff)))
    out_log: np.ndarray | None = None      # every servo output, one copy per step, split at the end
    delay = sens.cfg.delay
    for k in range(N):
        if on_tick is not None:
            on_tick(k)
        pos, vel = plant.motor_state()
        pm, vm = sens.read(pos, vel)
        log.pos[k], log.vel[k], log.pos_meas[k], log.vel_meas[k] = pos, vel, pm, vm
        inp[..., _IN["pos"]] = pm
        inp[..., _IN["vel"]] = vm
        for col, val in ref_cols:
            inp[..., col] = val[k]
        if bus_max:
            inp[..., _NI:_NI + J] = pm[:, None, :]
            inp[..., _NI + bus_max:_NI + bus_max + J] = vm[:, None, :]
        out, st = servos.step()
        if out_log is None:
            out_log = np.empty((N,) + np.shape(out), np.asarray(out).dtype)
        out_log[k] = out
        log.status[k] = st.reshape(B, J)
        u = out[:, _OUT["u"]].reshape(B, J).astype(f)
        uq = sens.write(u)
        if delay:
            applied, held = held, uq
        else:
            applied = uq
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
        for col, dest in (("u", log.u_cmd), ("pos_est", log.pos_est), ("vel_est", log.vel_est),
                          ("acc_est", log.acc_est), ("ref_v", log.ref_v), ("ref_a", log.ref_a),
                          ("u_unsat", log.u_unsat)):
            dest[...] = o[..., _OUT[col]]
        for i, name in enumerate(extra_out_names[:max(o.shape[-1] - _NO, 0)]):
            log.extra[name] = o[..., _NO + i].astype(f)
    if bar is not None:
        bar.close()
    return log
