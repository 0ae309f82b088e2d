"""Centralized reference controllers (docs/theory.md §6, last lines), for comparison.

* ``pd_gravity``   joint space:        tau = g(q) + K_P (q_d - q) - K_D q'
* ``op_space_pd``  operational space:  tau = g(q) + J^T K_P (p_d - p) - J^T K_D J q'

The joint torque is realised through the drive model (quasi-static armature):
v_c = (R_a tau/(n K_t) + K_B n q') / G_v, then clipped to the supply.  Unlike the
decentralized servos these need the whole arm state and model; they run in numpy
with the same batch interface as ``ijc_rt.ServoBank`` (inputs/outputs/status, column names
arrays of batch*joints rows, column 0 measured motor position, column 1
measured motor velocity, column 2 desired motor position), so the rig runs them
unchanged.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from firmware_sim.arm import SerialArm
from firmware_sim.drives import DriveParams

from ..core.constants import St
from ..core.servo import IN, IN_BASE, OUT, OUT_FIELDS



class CentralizedController:
    """Batch of ``batch`` centralized PD(+gravity) controllers for the whole arm.

    Parameters
    ----------
    kind : {'pd_gravity', 'op_space_pd'}
        Joint-space PD + gravity, or operational-space PD + gravity.
    arm : SerialArm
        The arm model (gravity, Jacobian, forward kinematics).
    drives : DriveParams
        Drive data used to turn torque into voltage.
    batch : int
        Number of independent scenarios.
    Kp : float or array_like
        Proportional gains per joint [N m/rad] (``op_space_pd``: [N/m], first three), > 0.
    Kd : float or array_like
        Derivative gains per joint [N m s/rad] (``op_space_pd``: [N s/m]), >= 0.
    v_limit : float or array_like
        Voltage limit per joint [V], > 0.

    Raises
    ------
    ValueError
        For an unknown ``kind`` or gains/limits out of range.
    """

    def __init__(self, kind: str, arm: SerialArm, drives: DriveParams, batch: int,
                 Kp: Any, Kd: Any, v_limit: Any) -> None:
        if kind not in ("pd_gravity", "op_space_pd"):
            raise ValueError(f"centralized controller must be 'pd_gravity' or 'op_space_pd', got {kind!r}")
        self.kind, self.arm, self.drives, self.batch = kind, arm, drives, int(batch)
        n = arm.n
        self.n_joints = n
        self.Kp = np.diag(np.broadcast_to(np.asarray(Kp, float), (n,)).copy())
        self.Kd = np.diag(np.broadcast_to(np.asarray(Kd, float), (n,)).copy())
        self.v_limit = np.broadcast_to(np.asarray(v_limit, float), (n,)).copy()
        if np.any(np.diag(self.Kp) <= 0) or np.any(np.diag(self.Kd) < 0) or np.any(self.v_limit <= 0):
            raise ValueError(f"{kind}: need Kp > 0, Kd >= 0, v_limit > 0 (got {Kp!r}, {Kd!r}, {v_limit!r})")
        self.gear = np.asarray(drives.gear, float)
        self.inputs = np.zeros((self.batch * n, len(IN_BASE)))
        self.outputs = np.zeros((self.batch * n, int(OUT.u_unsat) + 1))
        self.status = np.zeros(self.batch * n, dtype=np.uint32)
        self.precision = "double"

    #: names of the output columns (the first ones of ``ijc_rt.core.servo.OUT_FIELDS``)
    out_fields = OUT_FIELDS[:int(OUT.u_unsat) + 1]

    def __len__(self) -> int:
        return self.batch * self.n_joints

    def __repr__(self) -> str:
        return f"CentralizedController({self.kind!r}, batch={self.batch})"

    def reset(self, pos0: Any = 0.0) -> None:
        """Clear outputs and status (the controllers are static; ``pos0`` is accepted for the
        ServoBank interface and ignored).

        Parameters
        ----------
        pos0 : float or array_like
            Ignored.
        """
        self.outputs[...] = 0.0
        self.status[...] = 0

    def step(self, inputs: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """One control period for every scenario.

        Parameters
        ----------
        inputs : array_like or None
            (batch * joints, 7) inputs: measured motor position [rad], velocity [rad/s], desired
            motor position [rad] in columns 0-2 (the rest unused); None: use :attr:`inputs`.

        Returns
        -------
        outputs : numpy.ndarray
            (batch * joints, 7): column 0 the clipped voltage [V], 1-2 the measured position and
            velocity, 6 the unclipped voltage [V].
        status : numpy.ndarray of uint32
            ``IJC_ST_SAT_U_HI`` / ``IJC_ST_SAT_U_LO`` where the voltage was clipped.
        """
        if inputs is not None:
            self.inputs[...] = inputs
        n, B = self.n_joints, self.batch
        x = self.inputs.reshape(B, n, len(IN_BASE))
        q = x[..., IN.pos] / self.gear
        qd = x[..., IN.vel] / self.gear
        q_d = x[..., IN.pos_d] / self.gear
        tau = self.arm.gravity(q)
        if self.kind == "pd_gravity":
            tau = tau + (q_d - q) @ self.Kp.T - qd @ self.Kd.T
        else:
            J = self.arm.jacobian(q)
            p, p_d = self.arm.fkine(q), self.arm.fkine(q_d)
            f = (p_d - p) @ self.Kp[:3, :3].T - np.einsum("bij,bj->bi", J, qd) @ self.Kd[:3, :3].T
            tau = tau + np.einsum("bji,bj->bi", J, f)
        d = self.drives
        v = (np.asarray(d.R_a, float) * tau / (self.gear * np.asarray(d.K_t, float))
             + np.asarray(d.K_B, float) * self.gear * qd) / np.asarray(d.G_v, float)
        vs = np.clip(v, -self.v_limit, self.v_limit)
        out = self.outputs.reshape(B, n, -1)
        out[..., OUT.u] = vs
        out[..., OUT.pos_est] = x[..., IN.pos]
        out[..., OUT.vel_est] = x[..., IN.vel]
        out[..., OUT.u_unsat] = v
        st = self.status.reshape(B, n)
        st[...] = np.where(v > self.v_limit, St.SAT_U_HI, 0) | np.where(v < -self.v_limit, St.SAT_U_LO, 0)
        return self.outputs, self.status
