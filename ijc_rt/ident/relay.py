"""Relay-feedback experiments: run the C relay block (:mod:`ijc_rt.core.relay`) on a joint of the
simulated plant, and read a drive model from its limit cycle (docs/theory.md §12).

The block reports the limit cycle's period ``P`` and amplitude ``a`` (of the error e); with the
relay amplitude ``d`` and hysteresis ``ε`` they give the ultimate point of the describing-function
analysis, ``K_u = 4 d / (π sqrt(a² - ε²))`` and ``T_u = P`` (Åström & Hägglund), the quantities of
the classical relay tuning rules.  The drive MODEL is not read from the describing function: on
the Stanford joints that first-harmonic reading was 3-21 % off in k_m and up to 6x off in T_m
(T_m below the period, gravity-loaded joints; docs/decisions.md), so the model is fitted to the
relay experiment's own log by :func:`ijc_rt.ident.model.fit`, like any excitation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.relay import Relay, RelayConfig, RelayFlag


def ultimate_point(period: float, amplitude: float, d: float, hyst: float) -> tuple[float, float]:
    """``(K_u [V per unit of e], T_u [s])`` of a relay limit cycle (describing function).

    Raises
    ------
    ValueError
        When ``amplitude <= hyst`` (no cycle) or a value is not positive.
    """
    if not (period > 0 and amplitude > hyst >= 0 and d > 0):
        raise ValueError(f"relay result period {period!r} s, amplitude {amplitude!r} (hysteresis {hyst!r}) "
                         "is not a limit cycle")
    return 4 * d / (math.pi * math.sqrt(amplitude ** 2 - hyst ** 2)), period


class RelayBank:
    """A servo bank whose command on one joint comes from the relay block instead of its servo."""

    def __init__(self, bank: Any, joint: int, relay: Relay) -> None:
        self.bank, self.joint, self.relay = bank, joint, relay
        self.inputs = bank.inputs
        self.outputs = bank.outputs
        self.out_fields = getattr(bank, "out_fields", ())
        self.flags = RelayFlag(0)
        self.k = 0
        self.k_stop: int | None = None    # the period the relay stopped (done, aborted or faulted)
        self.e_seen: list[float] = []     # the error of every step, as the block got it

    def __len__(self) -> int:
        return len(self.bank)

    def reset(self, *a: Any, **kw: Any) -> None:
        """Reset the wrapped bank and the relay."""
        self.bank.reset(*a, **kw)
        self.relay.reset()

    def step(self) -> tuple[np.ndarray, np.ndarray]:
        """One period: the servos, then the relay's command on the tuned joint."""
        from ..core.servo import IN, OUT
        e = float(self.inputs[self.joint, IN["pos_d"]] - self.inputs[self.joint, IN["pos"]])
        out, st = self.bank.step()
        out = np.array(out, copy=True)
        self.e_seen.append(e)
        u, self.flags = self.relay.step(e)
        stopped = RelayFlag.DONE | RelayFlag.ABORT_LIMIT | RelayFlag.ABORT_TIME | RelayFlag.FAULT
        if self.k_stop is None and self.flags & stopped:
            self.k_stop = self.k
        self.k += 1
        out[self.joint, OUT["u"]] = u
        return out, st


@dataclass
class RelayRun:
    """A relay experiment on the simulated plant.

    Attributes
    ----------
    flags : RelayFlag
    period, amplitude : float
        The block's result [s], [rad motor side].
    cycles : int
    K_u, T_u : float
        Ultimate gain [V/rad] and period [s] (nan when not DONE).
    link_inertia : float
        ``b_jj`` at the hold pose [kg m² or kg].
    t, u, q : ndarray
        The log (time, applied voltage, encoder position) up to the stop plus ``tail`` periods.
    e : ndarray
        The error the block got at every step of the whole run [rad].
    """

    flags: RelayFlag
    period: float
    amplitude: float
    cycles: int
    K_u: float
    T_u: float
    link_inertia: float
    t: np.ndarray
    u: np.ndarray
    q: np.ndarray
    e: np.ndarray


def run_relay(s: Any, joint: int, cfg: RelayConfig, steps: int | None = None, tail: int = 100) -> RelayRun:
    """Run the relay on joint ``joint`` (from 0) of scenario ``s``, the other joints held; the log
    is kept up to ``tail`` periods after the relay stopped (the free decay at the bias)."""
    from firmware_sim.rig import Reference, run_loop
    from ..scenario.build import build
    from ..scenario.joint_models import effective_inertia

    n = int(steps if steps is not None else cfg.max_steps)
    s2 = s.replace(duration=n * s.T, payload=None, disturbances=[])
    b = build(s2)
    hold = b.ref.pos[0].copy()
    z = np.zeros((n,) + hold.shape)
    ref = Reference(np.broadcast_to(hold, (n,) + hold.shape).copy(), z, z.copy(), z.copy())
    relay = Relay(cfg, s.T, precision=s.controller.precision)
    bank = RelayBank(b.servos, joint, relay)
    log = run_loop(bank, b.plant, ref, s.T, sensors=s.sensors, v_ff=np.zeros_like(z))
    P, A, cyc = relay.result
    ku = tu = float("nan")
    if bank.flags & RelayFlag.DONE:
        ku, tu = ultimate_point(P, A, cfg.d, cfg.hyst)
    end = n if bank.k_stop is None else min(n, bank.k_stop + tail)
    return RelayRun(bank.flags, P, A, cyc, ku, tu, float(effective_inertia(s.arm, q=b.q_d[0])[joint]),
                    log.t[:end], log.u_applied[:end, 0, joint].copy(), log.pos_meas[:end, 0, joint].copy(),
                    np.asarray(bank.e_seen))
