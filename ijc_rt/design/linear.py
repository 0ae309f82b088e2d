"""Linear analysis helpers (numpy only): transfer functions as (num, den)
coefficient arrays in descending powers, their poles and norms.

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
