"""ijc_rt -- independent-joint-control runtime.

The servo core is portable C (csrc/), bound here through cffi in two builds:
``precision='double'`` (default) and ``'float'`` (what a Cortex-M4F runs).
"""
from __future__ import annotations

from .core._lib import backend
from .core.blocks import PI, Saturation, StateVariableFilter
from .core.config import Limit, SVFConfig, ServoConfig
from .core.errors import IjcConfigError
from .core.servo import IN_FIELDS, OUT_FIELDS, ServoBank, decode_status

__all__ = [
    "backend", "PI", "Saturation", "StateVariableFilter", "Limit", "SVFConfig",
    "ServoConfig", "IjcConfigError", "ServoBank", "decode_status", "IN_FIELDS", "OUT_FIELDS",
]
__version__ = "0.1.0"
