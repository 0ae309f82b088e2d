"""``ijc-rt run``: one scenario file (a path or a shipped name)."""
from __future__ import annotations

import argparse
import json
import sys

from ._common import jsonable
from ._user import UserError, WarningLog, plot_file

#: how the text and JSON output name where the servo ran
TARGET_TEXT = {"host": "host (C core via cffi)", "pil": "emulated Cortex-M4F (QEMU mps2-an386)"}


def cmd(a: argparse.Namespace) -> int:
    """Run ``ijc-rt run`` with the parsed arguments ``a``; return the exit status."""
    from .. import scenario as S
    from ..scenario.resources import parse_size

    limit = parse_size(a.max_memory) if a.max_memory is not None else None
    if a.plot is not None:
        a.plot = plot_file(a.plot)
    sc = S.load(S.resolve(a.scenario), variant=a.variant)
    target = a.target or sc.controller.target
    if target == "pil":
        # the Cortex-M4F build has real_t = float: a double run there does not exist
        if a.precision == "double":
            raise UserError("--precision double: the servo on the emulated Cortex-M4F (--target pil) is the "
                            "float build of the C core; drop --precision or use --precision float")
        sc.controller.precision = "float"     # what runs there, and what --json reports
    elif a.precision:
        sc.controller.precision = a.precision
    sc.controller.target = target
    factory = None
    if target == "pil":
        from .. import pil  # type: ignore[attr-defined]

        pil.ensure_built()
        factory = pil.servo_factory
    res = S.run(sc, progress=not a.json and not a.quiet, servo_factory=factory, max_memory=limit)
    soft = hasattr(res, "as_json")          # soft-joint results format themselves
    faults = S.faults(res)
    wlog: WarningLog | None = getattr(a, "warning_log", None)
    warned = wlog.entries if wlog is not None else []
    if a.json and soft:       # the keys every run has, then the study's own
        out = {"target": target, "ran_on": TARGET_TEXT[target], **res.as_json(), "faults": faults,
               "warnings": warned}
        print(json.dumps(jsonable(out), indent=2, allow_nan=False))
    elif a.json:
        out = {"scenario": sc.name, "variant": sc.variant, "source": sc.source, "duration_s": sc.duration,
               "T_s": sc.T, "target": target, "ran_on": TARGET_TEXT[target], "controller": jsonable(sc.controller),
               "gains": [g.as_dict() if g is not None else None for g in res.built.gains],
               "servo_configs": [jsonable(c.values()) for c in res.built.configs],
               "joints": res.metrics, "gripper_max_err_m": res.cartesian_max_err,
               "faults": faults, "warnings": warned}
        print(json.dumps(jsonable(out), indent=2, allow_nan=False))
    else:
        print(S.format_metrics(res))
        print(f"servo ran on: {TARGET_TEXT[target]}")
        if faults:
            print(S.format_faults(faults))
    if a.plot is not None:
        S.plot(res, a.plot)
        print(f"plot written to {a.plot}", file=sys.stderr)
    return 3 if faults else 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``ijc-rt run``."""
    r = sub.add_parser("run", help="run a scenario file (TOML) on the Stanford arm plant",
                       description="Run a scenario: a TOML file, or a shipped scenario by name "
                                   "(ijc-rt scenarios lists them). Exit 3 when a servo latched a fault.")
    r.add_argument("scenario", help="a scenario file, or a shipped name such as thesis_5_2 or default.toml")
    r.add_argument("--variant", metavar="NAME", help="merge the file's [variants.NAME] table over it "
                   "(thesis files: fixed, control1, control2, control3)")
    r.add_argument("--json", action="store_true", help="print the metrics (and warnings, faults) as JSON")
    r.add_argument("--plot", metavar="FILE.png", help="plot reference vs actual, errors, commands, saturation")
    r.add_argument("--target", choices=("host", "pil"), help="where the servo runs (default: the file's, else host)")
    r.add_argument("--precision", choices=("double", "float"),
                   help="host build of the C core (--target pil is always float, the Cortex-M4F build)")
    r.add_argument("--max-memory", metavar="SIZE",
                   help="refuse runs recording more than SIZE (e.g. 4G; default half of MemAvailable)")
    r.add_argument("--quiet", action="store_true", help="no progress bar, no warnings on stderr")
    r.set_defaults(func=cmd)
