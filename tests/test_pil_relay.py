"""The relay autotune block (ijc_relay_*) on the emulated Cortex-M4F vs the host float build.

RELAY_CONFIG / RELAY_STEP frames (firmware_sim/mcu/relay_fw.[ch]) through
:class:`ijc_rt.pil.relay.PilRelay`: the same error sequence gives the same commands, flags and
result bit for bit; a config the target refuses is named; instruction counts of the step.
"""
from __future__ import annotations

import gc
import os
import re

import numpy as np
import pytest

from ijc_rt import pil
from ijc_rt import scenario as S
from ijc_rt.core.errors import IjcConfigError
from ijc_rt.core.relay import Relay, RelayConfig, RelayFlag
from ijc_rt.ident.relay import run_relay
from ijc_rt.pil import relay as prelay
from ijc_rt.pil.wire import Msg

from helpers import pil_toolchain

ROOT = pil.ROOT


pytestmark = pytest.mark.skipif(not pil_toolchain(),
                                reason="arm-none-eabi-gcc / qemu-system-arm not installable here")

CFG = RelayConfig(d=10.0, u_max=150.0, hyst=5.0, e_max=200.0, max_steps=1500, tol=0.02)


def _fw_constants() -> dict[str, int]:
    text = open(os.path.join(ROOT, "firmware_sim", "mcu", "relay_fw.h"), encoding="utf-8").read()
    return {m.group(1): int(m.group(2), 0) for m in re.finditer(r"#define\s+(\w+)\s+(0x[0-9A-Fa-f]+|\d+)u?\b", text)}


def test_wire_tables_equal_the_firmware_header():
    c = _fw_constants()
    assert (prelay.RELAY_CFG_BYTES, prelay.RELAY_OUT_BYTES) == (c["FW_RELAY_CFG_BYTES"], c["FW_RELAY_OUT_BYTES"])
    proto = open(os.path.join(ROOT, "firmware_sim", "mcu", "proto.h"), encoding="utf-8").read()
    assert f"MSG_RELAY_CONFIG = 0x{int(Msg.RELAY_CONFIG):02X}" in proto
    assert f"MSG_RELAY_STEP = 0x{int(Msg.RELAY_STEP):02X}" in proto


def _sequences() -> dict[str, np.ndarray]:
    """Error sequences: a recorded relay experiment on joint 1 of `default` (float build: the
    position errors the block got, float32 already), a sinusoid, and one with a NaN and a limit excursion."""
    s = S.load(S.resolve("default"))
    s = s.replace(controller=s.controller.replace(precision="float"))
    rr = run_relay(s, 0, CFG)
    assert rr.flags == RelayFlag.DONE
    e_rec = rr.e.astype(np.float32)                     # exactly what the host block got
    k = np.arange(800)
    sine = (30 * np.sin(2 * np.pi * k / 37.3)).astype(np.float32)
    bad = sine.copy()
    bad[300] = np.nan
    lim = sine.copy()
    lim[200] = 250.0
    return {"recorded": e_rec, "sine": sine, "nan": bad, "limit": lim}


@pytest.mark.parametrize("name", ["recorded", "sine", "nan", "limit"])
def test_relay_on_target_is_bit_identical_to_host_float(name):
    pil.ensure_built()
    e = _sequences()[name]
    host = Relay(CFG, 0.01, precision="float")
    with prelay.PilRelay(CFG, 0.01) as tgt:
        for x in e:
            uh, fh = host.step(float(x))
            ut, ft = tgt.step(float(x))
            assert np.float32(uh).view(np.uint32) == np.float32(ut).view(np.uint32) and fh == ft, (x, uh, ut)
        ph, ah, ch = host.result
        pt, at, ct = tgt.result
        assert (np.float32(ph), np.float32(ah), ch) == (np.float32(pt), np.float32(at), ct)
    if name == "recorded":
        assert fh == RelayFlag.DONE
    gc.collect()
    assert pil.live_emulators() == []


def test_rejected_config_is_named_and_counts_are_measured():
    pil.ensure_built()
    with pytest.raises(IjcConfigError, match="hyst"):
        prelay.PilRelay(RelayConfig(hyst=-1.0), 0.01)
    t = prelay.PilRelay(CFG, 0.01, count_instructions=True)
    try:
        for x in _sequences()["sine"][:400]:
            t.step(float(x))
    finally:
        t.close()
    n = t.icounts["step"]
    assert n.size == 400
    # the relay step is straight-line arithmetic: a few tens of instructions, ~100 at a cycle end
    assert 10 < float(np.mean(n)) < 150 and int(np.max(n)) < 300, (np.mean(n), np.max(n))
    print(f"ijc_relay_step on the Cortex-M4F: mean {np.mean(n):.1f}, max {np.max(n)} instructions")
