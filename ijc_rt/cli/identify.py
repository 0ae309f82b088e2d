"""``ijc-rt identify LOG``: the drive model of one joint from a log (docs/tuning.md)."""
from __future__ import annotations

import argparse
import json
import sys

from ._common import jsonable
from ._user import UserError
from .design import number


def _motor(text: str | None) -> object:
    from ..ident.report import MotorData
    if text is None:
        return None
    parts = text.split(",")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise UserError(f"--motor {text!r}: expected R_a,K_t,K_B[,G_v] as numbers") from None
    if len(vals) not in (3, 4) or not all(v > 0 and v < 1e9 for v in vals):
        raise UserError(f"--motor {text!r}: expected 3 or 4 positive finite numbers R_a,K_t,K_B[,G_v]")
    return MotorData(*vals)


def load_log(a: argparse.Namespace) -> object:
    """The checked log of ``a.log`` (``--cpr``, ``--u-max``), a :class:`UserError` for a bad one."""
    from ..ident.logs import LogError, load
    try:
        return load(a.log, cpr=a.cpr, u_max=a.u_max)
    except LogError as exc:
        raise UserError(str(exc)) from None


def cmd(a: argparse.Namespace) -> int:
    """Run ``ijc-rt identify``; exit 1 when the data do not excite the model."""
    from ..ident.model import IdentificationError
    from ..ident.report import format_report, identify, plot

    if a.plot is not None and (not a.plot.strip() or not a.plot.lower().endswith((".png", ".pdf", ".svg"))):
        raise UserError(f"--plot {a.plot!r}: give a file name ending in .png, .pdf or .svg")
    log = load_log(a)
    try:
        r = identify(log, holdout=a.holdout, coulomb=a.coulomb, motor=_motor(a.motor))
    except IdentificationError as exc:
        raise UserError(f"{a.log}: {exc}") from None
    if a.json:
        out = {k: v for k, v in r.items() if k not in ("fit", "validation")}
        print(json.dumps(jsonable(out), indent=2))
    else:
        print(format_report(r))
    if a.plot:
        plot(r, a.plot)
        print(f"plot written to {a.plot}", file=sys.stderr)
    return 1 if r["warnings"] else 0


def add_log_options(p: argparse.ArgumentParser) -> None:
    """The options that say how to read a log (shared with ``tune``)."""
    p.add_argument("log", help="CSV or Parquet log: columns t [s], u [V], q [rad or counts], optional v [rad/s]")
    p.add_argument("--cpr", type=number(0, 1e12), help="q is in encoder counts: counts per motor revolution")
    p.add_argument("--u-max", type=number(0, 1e6), help="the amplifier's voltage limit [V]: samples at it are "
                                                         "refused as saturated")
    p.add_argument("--holdout", type=number(0.05, 0.6, lo_open=False), default=0.3,
                   help="fraction of the log held out to judge the model, [0.05, 0.6] (default 0.3)")
    p.add_argument("--coulomb", action="store_true", help="also estimate a Coulomb term u_c sign(velocity)")


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``ijc-rt identify``."""
    p = sub.add_parser("identify", help="identify a joint drive (k_m, T_m, offset) from a log",
                       description="Fit the ZOH model of k_m/(s(1+sT_m)) plus a constant offset to a "
                                   "fixed-rate log by output-error least squares; 95 %% intervals, held-out "
                                   "fit and residual whiteness. Exit 1 when the log does not excite the "
                                   "model. Walk-through: docs/tuning.md.")
    add_log_options(p)
    p.add_argument("--motor", metavar="R_a,K_t,K_B[,G_v]",
                   help="datasheet constants: also report the inertia and viscous friction")
    p.add_argument("--plot", metavar="FILE.png", help="measured vs predicted held-out data")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd)
