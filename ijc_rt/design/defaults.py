"""Design defaults shared by scenario files and ``ijc-rt design`` (one place, one meaning).

The values and why they pass the sampled-data check are recorded in ``docs/decisions.md``
("Design defaults that pass the discrete check").
"""
from __future__ import annotations

import math

#: design damping zeta [-]
ZETA = 0.8
#: scheme 3 acceleration-loop gain k_m K_A k_TA [-]; X_R = (1 + ACCEL_GAIN) omega_n^2 / k_m
ACCEL_GAIN = 0.5
#: state variable filter damping [-] (critically damped; 0.7 fails the check at omega_n = 20)
SVF_ZETA = 1.0
#: least discrete damping ratio the sampled-data check accepts [-]
MIN_DAMPING = 0.3
#: control period [s]
T = 0.01


def svf_wn(omega_n: float, T: float) -> float:
    """Default SVF natural frequency [rad/s]: ``min(10 omega_n, 0.8 pi / T)`` (a decade above the
    loop, at most 0.4 of the Nyquist frequency).

    Parameters
    ----------
    omega_n : float
        Design natural frequency [rad/s].
    T : float
        Control period [s].
    """
    return min(10.0 * omega_n, 0.8 * math.pi / T)


def x_r(omega_n: float, k_m: float, accel_gain: float = ACCEL_GAIN) -> float:
    """Default scheme-3 disturbance rejection factor ``(1 + accel_gain) omega_n^2 / k_m`` [-].

    Parameters
    ----------
    omega_n : float
        Design natural frequency [rad/s].
    k_m : float
        Drive gain [rad/(V s)].
    accel_gain : float
        k_m K_A k_TA [-].
    """
    return (1.0 + accel_gain) * omega_n * omega_n / k_m
