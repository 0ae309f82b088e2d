"""Processor-in-the-loop: csrc/ as Cortex-M4F machine code on QEMU mps2-an386.

Skipped only when the cross toolchain / emulator cannot be installed
(``make cross-toolchain`` is tried first).  Every test leaves no emulator
behind (checked at module teardown with the module registry and pgrep).
"""
from __future__ import annotations

import gc
import json
import os
import re
import shutil
import struct
import subprocess
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hst

from ijc_rt import pil
from ijc_rt.core.config import Limit, ServoConfig
from ijc_rt.core.constants import SERVO_OUT_N, Err, Scheme, St
from ijc_rt.core.errors import IjcConfigError
from ijc_rt.pil import wire
from ijc_rt.pil.wire import ProtoErr
from ijc_rt.core.servo import IN, OUT
from helpers import examples, pil_toolchain

ROOT = pil.ROOT
U8 = {f: i for i, f in enumerate(pil.CFG_U8)}


pytestmark = pytest.mark.skipif(not pil_toolchain(),
                                reason="arm-none-eabi-gcc / qemu-system-arm not installable here")


@pytest.fixture(scope="module", autouse=True)
def built():
    pil.ensure_built(plugin=True)
    yield
    gc.collect()
    assert pil.live_emulators() == []


def _pgrep_qemu_children() -> list[int]:
    r = subprocess.run(["pgrep", "-P", str(os.getpid()), "qemu-system-arm"], capture_output=True, text=True)
    return [int(p) for p in r.stdout.split()]


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    # may be a zombie until reaped; check its state
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            return fh.read().split()[2] == "Z"
    except FileNotFoundError:
        return True


# --------------------------------------------------------------------------- host tables = firmware C
def _c_constants(*names: str) -> dict[str, int]:
    """Integer #defines and enum members of the firmware headers (proto.h, adapt.h)."""
    out: dict[str, int] = {}
    for h in names:
        text = open(os.path.join(ROOT, "firmware_sim", "mcu", h), encoding="utf-8").read()
        for m in re.finditer(r"(?:#define\s+(\w+)\s+|\b(\w+)\s*=\s*)(0x[0-9A-Fa-f]+|\d+)u?\b", text):
            out[m.group(1) or m.group(2)] = int(m.group(3), 0)
    return out


def test_wire_tables_equal_the_firmware_headers():
    c = _c_constants("proto.h", "adapt.h")
    assert {m.name: int(m) for m in pil.Msg} == {k[4:]: v for k, v in c.items() if k.startswith("MSG_")}
    assert {e.name: int(e) for e in ProtoErr} == {k[5:]: v for k, v in c.items() if k.startswith("PERR_")}
    assert (pil.PROTO_VERSION, pil.CFG_WIRE_BYTES) == (c["PROTO_VERSION"], c["CFG_WIRE_BYTES"])
    assert (wire.HEADER_BYTES, wire.CRC_BYTES) == (c["PROTO_HDR"], c["PROTO_CRC"])
    assert (pil.EXT_NONE, pil.EXT_ADAPTIVE) == (c["FW_EXT_NONE"], c["FW_EXT_ADAPTIVE"])
    assert (pil.ADAPT_BLOCK_VERSION, pil.ADAPT_BLOCK_BYTES) == (c["FW_ADAPT_BLOCK_VERSION"],
                                                                c["FW_ADAPT_BLOCK_BYTES"])
    assert pil.PERR[ProtoErr.OVERFLOW] == "overflow" and len(pil.PERR) == len(ProtoErr)


def _crc32_bitwise(data: bytes) -> int:
    crc = 0xFFFFFFFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ (0xEDB88320 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF


@settings(max_examples=examples(200), deadline=None)
@given(hst.binary(max_size=700), hst.integers(0, 0xFFFF), hst.sampled_from(list(pil.Msg)))
def test_frame_round_trip_and_crc(payload, seq, ftype):
    enc = pil.cobs_encode(payload)
    assert b"\0" not in enc and pil.cobs_decode(enc) == payload
    assert len(enc) <= len(payload) + 1 + len(payload) // 254
    frame = pil.encode_frame(ftype, seq, payload)
    assert frame.endswith(b"\0") and frame.count(0) == 1
    raw = pil.cobs_decode(frame[:-1])
    assert struct.unpack_from("<I", raw, len(raw) - 4)[0] == _crc32_bitwise(raw[:-4])
    assert pil.parse_frame(raw) == (ftype, seq, payload)
    if payload:
        bad = bytearray(raw); bad[wire.HEADER_BYTES] ^= 0x01
        with pytest.raises(pil.PilError):
            pil.parse_frame(bytes(bad))


def test_pil_package_modules_small_and_documented():
    pkg = os.path.dirname(pil.__file__)
    for f in sorted(os.listdir(pkg)):
        if f.endswith(".py"):
            n = sum(1 for _ in open(os.path.join(pkg, f), encoding="utf-8"))
            assert n < 500, f"ijc_rt/pil/{f}: {n} lines"
    for name in pil.__all__:
        obj = getattr(pil, name)
        if callable(obj):
            assert (obj.__doc__ or "").strip(), f"ijc_rt.pil.{name} has no docstring"


# --------------------------------------------------------------------------- cross build
def test_cross_build_is_warning_free():
    flags = subprocess.run(["make", "-C", ROOT, "-s", "cross-flags"], capture_output=True, text=True,
                           check=True).stdout.split()
    assert "-Werror" in flags and "-Wdouble-promotion" in flags and "-ffp-contract=off" in flags
    assert "-mfloat-abi=hard" in flags and "-mfpu=fpv4-sp-d16" in flags
    for src in sorted(os.listdir(os.path.join(ROOT, "csrc"))):
        if src.endswith(".c"):
            r = subprocess.run(flags + ["-Wno-error", "-c", os.path.join("csrc", src), "-o", os.devnull],
                               cwd=ROOT, capture_output=True, text=True)
            assert r.returncode == 0 and r.stderr == "", f"{src}:\n{r.stderr}"


def test_size_stack_report_within_budget():
    r = subprocess.run(["make", "-C", ROOT, "-s", "cross-report"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    rep = json.load(open(os.path.join(pil.BUILD, "report.json"), encoding="utf-8"))
    assert rep["ok"]
    m, b = rep["measured"], rep["budget"]
    assert all(m[k] <= b[k] for k in b)
    assert "no double-precision arithmetic" in r.stdout
    assert rep["sizeof"]["enum_ijc_scheme_t"] in (1, 4)   # short enums possible: wire format is explicit


# --------------------------------------------------------------------------- equality with host float
def test_each_scheme_bit_identical_to_host_float_and_counted():
    cfgs = pil.smoke_configs("base")
    r = pil.run_compare(cfgs, steps=300, count=True)
    assert r["faults"] == 0
    assert r["identical"], f"max ulp per servo {r['max_ulp']}"
    # the loop did something: commands vary and stay finite
    assert np.all(np.isfinite(r["pil"])) and np.ptp(r["pil"][:, :, OUT.u]) > 0.1
    ic = r["icounts"]
    steps = ic["step"]
    assert steps.shape == (300, len(cfgs))
    assert 100 < steps.min() and steps.max() < 5000
    assert len(ic["frame"]) == 300 and ic["frame"].min() > steps.sum(axis=1).min()
    assert len(ic["init"]) == len(cfgs)
    assert r["stats"]["stack_used"] < 8192


def test_zoh_backcalc_feedforward_ratelimits_match_host():
    """Transcendental functions (ZOH SVF init: expf, cosf, ...) come from the
    firmware's own float libm (firmware_sim/mcu/libm_min.c, <= 1 ulp), not glibc, so IEEE
    does not promise equality; the servo step itself uses basic operations only.

    Tolerance: measured, not guessed -- on these configurations the outputs are bit-identical
    (max 0 ulp, status words equal; the emulator is deterministic, so there is no run-to-run
    spread).  Equality is asserted: a libm or init change that moves a coefficient by an ulp
    fails here and is reviewed (re-derive the bound then), instead of passing unseen."""
    cfgs = pil.smoke_configs("zoh")
    r = pil.run_compare(cfgs, steps=200, count=False)
    assert r["faults"] == 0
    assert np.array_equal(r["status_pil"], r["status_host"])
    assert r["max_ulp"].max() == 0, r["max_ulp"]
    assert r["identical"]


def test_uart_transport_matches_host():
    cfgs = pil.smoke_configs("base")[1:3]
    r = pil.run_compare(cfgs, steps=15, transport="uart", count=False)
    assert r["identical"]


def test_interface_like_servobank():
    cfg = ServoConfig(scheme="scheme2", K_P=30.0, K_V=1.0, T_V=0.05, T=0.001)
    with pil.PilServoBank(cfg, n=2) as b:
        assert b.n == 2 and len(b) == 2
        assert b.inputs.shape[0] == 2 and b.inputs.dtype == np.float32
        assert b.outputs.shape[0] == 2 and b.status.shape == (2,)
        b.reset([0.1, -0.2])
        b.inputs[:, IN.pos_d] = [0.5, 0.5]
        out, st = b.step()
        assert out is b.outputs and st is b.status
        host = pil.HostFloat([cfg, cfg])
        host.reset([0.1, -0.2])
        host.inputs[:, IN.pos_d] = [0.5, 0.5]
        ho, hs = host.step()
        assert np.array_equal(out.view(np.uint32), ho.view(np.uint32)) and np.array_equal(st, hs)
        pid = b.pid
    assert _gone(pid)


# --------------------------------------------------------------------------- configuration on target
def test_config_rejected_on_target_raises_and_stops_emulator():
    before = set(pil.live_emulators())
    bad = ServoConfig(scheme="scheme3", K_P=10.0, K_V=20.0, K_A=0.0, T=0.001)   # K_A must be > 0
    with pytest.raises(IjcConfigError) as ei:
        pil.PilServoBank([ServoConfig(T=0.001), bad])
    assert ei.value.field == "K_A" and "on target" in str(ei.value)
    assert set(pil.live_emulators()) == before
    # sat_v on scheme 1 is validated on the target as well
    with pytest.raises(IjcConfigError) as ei:
        pil.PilServoBank(ServoConfig(scheme="scheme1", sat_v=Limit(-1, 1), T=0.001))
    assert ei.value.code == Err.SAT_V_UNUSED


def test_config_wire_record_is_field_by_field():
    c = ServoConfig(scheme="scheme3", K_P=3.0, K_V=4.0, K_A=0.5, T_A=0.02, sat_u=Limit(-5, 6, 7))
    rec = pil.pack_config(c)
    assert len(rec) == pil.CFG_WIRE_BYTES
    assert rec[U8["scheme"]] == Scheme.scheme3 and rec[U8["sat_u.enabled"]] == 1 and rec[U8["sat_v.enabled"]] == 0
    f = struct.unpack_from("<27f", rec, 12)
    d = dict(zip(pil.CFG_F32, f))
    assert d["K_A"] == np.float32(0.5) and (d["sat_u.lo"], d["sat_u.hi"], d["sat_u.rate"]) == (-5, 6, 7)


# --------------------------------------------------------------------------- adaptive loop
def test_adaptive_models_bit_identical_to_host_float_and_counted():
    """Models 1, 2, 3 with N = 3 joints on the bus (9 servos, one bank): every output
    column (u ... b0_est, eps, trace_f) and status word bit-identical to the host
    float build.  RLS uses +-*/ and sqrtf (VSQRT) only; expf is called once per
    adaptive servo in ijc_servo_init (crude model) -- equal here (see porting.md)."""
    cfgs = [c for m in pil.ADAPTIVE_MODELS for c in pil.adaptive_configs(m)]
    r = pil.run_compare(cfgs, steps=250, count=True)
    assert r["faults"] == 0
    assert r["identical"], f"max ulp per servo {r['max_ulp']}"
    out = r["pil"]
    assert out.shape[2] == len(pil.OUT_FIELDS) == SERVO_OUT_N and np.all(np.isfinite(out))
    b0 = out[:, :, OUT.b0_est]
    assert np.all(b0 > 0) and np.all(np.ptp(b0[30:], axis=0) > 0)        # it adapts
    assert np.all(np.any(r["status_pil"] & St.AD_LEARN, axis=0))                # learning signal was on
    steps = r["icounts"]["step"]
    assert steps.shape == (250, 9)
    m1, m2, m3 = (steps[:, 3 * k:3 * k + 3].mean() for k in range(3))
    assert m2 < m3 < m1 < 20000 and steps.min() > 400      # more than any fixed-gain step
    assert r["stats"]["stack_used"] < 4096


def test_adaptive_config_block_on_the_wire():
    c = pil.adaptive_configs(3)[1]
    rec = pil.pack_config(c)
    assert len(rec) == pil.CFG_WIRE_BYTES + pil.ADAPT_BLOCK_BYTES
    assert rec[U8["scheme"]] == Scheme.adaptive and struct.unpack_from("<BBH", rec, 120) == (pil.EXT_ADAPTIVE, 0, pil.ADAPT_BLOCK_BYTES)
    blk = rec[pil.CFG_WIRE_BYTES:]
    assert blk[0] == pil.ADAPT_BLOCK_VERSION and tuple(blk[1:4]) == (3, 3, 1)
    f = dict(zip(pil.ADAPT_F32, struct.unpack_from("<16f", blk, 20)))
    assert f["rls.lambda"] == np.float32(0.99) and f["learn_amp"] == np.float32(0.5)
    assert struct.unpack_from("<2I", blk, 12) == (2, 0xACE1 + 7)
    assert len(pil.pack_config(ServoConfig(T=0.001))) == pil.CFG_WIRE_BYTES     # fixed gain: no block


def test_adaptive_config_validated_on_target():
    from ijc_rt.core.adaptive import AdaptiveConfig, adaptive_servo
    ok = adaptive_servo(AdaptiveConfig(model=2), T=0.01)
    bad_cr = adaptive_servo(AdaptiveConfig(model=2, c_R1=1.5), T=0.01)
    m1_n6 = adaptive_servo(AdaptiveConfig(model=1, n_joints=6, joint=0), T=0.01)   # 20 > IJC_RLS_MAX
    for cfg, code, field in ((bad_cr, Err.AD_CR, "c_R1"), (m1_n6, Err.AD_NPARAM, None)):
        with pytest.raises(IjcConfigError) as ei:
            pil.PilServoBank([ok, cfg])
        assert ei.value.code == code and "on target" in str(ei.value)
        if field:
            assert ei.value.field == field
    # framing of the block: checked before ijc_servo_init, FIELD errors, nothing changes
    with pil.PilServoBank(ok) as b:
        def cfg_frame(rec: bytes) -> bytes:
            return pil.encode_frame(pil.CONFIG, b.seq, struct.pack("<BBH", 1, 0, 0) + rec)
        rec = bytearray(pil.pack_config(ok))
        no_block = bytes(rec[:120]) + struct.pack("<BBH", 0, 0, 0)
        _expect_error(b, cfg_frame(no_block), ProtoErr.FIELD)                           # adaptive without block
        for off, val in ((0, 1), (7, 3), (10, 1)):                         # old version, bool, padding
            r2 = bytearray(rec); r2[pil.CFG_WIRE_BYTES + off] = val
            _expect_error(b, cfg_frame(bytes(r2)), ProtoErr.FIELD)
        short = bytes(rec[:122]) + struct.pack("<H", 80) + bytes(rec[124:204])
        _expect_error(b, cfg_frame(short), ProtoErr.FIELD)
        assert b.stats()["frames_err"] == 5
        b.inputs[:, IN.pos_d] = 0.1
        out, st = b.step()
        host = pil.HostFloat([ok]); host.reset(0.0); host.inputs[:, IN.pos_d] = 0.1
        ho, hs = host.step()
        assert np.array_equal(out.view(np.uint32), ho.view(np.uint32)) and np.array_equal(st, hs)


def _scenario_logs(fname: str, target: str, model: int | None, duration: float | None = None):
    from ijc_rt import scenario as S
    s = S.load(os.path.join(ROOT, "firmware_sim", "scenarios", fname))
    s.controller.precision = "float"
    if duration is not None:
        s.duration = duration
    if model is not None:
        from ijc_rt.studies.adaptive_report import ADAPT_DEFAULTS
        s.controller.scheme = ["adaptive"] * 3
        s.controller.adaptive = S.AdaptiveSpec(**dict(ADAPT_DEFAULTS, model=model, learn_amp=np.array([0.5, 0.5, 0.5]),
                                                      learn_time=0.2))
    return S.run(s, progress=False, servo_factory=pil.servo_factory if target == "pil" else None)


@pytest.mark.parametrize("model", [None, 1, 2, 3])
def test_scenario_on_pil_equals_host_float(model):
    """thesis 5.4.1 (1 s, 100 steps; 3 servos with the (n, 19) bus inputs and (n, 10)
    outputs): fixed scheme 3 and adaptive models 1/2/3 -- identical commands, status
    words and metrics on the emulated MCU and the host float build."""
    h = _scenario_logs("thesis_5_4_1.toml", "host", model)
    p = _scenario_logs("thesis_5_4_1.toml", "pil", model)
    assert np.array_equal(h.log.u_cmd, p.log.u_cmd) and np.array_equal(h.log.status, p.log.status)
    assert np.array_equal(h.log.pos, p.log.pos)
    assert h.metrics == p.metrics and h.cartesian_max_err == p.cartesian_max_err
    assert np.ptp(p.log.u_cmd) > 1.0


def test_cli_run_target_pil_equals_precision_float():
    def run(*extra: str) -> dict:
        r = subprocess.run([os.path.join(ROOT, ".venv", "bin", "python"), "-m", "ijc_rt", "run",
                            os.path.join("firmware_sim", "scenarios", "thesis_5_2.toml"), "--json", *extra],
                           cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)
    a, b = run("--target", "pil"), run("--precision", "float")   # thesis 5.2, 200 steps
    assert a["target"] == "pil" and a["joints"] == b["joints"]
    assert a["gripper_max_err_m"] == b["gripper_max_err_m"]


# --------------------------------------------------------------------------- protocol robustness
def _bank():
    cfgs = pil.smoke_configs("base")[:3]
    return cfgs, pil.PilServoBank(cfgs)


def _expect_error(b: pil.PilServoBank, data: bytes, code: int | tuple[int, ...]) -> None:
    codes = code if isinstance(code, tuple) else (code,)
    b.send_raw(data)
    t, _, pl = b.read_frame()
    assert t == pil.ERROR, f"expected an error frame, got 0x{t:02x}"
    got = struct.unpack("<BBHHH", pl)
    assert got[0] in codes, f"error {pil.PERR.get(got[0])}, expected {[pil.PERR[c] for c in codes]}"
    assert got[2] == b.seq                       # the expected sequence number is unchanged


def test_bad_frames_are_rejected_and_change_nothing():
    cfgs, b = _bank()
    with b:
        host = pil.HostFloat(cfgs)
        host.reset(0.0)
        rng = np.random.default_rng(1)
        x = np.zeros_like(b.inputs)

        def good_step(k):
            x[:, IN.pos] = 0.01 * np.sin(0.1 * k + np.arange(b.n))
            x[:, IN.pos_d] = 0.2
            out, st = b.step(x)
            ho, hs = host.step(x)
            assert np.array_equal(out.view(np.uint32), ho.view(np.uint32)) and np.array_equal(st, hs)

        good_step(0)
        payload = struct.pack("<B3x", b.n) + (x + 100.0).astype("<f4").tobytes()   # would move the state
        raw = pil.raw_frame(pil.STEP, b.seq, payload)
        # 1. corrupted payload byte (CRC mismatch)
        bad = bytearray(raw); bad[20] ^= 0x40
        _expect_error(b, pil.cobs_encode(bytes(bad)) + b"\0", ProtoErr.CRC)
        good_step(1)
        # 2. truncated frame (the link lost its tail; the delimiter still arrives)
        raw = pil.raw_frame(pil.STEP, b.seq, payload)
        _expect_error(b, pil.cobs_encode(raw[:len(raw) // 2]) + b"\0", ProtoErr.CRC)
        _expect_error(b, pil.cobs_encode(raw[:7]) + b"\0", ProtoErr.FRAMING)
        # 3. length field inconsistent with the frame (CRC recomputed)
        head = bytearray(raw[:-4]); head[4] += 4
        _expect_error(b, pil.cobs_encode(bytes(head) + struct.pack("<I", pil.crc32(bytes(head)))) + b"\0", ProtoErr.LENGTH)
        # 4. out of order: a future and a past sequence number
        _expect_error(b, pil.encode_frame(pil.STEP, b.seq + 1, payload), ProtoErr.SEQ)
        _expect_error(b, pil.encode_frame(pil.STEP, b.seq - 1, payload), ProtoErr.SEQ)
        good_step(2)
        # 5. invalid COBS, random garbage, unknown type, wrong payload size, wrong version
        _expect_error(b, b"\x05\x01\x02\0", ProtoErr.FRAMING)
        _expect_error(b, bytes(rng.integers(1, 256, 40, dtype=np.uint8)) + b"\0", (ProtoErr.FRAMING, ProtoErr.CRC))
        _expect_error(b, pil.encode_frame(0x33, b.seq), ProtoErr.TYPE)
        _expect_error(b, pil.encode_frame(pil.STEP, b.seq, payload[:-4]), ProtoErr.PAYLOAD)
        _expect_error(b, pil.encode_frame(pil.RESET, b.seq, b"\0" * 4 * (b.n + 1)), ProtoErr.PAYLOAD)
        v2 = pil.raw_frame(pil.STEP, b.seq, payload, version=pil.PROTO_VERSION + 1)
        _expect_error(b, pil.cobs_encode(v2) + b"\0", ProtoErr.VERSION)
        # 6. a frame longer than the receive buffer
        _expect_error(b, b"\x01" * (b.info["raw_max"] * 2) + b"\0", ProtoErr.OVERFLOW)
        # 7. a bad bool in a CONFIG record is a field error, the servo keeps its config
        rec = bytearray(pil.pack_config(cfgs[0])); rec[U8["sat_a.enabled"]] = 7
        _expect_error(b, pil.encode_frame(pil.CONFIG, b.seq, struct.pack("<BBH", b.n, 0, 0) + bytes(rec)), ProtoErr.FIELD)
        for k in range(3, 30):
            good_step(k)             # state identical to the host that never saw the bad frames
        s = b.stats()
        assert s["frames_err"] == 14 and s["steps"] == 30 * b.n


def test_step_before_config_is_a_state_error():
    _, b = _bank()
    with b:
        # re-HELLO then CONFIG only joint 0 of a new bank of 2: STEP must be refused
        b.hello()
        rec = pil.pack_config(ServoConfig(T=0.001))
        b.request(pil.CONFIG, struct.pack("<BBH", 2, 0, 0) + rec)
        with pytest.raises(pil.PilProtocolError) as ei:
            b.request(pil.STEP, struct.pack("<B3x", 2) + b"\0" * 8 * b.n_in)
        assert ei.value.kind == "state" and ei.value.code == ProtoErr.STATE


def test_rejected_config_leaves_running_servo_bit_identical():
    """A CONFIG valid on the wire but semantically invalid (joint 0 and joint 1)
    is refused with its ijc_err_t; the running servos, the bank size and every
    configured bit stay exactly as they were (commands bit-identical to a host
    that never saw the frames)."""
    cfgs, b = _bank()
    with b:
        host = pil.HostFloat(cfgs)
        host.reset(0.0)
        x = np.zeros_like(b.inputs)

        def good_step(k):
            x[:, 0] = 0.01 * np.sin(0.1 * k + np.arange(b.n))
            x[:, 2] = 0.2
            out, st = b.step(x)
            ho, hs = host.step(x)
            assert np.array_equal(out.view(np.uint32), ho.view(np.uint32)) and np.array_equal(st, hs)

        for k in range(10):
            good_step(k)
        mask = b.stats()["cfg_mask"]
        assert mask == (1 << b.n) - 1
        bad = cfgs[0].replace(K_P=-1.0)                      # IJC_E_K_P on the target
        for j, n in ((0, b.n), (1, b.n), (0, b.n - 1)):      # joint 0 also tries to resize the bank
            pl = b.request(pil.CONFIG, struct.pack("<BBH", n, j, 0) + pil.pack_config(bad), pil.CONFIG)
            assert struct.unpack("<BBH", pl) == (j, 0, 44)
        assert b.stats()["cfg_mask"] == mask
        for k in range(10, 40):
            good_step(k)


def test_replayed_hello_and_boot_config_refused():
    """HELLO carries a nonce and never rewinds the sequence: the same HELLO frame
    replayed is refused, and the boot CONFIG replayed after a fresh HELLO is
    refused as out of sequence; the servo keeps running unchanged."""
    cfgs, b = _bank()
    with b:
        host = pil.HostFloat(cfgs)
        host.reset(0.0)
        x = np.zeros_like(b.inputs)
        x[:, 2] = 0.3
        nonce = b.info["nonce"]
        replay_hello = pil.encode_frame(pil.HELLO, 0, struct.pack("<I", nonce))
        # the boot CONFIG of joint 0 as it went over the wire (seq 1 after the first HELLO)
        boot_cfg = pil.encode_frame(pil.CONFIG, 1, struct.pack("<BBH", b.n, 0, 0) +
                                    pil.pack_config(cfgs[0].replace(K_P=cfgs[0].K_P * 2)))
        for _ in range(5):
            assert np.array_equal(b.step(x)[0].view(np.uint32), host.step(x)[0].view(np.uint32))
        _expect_error(b, replay_hello, 4)                  # the sequence never rewinds
        _expect_error(b, pil.encode_frame(pil.HELLO, b.seq, struct.pack("<I", nonce)), 11)  # same nonce
        _expect_error(b, pil.encode_frame(pil.HELLO, b.seq, b"\0" * 4), 11)                # nonce 0
        _expect_error(b, boot_cfg, 4)                       # old sequence number
        seq_before = b.seq
        info = b.hello()                                    # a genuine re-HELLO
        assert info["epoch"] == b.info["epoch"] + 1 and b.seq == seq_before + 1
        _expect_error(b, boot_cfg, 4)                       # still refused after a new session
        _expect_error(b, replay_hello, 4)
        for _ in range(5):
            assert np.array_equal(b.step(x)[0].view(np.uint32), host.step(x)[0].view(np.uint32))


# --------------------------------------------------------------------------- lifecycle
def test_emulator_never_outlives_the_bank():
    b = pil.PilServoBank(ServoConfig(T=0.001))
    pid = b.pid
    assert pid in pil.live_emulators()
    del b
    gc.collect()
    deadline = time.monotonic() + 5
    while not _gone(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _gone(pid)
    # a wedged target (no reply) is killed on timeout
    b = pil.PilServoBank(ServoConfig(T=0.001), timeout=0.5)
    pid = b.pid
    os.kill(pid, 19)   # SIGSTOP: the emulator stops answering
    deadline = time.monotonic() + 5      # signal delivery is asynchronous: wait until stopped
    while time.monotonic() < deadline:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            if fh.read().rsplit(")", 1)[1].split()[0] in ("T", "t"):
                break
        time.sleep(0.01)
    with pytest.raises(pil.PilError):
        b.step()
    assert _gone(pid)
    b.close()
    assert pil.live_emulators() == [] or pid not in pil.live_emulators()
    assert not [p for p in _pgrep_qemu_children() if p == pid]


def test_no_qemu_left():
    gc.collect()
    assert pil.live_emulators() == []
    if shutil.which("pgrep"):
        assert _pgrep_qemu_children() == []
