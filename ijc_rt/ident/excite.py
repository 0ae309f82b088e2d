"""Excitation experiments for one joint: the signal, and playing it against the simulated plant.

:func:`signal` makes a PRBS (a maximum-length sequence of a 10-bit shift register, one bit held
for ``bit`` periods), a logarithmic chirp or alternating steps, of amplitude ``amplitude`` [V].
:func:`play` runs it on a scenario's plant with every joint held at the start pose by its own
servo; the excited joint gets the signal added to its servo's command (``mode='closed'``: the
servo keeps the joint inside its stroke, the usual way to identify a loaded joint) or instead
of it (``mode='open'``).  The log it returns is what the hardware would record: the voltage
the DAC applied over each period and the encoder's position at each sample instant.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

KINDS = ("prbs", "chirp", "steps")
MODES = ("closed", "open")


def prbs_bits(n_bits: int, order: int = 10) -> np.ndarray:
    """±1 maximum-length sequence of the shift register x^10 + x^7 + 1 (period 1023), repeated."""
    if order != 10:
        raise ValueError(f"only the 10-bit register is provided, got order {order!r}")
    state = 0x3FF
    out = np.empty(n_bits)
    for i in range(n_bits):          # at most a few thousand bits: a one-off table
        b = ((state >> 9) ^ (state >> 6)) & 1
        out[i] = 1.0 if state & 1 else -1.0
        state = ((state << 1) | b) & 0x3FF
    return out


def signal(kind: str, n: int, T: float, amplitude: float, bit: int = 5, f0: float = 0.2,
           f1: float | None = None, hold: int = 100) -> np.ndarray:
    """``n`` samples of an excitation voltage [V].

    Parameters
    ----------
    kind : {'prbs', 'chirp', 'steps'}
    n : int
        Periods.
    T : float
        Control period [s].
    amplitude : float
        Peak voltage [V].
    bit : int
        PRBS: periods per bit (the band reaches about 1/(2 bit T) Hz).
    f0, f1 : float
        Chirp: start and end frequency [Hz] (default end: a quarter of the sample rate).
    hold : int
        Steps: periods per level.

    Returns
    -------
    ndarray
    """
    if kind not in KINDS:
        raise ValueError(f"kind {kind!r}: one of {', '.join(KINDS)}")
    if not (isinstance(n, int) and n > 0):
        raise ValueError(f"n must be a positive integer, got {n!r}")
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise ValueError(f"amplitude must be a finite positive voltage, got {amplitude!r}")
    if kind == "prbs":
        if not (isinstance(bit, int) and bit >= 1):
            raise ValueError(f"bit must be a positive integer number of periods, got {bit!r}")
        return amplitude * np.repeat(prbs_bits(-(-n // bit)), bit)[:n]
    if kind == "chirp":
        fe = f1 if f1 is not None else 0.25 / T
        if not (0 < f0 < fe <= 0.5 / T):
            raise ValueError(f"chirp band {f0!r}..{fe!r} Hz must satisfy 0 < f0 < f1 <= Nyquist {0.5 / T:g} Hz")
        t = np.arange(n) * T
        dur = n * T
        k = math.log(fe / f0) / dur
        return amplitude * np.sin(2 * math.pi * f0 * np.expm1(k * t) / k)
    if not (isinstance(hold, int) and hold >= 1):
        raise ValueError(f"hold must be a positive integer number of periods, got {hold!r}")
    return amplitude * np.where((np.arange(n) // hold) % 2 == 0, 1.0, -1.0)


class ExcitedBank:
    """A servo bank whose command on one joint is replaced by, or added to, a signal.

    Parameters
    ----------
    bank : ServoBank
        The scenario's servos (batch 1).
    joint : int
        Joint index (from 0).
    sig : ndarray
        Voltage per period [V].
    mode : {'closed', 'open'}
    """

    def __init__(self, bank: Any, joint: int, sig: np.ndarray, mode: str) -> None:
        self.bank, self.joint, self.sig, self.mode = bank, joint, np.asarray(sig, float), mode
        self.k = 0
        self.inputs = bank.inputs
        self.outputs = bank.outputs
        self.out_fields = getattr(bank, "out_fields", ())

    def __len__(self) -> int:
        return len(self.bank)

    def reset(self, *a: Any, **kw: Any) -> None:
        """Reset the wrapped bank and the signal index."""
        self.k = 0
        self.bank.reset(*a, **kw)

    def step(self) -> tuple[np.ndarray, np.ndarray]:
        """One period: the servos' step, then the signal on the excited joint's command."""
        from ..core.servo import OUT
        out, st = self.bank.step()
        out = np.array(out, copy=True)
        col = OUT["u"]
        v = self.sig[min(self.k, len(self.sig) - 1)]
        out[self.joint, col] = v if self.mode == "open" else out[self.joint, col] + v
        self.k += 1
        return out, st


@dataclass
class PlayedLog:
    """What :func:`play` recorded on the excited joint.

    Attributes
    ----------
    t, u, q, v : ndarray
        Time [s], applied voltage [V], encoder position [rad], tachometer velocity [rad/s]
        (motor side).
    q_hold : ndarray
        The joint-side hold pose of every joint [rad or m].
    link_inertia : float
        The link inertia ``b_jj`` the joint saw at the hold pose [kg m² or kg].
    stroke_used : float
        Largest joint-side excursion from the hold pose [rad or m].
    """

    t: np.ndarray
    u: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_hold: np.ndarray
    link_inertia: float
    stroke_used: float


def play(s: Any, joint: int, sig: np.ndarray, mode: str = "closed") -> PlayedLog:
    """Play ``sig`` on joint ``joint`` (from 0) of scenario ``s`` (rigid arm), others held.

    Raises
    ------
    ValueError
        Bad joint or mode, or a scenario that is not a decentralized rigid-arm one.
    """
    from firmware_sim.rig import Reference, run_loop
    from ..scenario.build import build
    from ..scenario.joint_models import effective_inertia

    if mode not in MODES:
        raise ValueError(f"mode {mode!r}: one of {', '.join(MODES)}")
    if s.plant.type != "rigid" or s.controller.type != "decentralized":
        raise ValueError("excite --run needs a rigid-arm scenario with decentralized servos "
                         f"(got plant.type = {s.plant.type!r}, controller.type = {s.controller.type!r})")
    J = len(s.drives.gear) if np.ndim(s.drives.gear) else 3
    if not (0 <= joint < J):
        raise ValueError(f"joint {joint + 1} does not exist (1..{J})")
    n = len(sig)
    s2 = s.replace(duration=n * s.T, payload=None, disturbances=[])
    b = build(s2)
    hold = b.ref.pos[0].copy()
    N = n
    z = np.zeros((N,) + hold.shape)
    ref = Reference(np.broadcast_to(hold, (N,) + hold.shape).copy(), z, z.copy(), z.copy())
    bank = ExcitedBank(b.servos, joint, sig, mode)
    log = run_loop(bank, b.plant, ref, s.T, sensors=s.sensors, v_ff=np.zeros_like(z))
    gear = np.asarray(s.drives.gear, float)
    q_hold = b.q_d[0]
    inertia = float(effective_inertia(s.arm, q=q_hold)[joint])
    excursion = float(np.max(np.abs(log.pos[:, 0, joint] - log.pos[0, 0, joint]))) / gear[joint]
    return PlayedLog(log.t, log.u_applied[:, 0, joint].copy(), log.pos_meas[:, 0, joint].copy(),
                     log.vel_meas[:, 0, joint].copy(), q_hold, inertia, excursion)
