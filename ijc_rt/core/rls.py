"""Recursive least squares estimator ``ijc_rls_*`` (docs/theory.md §7) with numpy in/out.

* :class:`RLSConfig` -- ``ijc_rls_cfg_t`` (forgetting factor, initial covariance, bounds,
  b0 projection, dead zone).
* :class:`RLS` -- the C estimator: ``update`` one sample, ``run`` m samples in one C call.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ._lib import backend
from .constants import RLS_MAX, Err, RlsBound, RlsFact, RlsForm, enum_value
from .errors import IjcConfigError, quoted_values, raise_for_code, set_real, set_uint


def c_defaults(ctype: str, fn: str) -> Any:
    """The C core's defaults for a config struct: ``ctype`` filled by its ``fn`` (double build).

    One source of truth: the dataclass defaults of :class:`RLSConfig` and
    :class:`~ijc_rt.core.adaptive.AdaptiveConfig` are read from ``ijc_rls_cfg_default`` /
    ``ijc_adapt_cfg_default`` through this call.

    Parameters
    ----------
    ctype : str
        The C struct type, e.g. ``'ijc_rls_cfg_t'``.
    fn : str
        Its default function, e.g. ``'ijc_rls_cfg_default'``.

    Returns
    -------
    cffi cdata
        A pointer to the filled struct.
    """
    be = backend("double")
    c = be.ffi.new(ctype + " *")
    getattr(be.lib, fn)(c)
    return c


_D = c_defaults("ijc_rls_cfg_t", "ijc_rls_cfg_default")


@dataclass
class RLSConfig:
    """ijc_rls_cfg_t.  lam: forgetting factor (0, 1]; sigma: F(0) = sigma I;
    form: 'apriori' (Landau, T4.3.14-15, default) or 'exact' (exponentially
    weighted LS); bound: 'reset' (F -> reset_sigma I when trace F > trace_max),
    'scale' (F scaled to trace trace_max) or 'none'; b0_index: parameter kept in
    [b0_min, b0_max] (an interval excluding 0), -1 for none; dead_zone: no
    update while |eps| <= dead_zone [target unit] (0 = off); fact: covariance factorisation
    'ud' (Bierman) or 'full', 'auto' = the build's default.  The defaults are the C core's
    (``ijc_rls_cfg_default``).

    Parameters
    ----------
    n : int
        Number of parameters, 1..``RLS_MAX``.
    lam : float
        Forgetting factor [-], 0 < lam <= 1.
    sigma : float
        Initial covariance F(0) = sigma I [-], > 0.
    form : {'apriori', 'exact'}
        Update form (:class:`~ijc_rt.core.constants.RlsForm`).
    bound : {'reset', 'scale', 'none'}
        Covariance bound (:class:`~ijc_rt.core.constants.RlsBound`).
    trace_max : float
        Covariance trace bound [-], >= n max(sigma, reset_sigma).
    reset_sigma : float
        Covariance level after a reset [-], > 0.
    b0_index : int
        Index of the projected parameter, -1 for none.
    b0_min, b0_max : float
        Projection interval [parameter unit], excluding 0.
    dead_zone : float
        Dead zone on |eps| [target unit], >= 0; 0: off.
    fact : {'auto', 'ud', 'full'}
        Covariance factorisation (:class:`~ijc_rt.core.constants.RlsFact`): Bierman's U-D update or
        the full covariance with its positive-definiteness certificate; 'auto': the build's
        default (U-D in float, full in double; docs/theory.md section 11).
    """

    n: int = int(_D.n)
    lam: float = float(getattr(_D, "lambda"))
    sigma: float = float(_D.sigma)
    form: str = RlsForm(_D.form).name
    bound: str = RlsBound(_D.bound).name
    trace_max: float = float(_D.trace_max)
    reset_sigma: float = float(_D.reset_sigma)
    b0_index: int = int(_D.b0_index)
    b0_min: float = float(_D.b0_min)
    b0_max: float = float(_D.b0_max)
    dead_zone: float = float(_D.dead_zone)
    fact: str = "auto"

    def fill(self, c: Any, keep_n_b0: bool = False) -> None:
        """Write into an ``ijc_rls_cfg_t`` cdata.

        Parameters
        ----------
        c : cffi cdata
            The ``ijc_rls_cfg_t`` to fill.
        keep_n_b0 : bool
            Leave ``n``, ``b0_index``, ``b0_min``, ``b0_max`` of ``c`` alone (the adaptive loop
            sets them from its model).

        Raises
        ------
        IjcConfigError
            Naming the field whose value has the wrong type or an unknown name.
        """
        if not keep_n_b0:
            set_uint(c, "n", self.n, "n")
            set_uint(c, "b0_index", self.b0_index, "b0_index", signed=True)
            set_real(c, "b0_min", self.b0_min, "b0_min")
            set_real(c, "b0_max", self.b0_max, "b0_max")
        set_real(c, "lambda", self.lam, "lam")
        set_real(c, "sigma", self.sigma, "sigma")
        c.form = enum_value(RlsForm, self.form, "form")
        c.bound = enum_value(RlsBound, self.bound, "bound")
        set_real(c, "trace_max", self.trace_max, "trace_max")
        set_real(c, "reset_sigma", self.reset_sigma, "reset_sigma")
        set_real(c, "dead_zone", self.dead_zone, "dead_zone")
        if self.fact != "auto":       # else: the C default of the build c belongs to
            c.fact = enum_value(RlsFact, self.fact, "fact")

    def values(self) -> dict[str, Any]:
        """Field values by name, for quoting a rejected value.

        Returns
        -------
        dict
        """
        return quoted_values(self)


class RLS:
    """The C recursive-least-squares block ``ijc_rls_t`` (one estimator), numpy in/out.

    Parameters
    ----------
    cfg : RLSConfig or None
        Estimator configuration; None: ``RLSConfig()``.
    theta0 : array_like or None
        Initial estimate (n,), projected into the b0 interval; None: zeros.
    precision : {'double', 'float'}
        Which build of the C core runs the estimator.
    **kw
        RLSConfig fields overriding those of ``cfg``.

    Raises
    ------
    IjcConfigError
        Naming the rejected field.
    ValueError
        When ``theta0`` does not have n entries.
    """

    def __init__(self, cfg: RLSConfig | None = None, theta0: Any = None,
                 precision: str = "double", **kw: Any) -> None:
        cfg = replace(cfg or RLSConfig(), **kw) if kw else (cfg or RLSConfig())
        self.cfg = cfg
        self._be = be = backend(precision)
        if not (isinstance(cfg.n, (int, np.integer)) and 1 <= int(cfg.n) <= RLS_MAX):
            raise IjcConfigError(int(Err.RLS_N), "n", cfg.n, f"number of parameters must be 1..{RLS_MAX}")
        self.n = int(cfg.n)
        c = be.ffi.new("ijc_rls_cfg_t *")
        be.lib.ijc_rls_cfg_default(c)
        cfg.fill(c)
        self._r = be.ffi.new("ijc_rls_t *")
        th = self._vec(theta0) if theta0 is not None else None
        code = int(be.lib.ijc_rls_init(self._r, c, be.ptr(th) if th is not None else be.ffi.NULL))
        raise_for_code(code, cfg.values(), where="RLS")

    def _vec(self, x: Any) -> np.ndarray:
        a = self._be.as_real_array(x).reshape(-1)
        if a.shape != (self.n,):
            raise ValueError(f"expected {self.n} entries, got shape {np.shape(x)}")
        return a

    @property
    def precision(self) -> str:
        """Build of the C core in use ('double' or 'float')."""
        return self._be.precision

    @property
    def theta(self) -> np.ndarray:
        """Current estimate theta^ (n,)."""
        return np.array([float(self._r.st.theta[i]) for i in range(self.n)])

    @property
    def F(self) -> np.ndarray:
        """Current covariance F (n, n) (``ijc_rls_covariance``: U D U^T for the U-D form)."""
        F = np.zeros((self.n, self.n), self._be.dtype)
        self._be.lib.ijc_rls_covariance(self._r, self._be.ptr(F))
        return F.astype(float)

    @property
    def factors(self) -> tuple[np.ndarray, np.ndarray]:
        """The U-D factors (U (n, n) unit upper triangular, d (n,)) with F = U diag(d) U^T.

        Raises
        ------
        ValueError
            When the estimator stores the full covariance (``fact='full'``).
        """
        if self.fact != "ud":
            raise ValueError("factors: this estimator stores the full covariance (fact='full')")
        n = self.n
        S = np.array([float(self._r.st.F[i]) for i in range(n * n)]).reshape(n, n)
        return np.triu(S, 1) + np.eye(n), np.diag(S).copy()

    @property
    def fact(self) -> str:
        """Covariance factorisation in use ('ud' or 'full')."""
        return RlsFact(int(self._r.cfg.fact)).name

    @property
    def trace(self) -> float:
        """Trace of F, as the C core computes it."""
        return float(self._be.lib.ijc_rls_trace(self._r))

    @property
    def counters(self) -> dict[str, int]:
        """Event counters since init/reset: n_updates, n_deadzone, n_rejected, n_projected, n_resets."""
        st = self._r.st
        return {k: int(getattr(st, k)) for k in
                ("n_updates", "n_deadzone", "n_rejected", "n_projected", "n_resets")}

    def reset(self, theta0: Any = None) -> None:
        """Restart: estimate ``theta0``, F = sigma I, counters cleared (``ijc_rls_reset``).

        Parameters
        ----------
        theta0 : array_like or None
            New estimate (n,); None: the one given at construction.
        """
        th = self._vec(theta0) if theta0 is not None else None
        self._be.lib.ijc_rls_reset(self._r, self._be.ptr(th) if th is not None else self._be.ffi.NULL)

    def predict(self, phi: Any) -> float:
        """Prediction theta^T phi with the current estimate.

        Parameters
        ----------
        phi : array_like
            Regressor (n,).

        Returns
        -------
        float
            The predicted target [target unit].
        """
        p = self._vec(phi)
        return float(self._be.lib.ijc_rls_predict(self._r, self._be.ptr(p)))

    def update(self, phi: Any, y: float) -> tuple[float, int]:
        """One update with regressor phi(k-1) and target y(k).

        Parameters
        ----------
        phi : array_like
            Regressor (n,).
        y : float
            Target [target unit].

        Returns
        -------
        eps : float
            A priori error y - theta^T phi [target unit].
        flags : int
            :class:`~ijc_rt.core.constants.RlsFlag` bits.
        """
        p = self._vec(phi)
        e = self._be.ffi.new("real_t *")
        f = int(self._be.lib.ijc_rls_update(self._r, self._be.ptr(p), float(y), e))
        return float(e[0]), f

    def run(self, phi: Any, y: Any, history: bool = True) -> dict[str, np.ndarray]:
        """m updates in one C call.

        Parameters
        ----------
        phi : array_like
            Regressors (m, n).
        y : array_like
            Targets (m,) [target unit].
        history : bool
            Also return the estimate after each update.

        Returns
        -------
        dict
            ``eps`` (m,), ``flags`` (m,) uint32, ``rejected`` (int, samples rejected) and, with
            ``history``, ``theta`` (m, n).

        Raises
        ------
        ValueError
            When the shapes do not match.
        """
        be = self._be
        P = be.as_real_array(phi)
        if P.ndim != 2 or P.shape[1] != self.n:
            raise ValueError(f"phi must be (m, {self.n}), got {P.shape}")
        m = P.shape[0]
        Y = be.as_real_array(y).reshape(-1)
        if Y.shape != (m,):
            raise ValueError(f"y must have {m} entries, got {Y.shape}")
        eps = np.zeros(m, be.dtype)
        flags = np.zeros(m, np.uint32)
        hist = np.zeros((m, self.n), be.dtype) if history else None
        rej = be.lib.ijc_rls_run(self._r, be.ptr(P), be.ptr(Y), m, be.ptr(eps),
                                 be.ffi.cast("uint32_t *", be.ffi.from_buffer(flags)),
                                 be.ptr(hist) if hist is not None else be.ffi.NULL)
        out: dict[str, Any] = {"eps": eps, "flags": flags, "rejected": int(rej)}
        if hist is not None:
            out["theta"] = hist
        return out
