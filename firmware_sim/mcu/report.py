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

# Budgets (docs/porting.md, where `make cross-docs` prints the measured margin of each).
BUDGET = {
    "core_flash": 20 * 1024,          # .text+.rodata of all csrc/ objects [bytes] (issue 11: the
                                      # derived-coefficient validation and the inlined step)
    "relay_flash": 2 * 1024,          # .text+.rodata of csrc/ijc_relay.o, the optional autotune block
                                      # (not in core_flash: a servo firmware links it only to tune) [bytes]
    "host_flash": 1024,               # .text+.rodata of csrc/ijc_host.o, the host batch / analysis loops
                                      # (not in core_flash: a firmware steps each unit once a period) [bytes]
    "fw_flash": 32 * 1024,            # whole firmware image [bytes]
    "fw_ram_static": 64 * 1024,       # .data + .bss without the stack region [bytes]
    "servo_ram_scheme": 256,          # a fixed-gain servo: sizeof(ijc_servo_t) (no RLS memory) [bytes]
    "adapt_ram": 1280,                # sizeof(ijc_adapt_t), IJC_RLS_MAX = 12 [bytes]
    "servo_ram_adaptive": 1300,       # an adaptive servo: ijc_servo_t + its attached ijc_adapt_t [bytes]
    "scheme3_live_state": 128,        # evolving state of a scheme-3 servo [bytes]
    "stack_servo_step": 2304,         # worst-case stack of ijc_servo_step (the adaptive path) [bytes]
    "stack_servo_init": 512,          # worst-case stack of ijc_servo_init [bytes]
}
# Instruction budgets per ijc_servo_step (max over the counted smoke run of
# `python -m ijc_rt.pil --smoke`, build/cross/icounts.json; checked when present)
# and the CPU load of the heaviest servo kind at 168 MHz, 6 joints, 100 Hz.
INSN_BUDGET = {
    "insn_scheme_max": 300,           # fixed schemes 1/2/3 and the equivalent regulators (run base)
    "insn_scheme_full_max": 350,      # the same with ZOH filter, limits, rate limits, feedforward (run zoh)
    "insn_adapt_m1_max": 7500,        # adaptive model 1, N = 3 (11 parameters), worst step
    "insn_adapt_m2_max": 1400,        # adaptive model 2 (3 parameters), worst step
    "insn_adapt_m3_max": 3500,        # adaptive model 3, N = 3 (7 parameters), worst step
    "insn_adapt_m1_mean": 4200,       # mean per step (issue-21 target, U-D update in float)
    "insn_adapt_m2_mean": 1050,       # mean per step (issue-21 target)
    "insn_adapt_m3_mean": 2400,       # mean per step (issue-21 target)
    "insn_relay_max": 200,            # ijc_relay_step (autotune block), worst step of the counted run
    "load_pct_x100": 500,             # heaviest kind, 6 joints at 100 Hz, 168 MHz [0.01 %] (5 %)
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
    rep: dict = {"budget": dict(BUDGET)}

    print("== flash / RAM per object (arm-none-eabi-size; text = code + rodata) ==")
    print(f"  {'object':34s} {'text':>7s} {'data':>6s} {'bss':>6s}")
    core_text = 0
    relay_text = 0
    host_text = 0
    for name, t, d, b in sizes(core + fw):
        print(f"  {os.path.relpath(name, xdir):34s} {t:7d} {d:6d} {b:6d}")
        if name.endswith(os.path.join("core", "ijc_relay.o")):
            relay_text = t + d
        elif name.endswith(os.path.join("core", "ijc_host.o")):
            host_text = t + d
        elif "/core/" in name:
            core_text += t + d
    print(f"  {'csrc/ total (all functions, without the relay block and the host loops)':34s} {core_text:7d}")
    print(f"  {'csrc/ijc_relay.o (autotune, optional)':34s} {relay_text:7d}")
    print(f"  {'csrc/ijc_host.o (host batch / analysis loops)':34s} {host_text:7d}")
    print(f"  {'csrc/ every object':34s} {core_text + relay_text + host_text:7d}")
    rep["relay_flash"] = relay_text
    rep["host_flash"] = host_text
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
    for entry in ("ijc_servo_step", "ijc_adapt_output", "ijc_rls_apply", "ijc_servo_init", "main"):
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
    print(f"  ijc_servo_t (state + kept parameters + coefficients), every scheme: {szs['ijc_servo_t']}")
    print(f"    state ijc_servo_state_t {szs['ijc_servo_state_t']}, parameters ijc_servo_params_t "
          f"{szs['ijc_servo_params_t']}, 3 limiters ijc_lim_t {szs['ijc_lim_t']} each, filter matrices "
          f"{szs['svf_matrices']}, 12 gains {szs['gains']}, ok + adaptive pointer {szs['tail']} "
          f"(the config itself, ijc_servo_cfg_t {szs['ijc_servo_cfg_t']}, is not kept)")
    print(f"    enum {szs['enum_ijc_scheme_t']} B, bool {szs['bool_t']} B")
    print(f"  per-joint I/O in the firmware: in {szs['ijc_servo_in_t']} + out {szs['ijc_servo_out_t']}"
          f" + status 4 (IJC_SERVO_IN_N / IJC_SERVO_OUT_N real_t)")
    print(f"  ijc_adapt_t (IJC_RLS_MAX = {szs['rls_max']}): {szs['ijc_adapt_t']}  = kept config ijc_adapt_kept_t {szs['ijc_adapt_kept_t']}"
          f" + ijc_rls_t {szs['ijc_rls_t']} (its state {szs['ijc_rls_state_t']}) + ijc_adapt_state_t "
          f"{szs['ijc_adapt_state_t']} + scalars")
    if "ijc_vsa_t" in szs:      # the VSA command block (vsa_fw.c holds FW_VSA_MAX of them)
        vsa_text = sum(t for name, t, _, _ in sizes([o for o in core if o.endswith("ijc_vsa.o")]))
        print(f"  VSA command block ijc_vsa_t: {szs['ijc_vsa_t']} B per VSA joint (+ its two servos); "
              f"ijc_vsa.o .text {vsa_text} B")
        rep["vsa_block"] = {"sizeof_ijc_vsa_t": szs["ijc_vsa_t"], "text": vsa_text}
    # the same structs compiled with the RLS storage sized to one model (sizes_rls<n>.o)
    rls = {}
    for n in (3, 7, 11):
        path = os.path.join(xdir, f"sizes_rls{n}.o")
        if os.path.exists(path):
            d = {}
            for line in run(P + "nm", "-S", path).splitlines():
                f = line.split()
                if len(f) == 4 and f[3].startswith("sz_"):
                    d[f[3][3:]] = int(f[1], 16)
            rls[n] = d
    rep["sizeof_rls"] = {str(k): v for k, v in rls.items()}
    sv = szs["ijc_servo_t"]
    print(f"  {'servo kind':26s} {'RAM/servo':>9s} {'evolving state':>15s}   "
          f"{'sized build (-DIJC_RLS_MAX = n params)':s}")
    rows = []
    for sc, live in (("scheme1/pi", "live_scheme1"), ("scheme2/pid", "live_scheme2"),
                     ("scheme3/pidd2", "live_scheme3")):
        print(f"  {sc:26s} {sv:9d} {szs[live]:15d}")
        rows.append((sc, sv, szs[live]))
    for m, npar, lab in ((1, 11, "adaptive model 1 (N = 3)"), (2, 3, "adaptive model 2"),
                         (3, 7, "adaptive model 3 (N = 3)")):
        tot = sv + szs["ijc_adapt_t"]
        extra = ""
        if npar in rls:
            extra = (f"   {sv + rls[npar]['ijc_adapt_t']} (servo {sv} + ijc_adapt_t {rls[npar]['ijc_adapt_t']}; "
                     f"state {rls[npar]['live_adaptive']}) with -DIJC_RLS_MAX={npar}")
        print(f"  {lab:26s} {tot:9d} {szs['live_adaptive']:15d}{extra}")
        rows.append((lab, tot, szs["live_adaptive"]))
    rep["servo_bytes"] = rows
    print(f"  (adaptive = ijc_servo_t {sv} + the attached ijc_adapt_t {szs['ijc_adapt_t']}; every model "
          f"takes the same IJC_RLS_MAX = {szs['rls_max']} storage, F is RLS_MAX^2 reals.  A model-2-only "
          f"build with -DIJC_RLS_MAX=3: {sv + rls.get(3, {}).get('ijc_adapt_t', 0)} B per adaptive servo.  "
          f"IJC_RLS_MAX must be the same for every unit and the host build.)")

    counts_path = os.path.join(xdir, "icounts.json")
    ic = json.load(open(counts_path, encoding="ascii")) if os.path.exists(counts_path) else None
    insn_measured: dict[str, int] = {}
    print("\n== instructions per ijc_servo_step (QEMU plugin, python -m ijc_rt.pil --smoke) ==")
    if ic is None:
        print("  not measured yet: run `make pil` (or python -m ijc_rt.pil --smoke --counts-only)")
    else:
        print(f"  {'run':9s} {'servo kind':10s} {'min':>6s} {'mean':>8s} {'max':>6s} {'init':>6s}  "
              f"{'load 6 j @100 Hz, 168 MHz (mean / max)':38s} bit-identical to host float")
        heavy = ("", 0.0, 0)
        for run_name in ("base", "zoh", "adaptive"):
            for lab, v in (ic.get(run_name) or {}).items():
                lm, lx = (v[k] * 6 * 100 / 168e6 * 100 for k in ("mean", "max"))
                print(f"  {run_name:9s} {lab:10s} {v['min']:6d} {v['mean']:8.1f} {v['max']:6d} "
                      f"{v['init'] or 0:6d}  {lm:6.3f} % / {lx:6.3f} %{'':22s}"
                      f"{'yes' if v['identical'] and v['max_ulp'] == 0 else 'NO, max ulp %d' % v['max_ulp']}")
                if lab.startswith("adapt"):
                    key = f"insn_adapt_m{lab[-1]}_max"
                    mk = f"insn_adapt_m{lab[-1]}_mean"
                    insn_measured[mk] = max(insn_measured.get(mk, 0), int(round(v["mean"])))
                else:
                    key = "insn_scheme_max" if run_name == "base" else "insn_scheme_full_max"
                insn_measured[key] = max(insn_measured.get(key, 0), v["max"])
                if v["max"] > heavy[2]:
                    heavy = (lab, v["mean"], v["max"])
        insn_measured["load_pct_x100"] = int(round(heavy[2] * 6 * 100 / 168e6 * 1e4))
        rl = ic.get("relay")
        if rl:
            print(f"  relay     ijc_relay_step {rl['min']:6d} {rl['mean']:8.1f} {rl['max']:6d}         "
                  f"bit-identical to host float: {'yes' if rl['identical'] else 'NO'}")
            insn_measured["insn_relay_max"] = int(rl["max"])
            ok &= bool(rl["identical"])
        print(f"  over {ic.get('steps')} steps per run; stack high-water of the firmware: schemes "
              f"{ic.get('base_stack')} B, adaptive {ic.get('adaptive_stack')} B")
        print(f"  heaviest: {heavy[0]} -- 6 joints at 100 Hz on a 168 MHz M4: "
              f"{heavy[1] * 600 / 168e6 * 100:.2f} % mean, {heavy[2] * 600 / 168e6 * 100:.2f} % worst step "
              f"(instructions, not cycles: x1.3-2 from flash; at 1 kHz x10)")
    rep["icounts"] = ic

    print("\n== checks ==")
    for e in elfs:
        bad = double_check(e)
        print(f"  {os.path.basename(e)}: " + ("no double-precision arithmetic" if not bad else "; ".join(bad)))
        ok &= not bad
    measured = {
        "core_flash": core_text, "relay_flash": relay_text, "host_flash": host_text, "fw_flash": img["flash"], "fw_ram_static": img["ram_static"],
        "servo_ram_scheme": szs["servo_without_adapt"], "adapt_ram": szs["ijc_adapt_t"],
        "servo_ram_adaptive": szs["ijc_servo_t"] + szs["ijc_adapt_t"],
        "scheme3_live_state": szs["live_scheme3"],
        "stack_servo_step": rep["stack_chain_ijc_servo_step"],
        "stack_servo_init": rep["stack_chain_ijc_servo_init"],
    }
    measured.update(insn_measured)
    budget = dict(BUDGET, **{k: v for k, v in INSN_BUDGET.items() if k in insn_measured})
    rep["budget"] = budget
    rep["measured"] = measured
    for k, lim in budget.items():
        good = measured[k] <= lim
        ok &= good
        print(f"  {k:20s} {measured[k]:7d} <= {lim:7d}  {'ok' if good else 'OVER BUDGET'}")
    for k in INSN_BUDGET:
        if k not in insn_measured:
            print(f"  {k:20s} not measured (no build/cross/icounts.json: run make pil)")
    rep["ok"] = bool(ok)
    with open(os.path.join(xdir, "report.json"), "w", encoding="utf-8") as fh:
        json.dump(rep, fh, indent=1)
    print(f"\ncross report: {'all within budget' if ok else 'FAILED'} ({os.path.join(xdir, 'report.json')})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
