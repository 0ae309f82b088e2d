"""Computed-torque feedforward d_d along the desired trajectory (docs/theory.md §6).

    d_d = K_r^-1 dB(q_d) K_r^-1 q''_md + K_r^-1 C(q_d, q'_d) K_r^-1 q'_md + K_r^-1 g(q_d)
        = (dB(q_d) q''_d + C(q_d, q'_d) q'_d + g(q_d)) / n          (motor-side torque)

with dB = B - diag(b_bar) (the part the decentralized servo does not see).  It is
added at each joint as the voltage (R_a/k_t) d_d / G_v.  Modes:

* ``full``            -- all three terms;
* ``gravity``         -- K_r^-1 g(q_d) only;
* ``gravity_inertia`` -- gravity + configuration-dependent inertia (no Coriolis/centrifugal);
* ``none``            -- zeros.

Everything depends only on the desired trajectory, so it is computed once,
offline, before the run (as the source suggests for repetitive paths).
"""
from __future__ import annotations

import numpy as np

from firmware_sim.arm import SerialArm
from firmware_sim.drives import DriveParams

MODES = ("none", "gravity", "gravity_inertia", "full")
#: joint torques along desired paths, by (arm fingerprint, mode, b_bar, q, qd, qdd): per process
_TORQUE: dict[tuple, np.ndarray] = {}


def computed_torque_voltage(arm: SerialArm, drives: DriveParams, b_bar: np.ndarray,
                            q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                            mode: str = "full") -> np.ndarray:
    """Feedforward voltages (..., n) [V] for desired joint trajectories (..., n).

    Parameters
    ----------
    arm : SerialArm
        The arm model.
    drives : DriveParams
        Drive data (gear, R_a, K_t, G_v).
    b_bar : numpy.ndarray
        (n,) average inertias b_bar_ii [kg m^2 or kg] the decentralized servo already sees.
    q, qd, qdd : numpy.ndarray
        Desired joint positions [rad or m], velocities, accelerations, (..., n).
    mode : {'none', 'gravity', 'gravity_inertia', 'full'}
        Which terms to include (see the module docstring).

    Returns
    -------
    numpy.ndarray
        (..., n) voltages (R_a/k_t) d_d / G_v [V].

    Raises
    ------
    ValueError
        For an unknown ``mode``.
    """
    if mode not in MODES:
        raise ValueError(f"computed-torque mode must be one of {MODES}, got {mode!r}")
    q = np.asarray(q, float)
    if mode == "none":
        return np.zeros_like(q)
    gear = np.asarray(drives.gear, float)
    qd_, qdd_, bb = np.asarray(qd, float), np.asarray(qdd, float), np.asarray(b_bar, float)
    key = (arm.fingerprint(), mode) + tuple((x.shape, x.tobytes()) for x in (bb, q, qd_, qdd_))
    tau = _TORQUE.get(key)
    if tau is None:          # RNE along the path (~2 ms); a rebuilt scenario asks again
        tau = arm.gravity(q).copy()
        if mode in ("gravity_inertia", "full"):
            B = arm.mass_matrix(q)
            dB = B - np.diag(bb)
            tau = tau + np.einsum("...ij,...j->...i", dB, qdd_)
        if mode == "full":
            tau = tau + arm.coriolis_vector(q, qd_)
        tau.setflags(write=False)
        if len(_TORQUE) >= 32:
            _TORQUE.pop(next(iter(_TORQUE)))
        _TORQUE[key] = tau
    d = tau / gear
    return np.asarray(drives.R_a, float) / np.asarray(drives.K_t, float) * d / np.asarray(drives.G_v, float)
