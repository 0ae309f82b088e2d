"""Per-joint linear drive models k_m/(s(1+sT_m)) of an arm (docs/theory.md §1, B6.8).

The inertia a joint's motor sees, I = J_m + b_ii/n^2, depends on the arm's
configuration; the decentralized design uses one value per joint:

* ``q``                         -- b_ii = B_ii(q) at one configuration;
* ``average='workspace'``       -- mean of B_ii over configurations uniform in the joint limits;
* ``average='trajectory'``      -- mean of B_ii along the given joint trajectory ``q_traj``.

``friction=True`` keeps the viscous friction (B6.8) drops (see docs/decisions.md).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ijc_rt.design.gains import Drive, drive_from_motor

from firmware_sim.drives import DriveParams, mean_effective_inertia


#: path-averaged inertias by (arm fingerprint, path): per process
_TRAJ_INERTIA: dict[tuple, np.ndarray] = {}


def effective_inertia(arm: Any, q: Any = None, average: str | None = None, q_traj: Any = None,
                      samples: int = 4000, seed: int = 1) -> np.ndarray:
    """b_ii per joint [kg m^2 or kg]."""
    if (q is None) == (average is None):
        raise ValueError("give exactly one of q (a configuration) or average ('workspace' | 'trajectory')")
    if q is not None:
        return np.diagonal(arm.mass_matrix(np.asarray(q, float)[None, :]), axis1=-2, axis2=-1)[0]
    if average == "workspace":
        return mean_effective_inertia(arm, arm.qlim[:, 0], arm.qlim[:, 1], samples=samples, seed=seed)
    if average == "trajectory":
        if q_traj is None:
            raise ValueError("average='trajectory' needs q_traj (steps, n)")
        qt = np.asarray(q_traj, float)
        key = (arm.fingerprint(), qt.shape, qt.tobytes()) if hasattr(arm, "fingerprint") else None
        b = _TRAJ_INERTIA.get(key) if key is not None else None
        if b is None:             # RNE at every sample of the path; a rebuilt scenario asks again
            b = np.diagonal(arm.mass_matrix(qt), axis1=-2, axis2=-1).mean(axis=0)
            if key is not None:
                if len(_TRAJ_INERTIA) >= 64:
                    _TRAJ_INERTIA.pop(next(iter(_TRAJ_INERTIA)))
                _TRAJ_INERTIA[key] = b
        return b.copy()
    raise ValueError(f"average must be 'workspace' or 'trajectory', got {average!r}")


def joint_drives(arm: Any, drives: DriveParams, q: Any = None, average: str | None = None,
                 q_traj: Any = None, friction: bool = True, **kw: Any) -> list[Drive]:
    """One ijc_rt.design.Drive (motor-side k_m [rad/(V s)], T_m [s]) per joint."""
    b = effective_inertia(arm, q, average, q_traj, **kw)
    n = arm.n
    pj = lambda x: np.broadcast_to(np.asarray(x, float), (n,))  # noqa: E731
    R, Kt, Kb, Jm, Bv, g, Gv = (pj(x) for x in (drives.R_a, drives.K_t, drives.K_B, drives.J_m,
                                                drives.B_v, drives.gear, drives.G_v))
    return [drive_from_motor(float(R[j]), float(Kt[j]), float(Kb[j]), float(Jm[j]), float(Bv[j]),
                             float(g[j]), float(b[j]), G_v=float(Gv[j]), friction=friction) for j in range(n)]
