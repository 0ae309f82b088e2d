"""PIL = host float, bit for bit, for every variant of the four thesis scenarios (chapter 5).

Two ways of configuring the emulated Cortex-M4F: the CONFIG frame sent by the host
(``ijc-rt run ... --target pil``) and a firmware built with the header ``ijc-rt export-c``
generates (the servos configured at boot).  Both must give the host float build's commands,
status words and hence plant trajectories exactly: the crude-model exponentials of the adaptive
loop use ``ijc_exp`` (+ - * / only), the U-D update divisions and products only.
"""
from __future__ import annotations

import subprocess
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

from ijc_rt import pil
from ijc_rt import scenario as S
from ijc_rt.cli import main
from ijc_rt.studies import thesis_runs as TR

ROOT = Path(__file__).resolve().parents[1]


def _variants(exp: str) -> list[str]:
    raw = tomllib.loads((TR.S.SCENARIO_DIR / TR.FILES[exp]).read_text(encoding="utf-8"))
    return list(raw.get("variants", {}))


RUNS = [(exp, v) for exp in ("5.2", "5.3", "5.4.1", "5.4.2") for v in _variants(exp)]


@pytest.fixture(scope="module")
def target() -> None:
    if not pil.toolchain_available():
        subprocess.run(["make", "-C", str(ROOT), "-s", "cross-toolchain"], capture_output=True)
    assert pil.toolchain_available(), "arm-none-eabi-gcc / qemu-system-arm missing (make cross-toolchain)"
    pil.ensure_built()


def _log(exp: str, variant: str, factory=None):
    s = TR.scenario(exp, variant, {"controller": {"precision": "float"}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # the 5.4 runs warn about the stroke
        return S.run(s, progress=False, servo_factory=factory).log


def _assert_identical(tgt, host) -> None:
    assert np.array_equal(tgt.u_cmd.astype(np.float32).view(np.uint32),
                          host.u_cmd.astype(np.float32).view(np.uint32))
    assert np.array_equal(tgt.status, host.status)
    assert np.array_equal(tgt.pos, host.pos)
    assert np.ptp(host.u_cmd) > 0.1


@pytest.mark.parametrize("exp,variant", RUNS)
def test_config_frame_path_bit_identical(target, exp, variant):
    _assert_identical(_log(exp, variant, pil.servo_factory), _log(exp, variant))
    assert pil.live_emulators() == []


@pytest.mark.parametrize("exp,variant", RUNS)
def test_exported_header_path_bit_identical(target, exp, variant, tmp_path):
    h = tmp_path / "joint_config.h"
    name = TR.FILES[exp].removesuffix(".toml")
    assert main(["export-c", name, "--variant", variant, "-o", str(h), "--quiet"]) == 0
    r = subprocess.run(["make", "-C", str(ROOT), "-s", "cross-export-fw", f"XEXPORT={tmp_path}",
                        f"EXPORT_H={h}"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    elf = str(tmp_path / "fw_semihost.elf")
    tgt = _log(exp, variant, lambda cfgs: pil.PilServoBank(cfgs, elf=elf, preconfigured=True))
    _assert_identical(tgt, _log(exp, variant))
    assert pil.live_emulators() == []


def test_refused_boot_configuration_names_joint_and_code(target, tmp_path):
    """A firmware whose generated header the target refuses at boot (joint 2's K_A < 0) says
    which joint and which ijc_err_t, over the protocol (STATS) and in the PIL error."""
    import re

    from ijc_rt.core.config import ServoConfig
    from ijc_rt.core.constants import Err
    h = tmp_path / "joint_config.h"
    assert main(["export-c", "thesis_5_2", "-o", str(h), "--quiet"]) == 0
    text = h.read_text()
    hits = list(re.finditer(r"\.K_A = ([0-9.e+-]+)f", text))
    assert len(hits) == 3
    m = hits[1]                                           # joint 2
    h.write_text(text[:m.start(1)] + "-1.0" + text[m.end(1):])
    r = subprocess.run(["make", "-C", str(ROOT), "-s", "cross-export-fw", f"XEXPORT={tmp_path}",
                        f"EXPORT_H={h}"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    elf = str(tmp_path / "fw_semihost.elf")
    with pytest.raises(pil.PilError, match=r"joint 2 \(servo 1\): K_A: .*\(ijc_err_t 48\)"):
        pil.PilServoBank([ServoConfig()] * 3, elf=elf, preconfigured=True)
    with pil.PilServoBank([], elf=elf) as b:
        st = b.stats()
    assert (st["boot_joint"], st["boot_err"], st["cfg_mask"]) == (1, int(Err.K_A), 0)
    assert pil.live_emulators() == []


@pytest.mark.parametrize("model_variant", ["control1", "control2", "control3"])
def test_joint_side_coordinates_bit_identical_on_the_target(target, model_variant):
    # controller.adaptive.coordinates = "joint" wraps the bank (inputs / n, outputs · n) in the
    # host process: the emulated MCU behind the wrapper must still equal the host float build
    over = {"controller": {"precision": "float", "adaptive": {"coordinates": "joint"}}}

    def log(factory=None):
        s = TR.scenario("5.4.1", model_variant, over)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return S.run(s, progress=False, servo_factory=factory).log

    _assert_identical(log(pil.servo_factory), log())
