"""PIL versus host float: the closed smoke loop, bit comparison and instruction-count tables."""
from __future__ import annotations

import time
from typing import Any, Sequence

import numpy as np
from firmware_sim.linear_joint import LinearJointPlant

from ..core.config import ServoConfig
from ..core.constants import St
from ..core.servo import IN, OUT
from .bank import PilServoBank
from .host import HostFloat
from .smoke import SMOKE_DRIVE, bus_groups, label

ENCODER_QUANT = 2 * np.pi / 4096
"""Default encoder resolution of the smoke loop [rad] (12 bit per turn)."""
TACH_QUANT = 0.01
"""Tachometer resolution of the smoke loop [rad/s]."""
REF_HZ = 2.0
"""Frequency of the raised-cosine reference [Hz]."""


def ulp_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance in units in the last place between two float32 arrays.

    Parameters
    ----------
    a, b : ndarray
        float32 arrays of one shape.

    Returns
    -------
    ndarray
        int64 distances; int32 max where the signs differ.
    """
    bits_a = a.view(np.int32).astype(np.int64)
    bits_b = b.view(np.int32).astype(np.int64)
    ulp = np.abs(bits_a - bits_b)          # same-sign floats: integer distance = ulps
    ulp[np.sign(a) != np.sign(b)] = np.iinfo(np.int32).max
    return ulp


def run_compare(configs: Sequence[ServoConfig], steps: int = 500, transport: str = "semihost",
                count: bool = True, quant: float = ENCODER_QUANT, pin_cpu: int | None = None
                ) -> dict[str, Any]:
    """Closed loop: drives of :data:`~ijc_rt.pil.smoke.SMOKE_DRIVE` in Python, servos on the target.

    The host float build (:class:`~ijc_rt.pil.host.HostFloat`) is fed the same
    inputs every step.  Reference: raised cosine at :data:`REF_HZ`, amplitude
    1, 0.75, 0.5 rad cycling over the joints; quantised encoder and tachometer;
    adaptive servos get their bus (the measured joints of their arm).

    Parameters
    ----------
    configs : sequence of ServoConfig
        One config per servo (one bank).
    steps : int, optional
        Control periods.
    transport : {"semihost", "uart"}, optional
        Link of the bank.
    count : bool, optional
        Count instructions (QEMU plugin).
    quant : float, optional
        Encoder resolution [rad].
    pin_cpu : int or None, optional
        Pin the emulator to this CPU.

    Returns
    -------
    dict
        pil, host: (steps, n, OUT_N) float32 outputs; status_pil, status_host: (steps, n);
        identical: bool (every output bit and status word); max_ulp: (n,);
        steps_per_s: frames per second of the loop; boot_s [s]; icounts, stats, info of
        the bank; faults: number of status words with a fault bit.
    """
    n = len(configs)
    T = float(configs[0].T)
    host = HostFloat(configs)
    host.reset(0.0)
    plant = LinearJointPlant(SMOKE_DRIVE, T=T, batch=n)
    t = np.arange(steps) * T
    amp = 1.0 - 0.25 * (np.arange(n) % 3)      # joints on one bus move differently
    w = 2 * np.pi * REF_HZ
    pos_d = (1 - np.cos(w * t))[:, None] * amp
    vel_d = w * np.sin(w * t)[:, None] * amp
    acc_d = w ** 2 * np.cos(w * t)[:, None] * amp
    n_out = host.outputs.shape[1]
    groups = bus_groups(configs)
    u_pil = np.zeros((steps, n, n_out), np.float32)
    u_host = np.zeros((steps, n, n_out), np.float32)
    st_pil = np.zeros((steps, n), np.uint32)
    st_host = np.zeros((steps, n), np.uint32)
    t0 = time.perf_counter()
    with PilServoBank(list(configs), transport=transport, count_instructions=count,
                      pin_cpu=pin_cpu) as pil:
        t_boot = time.perf_counter() - t0
        for k in range(steps):
            th, om = plant.motor_state()
            x = pil.inputs
            x[:, IN.pos] = np.round(th[:, 0] / quant) * quant            # quantised encoder
            x[:, IN.vel] = np.round(om[:, 0] / TACH_QUANT) * TACH_QUANT  # quantised tachometer
            x[:, IN.pos_d], x[:, IN.vel_d], x[:, IN.acc_d] = pos_d[k], vel_d[k], acc_d[k]
            x[:, IN.jerk_d:] = 0.0                                      # jerk_d, v_ff, bus
            for i, (first, N) in enumerate(groups):                    # the arm's measured joints
                if N:
                    x[i, IN.bus_pos0:IN.bus_pos0 + N] = x[first:first + N, IN.pos]
                    x[i, IN.bus_vel0:IN.bus_vel0 + N] = x[first:first + N, IN.vel]
            out, st = pil.step()
            u_pil[k], st_pil[k] = out, st
            ho, hs = host.step(x)
            u_host[k], st_host[k] = ho, hs
            plant.step(out[:, OUT.u:OUT.u + 1].astype(np.float64))
        t_loop = time.perf_counter() - t0 - t_boot
        info = dict(pil.info)
    ulp = ulp_distance(u_pil, u_host)
    identical = bool(np.array_equal(u_pil.view(np.int32), u_host.view(np.int32))
                     and np.array_equal(st_pil, st_host))
    return dict(pil=u_pil, host=u_host, status_pil=st_pil, status_host=st_host,
                identical=identical, max_ulp=ulp.max(axis=(0, 2)), steps_per_s=steps / t_loop,
                boot_s=t_boot, icounts=pil.icounts, stats=pil.stats_at_close, info=info,
                faults=int(np.count_nonzero(st_pil & St.FAULT_ANY)))


def count_table(r: dict[str, Any], configs: Sequence[ServoConfig]) -> dict[str, dict[str, Any]]:
    """Instructions per ``ijc_servo_step`` by servo kind (the joints of one kind pooled).

    Parameters
    ----------
    r : dict
        Result of :func:`run_compare` with ``count=True``.
    configs : sequence of ServoConfig
        The configs of that run.

    Returns
    -------
    dict of str to dict
        Per kind (:func:`~ijc_rt.pil.smoke.label`): min, mean, max, steps, servos,
        max_ulp, identical, init (instructions of ``ijc_servo_init``, max over the
        kind's servos). Empty without counts.
    """
    ic = r["icounts"] or {}
    out: dict[str, dict[str, Any]] = {}
    if "step" not in ic:
        return out
    labels = [label(c) for c in configs]
    for lab in dict.fromkeys(labels):
        cols = [j for j, l_ in enumerate(labels) if l_ == lab]
        v = ic["step"][:, cols]
        out[lab] = dict(min=int(v.min()), mean=round(float(v.mean()), 1), max=int(v.max()),
                        steps=int(v.shape[0]), servos=len(cols),
                        max_ulp=int(max(int(r["max_ulp"][j]) for j in cols)), identical=bool(r["identical"]),
                        init=int(max(int(ic["init"][j]) for j in cols)) if "init" in ic else None)
    return out
