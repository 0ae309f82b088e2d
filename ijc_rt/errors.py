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
    70: ("n", "number of RLS parameters must be 1..IJC_RLS_MAX"),
    71: ("lam", "forgetting factor must be finite with 0 < lam <= 1"),
    72: ("sigma", "initial covariance F(0) = sigma I: sigma must be finite and > 0"),
    73: ("form", "unknown RLS form (apriori | exact)"),
    74: ("bound", "unknown covariance bound (none | reset | scale)"),
    75: ("trace_max", "covariance trace bound must be finite and >= n * max(sigma, reset_sigma)"),
    76: ("reset_sigma", "covariance reset level must be finite and > 0"),
    77: ("b0_index", "projected parameter index must be -1 (none) or < n"),
    78: ("b0_min/b0_max", "projection interval must be finite, b0_min < b0_max, and exclude 0"),
    79: ("dead_zone", "dead zone must be finite and >= 0"),
    80: ("model", "unknown subsystem model (model1 | model2 | model3)"),
    81: ("n_joints", "number of joints on the bus must be 1..IJC_MAX_JOINTS"),
    82: ("joint", "own joint index must be < n_joints"),
    83: ("model", "this model has more parameters for n_joints than IJC_RLS_MAX"),
    84: ("c_R1", "C_R = 1 + c_R1 z^-1: c_R1 must be finite with |c_R1| < 1"),
    85: ("init", "unknown initial-estimate mode (drive | zero)"),
    86: ("J", "drive inertia must be finite and > 0"),
    87: ("B_v", "viscous friction must be finite and >= 0"),
    88: ("K_t", "torque constant must be finite and > 0"),
    89: ("K_B", "back-emf constant must be finite and >= 0"),
    90: ("R_m", "armature resistance must be finite and > 0"),
    91: ("n_gear", "gear ratio must be finite and > 0"),
    92: ("b0_min/b0_max", "b0 interval must be finite with 0 < b0_min < b0_max (both 0: auto, "
                          "init='drive' only) and the crude b0 must be finite and > 0"),
    93: ("learn_amp", "learning-signal amplitude must be finite and >= 0"),
    94: ("learn_time", "learning-signal duration must be finite and >= 0"),
    95: ("learn_hold", "samples per PRBS bit must be >= 1"),
    96: ("adaptive", "scheme 'adaptive' needs an ijc_adapt_t attached (ijc_servo_attach_adaptive)"),
    97: ("K_P/T_P/K_V/T_V/K_A/T_A/ff_k_m", "a product or ratio of these gains (K Ti, K T, K_V K_P k_tp, "
         "1/(k_m K_V), ...) is not finite: gains out of the representable range"),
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
    if "/" in field and (value == "?" or value is None):
        value = tuple(values.get(f, "?") for f in field.split("/"))
    raise IjcConfigError(code, field, value, req, where)
