"""The VSA command block (ijc_vsa_*) on the emulated Cortex-M4F vs the host float build.

VSA_CONFIG / VSA_STEP frames (firmware_sim/mcu/vsa_fw.[ch]), :class:`ijc_rt.pil.vsa.PilVsaCommand`,
and the VSA scenarios with the command block on the target (``--target pil``) against the host
float build (``--precision float``): bit for bit.  Skipped when the cross toolchain / emulator
cannot be installed; no emulator is left behind.
"""
from __future__ import annotations

import gc
import json
import os
import re
import struct
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hst

from ijc_rt import pil
from ijc_rt.core.errors import IjcConfigError
from ijc_rt.pil import vsa as pvsa
from ijc_rt.pil.wire import ProtoErr
from ijc_rt.core.vsa import VSA_FAULT, VSA_HI, VSA_LO, VsaCommand, VsaConfig
from helpers import examples, pil_toolchain

ROOT = pil.ROOT


pytestmark = pytest.mark.skipif(not pil_toolchain(),
                                reason="arm-none-eabi-gcc / qemu-system-arm not installable here")
N = 6                   # the firmware's FW_VSA_MAX


@pytest.fixture(scope="module")
def target():
    pil.ensure_built()
    t = pvsa.PilVsaCommand(VsaConfig(), n=N)
    yield t
    t.close()
    gc.collect()
    assert pil.live_emulators() == []


def _fw_constants() -> dict[str, int]:
    text = open(os.path.join(ROOT, "firmware_sim", "mcu", "vsa_fw.h"), encoding="utf-8").read()
    return {m.group(1): int(m.group(2), 0) for m in re.finditer(r"#define\s+(\w+)\s+(0x[0-9A-Fa-f]+|\d+)u?\b", text)}


def _same(a: tuple[dict, np.ndarray], b: tuple[dict, np.ndarray]) -> None:
    """Outputs bit-identical (NaN-safe: compared as uint32) and flags equal."""
    (oa, fa), (ob, fb) = a, b
    assert oa.keys() == ob.keys()
    for k in oa:
        assert oa[k].dtype == ob[k].dtype == np.float32
        assert np.array_equal(oa[k].view(np.uint32), ob[k].view(np.uint32)), (k, oa[k], ob[k])
    assert np.array_equal(fa, fb), (fa, fb)


def test_wire_tables_equal_the_firmware_header(target):
    c = _fw_constants()
    assert (pvsa.VSA_VERSION, pvsa.VSA_CFG_BYTES, pvsa.VSA_IN_BYTES, pvsa.VSA_OUT_BYTES) == (
        c["FW_VSA_VERSION"], c["FW_VSA_CFG_BYTES"], c["FW_VSA_IN_BYTES"], c["FW_VSA_OUT_BYTES"])
    assert (pvsa.OP_STEP, pvsa.OP_RESET) == (c["FW_VSA_OP_STEP"], c["FW_VSA_OP_RESET"])
    info = target.bank.info
    assert (info["vsa_max"], info["vsa_version"]) == (c["FW_VSA_MAX"], c["FW_VSA_VERSION"]) == (N, 1)
    assert len(pvsa.pack_vsa_config(VsaConfig(), 3)) == pvsa.VSA_CFG_BYTES
    assert (int(pil.Msg.VSA_CONFIG), int(pil.Msg.VSA_STEP)) == (0x08, 0x09)
    # a reply type must not collide with BOOT (0x87 = 0x07 | REPLY)
    assert all(m | pil.REPLY != pil.BOOT for m in (pil.Msg.VSA_CONFIG, pil.Msg.VSA_STEP))


def test_interface_like_vsacommand(target):
    public = {m for m in dir(VsaCommand) if not m.startswith("_")}
    assert public <= set(dir(pvsa.PilVsaCommand))
    target.configure(VsaConfig())       # the module's target is shared: other tests reconfigure it
    h = VsaCommand(VsaConfig(), n=N, precision="float")
    assert target.sigma_range == h.sigma_range
    assert np.array_equal(target.stiffness([0.0, 0.4]), h.stiffness([0.0, 0.4]))
    with pytest.raises(ValueError, match="precision"):
        pvsa.PilVsaCommand(VsaConfig(), n=1, precision="double")
    with pytest.raises(IjcConfigError, match="n"):
        pvsa.PilVsaCommand(VsaConfig(), n=0, bank=target.bank)
    with pytest.raises(ValueError, match="n=7 VSA blocks"):
        pvsa.PilVsaCommand(VsaConfig(), n=7, bank=target.bank)


_real = hst.one_of(hst.floats(-3.0, 3.0, width=32), hst.sampled_from([np.nan, np.inf, -np.inf, 1e30, -1e30]))
_cfg = hst.builds(VsaConfig, law=hst.sampled_from(["sinh", "exp"]), k=hst.floats(0.005, 0.5),
                  a=hst.floats(0.5, 8.0), defl_max=hst.just(0.8), preset_max=hst.floats(0.0, 0.8),
                  gear=hst.floats(0.5, 50.0), cmd=hst.sampled_from(["preset", "stiffness"]))


@settings(max_examples=examples(40), deadline=None)
@given(cfg=_cfg, seq=hst.lists(hst.tuples(hst.lists(_real, min_size=N, max_size=N),
                                          hst.lists(_real, min_size=N, max_size=N)), min_size=1, max_size=12),
       qbar0=_real)
def test_block_bit_identical_to_host_float(target, cfg, seq, qbar0):
    """Random configs (both laws, preset and stiffness commands) and (qbar, cmd) sequences,
    in-range, clamped (LO / HI) and non-finite (FAULT: previous output held), plus reset:
    outputs and flags equal bit for bit."""
    target.configure(cfg)
    host = VsaCommand(cfg, n=N, precision="float")
    lo, hi = host.sigma_range
    for qbar, c in seq:
        c = np.asarray(c, float)
        if cfg.cmd == "stiffness":          # spread the request over the achievable range and beyond
            with np.errstate(invalid="ignore", over="ignore"):
                c = np.where(np.isfinite(c), lo + (c + 1.0) * 0.5 * (hi - lo), c)
        _same(target.step(qbar, c), host.step(qbar, c))
    target.reset(qbar0)
    host.reset(qbar0)
    _same(target.step(np.nan, 0.0), host.step(np.nan, 0.0))   # the held output after reset


def test_flags_clamps_and_faults_are_exercised(target):
    """The bit-identity property above sees every flag (a test that cannot fail is none)."""
    cfg = VsaConfig(preset_max=0.5)
    target.configure(cfg)
    host = VsaCommand(cfg, n=N, precision="float")
    q = np.array([0.1, 0.2, np.nan, 0.3, np.inf, 0.0])
    c = np.array([-0.1, 0.7, 0.2, 0.25, 0.1, np.nan])
    a = target.step(q, c)
    _same(a, host.step(q, c))
    assert list(a[1]) == [VSA_LO, VSA_HI, VSA_FAULT, 0, VSA_FAULT, VSA_FAULT]
    assert a[0]["p"][1] == np.float32(0.5) and a[0]["p"][0] == 0.0


def _raw(target, payload: bytes, ftype=pil.Msg.VSA_CONFIG) -> bytes:
    return target.bank.request(ftype, payload)


def test_rejected_vsa_config_leaves_the_block_as_it_was(target):
    """Configs valid on the wire but refused by ijc_vsa_validate on the target, and configs
    refused at the wire level, change nothing: the held outputs (seen through a non-finite
    step) and every later step equal a host block that never saw them."""
    cfg = VsaConfig(law="exp", k=0.05, a=4.0, preset_max=0.6, gear=10.0, cmd="stiffness")
    target.configure(cfg)
    host = VsaCommand(cfg, n=N, precision="float")
    rng = np.random.default_rng(3)
    lo, hi = host.sigma_range
    for _ in range(5):
        q, c = rng.normal(size=N), rng.uniform(lo, hi, N)
        _same(target.step(q, c), host.step(q, c))
    held = target.step(np.nan, 0.0)
    _same(held, host.step(np.nan, 0.0))
    bad = {"k": (VsaConfig(k=-1.0), 201), "preset_max": (VsaConfig(preset_max=0.9), 204),
           "gear": (VsaConfig(gear=0.0), 205), "k, a, defl_max": (VsaConfig(k=1e30, a=50.0), 207)}
    seq = target.bank.seq
    for name, (c_bad, code) in bad.items():
        with pytest.raises(IjcConfigError) as ei:
            target.configure(c_bad)
        assert ei.value.code == code, name
    assert target.bank.seq == seq + len(bad)         # each was a reply, not an ERROR frame
    assert target.config == cfg
    # law / cmd out of their enums, smaller n: refused by the target's validation (codes 200, 206)
    good = pvsa.pack_vsa_config(cfg, N)
    for patch, code in ((bytes([N, 7, 1, 0]), 200), (bytes([N, 1, 9, 0]), 206)):
        assert struct.unpack("<BBH", _raw(target, patch + good[4:])) == (N, 0, code)
    pl = struct.pack("<BBBx5f", 2, 0, 0, np.nan, 1.0, 0.8, 0.8, 1.0)
    assert struct.unpack("<BBH", _raw(target, pl)) == (2, 0, 201)
    # wire-level errors: ERROR frames (padding, n = 0, n > FW_VSA_MAX, length)
    for payload, kind, detail in ((good[:3] + b"\x01" + good[4:], ProtoErr.FIELD, 0x301),
                                  (b"\x00" + good[1:], ProtoErr.FIELD, 0x302),
                                  (bytes([N + 1]) + good[1:], ProtoErr.FIELD, 0x302),
                                  (good + b"\x00", ProtoErr.PAYLOAD, len(good) + 1)):
        seq = target.bank.seq
        with pytest.raises(pil.PilProtocolError) as pe:
            _raw(target, payload)
        assert (pe.value.code, pe.value.detail, pe.value.expected_seq) == (kind, detail, seq)
    # VSA_STEP with the wrong block count, an unknown op, a reset with a cmd
    x = np.zeros((N, 2), "<f4")
    x[0, 1] = 1.0
    for head, body, kind in ((struct.pack("<BBH", N - 1, 0, 0), x[:-1].tobytes(), ProtoErr.PAYLOAD),
                             (struct.pack("<BBH", N, 2, 0), x.tobytes(), ProtoErr.FIELD),
                             (struct.pack("<BBH", N, 1, 0), x.tobytes(), ProtoErr.FIELD)):
        with pytest.raises(pil.PilProtocolError) as pe:
            _raw(target, head + body, pil.Msg.VSA_STEP)
        assert pe.value.code == kind
    _same(target.step(np.nan, 0.0), held)             # the held output: untouched
    for _ in range(20):
        q, c = rng.normal(size=N), rng.uniform(lo - 1.0, hi + 1.0, N)
        _same(target.step(q, c), host.step(q, c))


def test_vsa_step_before_any_vsa_config_is_a_state_error():
    with pil.PilServoBank([]) as b:
        assert b.n == 0
        with pytest.raises(pil.PilProtocolError) as pe:
            b.request(pil.Msg.VSA_STEP, struct.pack("<BBH", 1, 0, 0) + bytes(8))
        assert pe.value.code == ProtoErr.STATE
        with pytest.raises(IjcConfigError):           # a rejected first config: still nothing to step
            pvsa.PilVsaCommand(VsaConfig(k=0.0), n=2, bank=b)
        with pytest.raises(pil.PilProtocolError) as pe:
            b.request(pil.Msg.VSA_STEP, struct.pack("<BBH", 2, 0, 0) + bytes(16))
        assert pe.value.code == ProtoErr.STATE
        assert b.alive


def _run(target: str, name: str):
    from ijc_rt import scenario as S
    s = S.load(S.resolve(name))
    s.controller.precision = "float"
    return S.run(s, progress=False, servo_factory=pil.servo_factory if target == "pil" else None)


def test_vsa_step_scenario_on_pil_equals_host_float():
    """The whole vsa_step scenario (3 presets, 3000 periods, 6 motor servos and 3 command
    blocks on the target): motor references, commands, positions, status words and the table
    identical to the host float build."""
    h, p = _run("host", "vsa_step"), _run("pil", "vsa_step")
    for k in ("ref", "q", "theta", "tau_s"):
        assert np.array_equal(h.signals[k], p.signals[k]), k
    assert np.array_equal(h.log.u_cmd, p.log.u_cmd) and np.array_equal(h.log.pos, p.log.pos)
    assert np.array_equal(h.log.status, p.log.status)
    assert h.rows == p.rows
    assert np.ptp(p.signals["ref"]) > 0.4 and np.ptp(p.log.u_cmd) > 1.0
    # the command block is in float (not the file's double precision): the references differ
    from ijc_rt import scenario as S
    d = S.load(S.resolve("vsa_step"))
    assert d.controller.precision == "double"
    hd = S.run(d, progress=False)
    assert not np.array_equal(hd.signals["ref"], p.signals["ref"])


def test_cli_run_vsa_step_target_pil_equals_precision_float():
    def run(*extra: str) -> dict:
        r = subprocess.run([os.path.join(ROOT, ".venv", "bin", "python"), "-m", "ijc_rt", "run", "vsa_step",
                            "--json", *extra], cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)
    a, b = run("--target", "pil"), run("--precision", "float")
    # what ran where is reported as such; everything measured must be identical
    assert (a.pop("target"), a.pop("ran_on")) == ("pil", "emulated Cortex-M4F (QEMU mps2-an386)")
    assert (b.pop("target"), b.pop("ran_on")) == ("host", "host (C core via cffi)")
    assert a == b and len(a["presets"]) == 3
