"""Small helpers shared by the closed-loop tests (no assertions here)."""
from __future__ import annotations

import numpy as np

from firmware_sim.linear_joint import LinearDrive, LinearJointPlant
from firmware_sim.rig import Reference, RunLog, SensorSuite, run_loop
from ijc_rt import ServoBank, ServoConfig


def closed_loop(configs: list[ServoConfig], drive: LinearDrive, T: float, n: int,
                pos_d: np.ndarray | None = None, vel_d: np.ndarray | None = None,
                acc_d: np.ndarray | None = None, dist: np.ndarray | None = None,
                sensors: SensorSuite | None = None, precision: str = "double") -> RunLog:
    """Run ``configs`` (one scenario each) on the linear drive for n samples."""
    B = len(configs)

    def col(x: np.ndarray | None) -> np.ndarray:
        if x is None:
            return np.zeros((n, B, 1))
        x = np.asarray(x, dtype=float)
        return (x.reshape(n, 1, 1) if x.ndim == 1 else x.reshape(n, B, 1)) * np.ones((1, B, 1))

    bank = ServoBank(configs, precision=precision)
    bank.reset(0.0)
    plant = LinearJointPlant(drive, T=T, batch=B)
    ref = Reference(col(pos_d), col(vel_d), col(acc_d))
    return run_loop(bank, plant, ref, T, sensors=sensors,
                    disturbance=None if dist is None else col(dist))
