"""Single C blocks (saturation, PI, state variable filter) with numpy in/out.

Each wraps one caller-owned C struct; ``run`` processes a whole signal in one
C call, ``step`` one sample.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ._lib import backend
from .constants import AntiWindup, Disc, SvfDisc, SvfInput, enum_value
from .errors import IjcConfigError, as_real, raise_for_code



class Saturation:
    """Saturation block ``ijc_sat_t``: clamp to [lo, hi], optional rate limit, at period ``T``.

    Parameters
    ----------
    lo, hi : float
        Output bounds [signal unit], finite with ``lo < hi``.
    rate : float
        Largest |rate of change| of the output [signal unit/s]; 0 turns the rate limit off.
    T : float
        Sample period [s], > 0.
    precision : {'double', 'float'}
        Which build of the C core runs the block.

    Raises
    ------
    IjcConfigError
        When the C validation rejects a value (the error names ``lo/hi``, ``rate`` or ``T``).
    """

    def __init__(self, lo: float, hi: float, rate: float = 0.0, T: float = 0.01,
                 precision: str = "double") -> None:
        self._be = be = backend(precision)
        self._c = be.ffi.new("ijc_sat_t *")
        cfg = be.ffi.new("ijc_sat_cfg_t *", {"enabled": True, "lo": as_real(lo, "lo"), "hi": as_real(hi, "hi"),
                                            "rate": as_real(rate, "rate")})
        code = int(be.lib.ijc_sat_init(self._c, cfg, as_real(T, "T")))
        raise_for_code(code, {"lo/hi": (lo, hi), "rate": rate, "T": T}, "Saturation")
        self.lo, self.hi, self.rate, self.T = lo, hi, rate, T

    def __repr__(self) -> str:
        return (f"Saturation(lo={self.lo!r}, hi={self.hi!r}, rate={self.rate!r}, T={self.T!r}, "
                f"precision={self._be.precision!r})")

    def reset(self, y0: float = 0.0) -> None:
        """Restart the rate limiter from the output ``y0``.

        Parameters
        ----------
        y0 : float
            Last output the rate limit starts from [signal unit].
        """
        self._be.lib.ijc_sat_reset(self._c, y0)

    def step(self, x: float) -> float:
        """One sample through the block.

        Parameters
        ----------
        x : float
            Input [signal unit].

        Returns
        -------
        float
            The clamped (and rate-limited) output [signal unit].
        """
        return float(self._be.lib.ijc_sat_step(self._c, x, self._be.ffi.NULL))

    def run(self, x: Any) -> tuple[np.ndarray, np.ndarray]:
        """Process a whole signal in one C call, continuing from the current state.

        Parameters
        ----------
        x : array_like
            Input samples [signal unit]; flattened.

        Returns
        -------
        y : numpy.ndarray
            Output samples, same length, in the build's real dtype.
        flags : numpy.ndarray of uint32
            Per sample the bit-or of :class:`ijc_rt.core.constants.SatFlag` bits.
        """
        be = self._be
        xa = be.as_real_array(x).ravel()
        y = np.empty_like(xa)
        fl = np.empty(xa.shape, dtype=np.uint32)
        be.lib.ijc_sat_run(self._c, be.ptr(xa), be.ptr(y), be.ptr(fl, "uint32_t *"), xa.size)
        return y, fl


class PI:
    """Discrete PI ``K (1 + s Ti)/s`` (``ijc_pi_t``) at period ``T``, anti-windup, optional limits.

    Parameters
    ----------
    K : float
        Gain [output unit/(input unit s)], > 0.
    Ti : float
        Zero time constant [s], >= 0 (0: a pure integrator ``K/s``).
    T : float
        Sample period [s], > 0.
    disc : {'tustin', 'backward_euler'}
        Integrator discretization (:class:`ijc_rt.core.constants.Disc`).
    aw : {'clamp', 'backcalc', 'none'}
        Anti-windup method (:class:`ijc_rt.core.constants.AntiWindup`); it acts only with ``limits``.
    Tt : float or None
        Back-calculation tracking time constant [s], >= ``T``; None: ``10 T``.
    limits : (float, float) or None
        Output limits ``(u_min, u_max)`` [output unit]; None: unlimited.
    precision : {'double', 'float'}
        Which build of the C core runs the block.

    Raises
    ------
    IjcConfigError
        When a value is rejected (the error names ``K``, ``Ti``, ``T``, ``Tt``, ``disc``, ``aw``,
        ``limits`` or ``u_min/u_max``).
    """

    def __init__(self, K: float, Ti: float = 0.0, T: float = 0.01, disc: str = "tustin",
                 aw: str = "clamp", Tt: float | None = None,
                 limits: tuple[float, float] | None = None, precision: str = "double") -> None:
        self._be = be = backend(precision)
        self._c = be.ffi.new("ijc_pi_t *")
        cfg = be.ffi.new("ijc_pi_cfg_t *")
        be.lib.ijc_pi_cfg_default(cfg)
        T = as_real(T, "T")
        Tt = T * 10 if Tt is None else Tt
        cfg.K, cfg.Ti, cfg.T, cfg.Tt = as_real(K, "K"), as_real(Ti, "Ti"), T, as_real(Tt, "Tt")
        cfg.disc = enum_value(Disc, disc, "disc")
        cfg.aw = enum_value(AntiWindup, aw, "aw")
        if limits is not None:
            if isinstance(limits, (str, bytes)) or not hasattr(limits, "__len__") or len(limits) != 2:
                raise IjcConfigError(0, "limits", limits, "must be a pair (u_min, u_max)")
            lo, hi = as_real(limits[0], "u_min"), as_real(limits[1], "u_max")
            cfg.limit = True
            cfg.u_min, cfg.u_max = lo, hi
        code = int(be.lib.ijc_pi_init(self._c, cfg))
        raise_for_code(code, {"K": K, "Ti": Ti, "T": T, "Tt": Tt, "disc": disc, "aw": aw,
                              "u_min/u_max": limits}, "PI")
        self.K, self.Ti, self.T, self.disc, self.aw, self.Tt, self.limits = K, Ti, T, disc, aw, Tt, limits

    def __repr__(self) -> str:
        return (f"PI(K={self.K!r}, Ti={self.Ti!r}, T={self.T!r}, disc={self.disc!r}, aw={self.aw!r}, "
                f"Tt={self.Tt!r}, limits={self.limits!r}, precision={self._be.precision!r})")

    @property
    def integrator(self) -> float:
        """Integrator state I [output unit]."""
        return float(self._c.st.I)

    def reset(self, I0: float = 0.0) -> None:
        """Restart with integrator state ``I0`` and zero previous error.

        Parameters
        ----------
        I0 : float
            Initial integrator state [output unit].
        """
        self._be.lib.ijc_pi_reset(self._c, I0)

    def step(self, e: float) -> float:
        """One sample of the PI.

        Parameters
        ----------
        e : float
            Error input [input unit].

        Returns
        -------
        float
            Control output u [output unit] (limited when ``limits`` is set).
        """
        return float(self._be.lib.ijc_pi_step(self._c, e, self._be.ffi.NULL))

    def run(self, e: Any) -> tuple[np.ndarray, np.ndarray]:
        """Process a whole error signal in one C call, continuing from the current state.

        Parameters
        ----------
        e : array_like
            Error samples [input unit]; flattened.

        Returns
        -------
        u : numpy.ndarray
            Outputs [output unit], same length, in the build's real dtype.
        flags : numpy.ndarray of uint32
            Per sample the bit-or of :class:`ijc_rt.core.constants.SatFlag` of the output limit.
        """
        be = self._be
        ea = be.as_real_array(e).ravel()
        u = np.empty_like(ea)
        fl = np.empty(ea.shape, dtype=np.uint32)
        be.lib.ijc_pi_run(self._c, be.ptr(ea), be.ptr(u), be.ptr(fl, "uint32_t *"), ea.size)
        return u, fl


class StateVariableFilter:
    """Second-order state variable filter ``ijc_svf_t`` (docs/theory.md §3).

    ``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` with its first and second derivative: per sample the
    filtered signal and its estimated derivatives (w~, w~', w~'').

    Parameters
    ----------
    wn : float
        Filter natural frequency [rad/s], > 0 and below Nyquist (``wn T < pi``).
    zeta : float
        Filter damping [-], > 0.
    T : float
        Sample period [s], > 0.
    disc : {'tustin', 'zoh'}
        Discretization (:class:`ijc_rt.core.constants.SvfDisc`).
    input : {'position', 'velocity'}
        What the filter is fed (:class:`ijc_rt.core.constants.SvfInput`).
    precision : {'double', 'float'}
        Which build of the C core runs the block.

    Raises
    ------
    IjcConfigError
        When a value is rejected (the error names ``svf.wn``, ``svf.zeta``, ``T``, ``svf.disc`` or
        ``svf.input``).
    """

    def __init__(self, wn: float, zeta: float = 0.7, T: float = 0.01, disc: str = "tustin",
                 input: str = "position", precision: str = "double") -> None:
        self._be = be = backend(precision)
        self._c = be.ffi.new("ijc_svf_t *")
        cfg = be.ffi.new("ijc_svf_cfg_t *")
        cfg.wn, cfg.zeta, cfg.T = as_real(wn, "svf.wn"), as_real(zeta, "svf.zeta"), as_real(T, "T")
        cfg.disc = enum_value(SvfDisc, disc, "svf.disc")
        cfg.input = enum_value(SvfInput, input, "svf.input")
        code = int(be.lib.ijc_svf_init(self._c, cfg))
        raise_for_code(code, {"svf.wn": wn, "svf.zeta": zeta, "T": T, "svf.disc": disc,
                              "svf.input": input}, "StateVariableFilter")
        self.wn, self.zeta, self.T, self.disc, self.input = wn, zeta, T, disc, input

    def __repr__(self) -> str:
        return (f"StateVariableFilter(wn={self.wn!r}, zeta={self.zeta!r}, T={self.T!r}, "
                f"disc={self.disc!r}, input={self.input!r}, precision={self._be.precision!r})")

    @property
    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Discrete (Ad, Bd, Cd, Dd) as computed by the C core."""
        c = self._c
        Ad = np.array([[c.Ad[i][j] for j in range(2)] for i in range(2)])
        Bd = np.array([c.Bd[i] for i in range(2)]).reshape(2, 1)
        Cd = np.array([[c.Cd[i][j] for j in range(2)] for i in range(3)])
        Dd = np.array([c.Dd[i] for i in range(3)]).reshape(3, 1)
        return Ad, Bd, Cd, Dd

    def reset(self, w0: float = 0.0) -> None:
        """Restart the filter at rest at the input value ``w0``.

        Parameters
        ----------
        w0 : float
            Input value the filter settles on [input unit] (its derivatives start at 0).
        """
        self._be.lib.ijc_svf_reset(self._c, w0)

    def run(self, w: Any) -> np.ndarray:
        """Filter a whole signal in one C call, continuing from the current state.

        Parameters
        ----------
        w : array_like
            Input samples [input unit]; flattened, length n.

        Returns
        -------
        numpy.ndarray
            (n, 3) array of (w~, w~', w~'') [input unit, /s, /s^2].
        """
        be = self._be
        wa = be.as_real_array(w).ravel()
        y = np.empty((wa.size, 3), dtype=be.dtype)
        be.lib.ijc_svf_run(self._c, be.ptr(wa), be.ptr(y), wa.size)
        return y

    def step(self, w: float) -> np.ndarray:
        """One sample of the filter.

        Parameters
        ----------
        w : float
            Input [input unit].

        Returns
        -------
        numpy.ndarray
            (3,) array (w~, w~', w~'') [input unit, /s, /s^2].
        """
        return self.run(np.array([w]))[0]
