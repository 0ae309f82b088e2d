"""Wire format of the PIL link: frame types, error codes, CRC-32, COBS, frames, HELLO reply.

The C side is ``firmware_sim/mcu/proto.h`` (``tests/test_pil.py`` proves the
tables here equal to it).  All multi-byte fields are little-endian::

    frame = COBS(raw) 0x00
    raw   = u8 type | u8 version | u16 seq | u16 len | payload[len] | u32 crc32(type..payload)
"""
from __future__ import annotations

import struct
import zlib
from enum import IntEnum
from typing import Any

from .errors import PilError

PROTO_VERSION = 3
"""Protocol version spoken by host and target (``PROTO_VERSION`` of proto.h)."""
HEADER_BYTES = 6
"""Raw frame header: type, version, seq, len (``PROTO_HDR``)."""
CRC_BYTES = 4
"""Trailing CRC-32 of a raw frame (``PROTO_CRC``)."""


class Msg(IntEnum):
    """Frame types (``MSG_*`` of proto.h); a reply is the request type | ``REPLY``."""

    HELLO = 0x01
    CONFIG = 0x02
    RESET = 0x03
    STEP = 0x04
    STATS = 0x05
    EXIT = 0x06
    VSA_CONFIG = 0x08
    VSA_STEP = 0x09
    RELAY_CONFIG = 0x0C
    RELAY_STEP = 0x0D
    ERROR = 0x7F
    REPLY = 0x80
    BOOT = 0x87


class ProtoErr(IntEnum):
    """Codes of an ERROR frame (``PERR_*`` of proto.h)."""

    FRAMING = 1
    CRC = 2
    LENGTH = 3
    SEQ = 4
    TYPE = 5
    VERSION = 6
    PAYLOAD = 7
    STATE = 8
    FIELD = 9
    OVERFLOW = 10
    REPLAY = 11


HELLO, CONFIG, RESET, STEP, STATS, EXIT = Msg.HELLO, Msg.CONFIG, Msg.RESET, Msg.STEP, Msg.STATS, Msg.EXIT
ERROR, REPLY, BOOT = Msg.ERROR, Msg.REPLY, Msg.BOOT
PERR: dict[int, str] = {int(e): e.name.lower() for e in ProtoErr}
"""ERROR frame code -> short name ("framing", "crc", ...)."""

HELLO_BYTES = 36
"""Size of the HELLO reply payload in protocol version 3: 28 bytes of build info, the u32 nonce
echo, the u16 session epoch and the u16 sequence number the target expects next."""
_HELLO_FMT = "<BBBBHHHBBBBHBBHHBBHBBIHH"
_HELLO_KEYS = ("version", "real_size", "max_joints", "transport", "sizeof_servo", "sizeof_state",
               "sizeof_cfg", "ijc_version_major", "ijc_version_minor", "n_ext", "adapt_block_version",
               "cfg_bytes", "in_n", "out_n", "raw_max", "sizeof_adapt", "rls_max", "max_bus",
               "adapt_block_bytes", "vsa_max", "vsa_version", "nonce", "epoch", "next_seq")


def crc32(data: bytes) -> int:
    """CRC-32 (IEEE 802.3, reflected 0xEDB88320, init/xorout 0xFFFFFFFF) of ``data``.

    Parameters
    ----------
    data : bytes
        The protected bytes (type .. payload of a raw frame).

    Returns
    -------
    int
        The unsigned 32-bit CRC.
    """
    return zlib.crc32(data) & 0xFFFFFFFF


def cobs_encode(data: bytes) -> bytes:
    """Consistent-overhead byte stuffing: ``data`` without any 0x00 byte.

    Parameters
    ----------
    data : bytes
        Raw bytes (may contain zeros).

    Returns
    -------
    bytes
        The encoding, without the 0x00 delimiter.
    """
    out = bytearray()
    for part in bytes(data).split(b"\x00"):
        while len(part) >= 254:
            out.append(255)
            out += part[:254]
            part = part[254:]
        out.append(len(part) + 1)
        out += part
    return bytes(out)


def cobs_decode(data: bytes) -> bytes:
    """Inverse of :func:`cobs_encode`.

    Parameters
    ----------
    data : bytes
        One COBS-encoded frame without its delimiter.

    Returns
    -------
    bytes
        The raw frame.

    Raises
    ------
    PilError
        If ``data`` is not a valid COBS encoding.
    """
    out = bytearray()
    i = 0
    while i < len(data):
        code = data[i]
        i += 1
        if code == 0 or i + code - 1 > len(data):
            raise PilError("bad COBS frame from target")
        out += data[i:i + code - 1]
        i += code - 1
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def raw_frame(ftype: int, seq: int, payload: bytes = b"", version: int = PROTO_VERSION) -> bytes:
    """Header + payload + CRC, before COBS (what the CRC protects).

    Parameters
    ----------
    ftype : int
        Frame type (:class:`Msg`).
    seq : int
        Sequence number (taken modulo 2**16).
    payload : bytes, optional
        Frame payload.
    version : int, optional
        Protocol version byte (another value only in protocol tests).

    Returns
    -------
    bytes
        The raw frame.
    """
    head = struct.pack("<BBHH", ftype, version, seq & 0xFFFF, len(payload)) + payload
    return head + struct.pack("<I", crc32(head))


def encode_frame(ftype: int, seq: int, payload: bytes = b"") -> bytes:
    """A complete wire frame: COBS(raw) + 0x00 delimiter.

    Parameters
    ----------
    ftype : int
        Frame type (:class:`Msg`).
    seq : int
        Sequence number.
    payload : bytes, optional
        Frame payload.

    Returns
    -------
    bytes
        The bytes to write to the link.
    """
    return cobs_encode(raw_frame(ftype, seq, payload)) + b"\x00"


def parse_frame(raw: bytes) -> tuple[int, int, bytes]:
    """Check and split a raw frame received from the target.

    Parameters
    ----------
    raw : bytes
        A COBS-decoded frame.

    Returns
    -------
    tuple of (int, int, bytes)
        Frame type, sequence number, payload.

    Raises
    ------
    PilError
        If the frame is short, its length field or CRC is wrong, or its version differs.
    """
    if len(raw) < HEADER_BYTES + CRC_BYTES:
        raise PilError(f"short frame from target ({len(raw)} bytes)")
    ftype, ver, seq, ln = struct.unpack_from("<BBHH", raw)
    if (ln + HEADER_BYTES + CRC_BYTES != len(raw)
            or crc32(raw[:-CRC_BYTES]) != struct.unpack_from("<I", raw, len(raw) - CRC_BYTES)[0]):
        raise PilError("corrupted frame from target (length/CRC)")
    if ver != PROTO_VERSION:
        raise PilError(f"target speaks protocol {ver}, host {PROTO_VERSION}")
    return ftype, seq, raw[HEADER_BYTES:-CRC_BYTES]


def parse_hello(payload: bytes) -> dict[str, Any]:
    """Decode the HELLO reply (target info, :data:`HELLO_BYTES` bytes).

    Parameters
    ----------
    payload : bytes
        Payload of the HELLO reply frame.

    Returns
    -------
    dict
        version, real_size [bytes], max_joints, transport, sizeof_servo / sizeof_state /
        sizeof_cfg / sizeof_adapt [bytes], ijc_version (major, minor), n_ext,
        adapt_block_version, adapt_block_bytes, cfg_bytes, in_n, out_n,
        raw_max [bytes], rls_max, max_bus, vsa_max (VSA command blocks held, 0: no VSA frames),
        vsa_version (layout of the VSA frames), nonce (the echo of the HELLO's), epoch (sessions
        opened since boot), next_seq (the sequence number the target expects next).

    Raises
    ------
    PilError
        If the payload size is not :data:`HELLO_BYTES`.
    """
    if len(payload) != HELLO_BYTES:
        raise PilError(f"HELLO reply of {len(payload)} bytes (protocol {PROTO_VERSION} has {HELLO_BYTES})")
    d: dict[str, Any] = dict(zip(_HELLO_KEYS, struct.unpack(_HELLO_FMT, payload)))
    d["ijc_version"] = (d.pop("ijc_version_major"), d.pop("ijc_version_minor"))
    return d
