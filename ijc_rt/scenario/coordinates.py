"""Joint-side coordinates for the adaptive loop (``controller.adaptive.coordinates = "joint"``).

The rig measures the motor shaft (θ = n q) and feeds the servos motor-side signals.  The thesis
writes its subsystem model, its regressors and its crude estimate in joint coordinates
(y = q = θ/n, α = K_t/(n J R_m): docs/theory.md §7).  :class:`JointCoordinates` wraps a servo bank
so that its adaptive servos receive the same measurements divided by the gear: own position,
velocity and reference columns by the own joint's n_i, the bus entry of joint j by n_j; the
feedforward voltage is not a coordinate and passes unchanged.  What the loop returns in its own
coordinates (estimates, references, b̂0, ε) is multiplied back by n_i, so the rig's log stays
motor side; ``trace_f`` is the trace of the joint-side covariance (it has no motor-side value).

Exactly equivalent to the motor-side loop (to rounding): the position loop, the control law, the
crude θ̂(0) = S θ̂_motor(0) and the b̂0 interval (both / n_i).  Not equivalent: F(0) = σ I, the
covariance reset to reset_sigma I, the trace bound and the dead zone, which act on the joint-side
parameters (docs/theory.md §7, "Coordinates"; docs/decisions.md, issue 20 item 5).
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..core.servo import BUS_POS, BUS_VEL, IN, OUT

#: input columns in the own joint's coordinate (divided by n_i); v_ff [V] is not a coordinate
OWN_IN = (int(IN.pos), int(IN.vel), int(IN.pos_d), int(IN.vel_d), int(IN.acc_d), int(IN.jerk_d))
#: output columns in the loop's coordinate (multiplied back by n_i); u, u_unsat [V] and trace_f are not
OWN_OUT = (int(OUT.pos_est), int(OUT.vel_est), int(OUT.acc_est), int(OUT.ref_v), int(OUT.ref_a),
           int(OUT.b0_est), int(OUT.eps))


def input_scale(gear: Sequence[float], joint_side: Sequence[bool], n_in: int) -> np.ndarray:
    """(J, n_in) factors the motor-side servo inputs of one arm are multiplied by: 1/n_i on the own
    columns and 1/n_j on bus entry j of every joint with ``joint_side``, 1 elsewhere.

    Parameters
    ----------
    gear : sequence of float
        Gear ratio n_j [-] of each joint of the arm (θ_j = n_j q_j), > 0.
    joint_side : sequence of bool
        Per joint: its servo works in joint coordinates.
    n_in : int
        Input columns of the bank (``IJC_SERVO_IN_N``).

    Returns
    -------
    numpy.ndarray
    """
    g = np.asarray(gear, float)
    J = g.size
    if not (np.all(np.isfinite(g)) and np.all(g > 0)):
        raise ValueError(f"gear = {g.tolist()!r}: every ratio must be finite and > 0")
    if len(joint_side) != J:
        raise ValueError(f"{len(joint_side)} joint_side flags for {J} joints")
    sc = np.ones((J, n_in))
    for i, js in enumerate(joint_side):
        if js:
            sc[i, list(OWN_IN)] = 1.0 / g[i]
            sc[i, BUS_POS:BUS_POS + J] = 1.0 / g
            sc[i, BUS_VEL:BUS_VEL + J] = 1.0 / g
    return sc


class JointCoordinates:
    """A servo bank whose ``joint_side`` servos see joint coordinates (module docstring).

    The rig fills :attr:`inputs` (motor side, as for any bank); :meth:`step` hands the wrapped
    bank those inputs times :func:`input_scale` and returns its outputs with the coordinate
    columns multiplied back.  No C batch step of its own (the fused rig period would bypass the
    scaling): the rig runs its numpy loop.  Everything else is the wrapped bank's.

    Parameters
    ----------
    bank : servo bank
        ``B * J`` servos, scenario-major (as :func:`firmware_sim.rig.run_loop` orders them).
    gear : sequence of float
        Gear ratio of each of the J joints.
    joint_side : array_like of bool, (J,) or (B, J)
        Per joint (and per arm): its servo works in joint coordinates.
    """

    #: the fused rig period would step the wrapped bank with motor-side inputs
    batch_step_pointer = None

    def __init__(self, bank: Any, gear: Sequence[float], joint_side: Any) -> None:
        self.bank = bank
        n, n_in = bank.inputs.shape
        g = np.asarray(gear, float)
        J = g.size
        if n % J:
            raise ValueError(f"{n} servos are not a whole number of arms of {J} joints")
        flags = np.broadcast_to(np.asarray(joint_side, bool), (n // J, J))
        self.scale_in = np.concatenate([input_scale(g, list(f), n_in) for f in flags])
        back = np.ones((n, bank.outputs.shape[1]))
        back[:, list(OWN_OUT)] = np.where(flags.reshape(-1), np.tile(g, n // J), 1.0)[:, None]
        self.scale_out = back
        self.inputs = np.zeros((n, n_in))
        self.outputs = np.zeros(bank.outputs.shape)

    def __len__(self) -> int:
        return len(self.bank)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.bank, name)

    def reset(self, pos0: Any = 0.0) -> None:
        """Reset the wrapped bank at motor-side positions ``pos0`` [rad] (divided like the inputs)."""
        own = self.scale_in[:, int(IN.pos)]
        self.bank.reset(np.broadcast_to(np.asarray(pos0, float), own.shape) * own)

    def step(self, inputs: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """One period: the wrapped bank stepped on the scaled inputs; (outputs, status), motor side."""
        if inputs is not None:
            a = np.asarray(inputs, float)
            self.inputs[:, :a.shape[-1]] = a
        self.bank.inputs[...] = self.inputs * self.scale_in
        out, st = self.bank.step()
        np.multiply(out, self.scale_out, out=self.outputs)
        return self.outputs, st


def joint_side_flags(scenarios: Sequence[Any]) -> np.ndarray:
    """(B, J) flags: joint j of scenario b runs the adaptive loop in joint coordinates."""
    rows = []
    for s in scenarios:
        c = s.controller
        js = c.adaptive is not None and c.adaptive.coordinates == "joint"
        rows.append([js and sch == "adaptive" for sch in c.scheme])
    return np.array(rows, bool)


def in_coordinates(scenarios: Sequence[Any], servos: Any, gear: Sequence[float]) -> Any:
    """``servos`` (the bank of ``scenarios``, one arm each, in order) wrapped in
    :class:`JointCoordinates` when any of their adaptive joints asks for joint coordinates; else
    ``servos`` itself (the motor-side default runs unwrapped, on the fused rig period)."""
    flags = joint_side_flags(scenarios)
    return JointCoordinates(servos, gear, flags) if flags.any() else servos
