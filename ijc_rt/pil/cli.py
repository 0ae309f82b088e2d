"""Command line of the PIL host: ``python -m ijc_rt.pil --smoke`` (used by ``make pil`` / ``make cross``)."""
from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any, Sequence

from ..core.config import ServoConfig
from .compare import count_table, run_compare
from .emulator import live_emulators
from .smoke import ADAPTIVE_MODELS, adaptive_configs, label, smoke_configs
from .toolchain import BUILD, ELF, toolchain_available

DESCRIPTION = "Processor-in-the-loop (PIL): the csrc/ servo core running as Cortex-M4F machine code."
"""First line of ``--help``."""
CLOCK_HZ = 168e6
"""Core clock of the CPU-load estimate [Hz]."""
LOAD_JOINTS, LOAD_RATE_HZ = 6, 100
"""Joints and control rate [Hz] of the CPU-load estimate."""


def _summary(name: str, r: dict[str, Any], configs: Sequence[ServoConfig]) -> None:
    ic = r["icounts"] or {}
    print(f"\n[{name}] {len(r['pil'])} steps x {len(configs)} servos, "
          f"{r['steps_per_s']:.0f} frames/s (boot {r['boot_s']:.2f} s), "
          f"bit-identical to host float: {r['identical']}, faults: {r['faults']}")
    if "step" in ic:
        s = ic["step"]
        print(f"  {'servo':8s} {'min':>6s} {'mean':>8s} {'max':>6s}  instructions per ijc_servo_step "
              f"(call overhead {int(ic['step_overhead'])} subtracted)   load @168 MHz, 6 joints, 100 Hz   max ulp")
        for j, c in enumerate(configs):
            col = s[:, j]
            load = col.mean() * LOAD_JOINTS * LOAD_RATE_HZ / CLOCK_HZ * 100
            print(f"  {label(c):8s} {col.min():6d} {col.mean():8.1f} {col.max():6d}"
                  f"{'':60s}{load:7.4f} %   {int(r['max_ulp'][j])}")
    if "frame" in ic:
        f = ic["frame"]
        print(f"  whole STEP frame (decode + {len(configs)} steps + encode + CRC): "
              f"min {f.min()} mean {f.mean():.1f} max {f.max()}")
    if "init" in ic:
        print(f"  ijc_servo_init per servo: {list(int(v) for v in ic['init'])}")
    if r["stats"]:
        print(f"  target stack high-water mark: {r['stats']['stack_used']} bytes")


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m ijc_rt.pil``.

    Returns
    -------
    argparse.ArgumentParser
    """
    ap = argparse.ArgumentParser(prog="python -m ijc_rt.pil", description=DESCRIPTION)
    ap.add_argument("--smoke", action="store_true", help="PIL run of each scheme vs host float")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--transport", choices=sorted(ELF), default="semihost")
    ap.add_argument("--pin", type=int, default=None, help="pin the emulator to this CPU")
    ap.add_argument("--counts-only", action="store_true",
                    help="with --smoke: only the counted semihost runs (no UART run); writes build/cross/icounts.json")
    return ap


def _relay_counts(steps: int) -> dict[str, Any]:
    """The relay autotune block on the target, counted: a sinusoidal error of 37.3 samples per
    period (a limit cycle of the size the Stanford joints show), ``steps`` samples; bit identity
    to the host float build checked on every command."""
    import numpy as np

    from ..core.relay import Relay, RelayConfig
    from .relay import PilRelay

    cfg = RelayConfig(d=10.0, u_max=150.0, hyst=5.0, e_max=200.0, max_steps=100000, tol=0.02)
    e = (30 * np.sin(2 * np.pi * np.arange(steps) / 37.3)).astype(np.float32)
    host = Relay(cfg, 0.01, precision="float")
    same = True
    t = PilRelay(cfg, 0.01, count_instructions=True)
    try:
        for x in e:
            same &= host.step(float(x)) == t.step(float(x))
    finally:
        t.close()
    n = (t.icounts or {}).get("step")
    if n is None or not n.size:
        return {"identical": bool(same), "min": 0, "mean": 0.0, "max": 0}
    print(f"relay block: ijc_relay_step min {int(n.min())}, mean {float(n.mean()):.1f}, max {int(n.max())} "
          f"instructions over {steps} steps; bit-identical to host float: {'yes' if same else 'NO'}")
    return {"identical": bool(same), "min": int(n.min()), "mean": round(float(n.mean()), 1), "max": int(n.max())}


def main(argv: Sequence[str] | None = None) -> int:
    """Smoke runs on the emulated MCU versus the host float build, with instruction counts.

    Runs every scheme (base and ZOH variants) and adaptive models 1/2/3 (N = 3),
    writes ``build/cross/icounts.json`` (read by ``make cross-report``), then,
    unless ``--counts-only``, a short UART-transport run.

    Parameters
    ----------
    argv : sequence of str or None, optional
        Arguments (None: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 when every required run is bit-identical, fault-free and no emulator is left;
        1 otherwise; 2 when the toolchain is missing.
    """
    a = parser().parse_args(argv)
    if not toolchain_available():
        print("PIL: qemu-system-arm / arm-none-eabi not installed (run `make cross`)", file=sys.stderr)
        return 2
    ok = True
    counts: dict[str, Any] = {"steps": a.steps}
    for variant in ("base", "zoh"):
        cfgs = smoke_configs(variant)
        r = run_compare(cfgs, steps=a.steps, transport=a.transport, pin_cpu=a.pin)
        _summary(f"{variant}, {a.transport}", r, cfgs)
        counts[variant] = count_table(r, cfgs)
        counts[variant + "_stack"] = (r["stats"] or {}).get("stack_used")
        if variant == "base" and not r["identical"]:
            ok = False
    # adaptive loop: models 1, 2, 3, three joints on the bus each (9 servos, one bank)
    cfgs = [c for m in ADAPTIVE_MODELS for c in adaptive_configs(m)]
    r = run_compare(cfgs, steps=a.steps, transport=a.transport, pin_cpu=a.pin)
    _summary(f"adaptive models 1/2/3, N = 3, {a.transport}", r, cfgs)
    counts["adaptive"] = count_table(r, cfgs)
    counts["adaptive_stack"] = (r["stats"] or {}).get("stack_used")
    ok = ok and r["identical"] and r["faults"] == 0
    counts["relay"] = _relay_counts(a.steps)
    ok = ok and counts["relay"]["identical"]
    try:   # read by the cross report (make cross-report)
        with open(os.path.join(BUILD, "icounts.json"), "w", encoding="ascii") as fh:
            json.dump(counts, fh, indent=1)
    except OSError:
        pass
    if a.counts_only:
        return 0 if ok else 1
    r = run_compare(smoke_configs("base")[:3], steps=min(a.steps, 100), transport="uart", count=False,
                    pin_cpu=a.pin)
    print(f"\n[uart transport] 3 servos: {r['steps_per_s']:.0f} frames/s, bit-identical: {r['identical']}")
    ok = ok and r["identical"]
    left = live_emulators()
    if left:
        print(f"emulators still running: {left}", file=sys.stderr)
        ok = False
    return 0 if ok else 1
