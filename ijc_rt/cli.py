"""Command line: ``ijc-rt`` (also ``python -m ijc_rt``)."""
from __future__ import annotations

import argparse
import json
import sys
from typing import Sequence


def _cmd_demo(a: argparse.Namespace) -> int:
    from .demo import DemoSetup, format_table, plot_demo, run_demo

    s = DemoSetup(delay=a.delay, precision=a.precision)
    rows, log, names = run_demo(s)
    if a.json:
        print(json.dumps(rows, indent=2))
    else:
        print(f"single-joint demo (T = {s.T} s, encoder {s.encoder_cpr} cpr, 12-bit DAC +-10 V, "
              f"delay {'on' if s.delay else 'off'}, {s.precision})")
        print(format_table(rows))
    if a.plot:
        plot_demo(log, names, s, a.plot)
        print(f"plot written to {a.plot}", file=sys.stderr)
    return 0


def _cmd_run(a: argparse.Namespace) -> int:
    from firmware_sim import scenario as S

    sc = S.load(a.scenario)
    if a.precision:
        sc.controller["precision"] = a.precision
    target = a.target or sc.controller.get("target", "host")
    factory = None
    if target == "pil":
        from . import pil  # type: ignore[attr-defined]

        factory = pil.servo_factory
    res = S.run(sc, progress=not a.json and not a.quiet, servo_factory=factory)
    if a.json:
        out = {"scenario": sc.name, "source": sc.source, "duration_s": sc.duration, "T_s": sc.T,
               "target": target, "controller": {k: v for k, v in sc.controller.items()
                                                if isinstance(v, (str, list))},
               "joints": res.metrics, "gripper_max_err_m": res.cartesian_max_err}
        print(json.dumps(out, indent=2))
    else:
        print(S.format_metrics(res))
    if a.plot:
        S.plot(res, a.plot)
        print(f"plot written to {a.plot}", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ijc-rt", description="independent-joint-control runtime")
    sub = p.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("demo", help="single-joint demo of the three schemes and their equivalent regulators")
    d.add_argument("--plot", metavar="FILE.png")
    d.add_argument("--json", action="store_true", help="print the metrics as JSON")
    d.add_argument("--delay", action="store_true", help="one-sample computation delay")
    d.add_argument("--precision", choices=("double", "float"), default="double")
    d.set_defaults(func=_cmd_demo)
    r = sub.add_parser("run", help="run a scenario file (TOML) on the Stanford arm plant")
    r.add_argument("scenario", help="scenario file, e.g. firmware_sim/scenarios/default.toml")
    r.add_argument("--json", action="store_true", help="print the metrics as JSON")
    r.add_argument("--plot", metavar="FILE.png", help="plot joint errors, commands and saturation")
    r.add_argument("--target", choices=("host", "pil"), help="where the servo runs (default: the file's, else host)")
    r.add_argument("--precision", choices=("double", "float"), help="host build of the C core")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_run)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    p = build_parser()
    a = p.parse_args(argv)
    try:
        return int(a.func(a))
    except (ValueError, OSError) as exc:
        print(f"ijc-rt: error: {exc}", file=sys.stderr)
        return 2
