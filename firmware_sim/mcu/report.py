#!/usr/bin/env python3
"""Cross-build report for the Cortex-M4F images (``make cross`` / ``make cross-report``).

Prints flash/RAM per object (arm-none-eabi-size), stack per function
(-fstack-usage) with the worst call chain of the servo entry points (static
call graph from the disassembly), bytes per joint servo for each scheme, and
checks: no double-precision helper or instruction in the image, and the
budgets below.  Writes build/cross/report.json.  Exit status 1 when a budget
or a check fails.  Standard library only.
"""
from __future__ import annotations

import glob
import json
import os
import re
import subprocess
import sys

# Budgets (docs/porting.md).  Measured values are well inside; the margins
# leave room for the adaptive models of issue 5.
BUDGET = {
    "core_flash": 16 * 1024,          # .text+.rodata of all csrc/ objects [bytes]
    "fw_flash": 32 * 1024,            # whole firmware image [bytes]
    "fw_ram_static": 64 * 1024,       # .data + .bss without the stack region [bytes]
    "servo_ram_scheme": 768,          # a scheme 1/2/3 servo: ijc_servo_t without the adaptive block [bytes]
    "servo_ram": 4096,                # sizeof(ijc_servo_t) as compiled (adaptive block included) [bytes]
    "scheme3_live_state": 128,        # evolving state of a scheme-3 servo [bytes]
    "stack_servo_step": 3072,         # worst-case stack of ijc_servo_step, adaptive path included [bytes]
    "stack_servo_init": 512,          # worst-case stack of ijc_servo_init [bytes]
}
P = os.environ.get("ARM_PREFIX", "arm-none-eabi-")


def run(*cmd: str) -> str:
    return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout


def sizes(objs: list[str]) -> list[tuple[str, int, int, int]]:
    rows = []
    for line in run(P + "size", *objs).splitlines()[1:]:
        f = line.split()
        rows.append((f[5], int(f[0]), int(f[1]), int(f[2])))
    return rows


def stack_usage(xdir: str) -> dict[str, tuple[int, str]]:
    su: dict[str, tuple[int, str]] = {}
    for path in glob.glob(os.path.join(xdir, "**", "*.su"), recursive=True):
        for line in open(path, encoding="utf-8"):
            loc, n, kind = line.rstrip("\n").split("\t")
            su[loc.rsplit(":", 1)[-1]] = (int(n), kind)
    return su


def call_graph(elf: str) -> dict[str, set[str]]:
    g: dict[str, set[str]] = {}
    cur = None
    for line in run(P + "objdump", "-d", "--no-show-raw-insn", elf).splitlines():
        m = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if m:
            cur = m.group(1)
            g.setdefault(cur, set())
            continue
        m = re.search(r"\b(bl|b\.w|b)\s+[0-9a-f]+ <([^>+]+)>", line)
        if cur and m and m.group(2) != cur:
            g[cur].add(m.group(2))
    return g


def worst_stack(fn: str, g: dict[str, set[str]], su: dict[str, tuple[int, str]], seen=()) -> tuple[int, list[str]]:
    own = su.get(fn, (0, "?"))[0]
    best, path = 0, []
    for c in g.get(fn, ()):
        if c in seen or c == fn:
            continue
        s, p = worst_stack(c, g, su, seen + (fn,))
        if s > best:
            best, path = s, p
    return own + best, [fn] + path


def double_check(elf: str) -> list[str]:
    bad = []
    syms = run(P + "nm", elf)
    for name in re.findall(r"\b(__aeabi_d\w+|__aeabi_[fil]2d|__aeabi_d2\w+|__\w+df\d?)\b", syms):
        bad.append(f"double-precision helper {name}")
    dis = run(P + "objdump", "-d", elf)
    n64 = len(re.findall(r"\bv\w+\.f64\b", dis))
    if n64:
        bad.append(f"{n64} double-precision VFP instructions")
    return bad


def main() -> int:
    xdir = sys.argv[1] if len(sys.argv) > 1 else "build/cross"
    core = sorted(glob.glob(os.path.join(xdir, "core", "*.o")))
    fw = sorted(glob.glob(os.path.join(xdir, "fw", "*.o")))
    elfs = [os.path.join(xdir, f"fw_{t}.elf") for t in ("semihost", "uart")]
    ok = True
    rep: dict = {"budget": BUDGET}

    print("== flash / RAM per object (arm-none-eabi-size; text = code + rodata) ==")
    print(f"  {'object':34s} {'text':>7s} {'data':>6s} {'bss':>6s}")
    core_text = 0
    for name, t, d, b in sizes(core + fw):
        print(f"  {os.path.relpath(name, xdir):34s} {t:7d} {d:6d} {b:6d}")
        if "/core/" in name:
            core_text += t + d
    print(f"  {'csrc/ total (all functions)':34s} {core_text:7d}")
    rep["core_flash"] = core_text
    for name, t, d, b in sizes(elfs):
        stack = int(run(P + "nm", name).split("__stack_top")[0].split()[-2], 16) - \
            int(run(P + "nm", name).split("__stack_limit")[0].split()[-2], 16)
        print(f"  image {os.path.basename(name):28s} flash {t + d:6d}  RAM {d + b:6d} "
              f"(of which stack region {stack}, static {d + b - stack})")
        rep.setdefault("images", {})[os.path.basename(name)] = dict(flash=t + d, ram=d + b, stack_region=stack,
                                                                   ram_static=d + b - stack)
    img = rep["images"]["fw_semihost.elf"]
    print("  (the image links only what is reached: --gc-sections; static RAM is mostly the"
          " servo array and the frame buffers)")

    su = stack_usage(xdir)
    g = call_graph(elfs[0])
    print("\n== stack per function (-fstack-usage, bytes) ==")
    core_funcs = sorted((k, v) for k, v in su.items() if k.startswith("ijc_"))
    for k, (n, kind) in core_funcs:
        print(f"  {k:28s} {n:5d}  {kind}")
    rep["stack"] = {k: v[0] for k, v in su.items()}
    for entry in ("ijc_servo_step", "ijc_servo_init", "main"):
        s, path = worst_stack(entry, g, su)
        print(f"  worst chain from {entry}: {s} bytes  ({' > '.join(path)})")
        rep[f"stack_chain_{entry}"] = s

    szs = {}
    for line in run(P + "nm", "-S", os.path.join(xdir, "sizes.o")).splitlines():
        f = line.split()
        if len(f) == 4 and f[3].startswith("sz_"):
            szs[f[3][3:]] = int(f[1], 16)
    rep["sizeof"] = szs
    print("\n== bytes per joint servo on the target (real_t = float) ==")
    print(f"  ijc_servo_t (config copy + coefficients + state), every scheme: {szs['ijc_servo_t']}")
    print(f"    of which config copy ijc_servo_cfg_t {szs['ijc_servo_cfg_t']}, "
          f"state ijc_servo_state_t {szs['ijc_servo_state_t']}")
    print(f"    sub-blocks: ijc_pi_t {szs['ijc_pi_t']}, ijc_sat_t {szs['ijc_sat_t']} (x3), "
          f"ijc_svf_t {szs['ijc_svf_t']}; enum {szs['enum_ijc_scheme_t']} B, bool {szs['bool_t']} B")
    print(f"  per-joint I/O in the firmware: in {szs['ijc_servo_in_t']} + out {szs['ijc_servo_out_t']}"
          f" + status 4 + model hook {szs['fw_model_t']}")
    print(f"  {'scheme':10s} {'RAM/servo':>9s} {'evolving state':>15s}")
    for sc, live in (("scheme1/pi", "live_scheme1"), ("scheme2/pid", "live_scheme2"),
                     ("scheme3/pidd2", "live_scheme3")):
        print(f"  {sc:14s} {szs['ijc_servo_t']:5d} {szs[live]:15d}")
    print("  adaptive models: not in this report yet (issue 5; the CONFIG model hook is id 0 = none)")

    print("\n== checks ==")
    for e in elfs:
        bad = double_check(e)
        print(f"  {os.path.basename(e)}: " + ("no double-precision arithmetic" if not bad else "; ".join(bad)))
        ok &= not bad
    measured = {
        "core_flash": core_text, "fw_flash": img["flash"], "fw_ram_static": img["ram_static"],
        "servo_ram_scheme": szs["servo_without_adapt"],
        "servo_ram": szs["ijc_servo_t"], "scheme3_live_state": szs["live_scheme3"],
        "stack_servo_step": rep["stack_chain_ijc_servo_step"],
        "stack_servo_init": rep["stack_chain_ijc_servo_init"],
    }
    rep["measured"] = measured
    for k, lim in BUDGET.items():
        good = measured[k] <= lim
        ok &= good
        print(f"  {k:20s} {measured[k]:7d} <= {lim:7d}  {'ok' if good else 'OVER BUDGET'}")
    rep["ok"] = bool(ok)
    with open(os.path.join(xdir, "report.json"), "w", encoding="utf-8") as fh:
        json.dump(rep, fh, indent=1)
    print(f"\ncross report: {'all within budget' if ok else 'FAILED'} ({os.path.join(xdir, 'report.json')})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
