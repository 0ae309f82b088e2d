"""Linear analysis helpers (numpy only): transfer functions as (num, den)
coefficient arrays in descending powers, impulse responses and norms.

python-control users: ``to_control(num, den)`` returns a ``control.TransferFunction``
when python-control is installed (optional dependency).
"""
from __future__ import annotations

from typing import Any

import numpy as np

Poly = np.ndarray


def poles(den: Any) -> np.ndarray:
    """Roots of a denominator polynomial.

    Parameters
    ----------
    den : array_like
        Coefficients in descending powers (of s or z).

    Returns
    -------
    numpy.ndarray
        The poles (complex when any is).
    """
    return np.roots(np.atleast_1d(np.asarray(den, float)))


def impulse(num: Any, den: Any, t: np.ndarray) -> np.ndarray:
    """Impulse response of a strictly proper continuous transfer function num/den.

    By partial fractions; repeated poles are split by a relative 1e-7 perturbation.

    Parameters
    ----------
    num, den : array_like
        Numerator and denominator coefficients in descending powers of s, ``len(num) < len(den)``.
    t : numpy.ndarray
        Times [s].

    Returns
    -------
    numpy.ndarray
        h(t), same shape as ``t``.

    Raises
    ------
    ValueError
        When num/den is not strictly proper.
    """
    num = np.atleast_1d(np.asarray(num, float))
    den = np.atleast_1d(np.asarray(den, float))
    if len(num) >= len(den):
        raise ValueError(f"impulse needs a strictly proper transfer function, got num {num}, den {den}")
    p = np.roots(den)
    for i in range(len(p)):
        for k in range(i):
            if abs(p[i] - p[k]) < 1e-7 * max(1.0, abs(p[i])):
                p[i] = p[i] * (1 + 1e-7) + 1e-9
    lead = den[0]
    h = np.zeros_like(t, dtype=complex)
    for i, pi in enumerate(p):
        others = np.prod([pi - pk for k, pk in enumerate(p) if k != i]) * lead
        h += np.polyval(num, pi) / others * np.exp(pi * t)
    return h.real


def to_control(num: Any, den: Any, dt: float | None = None) -> Any:
    """A python-control TransferFunction (requires ``pip install control``).

    Parameters
    ----------
    num, den : array_like
        Coefficients in descending powers.
    dt : float or None
        Sample period [s] of a discrete transfer function; None: continuous.

    Returns
    -------
    control.TransferFunction

    Raises
    ------
    ImportError
        When python-control is not installed.
    """
    try:
        import control  # type: ignore[import-not-found]
    except ImportError as exc:  # pragma: no cover - optional
        raise ImportError("python-control is not installed: pip install 'ijc_rt[control]'") from exc
    return control.tf(list(num), list(den)) if dt is None else control.tf(list(num), list(den), dt)
