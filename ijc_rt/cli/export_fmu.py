"""``ijc-rt export-fmu``: a scenario's servos as an FMI 2.0 co-simulation FMU (docs/fmu.md)."""
from __future__ import annotations

import argparse
import sys

from ._user import UserError, output_file, require_extra

DOC = "docs/fmu.md"


def cmd(a: argparse.Namespace) -> int:
    """Run ``ijc-rt export-fmu`` with the parsed arguments ``a``; return the exit status."""
    require_extra("fmpy", "export-fmu (the FMI 2 headers and the validation)")
    from ..export.c_header import CheckFailed, NotExportable
    from ..export.fmu import export_fmu

    out = output_file(a.output, "-o")
    if not out.endswith(".fmu"):
        raise UserError(f"-o {out}: an FMU file name ends in .fmu (importers refuse other names)")
    try:
        r = export_fmu(a.scenario, out, variant=a.variant, precision=a.precision, force=a.force)
    except CheckFailed as exc:
        print(f"ijc-rt: export-fmu: the discrete check failed: {exc}", file=sys.stderr)
        return 1
    except NotExportable as exc:
        raise UserError(str(exc)) from None
    from fmpy.validation import validate_fmu

    problems = validate_fmu(r.path)
    if problems:                     # a defect of this exporter, not of the user's input
        raise RuntimeError(f"{r.path}: fmpy's validation found {len(problems)} problem(s): {problems[0]}")
    if not a.quiet:
        n_in = sum(v.causality == "input" for v in r.variables)
        n_out = sum(v.causality == "output" for v in r.variables)
        kinds = ", ".join(f"{je.joint}: {je.config.scheme}" for je in r.joints)
        print(f"wrote {r.path}: FMI 2.0 co-simulation, {len(r.joints)} joint servos ({kinds}), real_t = "
              f"{r.precision}, step = whole periods of T = {r.T!r} s; {n_in} inputs, {n_out} outputs, "
              f"{len(r.variables)} variables; fmpy validation passed", file=sys.stderr)
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``ijc-rt export-fmu``."""
    r = sub.add_parser("export-fmu", help="write a scenario's servos as an FMI 2.0 co-simulation FMU",
                       description="Write an FMI 2.0 co-simulation FMU holding the C core and the scenario's "
                                   "per-joint configs (as export-c writes them), built for this platform "
                                   "(binaries/linux64) and shipped as sources (sources/, buildDescription.xml). "
                                   "One FMU step runs whole control periods (inputs held); a step that is not "
                                   "a multiple of T is refused with fmi2Error. Needs the fmu extra (fmpy) and a "
                                   "C compiler. Exit 1 when a joint's discrete check fails (unless --force), 2 "
                                   f"for bad input. Variables, fmpy use, coupling with a plant: {DOC}.")
    r.add_argument("scenario", help="a scenario file, or a shipped name such as thesis_5_2")
    r.add_argument("-o", "--output", required=True, metavar="FILE.fmu", help="the FMU to write")
    r.add_argument("--variant", metavar="NAME", help="merge the file's [variants.NAME] table over it")
    r.add_argument("--precision", choices=("double", "float"), default="double",
                   help="real_t of the core inside the FMU (float: the Cortex-M4F's; default double)")
    r.add_argument("--force", action="store_true", help="export even when a discrete check fails")
    r.add_argument("--quiet", action="store_true", help="no summary line on stderr")
    r.set_defaults(func=cmd)
