"""``ijc-rt adaptive-report``: the thesis experiments with adaptive controls."""
from __future__ import annotations

import argparse

from ._user import add_report_options, write_report


def cmd(a: argparse.Namespace) -> int:
    """Run ``ijc-rt adaptive-report`` with the parsed arguments ``a``; return the exit status."""
    from ..studies.adaptive_report import run_report

    return write_report(a, "adaptive-report", lambda: run_report(a.out, plots=not a.no_plots, quick=a.quick))


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``ijc-rt adaptive-report``."""
    ar = sub.add_parser("adaptive-report", help="thesis experiments with adaptive controls 1/2/3 vs fixed gains")
    add_report_options(ar, "out/adaptive", "no report on stdout, no warnings")
    ar.add_argument("--quick", action="store_true", help="claims and verdicts only, no sensitivity studies")
    ar.set_defaults(func=cmd)
