"""Recursive least squares and the adaptive velocity loop (docs/theory.md §7).

* :mod:`ijc_rt.core.rls` -- the C estimator ``ijc_rls_*`` (:class:`~ijc_rt.core.rls.RLS`) with numpy
  in/out (``update`` one sample, ``run`` m samples in one C call).
* :class:`AdaptiveConfig` -- ``ijc_adapt_cfg_t``, the adaptive sub-config of a
  :class:`~ijc_rt.core.config.ServoConfig` with ``scheme='adaptive'``.
* :func:`adaptive_servo` -- a ready ServoConfig for the adaptive scheme.

Units: the adaptive loop works on whatever coordinate the servo is fed (the rig
feeds motor-side angles [rad]); u is the motor voltage [V].  The models are
linear, so a coordinate scaling only rescales the parameters.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any


from ._lib import Backend, backend
from .constants import AdInit, AdModel, RlsBound, RlsForm, enum_value
from .errors import quoted_values, raise_for_code, set_real, set_uint
from .rls import RLSConfig, c_defaults

_D = c_defaults("ijc_adapt_cfg_t", "ijc_adapt_cfg_default")


@dataclass
class AdaptiveConfig:
    """ijc_adapt_cfg_t: the adaptive velocity loop of ``ServoConfig(scheme='adaptive')``.

    The position gain c [1/s] is the servo's ``K_P * k_tp``; the velocity demand
    is limited by the servo's ``sat_v`` and the voltage by ``sat_u``.

    model: 'model1' | 'model2' | 'model3' (or 1/2/3); n_joints N (1..6); joint:
    own index i; c_R1: C_R = 1 + c_R1 z^-1 (|c_R1| < 1, 0 = deadbeat).
    Estimator: lam, sigma, form, bound, trace_max, reset_sigma, dead_zone
    [rad/s] as in :class:`RLSConfig`; b0_min/b0_max [rad/(s V)], both 0 =
    [b0_crude/10, 10 b0_crude].  Initial estimate ``init='drive'`` from the
    crude drive model J [kg m^2] (motor side incl. reflected link inertia),
    B_v [N m s/rad] (motor side), K_t [N m/A], K_B [V s/rad], R_m [Ohm],
    n_gear [-] (used only with joint_side=True, i.e. when the servo is fed
    joint coordinates), or ``init='zero'`` (theta = 0, b0 = b0_min).
    Learning signal: PRBS of learn_amp [V] for learn_time [s] after reset,
    a new bit every learn_hold samples, seed learn_seed, open loop unless
    learn_closed.  The defaults are the C core's (``ijc_adapt_cfg_default``): they describe
    the linear drive of firmware_sim/linear_joint.py (k_m = 9.9 rad/(V s), T_m = 0.08 s).

    Parameters
    ----------
    model : {'model1', 'model2', 'model3'} or int
        Subsystem model (:class:`~ijc_rt.core.constants.AdModel`).
    n_joints : int
        Joints on the bus N, 1..6.
    joint : int
        Own joint index, < n_joints.
    c_R1 : float
        C_R = 1 + c_R1 z^-1 [-], |c_R1| < 1 (0: deadbeat).
    lam, sigma, form, bound, trace_max, reset_sigma, fact
        Estimator settings as in :class:`RLSConfig`.
    dead_zone : float
        Dead zone on |eps| [rad/s], >= 0.
    b0_min, b0_max : float
        Interval of b0^ [rad/(s V)]; both 0: [b0_crude/10, 10 b0_crude].
    init : {'drive', 'zero'}
        Initial estimate from the crude drive model, or zero (b0 = b0_min).
    J : float
        Crude drive inertia [kg m^2], motor side incl. reflected link inertia.
    B_v : float
        Crude viscous friction [N m s/rad], motor side.
    K_t : float
        Torque constant [N m/A].
    K_B : float
        Back-emf constant [V s/rad].
    R_m : float
        Armature resistance [Ohm].
    n_gear : float
        Gear ratio [-], used with ``joint_side`` only.
    joint_side : bool
        The servo is fed joint coordinates.
    learn_amp : float
        Learning-signal (PRBS) amplitude [V], >= 0.
    learn_time : float
        Learning duration after reset [s], >= 0.
    learn_hold : int
        Samples per PRBS bit, >= 1.
    learn_seed : int
        PRBS seed.
    learn_closed : bool
        Keep the loop closed while learning (default open).
    """

    model: str | int = AdModel(_D.model).name
    n_joints: int = int(_D.n_joints)
    joint: int = int(_D.joint)
    c_R1: float = float(_D.c_R1)
    lam: float = float(getattr(_D.rls, "lambda"))
    sigma: float = float(_D.rls.sigma)
    form: str = RlsForm(_D.rls.form).name
    bound: str = RlsBound(_D.rls.bound).name
    trace_max: float = float(_D.rls.trace_max)
    reset_sigma: float = float(_D.rls.reset_sigma)
    dead_zone: float = float(_D.rls.dead_zone)
    fact: str = "auto"
    b0_min: float = float(_D.b0_min)
    b0_max: float = float(_D.b0_max)
    init: str = AdInit(_D.init).name
    J: float = float(_D.J)
    B_v: float = float(_D.B_v)
    K_t: float = float(_D.K_t)
    K_B: float = float(_D.K_B)
    R_m: float = float(_D.R_m)
    n_gear: float = float(_D.n_gear)
    joint_side: bool = bool(_D.joint_side)
    learn_amp: float = float(_D.learn_amp)
    learn_time: float = float(_D.learn_time)
    learn_hold: int = int(_D.learn_hold)
    learn_seed: int = int(_D.learn_seed)
    learn_closed: bool = bool(_D.learn_closed)

    @classmethod
    def from_linear_drive(cls, k_m: float, T_m: float, **kw: Any) -> "AdaptiveConfig":
        """Crude model of the linear drive k_m/(s(1+s T_m)) (docs/theory.md §1).

        K_B = K_t = 1/k_m, R_m = 1, J = T_m / k_m^2, no friction -- then alpha/beta = k_m,
        beta = 1/T_m.

        Parameters
        ----------
        k_m : float
            Drive gain [rad/(V s)].
        T_m : float
            Drive time constant [s].
        **kw
            Other AdaptiveConfig fields.

        Returns
        -------
        AdaptiveConfig
        """
        K = 1.0 / float(k_m)
        return cls(J=float(T_m) * K * K, B_v=0.0, K_t=K, K_B=K, R_m=1.0, n_gear=1.0, **kw)

    def replace(self, **kw: Any) -> "AdaptiveConfig":
        """A copy with some fields changed.

        Parameters
        ----------
        **kw
            Field names and their new values.

        Returns
        -------
        AdaptiveConfig
        """
        return replace(self, **kw)

    def values(self) -> dict[str, Any]:
        """Field values by name, for quoting a rejected value.

        Returns
        -------
        dict
        """
        return quoted_values(self)

    def fill(self, c: Any) -> None:
        """Write into a ``ijc_adapt_cfg_t`` cdata.

        Parameters
        ----------
        c : cffi cdata
            The ``ijc_adapt_cfg_t`` to fill.

        Raises
        ------
        IjcConfigError
            Naming the field whose value has the wrong type, range or an unknown name.
        """
        c.model = enum_value(AdModel, self.model, "model")
        set_uint(c, "n_joints", self.n_joints, "n_joints")
        set_uint(c, "joint", self.joint, "joint")
        set_real(c, "c_R1", self.c_R1, "c_R1")
        RLSConfig(lam=self.lam, sigma=self.sigma, form=self.form, bound=self.bound,
                  trace_max=self.trace_max, reset_sigma=self.reset_sigma,
                  dead_zone=self.dead_zone, fact=self.fact).fill(c.rls, keep_n_b0=True)
        for name in ("b0_min", "b0_max", "J", "B_v", "K_t", "K_B", "R_m", "n_gear",
                     "learn_amp", "learn_time"):
            set_real(c, name, getattr(self, name), name)
        c.init = enum_value(AdInit, self.init, "init")
        c.joint_side = bool(self.joint_side)
        c.learn_closed = bool(self.learn_closed)
        set_uint(c, "learn_hold", self.learn_hold, "learn_hold")
        set_uint(c, "learn_seed", self.learn_seed, "learn_seed")

    def nparams(self, precision: str = "double") -> int:
        """Number of estimated parameters of this model for n_joints/joint (``ijc_adapt_nparams``).

        Parameters
        ----------
        precision : {'double', 'float'}
            Build to ask.

        Returns
        -------
        int
        """
        be = backend(precision)
        return int(be.lib.ijc_adapt_nparams(enum_value(AdModel, self.model, "model"), int(self.n_joints),
                                            int(self.joint)))

    def crude(self, T: float, precision: str = "double") -> tuple[float, float]:
        """(a1, b0) of the crude drive model, T4.2.4-7, as the C core computes them.

        Parameters
        ----------
        T : float
            Sample period [s].
        precision : {'double', 'float'}
            Build to compute in.

        Returns
        -------
        a1 : float
            Discrete pole parameter [-].
        b0 : float
            Input gain [rad/(s V)].
        """
        be = backend(precision)
        c = be.ffi.new("ijc_adapt_cfg_t *")
        be.lib.ijc_adapt_cfg_default(c)
        self.fill(c)
        a1, b0 = be.ffi.new("real_t *"), be.ffi.new("real_t *")
        be.lib.ijc_adapt_crude(c, float(T), a1, b0)
        return float(a1[0]), float(b0[0])

    def validate(self, T: float = 0.01, precision: str = "double") -> "AdaptiveConfig":
        """Validate with the C core (``ijc_adapt_validate``).

        Parameters
        ----------
        T : float
            Sample period [s] of the servo.
        precision : {'double', 'float'}
            Build whose validation runs.

        Returns
        -------
        AdaptiveConfig
            ``self``, when valid.

        Raises
        ------
        IjcConfigError
            Naming the first bad field.
        """
        be: Backend = backend(precision)
        c = be.ffi.new("ijc_adapt_cfg_t *")
        be.lib.ijc_adapt_cfg_default(c)
        self.fill(c)
        raise_for_code(int(be.lib.ijc_adapt_validate(c, float(T))), self.values(),
                       where="AdaptiveConfig")
        return self


def adaptive_servo(adaptive: AdaptiveConfig | None = None, c: float = 10.0, T: float = 0.01,
                   **kw: Any) -> Any:
    """ServoConfig for the adaptive scheme.

    Position gain c (K_P = c, k_tp = 1), measured velocity fed back (vel_source='tach', as the
    thesis assumes).

    Parameters
    ----------
    adaptive : AdaptiveConfig or None
        The adaptive velocity loop; None: ``AdaptiveConfig()``.
    c : float
        Position gain [1/s].
    T : float
        Sample period [s].
    **kw
        Further ServoConfig fields.

    Returns
    -------
    ServoConfig
    """
    from .config import ServoConfig

    base: dict[str, Any] = dict(scheme="adaptive", T=T, K_P=float(c), k_tp=1.0, vel_source="tach",
                                adaptive=adaptive if adaptive is not None else AdaptiveConfig())
    base.update(kw)
    return ServoConfig(**base)
