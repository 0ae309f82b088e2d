"""``ijc-rt excite``: an excitation experiment for one joint, as a CSV to play on the hardware,
or played against the simulated plant (``--run``) with the log written as the hardware would."""
from __future__ import annotations

import argparse
import sys

import numpy as np

from ._user import UserError, output_file
from .design import number


def periods(duration: float, T: float) -> int:
    """``duration`` [s] as a whole number of periods ``T`` (refused when it is not one)."""
    n = round(duration / T)
    if n < 1 or abs(n * T - duration) > 1e-9 * max(duration, T):
        raise UserError(f"--duration {duration:g} s is not a whole number of periods T = {T:g} s")
    return int(n)


def cmd(a: argparse.Namespace) -> int:
    """Run ``ijc-rt excite``."""
    from ..ident.excite import play, signal
    from ..ident.logs import write_csv

    out = output_file(a.output, "-o")
    s = None
    T = a.T
    if a.run is not None:
        from .. import scenario as S
        s = S.load(S.resolve(a.run), variant=a.variant)
        T = s.T
        if not 1 <= a.joint <= S.N_JOINTS:
            raise UserError(f"--joint {a.joint}: the joints are 1..{S.N_JOINTS}")
    n = periods(a.duration, T)
    if n > 10_000_000:
        raise UserError(f"--duration {a.duration:g} s is {n} periods: more than 1e7; split the experiment")
    amp = a.amplitude
    u_max = a.u_max
    if s is not None and u_max is None:
        u_max = float(np.broadcast_to(np.asarray(s.drives.v_supply, float), (3,))[a.joint - 1])
    if u_max is not None and amp >= u_max:
        raise UserError(f"--amplitude {amp:g} V is not below the voltage limit {u_max:g} V")
    if a.kind == "relay":
        return _relay(a, s, n, out, u_max)
    try:
        sig = signal(a.kind, n, T, amp, bit=a.bit, hold=a.hold)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    head = [f"ijc-rt excite --kind {a.kind} --amplitude {amp:g} V, T = {T:g} s, {n} periods"]
    if s is None:
        t = np.arange(n) * T
        with open(out, "w", encoding="utf-8") as fh:
            fh.write(f"# {head[0]}: play u [V] on the joint, one row per period\n")
            fh.write("t,u\n")
            for ti, ui in zip(t, sig):
                fh.write(f"{ti:.6f},{ui!r}\n")
        print(f"wrote {out}: {n} periods of {a.kind} excitation", file=sys.stderr)
        return 0
    try:
        pl = play(s, a.joint - 1, sig, a.mode)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    stroke = float(np.asarray(s.arm.qlim)[a.joint - 1][1] - np.asarray(s.arm.qlim)[a.joint - 1][0]) \
        if getattr(s.arm, "qlim", None) is not None else float("inf")
    if pl.stroke_used > 0.25 * stroke:
        print(f"warning: the joint moved {pl.stroke_used:.3g} from its hold pose, over a quarter of its stroke "
              f"{stroke:.3g}: lower --amplitude", file=sys.stderr)
    q = pl.q
    if a.counts:
        cpr = float(np.broadcast_to(np.asarray(s.sensors.encoder_cpr, float), (3,))[a.joint - 1])
        q = np.round(q * cpr / (2 * np.pi))
        head.append(f"q in encoder counts, cpr {cpr:g}")
    head.append(f"played on {a.run} joint {a.joint} ({a.mode} loop), other joints held at the start pose; "
                f"link inertia at the hold pose b_jj = {pl.link_inertia:.6g}")
    write_csv(out, pl.t, pl.u, q, pl.v, tuple(head))
    print(f"wrote {out}: {n} periods, joint {a.joint} moved up to {pl.stroke_used:.3g} from its hold pose",
          file=sys.stderr)
    return 0


def _relay(a: argparse.Namespace, s: object, n: int, out: str, u_max: float | None) -> int:
    """``--kind relay``: the C relay block on the joint (needs --run); exit 1 when it aborts."""
    from ..core.errors import IjcConfigError
    from ..core.relay import RelayConfig, RelayFlag
    from ..ident.logs import write_csv
    from ..ident.relay import run_relay

    if s is None:
        raise UserError("--kind relay runs the relay block in the loop: give --run SCENARIO (on hardware, "
                        "run ijc_relay_* in the firmware and log t,u,q)")
    try:
        cfg = RelayConfig(d=a.amplitude, u_max=u_max if u_max is not None else 10 * a.amplitude, hyst=a.hyst,
                          e_max=a.e_max, n_cycles=a.cycles, max_steps=n)
        r = run_relay(s, a.joint - 1, cfg)
    except IjcConfigError as exc:
        raise UserError(f"relay: {exc}") from None
    head = (f"ijc-rt excite --kind relay: d = {a.amplitude:g} V, hysteresis {a.hyst:g} rad, on {a.run} joint "
            f"{a.joint}, other joints held; flags {r.flags!r}",
            f"relay result: period {r.period:.6g} s, amplitude {r.amplitude:.6g} rad, K_u {r.K_u:.6g} V/rad")
    write_csv(out, r.t, r.u, r.q, None, head)
    if r.flags & RelayFlag.DONE:
        print(f"relay: {r.cycles} cycles; limit cycle period {r.period:.5g} s, amplitude {r.amplitude:.5g} rad "
              f"(motor side); ultimate gain K_u {r.K_u:.5g} V/rad; log written to {out}", file=sys.stderr)
        return 0
    why = ("|e| exceeded --e-max" if r.flags & RelayFlag.ABORT_LIMIT else
           "no steady cycle within --duration" if r.flags & RelayFlag.ABORT_TIME or r.flags & RelayFlag.RUNNING
           else "a non-finite error")
    print(f"relay: aborted ({why}; flags {r.flags!r}) after {r.cycles} cycles; log written to {out}",
          file=sys.stderr)
    return 1


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``ijc-rt excite``."""
    p = sub.add_parser("excite", help="write an excitation experiment (PRBS/chirp/steps), or play it on the "
                                      "simulated plant",
                       description="Without --run: a CSV t,u to play on the hardware. With --run SCENARIO "
                                   "--joint J: played on the simulated plant, other joints held by their "
                                   "servos; the log (t,u,q,v) is written in the format ijc-rt identify reads. "
                                   "Walk-through: docs/tuning.md.")
    p.add_argument("--kind", choices=("prbs", "chirp", "steps", "relay"), default="prbs",
                   help="relay: the C relay block (ijc_relay_*) drives the joint (needs --run)")
    p.add_argument("--amplitude", type=number(0, 1e4), required=True, help="peak voltage [V]")
    p.add_argument("--duration", type=number(0, 1e7), default=20.0, help="experiment length [s] (default 20)")
    p.add_argument("--T", type=number(0, 1), default=0.01, help="period [s] without --run (default 0.01)")
    p.add_argument("--bit", type=int, default=3, help="PRBS: periods per bit (default 3)")
    p.add_argument("--hold", type=int, default=100, help="steps: periods per level (default 100)")
    p.add_argument("--u-max", type=number(0, 1e6), help="voltage limit [V] (default with --run: the supply)")
    p.add_argument("--run", metavar="SCENARIO", help="play it on this scenario's simulated plant")
    p.add_argument("--variant", metavar="NAME")
    p.add_argument("--joint", type=int, default=1, help="joint to excite, from 1 (default 1)")
    p.add_argument("--mode", choices=("closed", "open"), default="closed",
                   help="closed: added to the joint's servo command (default); open: instead of it")
    p.add_argument("--hyst", type=number(0, 1e6, lo_open=False), default=5.0,
                   help="relay: hysteresis on the position error [motor rad] (default 5)")
    p.add_argument("--e-max", type=number(0, 1e9), default=200.0,
                   help="relay: abort when |error| exceeds this [motor rad] (default 200)")
    p.add_argument("--cycles", type=int, default=4, help="relay: steady cycles to average (default 4)")
    p.add_argument("--counts", action="store_true", help="write q in encoder counts (identify --cpr)")
    p.add_argument("-o", "--output", required=True, metavar="FILE.csv")
    p.set_defaults(func=cmd)
