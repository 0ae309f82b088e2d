"""CONFIG frame records: one servo config packed field by field (never a struct image).

Enum and bool sizes and padding differ between the host ABI and arm-none-eabi,
so every field is written explicitly (decoded by ``decode_cfg`` in
``firmware_sim/mcu/main.c`` and ``adapt.c``)::

    cfg(124):
      0 u8 scheme   1 u8 disc   2 u8 aw   3 u8 vel_source   4 u8 ff_mode   5 u8 safe_mode
      6 u8 svf.disc   7 u8 svf.input   8 u8 sat_v.enabled   9 u8 sat_a.enabled
      10 u8 sat_u.enabled   11 u8 0
      12 f32 x 27 (CFG_F32)
      120 u8 ext (0 = none, 1 = adaptive block)   121 u8 0   122 u16 ext block bytes

    adaptive block (ext 1, format version 1, 84 bytes; ijc_servo_cfg_t.adaptive,
    sent for scheme 'adaptive' and required by the target for it):
      0 u8 version(1)  1..8 u8 (ADAPT_U8)  9..11 u8 0
      12 u32 learn_hold  16 u32 learn_seed
      20 f32 x 16 (ADAPT_F32)
    (rls.n / b0_index / rls.b0_min/max are derived from the model by the core.)
"""
from __future__ import annotations

import struct
from typing import Any

from ..core._lib import backend
from ..core.config import ServoConfig
from ..core.constants import Scheme

CFG_WIRE_BYTES = 124
"""Size of the fixed config record (``CFG_WIRE_BYTES`` of proto.h)."""
CFG_U8 = ("scheme", "disc", "aw", "vel_source", "ff_mode", "safe_mode", "svf.disc", "svf.input",
          "sat_v.enabled", "sat_a.enabled", "sat_u.enabled")
"""``ijc_servo_cfg_t`` fields sent as u8 at offsets 0..10."""
CFG_F32 = ("T", "k_tp", "k_tv", "k_ta", "K_P", "T_P", "K_V", "T_V", "K_A", "T_A", "Tt",
           "sat_v.lo", "sat_v.hi", "sat_v.rate", "sat_a.lo", "sat_a.hi", "sat_a.rate",
           "sat_u.lo", "sat_u.hi", "sat_u.rate", "svf.wn", "svf.zeta", "svf.T",
           "ff_k_m", "ff_T_m", "safe_value", "input_max")
"""``ijc_servo_cfg_t`` fields sent as binary32 from offset 12."""
EXT_NONE, EXT_ADAPTIVE = 0, 1
"""Extension block ids of a config record."""
ADAPT_BLOCK_VERSION = 1
"""Format version of the adaptive block."""
ADAPT_BLOCK_BYTES = 84
"""Size of the adaptive block."""
ADAPT_U8 = ("model", "n_joints", "joint", "rls.form", "rls.bound", "init", "joint_side", "learn_closed")
"""``ijc_adapt_cfg_t`` fields sent as u8 at offsets 1..8 of the block."""
ADAPT_U32 = ("learn_hold", "learn_seed")
"""``ijc_adapt_cfg_t`` fields sent as u32 at offsets 12, 16 of the block."""
ADAPT_F32 = ("c_R1", "rls.lambda", "rls.sigma", "rls.trace_max", "rls.reset_sigma", "rls.dead_zone",
             "b0_min", "b0_max", "J", "B_v", "K_t", "K_B", "R_m", "n_gear", "learn_amp", "learn_time")
"""``ijc_adapt_cfg_t`` fields sent as binary32 from offset 20 of the block."""


def _get(c: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        c = getattr(c, part)
    return c


def pack_adaptive(a: Any) -> bytes:
    """The 84-byte adaptive block (format version 1) of an ``ijc_adapt_cfg_t``.

    Parameters
    ----------
    a : cdata
        An ``ijc_adapt_cfg_t`` of the host float build.

    Returns
    -------
    bytes
        :data:`ADAPT_BLOCK_BYTES` bytes.

    Raises
    ------
    ValueError
        If an enum or count field does not fit its u8.
    """
    u8 = [int(_get(a, f)) for f in ADAPT_U8]
    if any(not 0 <= v <= 255 for v in u8):
        raise ValueError(f"adaptive enum/count out of wire range: {dict(zip(ADAPT_U8, u8))}")
    blk = struct.pack("<B8B3x", ADAPT_BLOCK_VERSION, *u8)
    blk += struct.pack("<2I", *(int(_get(a, f)) for f in ADAPT_U32))
    blk += struct.pack("<16f", *(float(_get(a, f)) for f in ADAPT_F32))
    assert len(blk) == ADAPT_BLOCK_BYTES
    return blk


def pack_config(cfg: ServoConfig, ext: int | None = None) -> bytes:
    """The 124-byte wire record of one servo config (+ its extension block).

    Built from the host *float* build's ``ijc_servo_cfg_t`` (``cfg.to_c``), so the
    target receives exactly the float values the host float build uses.

    Parameters
    ----------
    cfg : ServoConfig
        The servo configuration.
    ext : int or None, optional
        None: the adaptive block for scheme 'adaptive', none otherwise; or force
        :data:`EXT_NONE` / :data:`EXT_ADAPTIVE` (protocol tests).

    Returns
    -------
    bytes
        :data:`CFG_WIRE_BYTES` bytes, plus :data:`ADAPT_BLOCK_BYTES` with the adaptive block.

    Raises
    ------
    ValueError
        If an enum field does not fit its u8.
    """
    c = cfg.to_c(backend("float"))
    u8 = [int(_get(c, f)) for f in CFG_U8]
    if any(not 0 <= v <= 255 for v in u8):
        raise ValueError(f"enum value out of wire range: {u8}")
    if ext is None:
        ext = EXT_ADAPTIVE if int(c.scheme) == Scheme.adaptive else EXT_NONE
    blk = pack_adaptive(c.adaptive) if ext == EXT_ADAPTIVE else b""
    rec = bytes(u8) + b"\x00" + struct.pack("<27f", *(float(_get(c, f)) for f in CFG_F32))
    rec += struct.pack("<BBH", ext, 0, len(blk))
    assert len(rec) == CFG_WIRE_BYTES
    return rec + blk
