"""Command line: ``ijc-rt`` (also ``python -m ijc_rt``).

One module per subcommand; each has ``add_parser(sub)`` registering its parser and a ``cmd(args)``
returning the exit status (:data:`EXIT_CODES`).  :func:`main` is the user boundary: no traceback
reaches the user (one ``ijc-rt: error: ...`` line), warnings are one clean line each.
"""
from __future__ import annotations

import argparse
import os
import sys
import warnings
from typing import Sequence

from . import adaptive_report, compare, demo, design, excite, export_c, identify, run, scenarios, sweep, tune
from ._user import EXTRAS, MissingExtra, UserError, WarningLog

#: the subcommand modules, in the order ``ijc-rt --help`` lists them
COMMANDS = (scenarios, run, demo, compare, adaptive_report, design, sweep, export_c, excite, identify, tune)

#: exit status -> meaning (``ijc-rt --help`` and the README list them)
EXIT_CODES = {
    0: "ok",
    1: "a check failed (design: the sampled-data check)",
    2: "bad input: a scenario key or option out of its domain, a missing file, a missing optional package",
    3: "the run completed but a servo latched a fault (the summary names joint, time and fault bits)",
    4: "internal error (rerun with IJC_RT_DEBUG=1 for the traceback)",
}


def _epilog() -> str:
    return "exit status:\n" + "\n".join(f"  {k}  {v}" for k, v in EXIT_CODES.items())


def build_parser() -> argparse.ArgumentParser:
    """The ``ijc-rt`` argument parser with every subcommand of :data:`COMMANDS`."""
    from .. import __version__

    p = argparse.ArgumentParser(prog="ijc-rt", description="independent-joint-control runtime",
                                epilog=_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"ijc-rt {__version__}")
    sub = p.add_subparsers(dest="cmd", required=True, metavar="COMMAND")
    for mod in COMMANDS:
        mod.add_parser(sub)
    return p


def _error(msg: str) -> None:
    print(f"ijc-rt: error: {' '.join(str(msg).split())}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``ijc-rt`` with ``argv`` (default ``sys.argv[1:]``); return the exit status
    (:data:`EXIT_CODES`).  ``IJC_RT_DEBUG=1`` lets internal errors raise with their traceback."""
    from ..core.errors import IjcConfigError

    p = build_parser()
    a = p.parse_args(argv)
    debug = os.environ.get("IJC_RT_DEBUG", "") not in ("", "0")
    wlog = WarningLog(quiet=bool(getattr(a, "quiet", False)))
    a.warning_log = wlog
    with warnings.catch_warnings():
        wlog.install()
        try:
            return int(a.func(a))
        except MissingExtra as exc:
            _error(str(exc))
            return 2
        except ModuleNotFoundError as exc:
            top = (exc.name or "").split(".")[0]
            if top in EXTRAS:
                _error(str(MissingExtra(top)))
                return 2
            if debug:
                raise
            _error(f"internal error: {exc}; rerun with IJC_RT_DEBUG=1 for the traceback")
            return 4
        except (UserError, IjcConfigError, ValueError, OSError, OverflowError) as exc:
            if debug:
                raise
            _error(str(exc))
            return 2
        except KeyboardInterrupt:
            print("ijc-rt: interrupted", file=sys.stderr)
            return 130
        except Exception as exc:  # the user boundary: one line, never a traceback
            if debug:
                raise
            from ..pil.errors import PilUnavailable

            if isinstance(exc, PilUnavailable):
                _error(str(exc))
                return 2
            _error(f"internal error: {type(exc).__name__}: {exc}; rerun with IJC_RT_DEBUG=1 for the traceback")
            return 4
