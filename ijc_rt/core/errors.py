"""C validation codes mapped to Python exceptions that name the bad field."""
from __future__ import annotations

from typing import Any

# ijc_err_t name (IJC_E_<name>) -> (field, requirement).  The numeric codes come from the compiled
# core (ERRORS below); tests/test_constants.py checks that this table names every IJC_E_* of
# csrc/ijc_rt.h and nothing else.
REQUIREMENTS: dict[str, tuple[str, str]] = {
    "NULL": ("pointer", "a pointer argument is NULL"),
    "T": ("T", "sample period must be finite and > 0"),
    "SAT_LIMITS": ("lo/hi", "limits must be finite with lo < hi"),
    "SAT_RATE": ("rate", "rate limit must be finite and >= 0 (0 = off)"),
    "PI_K": ("K", "gain must be finite and > 0"),
    "PI_TI": ("Ti", "zero time constant must be finite and >= 0"),
    "PI_DISC": ("disc", "unknown discretization method"),
    "PI_AW": ("aw", "unknown anti-windup method"),
    "PI_TT": ("Tt", "tracking time constant must be finite and >= T"),
    "PI_LIMITS": ("u_min/u_max", "output limits must be finite with u_min < u_max"),
    "SVF_WN": ("svf.wn", "filter frequency must be finite, > 0 and below Nyquist (wn*T < pi)"),
    "SVF_ZETA": ("svf.zeta", "filter damping must be finite and > 0"),
    "SVF_DISC": ("svf.disc", "unknown SVF discretization"),
    "SVF_INPUT": ("svf.input", "unknown SVF input kind"),
    "SCHEME": ("scheme", "unknown scheme"),
    "K_TP": ("k_tp", "position transducer constant must be finite and > 0"),
    "K_TV": ("k_tv", "velocity transducer constant must be finite and > 0 for this scheme"),
    "K_TA": ("k_ta", "acceleration transducer constant must be finite and > 0 for this scheme"),
    "K_P": ("K_P", "position gain must be finite and > 0"),
    "T_P": ("T_P", "position PI time constant must be finite and > 0"),
    "K_V": ("K_V", "velocity gain must be finite and > 0"),
    "T_V": ("T_V", "velocity PI time constant must be finite and >= 0"),
    "K_A": ("K_A", "acceleration gain must be finite and > 0"),
    "T_A": ("T_A", "acceleration PI time constant must be finite and >= 0"),
    "FF_MODE": ("ff_mode", "unknown feedforward mode"),
    "FF_KM": ("ff_k_m", "drive gain k_m must be finite and > 0 when feedforward is on"),
    "FF_TM": ("ff_T_m", "drive time constant T_m must be finite and >= 0 when feedforward is on"),
    "SAFE_MODE": ("safe_mode", "unknown safe-output mode"),
    "INPUT_MAX": ("input_max", "input bound must be finite and > 0"),
    "VEL_SOURCE": ("vel_source", "unknown velocity source"),
    "SAT_V_UNUSED": ("sat_v", "this scheme has no velocity reference to limit (schemes 2, 3 only)"),
    "SAT_A_UNUSED": ("sat_a", "this scheme has no acceleration reference to limit (scheme 3 only)"),
    "SAT_V": ("sat_v", "velocity-reference limits invalid (finite lo < hi, rate >= 0)"),
    "SAT_A": ("sat_a", "acceleration-reference limits invalid (finite lo < hi, rate >= 0)"),
    "SAT_U": ("sat_u", "voltage limits invalid (finite lo < hi, rate >= 0)"),
    "SAFE_VALUE": ("safe_value", "safe output must be finite and within the sat_u limits"),
    "RLS_N": ("n", "number of RLS parameters must be 1..IJC_RLS_MAX"),
    "RLS_LAMBDA": ("lam", "forgetting factor must be finite with 0 < lam <= 1"),
    "RLS_SIGMA": ("sigma", "initial covariance F(0) = sigma I: sigma must be finite and > 0"),
    "RLS_FORM": ("form", "unknown RLS form (apriori | exact)"),
    "RLS_BOUND": ("bound", "unknown covariance bound (none | reset | scale)"),
    "RLS_TRACE": ("trace_max", "covariance trace bound must be finite and >= n * max(sigma, reset_sigma)"),
    "RLS_RESET": ("reset_sigma", "covariance reset level must be finite and > 0"),
    "RLS_B0_INDEX": ("b0_index", "projected parameter index must be -1 (none) or < n"),
    "RLS_B0": ("b0_min/b0_max", "projection interval must be finite, b0_min < b0_max, and exclude 0"),
    "RLS_DEADZONE": ("dead_zone", "dead zone must be finite and >= 0"),
    "AD_MODEL": ("model", "unknown subsystem model (model1 | model2 | model3)"),
    "AD_NJOINTS": ("n_joints", "number of joints on the bus must be 1..IJC_MAX_JOINTS"),
    "AD_JOINT": ("joint", "own joint index must be < n_joints"),
    "AD_NPARAM": ("model", "this model has more parameters for n_joints than IJC_RLS_MAX"),
    "AD_CR": ("c_R1", "C_R = 1 + c_R1 z^-1: c_R1 must be finite with |c_R1| < 1"),
    "AD_INIT": ("init", "unknown initial-estimate mode (drive | zero)"),
    "AD_J": ("J", "drive inertia must be finite and > 0"),
    "AD_BV": ("B_v", "viscous friction must be finite and >= 0"),
    "AD_KT": ("K_t", "torque constant must be finite and > 0"),
    "AD_KB": ("K_B", "back-emf constant must be finite and >= 0"),
    "AD_RM": ("R_m", "armature resistance must be finite and > 0"),
    "AD_GEAR": ("n_gear", "gear ratio must be finite and > 0"),
    "AD_B0": ("b0_min/b0_max", "b0 interval must be finite with 0 < b0_min < b0_max (both 0: auto, "
                          "init='drive' only) and the crude b0 must be finite and > 0"),
    "AD_LEARN_AMP": ("learn_amp", "learning-signal amplitude must be finite and >= 0"),
    "AD_LEARN_TIME": ("learn_time", "learning-signal duration must be finite and >= 0"),
    "AD_LEARN_HOLD": ("learn_hold", "samples per PRBS bit must be >= 1"),
    "AD_STORAGE": ("adaptive", "scheme 'adaptive' needs an ijc_adapt_t attached (ijc_servo_attach_adaptive)"),
    "VSA_LAW": ("law", "unknown spring law (sinh | exp)"),
    "VSA_K": ("k", "spring torque scale must be finite and > 0 [N m]"),
    "VSA_A": ("a", "spring shape constant must be finite and > 0 [1/rad]"),
    "VSA_DEFL": ("defl_max", "deflection limit must be finite and > 0 [rad]"),
    "VSA_PRESET_MAX": ("preset_max", "must be finite with 0 <= preset_max <= defl_max [rad]"),
    "VSA_GEAR": ("gear", "gear ratio must be finite and > 0"),
    "VSA_CMD": ("cmd", "unknown command kind (preset | stiffness)"),
    "VSA_COEFF": ("k/a/defl_max", "the largest stiffness or spring torque is not finite"),
    "VSA_STIFFNESS": ("sigma", "requested stiffness outside [sigma_min, sigma_max]"),
    "VSA_PRESET": ("p", "requested preset outside [0, preset_max]"),
    "VSA_DEFLECTION": ("x", "|q - qbar| + p beyond the deflection limit defl_max"),
    "VSA_INPUT": ("input", "non-finite argument or result"),
    "VSA_UNINIT": ("config", "block not initialised with a valid configuration"),
    "RELAY_D": ("d", "relay amplitude must be finite and > 0 [V]"),
    "RELAY_LIMIT": ("bias/u_max", "u_max must be finite and > 0 and |bias| + d <= u_max [V]"),
    "RELAY_HYST": ("hyst", "hysteresis must be finite and >= 0"),
    "RELAY_EMAX": ("e_max", "abort threshold must be finite and > hyst"),
    "RELAY_CYCLES": ("n_cycles/skip_cycles", "n_cycles in 2..64 and skip_cycles in 0..64"),
    "RELAY_TOL": ("tol", "steadiness tolerance must be finite with 0 < tol < 1"),
    "RELAY_STEPS": ("max_steps", "must be at least 4 samples"),
    "COEFF": ("K_P/T_P/K_V/T_V/K_A/T_A/ff_k_m", "a product or ratio of these gains (K Ti, K T, K_V K_P k_tp, "
         "1/(k_m K_V), ...) is not finite: gains out of the representable range"),
}




def _codes() -> dict[int, tuple[str, str]]:
    from ._lib import backend  # the compiled core is the source of the numbers

    lib = backend("double").lib
    return {int(getattr(lib, f"IJC_E_{name}")): fr for name, fr in REQUIREMENTS.items()}


#: ijc_err_t value -> (field, requirement), numbers read from the compiled core.
ERRORS: dict[int, tuple[str, str]] = _codes()


class IjcConfigError(ValueError):
    """A configuration rejected by the C validation (or by Python checks).

    The message reads ``[where: ]invalid <field> = <value>: <requirement> (ijc_err_t <code>)``.

    Parameters
    ----------
    code : int
        ``ijc_err_t`` value (:class:`~ijc_rt.core.constants.Err`), 0 for Python-side checks.
    field : str
        The offending field name (e.g. ``svf.wn``, ``lo/hi``).
    value : object
        What was given.
    requirement : str
        What the field must satisfy.
    where : str
        Optional context, e.g. ``servo 3``.

    Attributes
    ----------
    code, field, value, requirement
        As given.
    """

    def __init__(self, code: int, field: str, value: Any, requirement: str, where: str = ""):
        self.code = code
        self.field = field
        self.value = value
        self.requirement = requirement
        loc = f"{where}: " if where else ""
        super().__init__(f"{loc}invalid {field} = {_show(value)}: {requirement} (ijc_err_t {code})")


def _show(value: Any) -> str:
    """A short repr: a huge integer is named by its digit count, long text is cut."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        return f"<{len(str(abs(value)))}-digit integer>"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def raise_for_code(code: int, values: dict[str, Any], where: str = "") -> None:
    """Raise IjcConfigError for a non-zero ijc_err_t ``code``; return for 0.

    Parameters
    ----------
    code : int
        ``ijc_err_t`` value returned by a C ``*_init``/``*_validate``.
    values : dict
        Field names (as in :data:`REQUIREMENTS`) to the values given, to quote the bad one; a
        ``a/b`` field is quoted as the tuple of ``a`` and ``b``.
    where : str
        Context put in front of the message.

    Raises
    ------
    IjcConfigError
        Naming the field and requirement of ``code`` when ``code != 0``.
    """
    if code == 0:
        return
    field, req = ERRORS.get(code, ("?", "unknown error"))
    value: Any = values.get(field, "?")
    if "/" in field and (value == "?" or value is None):
        value = tuple(values.get(f, "?") for f in field.split("/"))
    raise IjcConfigError(code, field, value, req, where)


def as_real(value: Any, field: str) -> float:
    """``value`` as a Python float for the config field ``field``, or IjcConfigError naming it.

    Accepts Python and numpy reals (ints included); refuses bools, strings, None and integers too
    large for a double (``10**400``).  Finiteness and sign are the C validation's business, so that
    Python and the firmware accept exactly the same configurations.

    Parameters
    ----------
    value : object
        The value given.
    field : str
        Config field named in the error.

    Returns
    -------
    float

    Raises
    ------
    IjcConfigError
        Naming ``field`` when ``value`` is not a real number representable as a double.
    """
    import numbers

    if isinstance(value, (bool, str, bytes)) or not isinstance(value, numbers.Real):
        raise IjcConfigError(0, field, value, "must be a real number")
    try:
        return float(value)
    except (OverflowError, ValueError, TypeError) as exc:
        raise IjcConfigError(0, field, value, "must be a real number representable as a double") from exc
