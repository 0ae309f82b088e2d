"""``ijc-rt tune LOG --scenario S --joint J``: identify -> design -> check -> export-c in one command."""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
from pathlib import Path

from ._common import jsonable
from ._user import UserError, output_file
from .design import number
from .identify import add_log_options, load_log


def cmd(a: argparse.Namespace) -> int:
    """Run ``ijc-rt tune``; exit 1 when the tuned joint fails the discrete check."""
    from .. import scenario as S
    from ..export.c_header import JointExport, joints_of, render
    from ..ident.model import IdentificationError
    from ..ident.report import identify
    from ..ident.tune import tune

    out = output_file(a.output, "-o") if a.output != "-" else "-"
    s = S.load(S.resolve(a.scenario), variant=a.variant)
    if s.plant.type != "rigid" or s.controller.type != "decentralized":
        raise UserError(f"--scenario {a.scenario}: tune needs a rigid-arm scenario with decentralized servos")
    if not 1 <= a.joint <= 3:
        raise UserError(f"--joint {a.joint}: joints are 1..3")
    log = load_log(a)
    try:
        r = identify(log, holdout=a.holdout, coulomb=a.coulomb)
        t = tune(s, a.joint - 1, r["fit"], scheme=a.scheme, zeta=a.zeta, omega_n=a.omega_n)
    except (IdentificationError, ValueError) as exc:
        raise UserError(str(exc)) from None
    joints = joints_of(s)
    joints[t.joint] = JointExport(t.joint + 1, t.config, t.gains, t.verdict, t.s_poles, t.k_m, t.T_m)
    digest = hashlib.sha256(Path(a.log).read_bytes()).hexdigest()
    notes = (f"joint {t.joint + 1} tuned by ijc-rt tune from log {os.path.basename(a.log)} (sha256 {digest}):",
             f"  identified k_m = {t.k_m:.6g} rad/(V s), T_m = {t.T_m:.6g} s; {t.scheme}, zeta {t.zeta:g}, "
             f"omega_n {t.omega_n:.4g} rad/s ({t.chosen_because})")
    text = render(s, joints, forced=not t.verdict.ok, notes=notes)
    why = {"identified": {k: v for k, v in r["parameters"].items()}, "fit_percent": r["fit_percent"],
           "scheme": t.scheme, "zeta": t.zeta, "omega_n": t.omega_n, "omega_n_max": t.omega_max,
           "omega_n_because": t.chosen_because, "gains": t.gains.as_dict() if t.gains is not None else None,
           "check": {"ok": t.verdict.ok, "message": t.verdict.message}, "warnings": r["warnings"],
           "header": out}
    if not t.verdict.ok and not a.force:
        print(f"ijc-rt: tune: the discrete check failed for joint {t.joint + 1}: {t.verdict.message}",
              file=sys.stderr)
        return 1
    if out == "-":
        sys.stdout.write(text)
    else:
        Path(out).write_text(text, encoding="ascii")
    if a.json:
        print(json.dumps(jsonable(why), indent=2), file=sys.stderr if out == "-" else sys.stdout)
    else:
        msg = sys.stderr if out == "-" else sys.stdout
        p = r["parameters"]
        print(f"identified: k_m = {p['k_m']['value']:.6g} rad/(V s) [{p['k_m']['interval95'][0]:.6g}, "
              f"{p['k_m']['interval95'][1]:.6g}], T_m = {p['T_m']['value']:.6g} s [{p['T_m']['interval95'][0]:.6g}, "
              f"{p['T_m']['interval95'][1]:.6g}], held-out fit {r['fit_percent']:.1f} %", file=msg)
        print(f"design: {t.scheme}, zeta {t.zeta:g} (the scenario's unless --zeta), omega_n {t.omega_n:.4g} rad/s: "
              f"{t.chosen_because}; largest passing {t.omega_max:.4g} rad/s", file=msg)
        print(f"check: {t.verdict.message}", file=msg)
        if out != "-":
            print(f"wrote {out}", file=msg)
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``ijc-rt tune``."""
    p = sub.add_parser("tune", help="identify a joint from a log, design its servo, check it, export-c",
                       description="identify (as ijc-rt identify) -> design on the identified drive (omega_n "
                                   "the largest that passes the sampled-data check with the scenario's least "
                                   "damping, or --omega-n) -> check -> the firmware header (as ijc-rt export-c, "
                                   "the other joints as the scenario designs them). Exit 1 when the check "
                                   "fails. Walk-through: docs/tuning.md.")
    add_log_options(p)
    p.add_argument("--scenario", required=True, help="period, sensors, limits and design rules (file or shipped name)")
    p.add_argument("--variant", metavar="NAME")
    p.add_argument("--joint", type=int, required=True, help="the joint the log is of, from 1")
    p.add_argument("--scheme", choices=("scheme1", "scheme2", "scheme3"))
    p.add_argument("--zeta", type=number(0, 100))
    p.add_argument("--omega-n", type=number(0, 1e4), help="natural frequency [rad/s] (default: the largest passing)")
    p.add_argument("--force", action="store_true", help="export even when the check fails")
    p.add_argument("-o", "--output", required=True, metavar="FILE.h", help="the header (- for stdout)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd)
