"""Single-joint linear drive  M(s) = k_m / (s (1 + s T_m))  (docs/theory.md §1).

The input is the control voltage v_c; the disturbance torque d enters as the
voltage (R_a/k_t) d subtracted at the motor input.  Angles are motor-side [rad].
Discretized EXACTLY under zero-order hold at the control period T: with
a = exp(-T/T_m) and u = v_c - (R_a/k_t) d held over the period,

    w(k+1)     = a w(k) + k_m (1 - a) u(k)
    theta(k+1) = theta(k) + T_m (1 - a) w(k) + k_m (T - T_m (1 - a)) u(k)

Vectorized over a batch of independent joints (arrays of shape (n,)).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class DriveValueError(ValueError):
    """A drive parameter out of its domain (the message names it)."""


@dataclass(frozen=True)
class LinearDrive:
    """The first-order joint drive ``M(s) = k_m / (s (1 + s T_m))`` (motor side) and its
    disturbance gain: what the gain design assumes (``ijc_rt.design.Drive`` is this class) and
    what :class:`LinearJointPlant` simulates.  ``DriveParams.first_order`` derives (k_m, T_m)
    from full motor data.

    Parameters
    ----------
    k_m : float
        Drive gain 1/k_v [rad/(V s)], > 0.
    T_m : float
        Drive time constant R_a I/(k_v k_t) [s], > 0.
    Ra_over_kt : float
        Disturbance torque -> voltage factor R_a/k_t [V/(N m)], > 0.

    Raises
    ------
    DriveValueError
        Naming a parameter that is not a finite real > 0.
    """

    k_m: float = 9.9         # drive gain 1/k_v [rad/(V s)]
    T_m: float = 0.08        # drive time constant R_a I/(k_v k_t) [s]
    Ra_over_kt: float = 20.0  # disturbance torque -> voltage factor R_a/k_t [V/(N m)]

    def __post_init__(self) -> None:
        for name in ("k_m", "T_m", "Ra_over_kt"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise DriveValueError(f"drive {name} must be a finite real > 0, got {v!r}")

    def zoh(self, T: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact ZOH matrices (Ad, Bd) for state (theta [rad], omega [rad/s]), input u [V].

        Parameters
        ----------
        T : float
            Sample period [s], > 0.

        Returns
        -------
        Ad : numpy.ndarray
            (2, 2) state matrix.
        Bd : numpy.ndarray
            (2,) input vector.

        Raises
        ------
        ValueError
            When ``T`` is not finite and > 0.
        """
        if not (math.isfinite(T) and T > 0):
            raise ValueError(f"sample period T must be finite and > 0, got {T!r}")
        a = math.exp(-T / self.T_m)
        Ad = np.array([[1.0, self.T_m * (1.0 - a)], [0.0, a]])
        Bd = np.array([self.k_m * (T - self.T_m * (1.0 - a)), self.k_m * (1.0 - a)])
        return Ad, Bd


class LinearJointPlant:
    """A batch of ``batch`` independent linear joint drives (one joint each)
    stepped at period ``T``; state arrays have shape (batch, 1).

    Parameters
    ----------
    drive : LinearDrive
        The drive every joint of the batch has.
    T : float
        Sample period [s].
    batch : int
        Number of independent joints.
    theta0 : float or numpy.ndarray
        Initial motor position [rad], scalar or (batch,).
    """

    n_joints = 1

    def __init__(self, drive: LinearDrive, T: float = 0.01, batch: int = 1,
                 theta0: float | np.ndarray = 0.0) -> None:
        self.drive = drive
        self.T = float(T)
        self.batch = int(batch)
        self.Ad, self.Bd = drive.zoh(self.T)
        self.theta = np.zeros((self.batch, 1)) + np.reshape(theta0, (-1, 1))
        self.omega = np.zeros((self.batch, 1))

    def reset(self, theta0: float | np.ndarray = 0.0) -> None:
        """Rest at ``theta0``.

        Parameters
        ----------
        theta0 : float or numpy.ndarray
            Motor position [rad], scalar or (batch,).
        """
        self.theta = np.zeros((self.batch, 1)) + np.reshape(theta0, (-1, 1))
        self.omega = np.zeros((self.batch, 1))

    def motor_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Motor position [rad] and velocity [rad/s], each (batch, 1).

        Returns
        -------
        theta, omega : numpy.ndarray
        """
        return self.theta, self.omega

    def step(self, v: np.ndarray, d: np.ndarray | float | None = None) -> None:
        """Advance one period with voltage ``v`` and disturbance torque ``d`` held.

        Parameters
        ----------
        v : numpy.ndarray
            Control voltage [V], (batch, 1) or broadcastable.
        d : numpy.ndarray, float or None
            Disturbance torque [N m]; None: none.
        """
        u = np.asarray(v, dtype=float)
        if d is not None:
            u = u - self.drive.Ra_over_kt * np.asarray(d, dtype=float)
        th, om = self.theta, self.omega
        self.theta = self.Ad[0, 0] * th + self.Ad[0, 1] * om + self.Bd[0] * u
        self.omega = self.Ad[1, 1] * om + self.Bd[1] * u
