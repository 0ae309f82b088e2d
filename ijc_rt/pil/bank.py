"""``PilServoBank``: n joint servos stepped on the emulated Cortex-M4F, one STEP frame per call."""
from __future__ import annotations

import os
import select
import struct
import tempfile
import time
import weakref
from typing import Any, Sequence

import numpy as np

from ..core import backend
from ..core.config import ServoConfig, config_list
from ..core.errors import ERRORS, raise_for_code
from ..core.servo import IN_FIELDS, OUT_FIELDS
from . import emulator
from .errors import PilError, PilProtocolError
from .icounts import plugin_arg, read_icounts
from .packing import ADAPT_BLOCK_BYTES, ADAPT_BLOCK_VERSION, CFG_WIRE_BYTES, EXT_ADAPTIVE, EXT_NONE, pack_config
from .toolchain import ELF, ensure_built
from .wire import (BOOT, CONFIG, ERROR, EXIT, HELLO, REPLY, RESET, SET_GAINS, STATS, STEP, cobs_decode, encode_frame,
                   parse_frame, parse_hello)


class PilServoBank:
    """``n`` joint servos executed on the emulated Cortex-M4F, stepped by one frame per call.

    Same interface as :class:`ijc_rt.core.servo.ServoBank` (float precision implied):
    float32 buffers ``inputs`` (n, IJC_SERVO_IN_N, columns :attr:`in_fields`),
    ``outputs`` (n, IJC_SERVO_OUT_N, columns :attr:`out_fields`), ``status`` (n,).
    Adaptive servos (scheme 'adaptive') get their ``adaptive`` sub-config in the
    CONFIG frame's adaptive block; the target attaches an ``ijc_adapt_t`` to them.

    Parameters
    ----------
    configs : ServoConfig or sequence of ServoConfig
        One config for all ``n`` servos, or one per servo.
    n : int or None, optional
        Number of servos when ``configs`` is a single config.
    transport : {"semihost", "uart"}, optional
        ARM semihosting (fast lockstep) or the board's CMSDK UART0 (WFI receive loop).
    count_instructions : bool, optional
        Load the ``insn_window`` QEMU plugin; counts in :attr:`icounts` after :meth:`close`.
    timeout : float, optional
        Seconds to wait for each reply [s].
    pin_cpu : int or None, optional
        Pin the emulator to this CPU (None: no pinning).
    elf : str or None, optional
        Firmware image to run (default: the transport's image of ``make cross-fw``).
    preconfigured : bool, optional
        The image configures its servos at boot (built with an ``ijc-rt export-c`` header,
        ``make cross-export``): no CONFIG frame is sent, ``configs`` only give the count and
        the target must report every one of the ``n`` joints configured (STATS) or PilError.

    Attributes
    ----------
    info : dict
        The target's HELLO reply (:func:`ijc_rt.pil.wire.parse_hello`).
    icounts : dict of str to ndarray or None
        Instruction counts per window (:func:`ijc_rt.pil.icounts.read_icounts`), after :meth:`close`.
    stats_at_close : dict or None
        :meth:`stats` taken just before the EXIT frame.

    Raises
    ------
    ijc_rt.core.errors.IjcConfigError
        A config rejected by the target's ``ijc_servo_init`` (the emulator is stopped first).
    PilError
        The emulator did not boot or answer, or its build differs from the host float build.
    """

    precision = "float"
    in_fields = IN_FIELDS
    out_fields = OUT_FIELDS

    def __init__(self, configs: ServoConfig | Sequence[ServoConfig], n: int | None = None, *,
                 transport: str = "semihost", count_instructions: bool = False,
                 timeout: float = 10.0, pin_cpu: int | None = None, elf: str | None = None,
                 preconfigured: bool = False) -> None:
        # an empty sequence: a session without servos (the VSA command blocks alone, ijc_rt.pil.vsa)
        empty = not isinstance(configs, ServoConfig) and len(configs) == 0 and not n
        cfg_list = [] if empty else config_list(configs, n, "PilServoBank")
        if transport not in ELF:
            raise ValueError(f"transport must be one of {sorted(ELF)}, got {transport!r}")
        self.n = len(cfg_list)
        self.configs = cfg_list
        self.transport = transport
        self._elf = elf or ELF[transport]
        self.timeout = float(timeout)
        wire = [pack_config(c) for c in cfg_list]   # Python-side errors first
        self.icounts: dict[str, np.ndarray] | None = None
        self.stats_at_close: dict[str, int] | None = None
        self._rx = bytearray()
        self._icount_file: str | None = None
        self._count = bool(count_instructions)
        self._link: emulator.Link | None = None
        self._finalizer: Any = None
        self._step_frame_hdr = struct.pack("<B3x", self.n)
        ensure_built(plugin=self._count)
        self._start(pin_cpu)
        try:
            self.info = info = self._hello()
            if self.n > info["max_joints"]:
                raise ValueError(f"n={self.n} > the firmware's {info['max_joints']} joints")
            # buffer widths = the firmware's IJC_SERVO_IN_N / IJC_SERVO_OUT_N (its header)
            self.n_in, self.n_out = info["in_n"], info["out_n"]
            lib = backend("float").lib
            host = (int(lib.IJC_SERVO_IN_N), int(lib.IJC_SERVO_OUT_N), int(lib.IJC_RLS_MAX),
                    int(lib.IJC_MAX_JOINTS))
            tgt = (self.n_in, self.n_out, info["rls_max"], info["max_bus"])
            if host != tgt or len(IN_FIELDS) != self.n_in or len(OUT_FIELDS) != self.n_out:
                raise PilError(f"firmware (IN_N, OUT_N, RLS_MAX, MAX_JOINTS) = {tgt}, host float build "
                               f"{host}: rebuild both (make install cross-fw)")
            self.inputs = np.zeros((self.n, self.n_in), dtype=np.float32)
            self.outputs = np.zeros((self.n, self.n_out), dtype=np.float32)
            self.status = np.zeros(self.n, dtype=np.uint32)
            self._rec = 4 * self.n_out + 4
            if preconfigured:
                sts = self.stats()
                mask = sts["cfg_mask"]
                if sts["boot_err"]:
                    code = sts["boot_err"]
                    field, why = ERRORS.get(code, ("?", "unknown ijc_err_t"))
                    raise PilError(f"firmware {self._elf} refused its boot configuration: joint "
                                   f"{sts['boot_joint'] + 1} (servo {sts['boot_joint']}): {field}: {why} "
                                   f"(ijc_err_t {code})")
                if mask != (1 << self.n) - 1:
                    raise PilError(f"firmware {self._elf} reports configured joints {mask:#x} at boot, "
                                   f"expected {(1 << self.n) - 1:#x} (built with a joint_config.h of n={self.n}?)")
            for i, (cfg, rec) in enumerate(zip(cfg_list, [] if preconfigured else wire)):
                pl = self.request(CONFIG, struct.pack("<BBH", self.n, i, 0) + rec, CONFIG)
                j, _, code = struct.unpack("<BBH", pl)
                if j != i:
                    raise PilError(f"config ack for joint {j}, expected {i}")
                raise_for_code(code, cfg.values(), where=f"servo {i} (on target)")
            if self.n:
                self.reset(0.0)
        except BaseException:
            self.close()
            raise

    # ---- process -------------------------------------------------------------------
    def _start(self, pin_cpu: int | None) -> None:
        plugin = None
        if self._count:
            fd, self._icount_file = tempfile.mkstemp(prefix="ijc_pil_icount_", suffix=".txt")
            os.close(fd)
            plugin = plugin_arg(self._elf, self._icount_file)
        self._link = link = emulator.start(emulator.qemu_command(self.transport, plugin, pin_cpu, self._elf))
        self._finalizer = weakref.finalize(self, emulator.shutdown, link)
        self._wfd = link.proc.stdin.fileno()
        self._rfd = link.proc.stdout.fileno()

    @property
    def pid(self) -> int | None:
        """Process id of the emulator (None before start)."""
        return self._link.proc.pid if self._link else None

    @property
    def alive(self) -> bool:
        """Whether the emulator is running."""
        return self._link is not None and self._link.proc.poll() is None

    # ---- link ----------------------------------------------------------------------
    def send_raw(self, data: bytes) -> None:
        """Write raw bytes to the link (protocol tests).

        Parameters
        ----------
        data : bytes
            Bytes written as they are (no framing added).

        Raises
        ------
        PilError
            If the emulator is not running.
        """
        if not self.alive:
            raise PilError("emulator not running")
        os.write(self._wfd, data)

    def read_frame(self, timeout: float | None = None) -> tuple[int, int, bytes]:
        """The next frame from the target.

        Parameters
        ----------
        timeout : float or None, optional
            Seconds to wait [s]; None: the bank's ``timeout``.

        Returns
        -------
        tuple of (int, int, bytes)
            Frame type, sequence number, payload.

        Raises
        ------
        PilError
            No frame in time (the emulator is then killed) or a corrupted frame.
        """
        wait = self.timeout if timeout is None else timeout
        deadline = time.monotonic() + wait
        while True:
            k = self._rx.find(0)
            if k >= 0:
                enc = bytes(self._rx[:k])
                del self._rx[:k + 1]
                return parse_frame(cobs_decode(enc))
            left = deadline - time.monotonic()
            if left <= 0:
                self._fail("no reply from the target within %.1f s" % wait)
            r, _, _ = select.select([self._rfd], [], [], left)
            if r:
                chunk = os.read(self._rfd, 65536)
                if not chunk:
                    self._fail("emulator closed its output")
                self._rx += chunk

    def _fail(self, why: str) -> None:
        err = b""
        link = self._link
        if link is not None:
            if link.proc.poll() is None:
                link.proc.kill()
            try:
                link.proc.wait(timeout=5)
                err = link.proc.stderr.read() or b""
            except Exception:
                pass
            emulator.shutdown(link, timeout=0.1)
        raise PilError(why + (": " + err.decode(errors="replace").strip() if err else ""))

    @property
    def seq(self) -> int:
        """Sequence number the target expects next."""
        assert self._link is not None
        return self._link.seq

    def request(self, ftype: int, payload: bytes = b"", expect: int | None = None) -> bytes:
        """Send one request with the next sequence number; return the reply payload.

        Parameters
        ----------
        ftype : int
            Request type (:class:`ijc_rt.pil.wire.Msg`).
        payload : bytes, optional
            Request payload.
        expect : int or None, optional
            Request type whose reply is expected (default ``ftype``).

        Returns
        -------
        bytes
            The reply payload.

        Raises
        ------
        PilProtocolError
            The target answered with an ERROR frame (the sequence is not advanced).
        PilError
            The bank is closed, or the reply has the wrong type or sequence number.
        """
        link = self._link
        if link is None or link.closed:
            raise PilError("bank is closed")
        self.send_raw(encode_frame(ftype, link.seq, payload))
        rtype, rseq, pl = self.read_frame()
        if rtype == ERROR:
            raise PilProtocolError(*struct.unpack("<BBHHH", pl))
        if rtype != (expect if expect is not None else ftype) | REPLY or rseq != link.seq:
            self._fail(f"unexpected reply type 0x{rtype:02x} seq {rseq} to 0x{ftype:02x} seq {link.seq}")
        link.seq = (link.seq + 1) & 0xFFFF
        return pl

    def _hello(self) -> dict[str, Any]:
        assert self._link is not None
        rtype, _, _ = self.read_frame(timeout=max(self.timeout, 20.0))
        if rtype != BOOT:   # the firmware announces that its receiver is enabled
            self._fail(f"expected the boot frame, got type 0x{rtype:02x}")
        return self.hello()

    def hello(self, nonce: int | None = None) -> dict[str, Any]:
        """(Re)open the session with a HELLO carrying a fresh nonce (protocol 3).

        The target never rewinds its sequence number within a boot and refuses a HELLO whose
        nonce is 0 or the last accepted one, so a replayed HELLO (or a replayed boot CONFIG
        after it) is refused; the host continues with the sequence number the reply reports.

        Parameters
        ----------
        nonce : int, optional
            Non-zero u32 chosen by the host; default random.

        Returns
        -------
        dict
            The target info of :func:`~ijc_rt.pil.wire.parse_hello`.
        """
        assert self._link is not None
        if nonce is None:
            nonce = int.from_bytes(os.urandom(4), "little") or 1
        err: PilProtocolError | None = None
        for _ in range(2):     # a host that does not know the sequence learns it from the ERROR
            self.send_raw(encode_frame(HELLO, self._link.seq, struct.pack("<I", nonce)))
            rtype, _, pl = self.read_frame(timeout=max(self.timeout, 20.0))
            if rtype != ERROR:
                break
            err = PilProtocolError(*struct.unpack("<BBHHH", pl))
            if err.kind != "seq":
                raise err
            self._link.seq = err.expected_seq
        else:
            assert err is not None
            raise err
        if rtype != HELLO | REPLY:
            self._fail(f"bad HELLO reply type 0x{rtype:02x}")
        try:
            info = parse_hello(pl)
        except PilError as e:
            self._fail(str(e))
        if info["nonce"] != nonce:
            self._fail(f"HELLO reply echoes nonce {info['nonce']:#x}, sent {nonce:#x}")
        self._link.seq = info["next_seq"]
        if info["real_size"] != 4 or info["cfg_bytes"] != CFG_WIRE_BYTES:
            self._fail(f"firmware has real_t of {info['real_size']} bytes / config record {info['cfg_bytes']}")
        if (info["n_ext"] <= EXT_ADAPTIVE or info["adapt_block_version"] != ADAPT_BLOCK_VERSION
                or info["adapt_block_bytes"] != ADAPT_BLOCK_BYTES):
            self._fail(f"firmware adaptive block v{info['adapt_block_version']} of "
                       f"{info['adapt_block_bytes']} bytes, host v{ADAPT_BLOCK_VERSION} of {ADAPT_BLOCK_BYTES}")
        return info

    # ---- ServoBank interface -----------------------------------------------------------
    def __len__(self) -> int:
        return self.n

    def __repr__(self) -> str:
        return f"PilServoBank(n={self.n}, transport={self.transport!r}, alive={self.alive})"

    def reset(self, pos0: Any = 0.0) -> None:
        """Reset every servo on the target; filters start at rest at ``pos0``.

        Parameters
        ----------
        pos0 : float or array_like, optional
            Initial position [rad], scalar or (n,).
        """
        p = np.broadcast_to(np.asarray(pos0, dtype=np.float32), (self.n,))
        self.request(RESET, np.ascontiguousarray(p, dtype="<f4").tobytes())

    def step(self, inputs: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """One control period for all servos on the target (one STEP frame).

        Parameters
        ----------
        inputs : array_like or None, optional
            (n, IJC_SERVO_IN_N) inputs copied into :attr:`inputs`; None: use the buffer as is.

        Returns
        -------
        outputs : ndarray
            (n, IJC_SERVO_OUT_N) float32, a view of the internal buffer (overwritten next call).
        status : ndarray
            (n,) uint32 status words, a view of the internal buffer.
        """
        if inputs is not None:
            self.inputs[...] = inputs
        pl = self.request(STEP, self._step_frame_hdr + self.inputs.astype("<f4", copy=False).tobytes())
        if len(pl) != 4 + self._rec * self.n:
            self._fail(f"STEP reply of {len(pl)} bytes")
        rec = np.frombuffer(pl, dtype=np.uint8, offset=4).reshape(self.n, self._rec)
        self.outputs[...] = rec[:, :-4].copy().view("<f4")
        self.status[...] = rec[:, -4:].copy().view("<u4")[:, 0]
        return self.outputs, self.status

    def set_gains(self, configs: ServoConfig | Sequence[ServoConfig]) -> None:
        """Bumpless gain change on the target (SET_GAINS frames), all joints or none.

        Each joint is staged with its new config and the next period's input (:attr:`inputs`),
        ``ijc_servo_set_gains`` running on a copy of the target's servo; only when every joint
        is staged does a commit frame make them all take the new gains.

        Parameters
        ----------
        configs : ServoConfig or sequence of ServoConfig
            The running configs with new gains; one, or one per servo.

        Raises
        ------
        IjcConfigError
            Naming the servo and the field the target rejected (then no servo changed).
        """
        cfg_list = config_list(configs, self.n, "set_gains")
        inp = self.inputs.astype("<f4", copy=False)
        for i, cfg in enumerate(cfg_list):
            rec = pack_config(cfg, ext=EXT_NONE)   # gains only: an adaptive servo is refused anyway
            pl = self.request(SET_GAINS, struct.pack("<BBH", self.n, i, 0) + rec + inp[i].tobytes(), SET_GAINS)
            j, _, code = struct.unpack("<BBH", pl)
            if j != i:
                raise PilError(f"set_gains ack for joint {j}, expected {i}")
            raise_for_code(code, cfg.values(), where=f"servo {i} (set_gains, on target)")
        pl = self.request(SET_GAINS, struct.pack("<BBH", self.n, 0xFF, 0), SET_GAINS)
        if struct.unpack("<BBH", pl) != (0xFF, 0, 0):
            raise PilError(f"set_gains commit answered {pl!r}")

    def vsa_command(self, config: Any = None, n: int = 1) -> Any:
        """``n`` VSA command blocks on this bank's target (:class:`ijc_rt.pil.vsa.PilVsaCommand`).

        The hook the VSA scenarios use: the target that servos the motors also runs the
        command block (a host :class:`~ijc_rt.core.servo.ServoBank` has no such method).

        Parameters
        ----------
        config : ijc_rt.core.vsa.VsaConfig or None, optional
            The blocks' configuration (None: the default).
        n : int, optional
            Number of blocks (at most the firmware's ``vsa_max``).

        Returns
        -------
        PilVsaCommand
            Blocks sharing this bank's emulator (closed with it).
        """
        from .vsa import PilVsaCommand
        return PilVsaCommand(config, n, bank=self)

    def stats(self) -> dict[str, int]:
        """Counters of the target (STATS frame).

        Returns
        -------
        dict of str to int
            frames_ok, frames_err, stack_used [bytes], steps, cfg_mask, and for a firmware built
            with a generated joint_config.h whose configuration it refused at boot: boot_joint and
            boot_err (the ijc_err_t of that joint; 0 when none was refused).
        """
        ok, err, stack, steps, mask, bj, _, be = struct.unpack("<5IBBH", self.request(STATS))
        return dict(frames_ok=ok, frames_err=err, stack_used=stack, steps=steps, cfg_mask=mask,
                    boot_joint=bj, boot_err=be)

    def close(self) -> None:
        """Send the EXIT frame, wait for the emulator to stop (kill after a timeout); idempotent."""
        link = self._link
        if link is None:
            return
        if not link.closed and link.proc.poll() is None:
            try:
                self.stats_at_close = self.stats()
                self.request(EXIT)
            except PilError:
                pass
        if self._finalizer is not None:
            self._finalizer()          # waits / kills, closes pipes, idempotent
        path, self._icount_file = self._icount_file, None
        if path:
            self.icounts = read_icounts(path, self.n)

    def __enter__(self) -> "PilServoBank":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def servo_factory(configs: Sequence[ServoConfig]) -> PilServoBank:
    """Factory used by the scenario rig (``ijc-rt run --target pil``).

    Parameters
    ----------
    configs : sequence of ServoConfig
        One config per servo.

    Returns
    -------
    PilServoBank
        A semihosting bank of ``len(configs)`` servos.
    """
    return PilServoBank(list(configs))
