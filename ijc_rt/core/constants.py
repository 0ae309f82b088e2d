"""The C core's constants as Python enums, read from the compiled cffi module at import.

``csrc/ijc_rt.h`` is the one source of truth: every value below is looked up by its C name in
the cffi ``lib`` (``IJC_*``); nothing is retyped.  ``tests/test_constants.py`` proves that every
``IJC_*`` name of the header is mapped here (so a constant added in C cannot be forgotten in
Python) and that the float and double builds agree.

Enumerations accept their lower-case names where a config takes them
(``ServoConfig(disc="tustin")``); :func:`enum_value` is the one parser.
"""
from __future__ import annotations

import enum
from typing import Any, Mapping

import numpy as np

from ._lib import backend
from .errors import IjcConfigError

_LIB = backend("double").lib


def c_value(name: str) -> int:
    """Integer value of the C constant ``name`` (e.g. ``"IJC_ST_FAULT"``) from the compiled core.

    Parameters
    ----------
    name : str
        An ``IJC_*`` name of ``csrc/ijc_rt.h``.

    Returns
    -------
    int
        Its value as compiled.
    """
    return int(getattr(_LIB, name))


def _enum(cls_name: str, members: Mapping[str, str], kind: Any = enum.IntEnum, doc: str = "") -> Any:
    cls = kind(cls_name, {py: c_value(c) for py, c in members.items()}, module=__name__)
    cls.__doc__ = doc + "\n\nMembers and C names: " + ", ".join(f"``{py}`` = ``{c}``" for py, c in members.items())
    return cls


def _prefixed(prefix: str, exclude: tuple[str, ...] = ()) -> dict[str, str]:
    """Every C name with ``prefix`` (minus ``exclude``), keyed by its lower-case suffix."""
    return {n[len(prefix):]: n for n in dir(_LIB) if n.startswith(prefix) and n not in exclude}


Scheme = _enum("Scheme", {"scheme1": "IJC_SCHEME_1", "scheme2": "IJC_SCHEME_2", "scheme3": "IJC_SCHEME_3",
                          "pi": "IJC_REG_PI", "pid": "IJC_REG_PID", "pidd2": "IJC_REG_PIDD2",
                          "adaptive": "IJC_SCHEME_ADAPTIVE"},
             doc='Servo schemes (``ijc_scheme_t``): nested schemes 1-3, their equivalent regulators, adaptive.')
Disc = _enum("Disc", {"tustin": "IJC_DISC_TUSTIN", "backward_euler": "IJC_DISC_BACKWARD_EULER"},
             doc='PI integrator discretization (``ijc_disc_t``).')
AntiWindup = _enum("AntiWindup", {"clamp": "IJC_AW_CLAMP", "backcalc": "IJC_AW_BACKCALC", "none": "IJC_AW_NONE"},
             doc='PI anti-windup method (``ijc_aw_t``).')
SvfDisc = _enum("SvfDisc", {"tustin": "IJC_SVF_TUSTIN", "zoh": "IJC_SVF_ZOH"},
             doc='State variable filter discretization (``ijc_svf_disc_t``).')
SvfInput = _enum("SvfInput", {"position": "IJC_SVF_POSITION", "velocity": "IJC_SVF_VELOCITY"},
             doc='State variable filter input kind (``ijc_svf_input_t``).')
VelSource = _enum("VelSource", {"svf": "IJC_VEL_SVF", "tach": "IJC_VEL_TACH"},
             doc='Source of the velocity estimate (``ijc_vel_source_t``).')
FFMode = _enum("FFMode", {"none": "IJC_FF_NONE", "decentralized": "IJC_FF_DECENTRALIZED"},
             doc='Feedforward mode (``ijc_ff_mode_t``).')
SafeMode = _enum("SafeMode", {"zero": "IJC_SAFE_ZERO", "hold": "IJC_SAFE_HOLD", "value": "IJC_SAFE_VALUE"},
             doc='Output while a fault is latched (``ijc_safe_mode_t``).')
RlsForm = _enum("RlsForm", {"apriori": "IJC_RLS_APRIORI", "exact": "IJC_RLS_EXACT"},
             doc='RLS update form (``ijc_rls_form_t``).')
RlsBound = _enum("RlsBound", {"none": "IJC_RLS_BOUND_NONE", "reset": "IJC_RLS_BOUND_RESET",
                              "scale": "IJC_RLS_BOUND_SCALE"},
             doc='RLS covariance bound (``ijc_rls_bound_t``).')
AdModel = _enum("AdModel", {"model1": "IJC_AD_MODEL1", "model2": "IJC_AD_MODEL2", "model3": "IJC_AD_MODEL3"},
             doc='Adaptive-loop subsystem model (``ijc_ad_model_t``).')
AdInit = _enum("AdInit", {"drive": "IJC_AD_INIT_DRIVE", "zero": "IJC_AD_INIT_ZERO"},
             doc='Initial estimate of the adaptive loop (``ijc_ad_init_t``).')

VsaLaw = _enum("VsaLaw", {"sinh": "IJC_VSA_LAW_SINH", "exp": "IJC_VSA_LAW_EXP"},
               doc="Spring law of the VSA command block (``ijc_vsa_law_t``).")
VsaCmd = _enum("VsaCmd", {"preset": "IJC_VSA_CMD_PRESET", "stiffness": "IJC_VSA_CMD_STIFFNESS"},
               doc="Coactivation input kind of the VSA command block (``ijc_vsa_cmd_t``).")
VsaFlag = _enum("VsaFlag", {"LO": "IJC_VSA_LO", "HI": "IJC_VSA_HI", "FAULT": "IJC_VSA_FAULT"}, enum.IntFlag,
                doc="VSA command block flags: request clamped up (LO) / down (HI), fault (non-finite).")
RelayFlag = _enum("RelayFlag", {k: f"IJC_RELAY_{k}" for k in ("RUNNING", "DONE", "ABORT_LIMIT", "ABORT_TIME",
                                                               "FAULT")}, enum.IntFlag,
                  doc="Relay autotune flags (``IJC_RELAY_*``): running, done, aborted (limit / time), fault.")
St = _enum("St", _prefixed("IJC_ST_"), enum.IntFlag,
             doc='Servo status word bits (``IJC_ST_*``): saturation, adaptive and fault bits (+ the ``*_ANY`` masks).')
SatFlag = _enum("SatFlag", {"HI": "IJC_SAT_HI", "LO": "IJC_SAT_LO", "RATE": "IJC_SAT_RATE",
                            "FAULT": "IJC_SAT_FAULT"}, enum.IntFlag,
             doc='Saturation-block status bits (``IJC_SAT_*``).')
RlsFlag = _enum("RlsFlag", {k: f"IJC_RLS_{k}" for k in ("UPDATED", "DEADZONE", "REJECTED", "PROJECTED",
                                                           "COV_RESET", "NOT_PD")}, enum.IntFlag,
             doc='RLS update flags (``IJC_RLS_*`` bits).')
AdFlag = _enum("AdFlag", {"LEARNING": "IJC_AD_LEARNING", "OPEN": "IJC_AD_OPEN"}, enum.IntFlag,
             doc='Adaptive-loop flags of ``ijc_adapt_step`` (``IJC_AD_LEARNING``, ``IJC_AD_OPEN``).')
Err = _enum("Err", {"OK": "IJC_OK", **_prefixed("IJC_E_")},
             doc='Validation error codes (``ijc_err_t``): ``Err.SVF_WN`` is ``IJC_E_SVF_WN``; ``Err.OK`` is 0.')

#: Compile-time sizes of the core.
MAX_JOINTS = c_value("IJC_MAX_JOINTS")
RLS_MAX = c_value("IJC_RLS_MAX")
RLS_PD_PERIOD = c_value("IJC_RLS_PD_PERIOD")
SERVO_IN_N = c_value("IJC_SERVO_IN_N")
SERVO_OUT_N = c_value("IJC_SERVO_OUT_N")
VERSION = (c_value("IJC_VERSION_MAJOR"), c_value("IJC_VERSION_MINOR"))

#: Every enum/flag class above, by the C type or prefix it mirrors (used by the header check).
ALL_ENUMS = (Scheme, Disc, AntiWindup, SvfDisc, SvfInput, VelSource, FFMode, SafeMode, RlsForm, RlsBound,
             AdModel, AdInit, VsaLaw, VsaCmd, St, SatFlag, RlsFlag, AdFlag, VsaFlag, RelayFlag, Err)
#: Plain integer constants (sizes, version) mapped above.
SIZES = ("IJC_MAX_JOINTS", "IJC_RLS_MAX", "IJC_RLS_PD_PERIOD", "IJC_SERVO_IN_N", "IJC_SERVO_OUT_N", "IJC_VERSION_MAJOR",
         "IJC_VERSION_MINOR")


def enum_value(cls: Any, value: Any, field: str) -> int:
    """Parse ``value`` as a member of the enum ``cls`` and return its C value.

    Parameters
    ----------
    cls : IntEnum subclass
        One of the enums of this module.
    value : str, int or enum member
        A member name (case-insensitive; ``-`` and spaces read as ``_``), a member, or its integer value.
    field : str
        Config field name, quoted in the error.

    Returns
    -------
    int
        The C value.

    Raises
    ------
    IjcConfigError
        Naming ``field`` and the allowed names when ``value`` is none of them.
    """
    if isinstance(value, enum.Enum):
        if isinstance(value, cls):
            return int(value)
    elif isinstance(value, str):
        key = value.strip().lower().replace("-", "_").replace(" ", "_")
        if key in cls.__members__:
            return int(cls.__members__[key])
    elif isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        if int(value) in {int(m) for m in cls}:
            return int(value)
    raise IjcConfigError(0, field, value, f"must be one of {sorted(cls.__members__)}")


def enum_name(cls: Any, value: Any, field: str) -> str:
    """Canonical member name of ``value`` in ``cls`` (see :func:`enum_value`).

    Parameters
    ----------
    cls : IntEnum subclass
        One of the enums of this module.
    value : str, int or enum member
        As for :func:`enum_value`.
    field : str
        Config field name, quoted in the error.

    Returns
    -------
    str
        The lower-case member name.

    Raises
    ------
    IjcConfigError
        Naming ``field`` when ``value`` is no member.
    """
    return cls(enum_value(cls, value, field)).name
