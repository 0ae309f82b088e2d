"""``ijc-rt export-c``: a scenario's per-joint servo configs as a C99 header for the firmware."""
from __future__ import annotations

import argparse
import sys

from ._user import output_file, write_output


def cmd(a: argparse.Namespace) -> int:
    """Run ``ijc-rt export-c`` with the parsed arguments ``a``; return the exit status."""
    from ..export.c_header import CheckFailed, export_c

    to_stdout = a.output == "-"
    out = "-" if to_stdout else output_file(a.output, "-o")
    try:
        text, joints = export_c(a.scenario, variant=a.variant, force=a.force)
    except CheckFailed as exc:
        print(f"ijc-rt: export-c: the discrete check failed: {exc}", file=sys.stderr)
        return 1
    write_output(out, text, "-o")
    if not a.quiet:
        kinds = ", ".join(f"{je.joint}: {je.config.scheme}" for je in joints)
        where = "standard output" if to_stdout else out
        print(f"wrote {where}: {len(joints)} joint configs ({kinds})", file=sys.stderr)
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``ijc-rt export-c``."""
    r = sub.add_parser("export-c", help="write a scenario's servo configs as a C99 header for the firmware",
                       description="Write one ijc_servo_cfg_t initializer per joint (every field, float "
                                   "values exact) with the design, predicted poles and discrete-check verdict "
                                   "as comments. Exit 1 when a joint's discrete check fails (unless --force), "
                                   "2 for a scenario that is not exportable (centralized controller, soft "
                                   "joints) or a config the core rejects.")
    r.add_argument("scenario", help="a scenario file, or a shipped name such as thesis_5_2")
    r.add_argument("-o", "--output", required=True, metavar="FILE.h",
                   help="the header to write ('-': standard output)")
    r.add_argument("--variant", metavar="NAME", help="merge the file's [variants.NAME] table over it")
    r.add_argument("--force", action="store_true", help="export even when a discrete check fails")
    r.add_argument("--quiet", action="store_true", help="no summary line on stderr")
    r.set_defaults(func=cmd)
