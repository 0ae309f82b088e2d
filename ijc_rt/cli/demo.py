"""``ijc-rt demo``: the single-joint demo."""
from __future__ import annotations

import argparse
import json
import sys

from ._common import jsonable

from ._user import plot_file


def cmd(a: argparse.Namespace) -> int:
    """Run ``ijc-rt demo`` with the parsed arguments ``a``; return the exit status."""
    from ..studies.demo import DemoSetup, format_table, plot_demo, run_demo

    if a.plot is not None:
        a.plot = plot_file(a.plot)

    s = DemoSetup(delay=a.delay, precision=a.precision)
    rows, log, names = run_demo(s)
    if a.json:
        print(json.dumps(jsonable(rows), indent=2, allow_nan=False))
    else:
        print(f"single-joint demo (T = {s.T} s, encoder {s.encoder_cpr} cpr, 12-bit DAC +-10 V, "
              f"delay {'on' if s.delay else 'off'}, {s.precision})")
        print(format_table(rows))
    if a.plot is not None:
        plot_demo(log, names, s, a.plot)
        print(f"plot written to {a.plot}", file=sys.stderr)
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``ijc-rt demo``."""
    d = sub.add_parser("demo", help="single-joint demo of the three schemes and their equivalent regulators")
    d.add_argument("--plot", metavar="FILE.png", help="plot the responses (parent folders are created)")
    d.add_argument("--quiet", action="store_true", help="no warnings on stderr")
    d.add_argument("--json", action="store_true", help="print the metrics as JSON")
    d.add_argument("--delay", action="store_true", help="one-sample computation delay")
    d.add_argument("--precision", choices=("double", "float"), default="double")
    d.set_defaults(func=cmd)
