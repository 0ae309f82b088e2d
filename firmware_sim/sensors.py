"""Quantised sensors and actuators of the rig (vectorized over any shape).

Conventions (all off-able by passing ``None``/0):

* Encoder: ``counts_per_rev`` counts per MOTOR revolution; the reading is the
  nearest count, ``round(theta * cpr / 2pi) * 2pi / cpr``, so the error is at most
  half a count (a real incremental encoder truncates; rounding removes the
  systematic half-count bias and is the usual model of an interpolated count).
* ADC (tachometer): ``bits`` over the symmetric range ``[-full_scale, full_scale]``
  [signal unit]; reading clipped to the range, then rounded to an LSB of
  ``2 full_scale / 2**bits``.
* DAC: the same quantiser on the command voltage [V]; the result is clipped to
  the DAC range.
* Noise: additive white Gaussian of standard deviation ``sigma`` [signal unit]
  before quantisation, from a seeded ``numpy.random.Generator``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * math.pi


def _check_pos(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


@dataclass(frozen=True)
class Encoder:
    """Incremental encoder on the motor shaft, read to the nearest count.

    Parameters
    ----------
    counts_per_rev : float
        Counts per motor revolution, > 0.

    Raises
    ------
    ValueError
        When ``counts_per_rev`` is not finite and > 0.
    """

    counts_per_rev: float

    def __post_init__(self) -> None:
        _check_pos("counts_per_rev", self.counts_per_rev)

    @property
    def resolution(self) -> float:
        """One count [rad]."""
        return TWO_PI / self.counts_per_rev

    def read(self, theta: np.ndarray) -> np.ndarray:
        """The encoder reading of motor angles.

        Parameters
        ----------
        theta : numpy.ndarray
            Motor angles [rad], any shape.

        Returns
        -------
        numpy.ndarray
            ``theta`` rounded to the nearest count [rad].
        """
        q = self.resolution
        return np.round(np.asarray(theta) / q) * q


@dataclass(frozen=True)
class Quantizer:
    """``bits``-bit converter over [-full_scale, full_scale] (ADC or DAC).

    Parameters
    ----------
    bits : int
        Resolution, 1..32.
    full_scale : float
        Half range [signal unit], > 0.

    Raises
    ------
    ValueError
        When ``bits`` or ``full_scale`` is out of range.
    """

    bits: int
    full_scale: float

    def __post_init__(self) -> None:
        if not (isinstance(self.bits, int) and 1 <= self.bits <= 32):
            raise ValueError(f"bits must be an integer in 1..32, got {self.bits!r}")
        _check_pos("full_scale", self.full_scale)

    @property
    def lsb(self) -> float:
        """One least significant bit, ``2 full_scale / 2**bits`` [signal unit]."""
        return 2.0 * self.full_scale / (2 ** self.bits)

    def read(self, x: np.ndarray) -> np.ndarray:
        """Convert: clip to the range, round to an LSB.

        Parameters
        ----------
        x : numpy.ndarray
            Signal [signal unit], any shape.

        Returns
        -------
        numpy.ndarray
            The quantised signal, within [-full_scale, full_scale].
        """
        x = np.clip(np.asarray(x, dtype=float), -self.full_scale, self.full_scale)
        return np.clip(np.round(x / self.lsb) * self.lsb, -self.full_scale, self.full_scale)


class Noise:
    """Seeded additive Gaussian noise of standard deviation ``sigma``; call it on a signal.

    Parameters
    ----------
    sigma : float
        Standard deviation [signal unit], >= 0 (0: the signal passes unchanged).
    seed : int or None
        Seed of the ``numpy.random.Generator``.

    Raises
    ------
    ValueError
        When ``sigma`` is not finite and >= 0.
    """

    def __init__(self, sigma: float, seed: int | None = 0) -> None:
        if not (math.isfinite(sigma) and sigma >= 0):
            raise ValueError(f"noise sigma must be finite and >= 0, got {sigma!r}")
        self.sigma = float(sigma)
        self._rng = np.random.default_rng(seed)

    @property
    def active(self) -> bool:
        """True when the noise changes a signal (``sigma > 0``)."""
        return self.sigma != 0.0

    def draw(self, shape: tuple[int, ...]) -> np.ndarray:
        """The next samples of the generator, an array of ``shape``.

        ``draw((n,) + s)`` gives the same values, in the same order, as ``n`` successive calls on
        a signal of shape ``s`` would add (numpy's ``Generator.normal`` fills its output in C order
        from one stream), so the fused period (:mod:`firmware_sim.fused`) can draw a chunk of
        periods at once and stay bit-identical to :meth:`__call__` period by period.

        Parameters
        ----------
        shape : tuple of int
            Shape of the samples.

        Returns
        -------
        numpy.ndarray
            Gaussian samples of standard deviation :attr:`sigma` [signal unit].
        """
        return self._rng.normal(0.0, self.sigma, size=shape)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if self.sigma == 0.0:
            return x
        return x + self.draw(np.shape(x))
