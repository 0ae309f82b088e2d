"""Typed configuration objects, converted to the C structs of csrc/ijc_rt.h.

Every field carries its unit.  Validation is done by the C core itself
(``ijc_*_validate``), so Python and the firmware accept exactly the same
configurations; a rejected field is reported by name with its value.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Any, Sequence

from ._lib import Backend, backend
from .adaptive import AdaptiveConfig
from .constants import AntiWindup, Disc, FFMode, SafeMode, Scheme, SvfDisc, SvfInput, VelSource, enum_value
from .errors import IjcConfigError, as_real, raise_for_code

#: nested scheme -> its equivalent position-only regulator (docs/theory.md §5)
EQUIVALENT = {Scheme.scheme1: Scheme.pi, Scheme.scheme2: Scheme.pid, Scheme.scheme3: Scheme.pidd2}


def scheme_code(scheme: str | int) -> int:
    """C value (``ijc_scheme_t``) of a scheme given by name, number or :class:`Scheme` member.

    Parameters
    ----------
    scheme : str, int or Scheme
        ``scheme1`` ... ``pidd2``, ``adaptive``, a :class:`~ijc_rt.core.constants.Scheme` member or its value.

    Returns
    -------
    int
        The C value.

    Raises
    ------
    IjcConfigError
        Naming ``scheme`` when it is none of the schemes.
    """
    return enum_value(Scheme, scheme, "scheme")


def scheme_name(scheme: str | int) -> str:
    """Canonical name (``scheme1`` ... ``pidd2``, ``adaptive``) of a scheme.

    Parameters
    ----------
    scheme : str, int or Scheme
        As for :func:`scheme_code`.

    Returns
    -------
    str
        The lower-case member name of :class:`~ijc_rt.core.constants.Scheme`.

    Raises
    ------
    IjcConfigError
        Naming ``scheme`` when it is none of the schemes.
    """
    return Scheme(scheme_code(scheme)).name


def scheme_base(scheme: str | int) -> int:
    """Nested scheme (1, 2 or 3) a fixed-gain scheme or its equivalent regulator is built on.

    ``scheme1``/``pi`` -> 1, ``scheme2``/``pid`` -> 2, ``scheme3``/``pidd2`` -> 3; the adaptive
    servo (P position loop + adaptive velocity loop) has no nested base and raises.

    Parameters
    ----------
    scheme : str, int or Scheme
        As for :func:`scheme_code`.

    Returns
    -------
    int
        1, 2 or 3.

    Raises
    ------
    IjcConfigError
        Naming ``scheme`` when it is unknown or adaptive.
    """
    sch = Scheme(scheme_code(scheme))
    for nested, equivalent in EQUIVALENT.items():
        if sch in (nested, equivalent):
            return int(nested)
    raise IjcConfigError(0, "scheme", scheme, "has no nested base scheme (fixed-gain schemes only)")


@dataclass
class Limit:
    """Saturation block (``ijc_sat_cfg_t``): clamp to [lo, hi], then limit the rate of change.

    Parameters
    ----------
    lo, hi : float
        Bounds [signal unit], finite with ``lo < hi``.
    rate : float
        Largest |rate of change| [signal unit/s], >= 0; 0: off.
    """

    lo: float
    hi: float
    rate: float = 0.0

    @classmethod
    def symmetric(cls, bound: float, rate: float = 0.0) -> "Limit":
        """The limit [-bound, bound].

        Parameters
        ----------
        bound : float
            Half width [signal unit], > 0.
        rate : float
            Rate limit [signal unit/s]; 0: off.

        Returns
        -------
        Limit
        """
        return cls(-float(bound), float(bound), rate)

    def fill(self, c: Any, name: str = "limit") -> None:
        """Write into an ``ijc_sat_cfg_t`` cdata (and enable it).

        Parameters
        ----------
        c : cffi cdata
            The ``ijc_sat_cfg_t`` to fill.
        name : str
            Field name (e.g. ``sat_u``) that prefixes errors: ``sat_u.lo``.

        Raises
        ------
        IjcConfigError
            When a bound is not a real number.
        """
        c.enabled = True
        c.lo = as_real(self.lo, f"{name}.lo")
        c.hi = as_real(self.hi, f"{name}.hi")
        c.rate = as_real(self.rate, f"{name}.rate")


def _fill_limit(c: Any, lim: "Limit | None", name: str) -> None:
    if lim is None:
        c.enabled = False
        c.lo, c.hi, c.rate = -1.0, 1.0, 0.0
    elif isinstance(lim, Limit):
        lim.fill(c, name)
    else:
        raise IjcConfigError(0, name, lim, "must be a Limit(lo, hi, rate) or None (no limit)")


@dataclass
class SVFConfig:
    """State variable filter of a servo (``ijc_svf_cfg_t``, docs/theory.md §3).

    Parameters
    ----------
    wn : float
        Natural frequency [rad/s], > 0 and below Nyquist (``wn T < pi``).
    zeta : float
        Damping [-], > 0.
    disc : {'tustin', 'zoh'}
        Discretization (:class:`~ijc_rt.core.constants.SvfDisc`).
    input : {'position', 'velocity'}
        What the filter is fed (:class:`~ijc_rt.core.constants.SvfInput`).
    """

    wn: float = 100.0
    zeta: float = 0.7
    disc: str = "tustin"
    input: str = "position"

    def fill(self, c: Any, T: float) -> None:
        """Write into an ``ijc_svf_cfg_t`` cdata.

        Parameters
        ----------
        c : cffi cdata
            The ``ijc_svf_cfg_t`` to fill.
        T : float
            Sample period [s] of the servo.

        Raises
        ------
        IjcConfigError
            Naming ``svf.*`` or ``T`` when a value has the wrong type or an unknown name.
        """
        c.wn, c.zeta, c.T = as_real(self.wn, "svf.wn"), as_real(self.zeta, "svf.zeta"), as_real(T, "T")
        c.disc = enum_value(SvfDisc, self.disc, "svf.disc")
        c.input = enum_value(SvfInput, self.input, "svf.input")


@dataclass
class ServoConfig:
    """Joint servo configuration (ijc_servo_cfg_t).  Angles motor-side.

    Gain units depend on the scheme (transducer constants dimensionless):
    scheme1/pi: K_P [V/(rad s)], T_P [s]; scheme2/pid: K_P [1/s], K_V [V/rad],
    T_V [s]; scheme3/pidd2: K_P [1/s], K_V [1/s], K_A [V s/rad], T_A [s];
    adaptive: K_P k_tp = c [1/s] (position gain of docs/theory.md §7); ``adaptive`` is
    the adaptive velocity loop (None: the C defaults, = AdaptiveConfig()).

    Parameters
    ----------
    scheme : str or int
        ``scheme1`` | ``scheme2`` | ``scheme3`` (nested), ``pi`` | ``pid`` | ``pidd2`` (their
        equivalent regulators) or ``adaptive`` (:class:`~ijc_rt.core.constants.Scheme`).
    T : float
        Sample period [s], > 0.
    k_tp, k_tv, k_ta : float
        Position, velocity, acceleration transducer constants [-], > 0 where the scheme uses them.
    K_P, K_V, K_A : float
        Position, velocity, acceleration gains, > 0 (units per scheme, above).
    T_P, T_V, T_A : float
        PI zero time constants [s] of the position, velocity, acceleration loop.
    disc : {'tustin', 'backward_euler'}
        Integrator discretization.
    aw : {'clamp', 'backcalc', 'none'}
        Anti-windup method.
    Tt : float
        Back-calculation tracking time constant [s], >= T.
    sat_v : Limit or None
        Velocity-reference limit [rad/s] (schemes 2, 3).
    sat_a : Limit or None
        Acceleration-reference limit [rad/s^2] (scheme 3).
    sat_u : Limit or None
        Control-voltage limit [V] (default +-10 V).
    svf : SVFConfig
        State variable filter.
    vel_source : {'svf', 'tach'}
        Velocity fed back: the filter's estimate or the measured ``vel`` column.
    ff_mode : {'none', 'decentralized'}
        Feedforward mode (docs/theory.md §5).
    ff_k_m : float
        Drive gain k_m [rad/(V s)] the feedforward assumes.
    ff_T_m : float
        Drive time constant T_m [s] the feedforward assumes.
    safe_mode : {'zero', 'hold', 'value'}
        Output while a fault is latched.
    safe_value : float
        Output [V] for ``safe_mode='value'``, within ``sat_u``.
    input_max : float
        Largest accepted |input| [input unit]; larger inputs latch ``fault_input``.
    adaptive : AdaptiveConfig or None
        Adaptive velocity loop (scheme ``adaptive`` only).
    """

    scheme: str | int = "scheme2"
    T: float = 0.01                 # sample period [s]
    k_tp: float = 1.0               # position transducer constant [-]
    k_tv: float = 1.0               # velocity transducer constant [-]
    k_ta: float = 1.0               # acceleration transducer constant [-]
    K_P: float = 1.0
    T_P: float = 1.0                # [s]
    K_V: float = 1.0
    T_V: float = 0.1                # [s]
    K_A: float = 1.0
    T_A: float = 0.1                # [s]
    disc: str = "tustin"            # integrator discretization: tustin | backward_euler
    aw: str = "clamp"               # anti-windup: clamp | backcalc | none
    Tt: float = 0.1                 # back-calculation tracking time constant [s], >= T
    sat_v: Limit | None = None      # velocity-reference limit [rad/s] (schemes 2, 3)
    sat_a: Limit | None = None      # acceleration-reference limit [rad/s^2] (scheme 3)
    sat_u: Limit | None = field(default_factory=lambda: Limit(-10.0, 10.0))  # voltage [V]
    svf: SVFConfig = field(default_factory=SVFConfig)
    vel_source: str = "svf"         # svf | tach
    ff_mode: str = "none"           # none | decentralized
    ff_k_m: float = 1.0             # drive gain k_m [rad/(V s)] for feedforward
    ff_T_m: float = 0.1             # drive time constant T_m [s] for feedforward
    safe_mode: str = "zero"         # output while faulted: zero | hold | value
    safe_value: float = 0.0         # [V] for safe_mode = value
    input_max: float = 1e6          # largest accepted |input| [input unit]
    adaptive: AdaptiveConfig | None = None  # adaptive velocity loop (scheme 'adaptive')

    def replace(self, **kw: Any) -> "ServoConfig":
        """A copy with some fields changed (``dataclasses.replace``).

        Parameters
        ----------
        **kw
            Field names and their new values.

        Returns
        -------
        ServoConfig
        """
        return replace(self, **kw)

    def values(self) -> dict[str, Any]:
        """Field values by the names C validation errors use (for quoting the bad value).

        Returns
        -------
        dict
            Every field, plus ``svf.wn`` ... ``svf.input`` and, with ``adaptive``, its fields.
        """
        v: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self)}
        v["svf.wn"], v["svf.zeta"] = self.svf.wn, self.svf.zeta
        v["svf.disc"], v["svf.input"] = self.svf.disc, self.svf.input
        v["lo/hi"] = None
        if self.adaptive is not None:
            for k, val in self.adaptive.values().items():
                v.setdefault(k, val)
        return v

    def fill(self, c: Any) -> None:
        """Write this config into a ``ijc_servo_cfg_t *`` cdata.

        Parameters
        ----------
        c : cffi cdata
            The ``ijc_servo_cfg_t *`` to fill (start from ``ijc_servo_cfg_default``).

        Raises
        ------
        IjcConfigError
            Naming the field whose value has the wrong type or an unknown name.
        """
        c.T = as_real(self.T, "T")
        c.scheme = scheme_code(self.scheme)
        for name in ("k_tp", "k_tv", "k_ta", "K_P", "T_P", "K_V", "T_V", "K_A", "T_A",
                     "Tt", "ff_k_m", "ff_T_m", "safe_value", "input_max"):
            setattr(c, name, as_real(getattr(self, name), name))
        c.disc = enum_value(Disc, self.disc, "disc")
        c.aw = enum_value(AntiWindup, self.aw, "aw")
        _fill_limit(c.sat_v, self.sat_v, "sat_v")
        _fill_limit(c.sat_a, self.sat_a, "sat_a")
        _fill_limit(c.sat_u, self.sat_u, "sat_u")
        if not isinstance(self.svf, SVFConfig):
            raise IjcConfigError(0, "svf", self.svf, "must be an SVFConfig(wn, zeta, disc, input)")
        self.svf.fill(c.svf, self.T)
        c.vel_source = enum_value(VelSource, self.vel_source, "vel_source")
        c.ff_mode = enum_value(FFMode, self.ff_mode, "ff_mode")
        c.safe_mode = enum_value(SafeMode, self.safe_mode, "safe_mode")
        if self.adaptive is not None and not isinstance(self.adaptive, AdaptiveConfig):
            raise IjcConfigError(0, "adaptive", self.adaptive, "must be an AdaptiveConfig or None")
        if self.adaptive is not None and scheme_code(self.scheme) == Scheme.adaptive:
            self.adaptive.fill(c.adaptive)      # fields a scheme does not use are not validated

    def to_c(self, be: Backend | None = None) -> Any:
        """A new ``ijc_servo_cfg_t *`` holding this config (not yet validated).

        Parameters
        ----------
        be : Backend or None
            Build to allocate in; None: the double build.

        Returns
        -------
        cffi cdata
            The filled ``ijc_servo_cfg_t *``.
        """
        be = be or backend()
        c = be.ffi.new("ijc_servo_cfg_t *")
        be.lib.ijc_servo_cfg_default(c)
        self.fill(c)
        return c

    def validate(self, precision: str = "double") -> "ServoConfig":
        """Validate with the C core (``ijc_servo_validate``).

        Parameters
        ----------
        precision : {'double', 'float'}
            Build whose validation runs.

        Returns
        -------
        ServoConfig
            ``self``, when valid.

        Raises
        ------
        IjcConfigError
            Naming the first bad field and its value.
        """
        be = backend(precision)
        code = int(be.lib.ijc_servo_validate(self.to_c(be)))
        raise_for_code(code, self.values(), where="ServoConfig")
        return self

    @property
    def equivalent(self) -> "ServoConfig":
        """The equivalent position-only regulator (docs/theory.md §5) of a nested scheme."""
        sch = Scheme(scheme_code(self.scheme))
        if sch not in EQUIVALENT:
            raise IjcConfigError(0, "scheme", self.scheme, "only scheme1/2/3 have an equivalent regulator")
        return replace(self, scheme=EQUIVALENT[sch].name, sat_v=None, sat_a=None)


def config_list(configs: "ServoConfig | Sequence[ServoConfig]", n: int | None, who: str) -> list["ServoConfig"]:
    """One config replicated n times (default 1), or a sequence whose length must match n.

    Parameters
    ----------
    configs : ServoConfig or sequence of ServoConfig
        The configuration(s).
    n : int or None
        Wanted count (None: 1 for a single config, the sequence's length otherwise).
    who : str
        Caller named in the error.

    Returns
    -------
    list of ServoConfig

    Raises
    ------
    ValueError
        When ``n`` does not match the sequence or there is no config.
    """
    if isinstance(configs, ServoConfig):
        out = [configs] * int(1 if n is None else n)
    else:
        out = list(configs)
        if n is not None and n != len(out):
            raise ValueError(f"n={n} does not match {len(out)} configs")
    if not out:
        raise ValueError(f"{who} needs at least one config")
    return out
