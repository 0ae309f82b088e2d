"""``ijc-rt compare``: the ten-controller comparison study."""
from __future__ import annotations

import argparse

from ._user import add_report_options, write_report


def cmd(a: argparse.Namespace) -> int:
    """Run ``ijc-rt compare`` with the parsed arguments ``a``; return the exit status."""
    from ..studies.compare import run_compare

    return write_report(a, "compare", lambda: run_compare(a.out, plots=not a.no_plots, progress=not a.quiet,
                                                          arm=not a.linear_only))


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``ijc-rt compare``."""
    c = sub.add_parser("compare", help="the ten-controller comparison study: Markdown report + plots")
    add_report_options(c, "out/compare", "no report on stdout, no progress, no warnings")
    c.add_argument("--linear-only", action="store_true", help="skip the Stanford-arm part")
    c.set_defaults(func=cmd)
