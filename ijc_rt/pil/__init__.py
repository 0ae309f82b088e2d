"""Processor-in-the-loop (PIL): the csrc/ servo core running as Cortex-M4F machine code.

:class:`PilServoBank` has the interface of :class:`ijc_rt.core.servo.ServoBank`
(float precision implied) but every servo step executes on QEMU's emulated
``mps2-an386`` board, inside the reference firmware of ``firmware_sim/mcu/``
(the unchanged csrc/ sources cross-compiled with ``make cross``).  The plant,
the quantisation and the logging stay in Python; only the servo moves.

Modules, one job each:

==============  =================================================================
``wire``        frame types, error codes, CRC-32, COBS, frame encode/parse, HELLO
``packing``     CONFIG records: the 124-byte config and the adaptive block
``toolchain``   firmware paths, toolchain availability, ``make cross-fw``, symbols
``emulator``    QEMU process lifecycle: command, start, shutdown, live emulators
``icounts``     instruction-count plugin: arguments and results
``bank``        :class:`PilServoBank` (and :func:`servo_factory` for the rig)
``host``        :class:`HostFloat`, the host float build stepped like the target
``smoke``       smoke configs (every scheme, adaptive models 1/2/3) and their drive
``vsa``         :class:`PilVsaCommand`, the VSA command block on the target (VSA_CONFIG / VSA_STEP)
``compare``     closed-loop PIL vs host float comparison, count tables
``cli``         ``python -m ijc_rt.pil`` (``make pil``, ``make cross``)
``errors``      :class:`PilError`, :class:`PilUnavailable`, :class:`PilProtocolError`
==============  =================================================================

Wire protocol (version 3; the C side is ``firmware_sim/mcu/proto.h``, ``main.c``
and ``adapt.[ch]``, ``vsa_fw.[ch]``; all multi-byte fields little-endian, floats IEEE-754 binary32)::

    frame   = COBS(raw) 0x00
    raw     = u8 type | u8 version | u16 seq | u16 len | payload[len] | u32 crc32(type..payload)

    BOOT   0x87  (target -> host, once after reset: receiver ready; the host waits for it)
    HELLO  0x01  u32 nonce (host-chosen, non-zero, not the last accepted one)
                                                     -> 0x81 target info (36 bytes, see wire.parse_hello):
                 28 bytes of build info | u32 nonce echo | u16 epoch | u16 expected seq
    CONFIG 0x02  u8 n | u8 j | u16 0 | cfg(124) | ext block      -> 0x82 u8 j | u8 0 | u16 ijc_err_t
    RESET  0x03  f32 pos0[n]                         -> 0x83 ()
    STEP   0x04  u8 n | 3x u8 0 | n x IN_N f32 (IN_FIELDS)       -> 0x84 u8 n | 3x0 | n x (OUT_N f32 OUT_FIELDS, u32 status)
                 IN_N = IJC_SERVO_IN_N (19: 7 + bus_pos[6] + bus_vel[6]),
                 OUT_N = IJC_SERVO_OUT_N (10: 7 + b0_est, eps, trace_f), from the
                 target's header (HELLO), checked against the host float build
    STATS  0x05  ()                                  -> 0x85 u32 ok, err, stack_used, steps, cfg_mask
    EXIT   0x06  ()                                  -> 0x86 () and the emulator stops
    VSA_CONFIG 0x08  u8 n | u8 law | u8 cmd | u8 0 | f32 k a defl_max preset_max gear
                                                     -> 0x88 u8 n | u8 0 | u16 ijc_err_t (transactional)
    VSA_STEP   0x09  u8 n | u8 op (0 step, 1 reset) | u16 0 | n x (f32 qbar, f32 cmd)
                                                     -> 0x89 u8 n | u8 op | u16 0 | n x (7 f32 theta1 theta2
                                                        motor1 motor2 qbar p sigma, u32 flags)
                 (the VSA command blocks, firmware_sim/mcu/vsa_fw.h; HELLO byte 26 = blocks held,
                 byte 27 = layout version)
    ERROR  0x7F  (target -> host) u8 code | u8 rx_type | u16 expected_seq | u16 rx_seq | u16 detail

    cfg(124), field by field (never a struct image: enum and bool sizes and
    padding differ between the host ABI and arm-none-eabi):
      0 u8 scheme   1 u8 disc   2 u8 aw   3 u8 vel_source   4 u8 ff_mode   5 u8 safe_mode
      6 u8 svf.disc   7 u8 svf.input   8 u8 sat_v.enabled   9 u8 sat_a.enabled
      10 u8 sat_u.enabled   11 u8 0
      12 f32 x 27: T k_tp k_tv k_ta K_P T_P K_V T_V K_A T_A Tt
                   sat_v.lo sat_v.hi sat_v.rate sat_a.lo sat_a.hi sat_a.rate
                   sat_u.lo sat_u.hi sat_u.rate svf.wn svf.zeta svf.T
                   ff_k_m ff_T_m safe_value input_max
      120 u8 ext (0 = none, 1 = adaptive block)   121 u8 0   122 u16 ext block bytes

    adaptive block (ext 1, format version 1, 84 bytes; ijc_servo_cfg_t.adaptive,
    sent for scheme 'adaptive' and required by the target for it):
      0 u8 version(1)  1 u8 model  2 u8 n_joints  3 u8 joint  4 u8 rls.form
      5 u8 rls.bound  6 u8 init  7 u8 joint_side  8 u8 learn_closed  9..11 u8 0
      12 u32 learn_hold  16 u32 learn_seed
      20 f32 x 16: c_R1 rls.lambda rls.sigma rls.trace_max rls.reset_sigma
                   rls.dead_zone b0_min b0_max J B_v K_t K_B R_m n_gear
                   learn_amp learn_time
    (rls.n / b0_index / rls.b0_min/max are derived from the model by the core.)

Every request, HELLO included, must carry the sequence number the target expects (0 after
boot); it is never reset within a boot and the HELLO reply reports the next one, so a replayed
HELLO or any replayed older request is refused (ERROR "seq"; a HELLO whose nonce is 0 or the
last accepted one: "replay").  A CONFIG that is valid on the wire but rejected by the core leaves
the running servo exactly as it was.  A frame with a bad COBS encoding, CRC, length, version,
sequence number, type, payload size or state is answered by an ERROR frame and has no effect.

Transports: ``"semihost"`` (default; ARM semihosting on the emulator's
stdin/stdout, fast lockstep) or ``"uart"`` (the board's CMSDK UART0 with a WFI
receive loop, the realistic driver).  ``count_instructions=True`` loads the
``insn_window`` QEMU plugin; after :meth:`PilServoBank.close` the exact
instruction counts per servo step / STEP frame / servo init are in
:attr:`PilServoBank.icounts`.

An emulator never outlives its bank: explicit EXIT frame on ``close()``
(context manager), a ``weakref.finalize`` (also run at interpreter exit), a
kill after a timeout, and ``PR_SET_PDEATHSIG`` so that it dies with Python.
"""
from __future__ import annotations

from ..core.servo import IN_FIELDS, OUT_FIELDS
from .bank import PilServoBank, servo_factory
from .cli import main
from .compare import count_table, run_compare, ulp_distance
from .emulator import live_emulators
from .errors import PilError, PilProtocolError, PilUnavailable
from .host import HostFloat
from .icounts import WINDOWS
from .packing import (ADAPT_BLOCK_BYTES, ADAPT_BLOCK_VERSION, ADAPT_F32, ADAPT_U8, ADAPT_U32, CFG_F32,
                      CFG_U8, CFG_WIRE_BYTES, EXT_ADAPTIVE, EXT_NONE, pack_adaptive, pack_config)
from .smoke import ADAPTIVE_MODELS, SMOKE_DRIVE, SMOKE_SCHEMES, adaptive_configs, smoke_configs
from .toolchain import BUILD, ELF, NM, PLUGIN, QEMU, ROOT, elf_symbols, ensure_built, toolchain_available
from .vsa import PilVsaCommand
from .wire import (BOOT, CONFIG, ERROR, EXIT, HELLO, PERR, PROTO_VERSION, REPLY, RESET, STATS, STEP, Msg,
                   ProtoErr, cobs_decode, cobs_encode, crc32, encode_frame, parse_frame, raw_frame)

__all__ = [
    "ADAPTIVE_MODELS", "ADAPT_BLOCK_BYTES", "ADAPT_BLOCK_VERSION", "ADAPT_F32", "ADAPT_U8", "ADAPT_U32",
    "BOOT", "BUILD", "CFG_F32", "CFG_U8", "CFG_WIRE_BYTES", "CONFIG", "ELF", "ERROR", "EXIT", "EXT_ADAPTIVE",
    "EXT_NONE", "HELLO", "HostFloat", "IN_FIELDS", "Msg", "NM", "OUT_FIELDS", "PERR", "PLUGIN",
    "PROTO_VERSION", "PilError", "PilProtocolError", "PilServoBank", "PilUnavailable",
    "PilVsaCommand", "ProtoErr", "QEMU",
    "REPLY", "RESET", "ROOT", "SMOKE_DRIVE", "SMOKE_SCHEMES", "STATS", "STEP", "WINDOWS", "adaptive_configs",
    "cobs_decode", "cobs_encode", "count_table", "crc32", "elf_symbols", "encode_frame", "ensure_built",
    "live_emulators", "main", "pack_adaptive", "pack_config", "parse_frame", "raw_frame", "run_compare",
    "servo_factory", "smoke_configs", "toolchain_available", "ulp_distance",
]
