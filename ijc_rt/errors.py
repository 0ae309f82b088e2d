"""C validation codes mapped to Python exceptions that name the bad field."""
from __future__ import annotations

from typing import Any

# code -> (field, requirement).  Mirrors ijc_err_t in csrc/ijc_rt.h.
ERRORS: dict[int, tuple[str, str]] = {
    1: ("pointer", "a pointer argument is NULL"),
    2: ("T", "sample period must be finite and > 0"),
    10: ("lo/hi", "limits must be finite with lo < hi"),
    11: ("rate", "rate limit must be finite and >= 0 (0 = off)"),
    20: ("K", "gain must be finite and > 0"),
    21: ("Ti", "zero time constant must be finite and >= 0"),
    22: ("disc", "unknown discretization method"),
    23: ("aw", "unknown anti-windup method"),
    24: ("Tt", "tracking time constant must be finite and >= T"),
    25: ("u_min/u_max", "output limits must be finite with u_min < u_max"),
    30: ("svf.wn", "filter frequency must be finite, > 0 and below Nyquist (wn*T < pi)"),
    31: ("svf.zeta", "filter damping must be finite and > 0"),
    32: ("svf.disc", "unknown SVF discretization"),
    33: ("svf.input", "unknown SVF input kind"),
    40: ("scheme", "unknown scheme"),
    41: ("k_tp", "position transducer constant must be finite and > 0"),
    42: ("k_tv", "velocity transducer constant must be finite and > 0 for this scheme"),
    43: ("k_ta", "acceleration transducer constant must be finite and > 0 for this scheme"),
    44: ("K_P", "position gain must be finite and > 0"),
    45: ("T_P", "position PI time constant must be finite and > 0"),
    46: ("K_V", "velocity gain must be finite and > 0"),
    47: ("T_V", "velocity PI time constant must be finite and >= 0"),
    48: ("K_A", "acceleration gain must be finite and > 0"),
    49: ("T_A", "acceleration PI time constant must be finite and >= 0"),
    50: ("ff", "unknown feedforward mode"),
    51: ("ff_k_m", "drive gain k_m must be finite and > 0 when feedforward is on"),
    52: ("ff_T_m", "drive time constant T_m must be finite and >= 0 when feedforward is on"),
    53: ("safe", "unknown safe-output mode"),
    54: ("input_max", "input bound must be finite and > 0"),
    55: ("vel_source", "unknown velocity source"),
    56: ("sat_v", "this scheme has no velocity reference to limit (schemes 2, 3 only)"),
    57: ("sat_a", "this scheme has no acceleration reference to limit (scheme 3 only)"),
    58: ("sat_v", "velocity-reference limits invalid (finite lo < hi, rate >= 0)"),
    59: ("sat_a", "acceleration-reference limits invalid (finite lo < hi, rate >= 0)"),
    60: ("sat_u", "voltage limits invalid (finite lo < hi, rate >= 0)"),
    61: ("safe_value", "safe output must be finite and within the sat_u limits"),
}


class IjcConfigError(ValueError):
    """A configuration rejected by the C validation (or by Python checks).

    Attributes: ``code`` (ijc_err_t value, 0 for Python-side checks), ``field``
    (the offending field name) and ``value`` (what was given).
    """

    def __init__(self, code: int, field: str, value: Any, requirement: str, where: str = ""):
        self.code = code
        self.field = field
        self.value = value
        self.requirement = requirement
        loc = f"{where}: " if where else ""
        super().__init__(f"{loc}invalid {field} = {value!r}: {requirement} (ijc_err_t {code})")


def raise_for_code(code: int, values: dict[str, Any], where: str = "") -> None:
    """Raise IjcConfigError for a non-zero ijc_err_t ``code``.

    ``values`` maps field names to the values given, to quote the bad one.
    """
    if code == 0:
        return
    field, req = ERRORS.get(code, ("?", "unknown error"))
    value: Any = values.get(field, "?")
    if "/" in field and value == "?":
        value = tuple(values.get(f, "?") for f in field.split("/"))
    raise IjcConfigError(code, field, value, req, where)
