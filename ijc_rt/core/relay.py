"""Binding of the relay-feedback autotune block ``ijc_relay_*`` (csrc/ijc_relay.c, docs/theory.md §12).

:class:`Relay` holds one block: ``step(e)`` one sample of the error it switches on (position
[rad] or velocity [rad/s]) -> the command [V] and the latched flags; :attr:`Relay.result` the
measured limit cycle once :attr:`RelayFlag.DONE` is set.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from ._lib import backend
from .constants import RelayFlag
from .errors import as_real, raise_for_code
from .rls import c_defaults

__all__ = ["RelayConfig", "Relay", "RelayFlag"]

#: the C core's defaults (``ijc_relay_cfg_default``): the one source of the dataclass defaults below
_D = c_defaults("ijc_relay_cfg_t", "ijc_relay_cfg_default")


@dataclass(frozen=True)
class RelayConfig:
    """``ijc_relay_cfg_t`` (units as in csrc/ijc_rt.h; ranges checked by C).

    d [V] relay amplitude; bias [V]; u_max [V] with |bias| + d <= u_max; hyst [unit of e] >= 0;
    e_max [unit of e] > hyst (abort guard); tol (0, 1) steadiness; n_cycles 2..64; skip_cycles
    0..64; max_steps [samples] >= 4.
    """

    d: float = float(_D.d)
    bias: float = float(_D.bias)
    u_max: float = float(_D.u_max)
    hyst: float = float(_D.hyst)
    e_max: float = float(_D.e_max)
    tol: float = float(_D.tol)
    n_cycles: int = int(_D.n_cycles)
    skip_cycles: int = int(_D.skip_cycles)
    max_steps: int = int(_D.max_steps)

    def to_c(self, be: Any) -> Any:
        """A new ``ijc_relay_cfg_t *`` of backend ``be``."""
        c = be.ffi.new("ijc_relay_cfg_t *")
        for k, v in asdict(self).items():
            if k in ("n_cycles", "skip_cycles", "max_steps"):
                if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < 2**32:
                    raise_for_code(int(be.lib.IJC_E_RELAY_STEPS if k == "max_steps" else be.lib.IJC_E_RELAY_CYCLES),
                                   {k: v}, "RelayConfig")
                setattr(c, k, v)
            else:
                setattr(c, k, as_real(v, k))
        return c


class Relay:
    """One relay autotune block in the ``precision`` build.

    Parameters
    ----------
    cfg : RelayConfig
    T : float
        Sample period [s].
    precision : {'double', 'float'}

    Raises
    ------
    IjcConfigError
        A field the C validation refuses, named.
    """

    def __init__(self, cfg: RelayConfig, T: float, precision: str = "double") -> None:
        self.be = backend(precision)
        self.cfg = cfg
        self._c = cfg.to_c(self.be)
        self._r = self.be.ffi.new("ijc_relay_t *")
        self._out = self.be.ffi.new("ijc_relay_out_t *")
        raise_for_code(int(self.be.lib.ijc_relay_init(self._r, self._c, as_real(T, "T"))),
                       {**asdict(cfg), "T": T}, "RelayConfig")

    def reset(self) -> None:
        """Start a new experiment."""
        self.be.lib.ijc_relay_reset(self._r)

    def step(self, e: float) -> tuple[float, RelayFlag]:
        """One sample: error ``e`` -> (command [V], flags)."""
        f = int(self.be.lib.ijc_relay_step(self._r, float(e), self._out))
        return float(self._out.u), RelayFlag(f)

    @property
    def result(self) -> tuple[float, float, int]:
        """(period [s], amplitude [unit of e], cycles seen); period and amplitude are 0 until DONE."""
        return float(self._out.period), float(self._out.amplitude), int(self._out.cycles)
