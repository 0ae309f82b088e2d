"""A scenario's servos as an FMI 2.0 co-simulation FMU (``ijc-rt export-fmu``, docs/fmu.md).

The FMU holds the unchanged C core of ``csrc/``, the per-joint configurations exactly as
``ijc-rt export-c`` writes them (:func:`ijc_rt.export.render`, in the FMU's precision), a fixed
wrapper (``fmu_c/ijc_fmu2.c``) and a generated ``ijc_fmu_model.h``: the period, the GUID and the
variable table, whose row index is the value reference.  ``modelDescription.xml`` is written from
the same table (:func:`variables`), and the table itself is walked from the cffi struct types
(``ijc_servo_in_t``, ``ijc_servo_out_t``, ``ijc_servo_cfg_t``) with the names, units and
descriptions of the ``/**< ... */`` member comments of ``csrc/ijc_rt.h`` (:func:`header_docs`):
no second table of signals is written by hand.

It is built for this platform (``binaries/linux64/<id>.so``, the compiler flags of the cffi build,
so the results are bit-identical to :class:`ijc_rt.servo.ServoBank`) and carries its sources
(``sources/`` with ``buildDescription.xml`` and the FMI 2 headers that fmpy ships).
"""
from __future__ import annotations

import hashlib
import math
import os
import re
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np

from ..core._lib import backend
from .c_header import CTYPE, JointExport, NotExportable, cfg_values, design_comment, joints_of, render

FMI_VERSION = "2.0"
#: FMI 2 platform folder of this machine's binary
PLATFORM = "linux64"
#: compiler flags of the FMU binary: those of the cffi build (ijc_rt._build.CFLAGS), so that the FMU
#: computes bit for bit what ServoBank computes, plus what a shared object needs
CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fno-fast-math", "-fPIC", "-shared", "-fvisibility=hidden")
#: the wrapper's source, copied into every FMU
WRAPPER = Path(__file__).with_name("fmu_c") / "ijc_fmu2.c"
UNITY = "ijc_fmu_all.c"
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: input columns every scheme reads (ijc_servo_in_t before the bus)
BUS_MEMBERS = ("bus_pos", "bus_vel")
#: tolerance of the wrapper's "h is a multiple of T" test (ijc_fmu2.c IJC_FMU_STEP_RTOL)
STEP_RTOL = 1e-9


# ---- csrc/ and its documentation ---------------------------------------------------------------
def core_dir() -> Path:
    """The folder of the C core: ``csrc/`` of a checkout, else the copy an installed wheel ships."""
    pkg = Path(__file__).resolve().parents[1]          # ijc_rt/
    tried = (pkg.parent / "csrc", pkg / "pil" / "_src" / "csrc")
    for d in tried:
        if (d / "ijc_rt.h").is_file():
            return d
    raise NotExportable(f"the C sources of the core are not found (looked in {tried[0]} and {tried[1]})")


@dataclass
class HeaderDocs:
    """The ``/**< ... */`` comments of ``csrc/ijc_rt.h``: struct members and ``#define`` constants."""

    members: dict[str, dict[str, str]] = field(default_factory=dict)   # struct typedef -> member -> doc
    defines: dict[str, tuple[int, str]] = field(default_factory=dict)  # IJC_* name -> (value, doc)


def _clean(doc: str) -> str:
    return " ".join(doc.replace("*", " ").split()) if doc else ""


def header_docs(text: str | None = None) -> HeaderDocs:
    """Parse the member and constant comments of ``csrc/ijc_rt.h`` (or ``text``)."""
    if text is None:
        text = (core_dir() / "ijc_rt.h").read_text(encoding="utf-8")
    hd = HeaderDocs()
    for m in re.finditer(r"typedef\s+struct\s*\{(.*?)\}\s*(\w+)\s*;", text, flags=re.S):
        body, name = m.group(1), m.group(2)
        docs: dict[str, str] = {}
        for mm in re.finditer(r"(\w+)\s*(?:\[[^\]]*\])*\s*;[ \t]*(/\*\*<(.*?)\*/)?", body, flags=re.S):
            docs[mm.group(1)] = _clean(mm.group(3) or "")
        hd.members[name] = docs
    for m in re.finditer(r"#define\s+(IJC_\w+)\s+(0x[0-9A-Fa-f]+|\d+)u?[ \t]*(/\*\*<(.*?)\*/)?", text):
        hd.defines[m.group(1)] = (int(m.group(2), 0), _clean(m.group(4) or ""))
    return hd


# SI base-unit exponents (FMI 2 BaseUnit attributes) of the unit atoms the header uses
_ATOMS = {"rad": {"rad": 1}, "s": {"s": 1}, "V": {"kg": 1, "m": 2, "s": -3, "A": -1}, "m": {"m": 1},
          "N": {"kg": 1, "m": 1, "s": -2}, "A": {"A": 1}, "kg": {"kg": 1},
          "Ohm": {"kg": 1, "m": 2, "s": -3, "A": -2}, "1": {}}


def _base_units(unit: str) -> dict[str, int] | None:
    """BaseUnit exponents of ``unit`` such as ``rad/(s V)`` or ``V s^2/rad`` (None: not parsed)."""
    num, _, den = unit.partition("/")
    out: dict[str, int] = {}
    for part, sign in ((num, 1), (den.strip("()"), -1)):
        for atom in part.replace("(", " ").replace(")", " ").split():
            a, _, e = atom.partition("^")
            if a not in _ATOMS or (e and not e.isdigit()):
                return None
            for k, v in _ATOMS[a].items():
                out[k] = out.get(k, 0) + sign * v * (int(e) if e else 1)
    return {k: v for k, v in out.items() if v}


def unit_of(doc: str) -> str | None:
    """The unit a header comment states in brackets (``[rad/s]``, ``[rad, motor side]``), or None
    (no bracket, ``[-]``, or words that are no unit such as ``[input unit]``)."""
    for g in re.findall(r"\[([^\]]+)\]", doc):
        u = g.split(",")[0].strip()
        if u and u != "-" and _base_units(u) is not None:
            return u
    return None


# ---- the variables ---------------------------------------------------------------------------
@dataclass
class Var:
    """One FMU variable; its index in :func:`variables` is its value reference."""

    name: str
    type: str                 # Real, Integer, Boolean, Enumeration
    kind: str                 # IN, OUT, STATUS, BIT, POS0, CFG
    joint: int                # 0-based
    causality: str
    variability: str
    initial: str | None
    start: Any
    description: str
    unit: str | None = None
    col: int = 0              # input/output column
    cpath: str = ""           # CFG: C member path inside ijc_servo_cfg_t
    ival: int = 0             # CFG Integer/Boolean/Enumeration value; BIT mask
    declared: str | None = None  # Enumeration type name


def _one_based(path: str) -> str:
    return re.sub(r"\[(\d+)\]", lambda m: f"[{int(m.group(1)) + 1}]", path)


def _leaves(ffi: Any, ctype: str) -> list[tuple[str, Any, str, str]]:
    """``(C path, cffi type, parent struct, member)`` of every scalar member of ``ctype``."""
    out: list[tuple[str, Any, str, str]] = []

    def walk(t: Any, prefix: str, parent: str, member: str) -> None:
        if t.kind == "struct":
            for name, f in t.fields:
                walk(f.type, f"{prefix}.{name}" if prefix else name, t.cname, name)
        elif t.kind == "array":
            for i in range(t.length):
                walk(t.item, f"{prefix}[{i}]", parent, member)
        else:
            out.append((prefix, t, parent, member))

    walk(ffi.typeof(ctype), "", ctype, "")
    return out


def n_bus(je: JointExport, precision: str) -> int:
    """Bus entries the core reads for joint ``je`` (``ijc_servo_params_t.n_bus`` after init)."""
    be = backend(precision)
    s = be.ffi.new("ijc_servo_t *")
    ad = be.ffi.new("ijc_adapt_t *")
    if je.config.scheme == "adaptive":
        be.lib.ijc_servo_attach_adaptive(s, ad)
    code = int(be.lib.ijc_servo_init(s, je.config.to_c(be)))
    if code:
        raise NotExportable(f"joint {je.joint}: the {precision} core refuses the config (code {code})")
    return int(s.p.n_bus)


#: design figures appear in the descriptions of these config members
GAIN_MEMBERS = ("K_P", "T_P", "K_V", "T_V", "K_A", "T_A", "k_tp")


def variables(joints: list[JointExport], precision: str, pos0: np.ndarray,
              docs: HeaderDocs | None = None) -> list[Var]:
    """Every variable of the FMU, in value-reference order, joint by joint.

    Per joint ``j`` (from 1): the inputs of ``ijc_servo_in_t`` (the seven signals, and for an
    adaptive joint the bus entries its model reads), the outputs of ``ijc_servo_out_t``, the status
    word and one Boolean per status bit, the ``pos0`` parameter and every member of its
    ``ijc_servo_cfg_t`` as a read-only (calculated) parameter.  Arrays are 1-based in names.
    """
    docs = docs or header_docs()
    be = backend(precision)
    ffi = be.ffi
    out: list[Var] = []
    in_doc, out_doc = docs.members["ijc_servo_in_t"], docs.members["ijc_servo_out_t"]
    bits = [(n[len("IJC_ST_"):].lower(), v, d) for n, (v, d) in docs.defines.items()
            if n.startswith("IJC_ST_") and v and not v & (v - 1)]
    bit_doc = {n: d for n, _, d in bits}
    for je in joints:
        j = je.joint - 1
        p = f"joint{je.joint}."
        nb = n_bus(je, precision)
        for col, (path, _t, _par, member) in enumerate(_leaves(ffi, "ijc_servo_in_t")):
            if member in BUS_MEMBERS:
                k = int(path.split("[")[1][:-1])
                if k >= nb:
                    continue
            d = in_doc.get(member, "")
            if member in BUS_MEMBERS:
                d = f"bus entry of joint {k + 1}: {d}"
            out.append(Var(p + _one_based(path), "Real", "IN", j, "input", "continuous", None, 0.0, d,
                           unit_of(d), col=col))
        for col, (path, _t, _par, member) in enumerate(_leaves(ffi, "ijc_servo_out_t")):
            d = out_doc.get(member, "")
            out.append(Var(p + path, "Real", "OUT", j, "output", "discrete", "exact", 0.0,
                           d + "; the last period of the communication step", unit_of(d), col=col))
        out.append(Var(p + "status_word", "Integer", "STATUS", j, "output", "discrete", "exact", 0,
                       "servo status word (IJC_ST_* bits of csrc/ijc_rt.h), bitwise OR over the periods of the "
                       "communication step; the FAULT bits stay set once latched"))
        for name, mask, d in bits:
            if not d and name.endswith("_lo") and "from above" in bit_doc.get(name[:-3] + "_hi", ""):
                d = bit_doc[name[:-3] + "_hi"].replace("from above", "from below")
            out.append(Var(f"{p}status.{name}", "Boolean", "BIT", j, "output", "discrete", "exact", False,
                           f"status bit IJC_ST_{name.upper()} (0x{mask:08x}): {d or 'see csrc/ijc_rt.h'}",
                           ival=mask))
        out.append(Var(p + "pos0", "Real", "POS0", j, "parameter", "fixed", "exact", float(pos0[j]),
                       "motor position [rad] at which the servo's filters start at rest (ijc_servo_reset at the "
                       "end of initialization); default: the scenario's initial reference", "rad"))
        cvals = cfg_values(be, je.config.to_c(be)[0])
        comment = "; ".join(ln.strip() for ln in design_comment(je))
        adaptive = je.config.scheme == "adaptive"
        for path, t, parent, member in _leaves(ffi, CTYPE):
            if path.startswith("adaptive.") and not adaptive:
                continue
            d = docs.members.get(parent, {}).get(member, "")
            unit = unit_of(d)                      # the member's own unit, not one of the design comment
            if path in GAIN_MEMBERS:
                d = f"{d} -- design: {comment}"
            v = cvals[path]
            name = p + "cfg." + _one_based(path)
            if t.kind == "enum":
                out.append(Var(name, "Enumeration", "CFG", j, "calculatedParameter", "fixed", "approx",
                               int(v), d, cpath=path, ival=int(v), declared=t.cname))
            elif t.cname in ("float", "double"):
                out.append(Var(name, "Real", "CFG", j, "calculatedParameter", "fixed", "approx", float(v), d,
                               unit, cpath=path))
            elif t.cname == "_Bool":
                out.append(Var(name, "Boolean", "CFG", j, "calculatedParameter", "fixed", "approx", bool(v), d,
                               cpath=path, ival=int(bool(v))))
            else:
                if not -2**31 <= int(v) < 2**31:
                    raise NotExportable(f"joint {je.joint}: {path} = {v} does not fit an FMI Integer")
                out.append(Var(name, "Integer", "CFG", j, "calculatedParameter", "fixed", "approx", int(v), d,
                               cpath=path, ival=int(v)))
    return out


# ---- generated C -------------------------------------------------------------------------------
def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def model_header(vs: list[Var], joints: list[JointExport], precision: str, T: float, guid: str) -> str:
    """``ijc_fmu_model.h``: the generated part of the FMU's C code."""
    from .. import __version__

    is_f = precision == "float"
    kinds = {"IN": "IJC_FMU_K_IN", "OUT": "IJC_FMU_K_OUT", "STATUS": "IJC_FMU_K_STATUS", "BIT": "IJC_FMU_K_BIT",
             "POS0": "IJC_FMU_K_POS0", "CFG": "IJC_FMU_K_CFG"}
    types = {"Real": "IJC_FMU_REAL", "Integer": "IJC_FMU_INTEGER", "Enumeration": "IJC_FMU_INTEGER",
             "Boolean": "IJC_FMU_BOOLEAN"}
    lines = [f"/* ijc_fmu_model.h -- generated by ijc-rt {__version__} (ijc-rt export-fmu); do not edit.",
             " * The row index of IJC_FMU_VARS is the value reference of modelDescription.xml. */",
             "#ifndef IJC_FMU_MODEL_H", "#define IJC_FMU_MODEL_H", "",
             f"#define IJC_FMU_FLOAT {int(is_f)}   /* real_t of this FMU: {precision} */"]
    if is_f:
        lines += ["#ifndef IJC_REAL_FLOAT", "#define IJC_REAL_FLOAT 1", "#endif"]
    lines += ['#include "joint_config.h"   /* ijc_joint_config[]: the scenario\'s servo configs (export-c) */', "",
              f"#define IJC_FMU_N_JOINTS {len(joints)}u",
              f"#define IJC_FMU_T {T!r}   /* control period [s]: one FMU step = n whole periods */",
              f"#define IJC_FMU_GUID {_c_string(guid)}", "",
              "enum { IJC_FMU_REAL, IJC_FMU_INTEGER, IJC_FMU_BOOLEAN };",
              "enum { IJC_FMU_K_IN, IJC_FMU_K_OUT, IJC_FMU_K_STATUS, IJC_FMU_K_BIT, IJC_FMU_K_POS0, IJC_FMU_K_CFG };",
              "typedef struct {",
              "    unsigned char type;   /* IJC_FMU_REAL / _INTEGER / _BOOLEAN */",
              "    unsigned char kind;   /* IJC_FMU_K_* */",
              "    unsigned char joint;  /* 0-based */",
              "    unsigned char col;    /* input / output column (ijc_servo_in_t, ijc_servo_out_t as real_t arrays) */",
              "    const real_t *cfg;    /* IJC_FMU_K_CFG Real: the member of ijc_joint_config */",
              "    long ival;            /* IJC_FMU_K_CFG Integer/Boolean value; IJC_FMU_K_BIT mask */",
              "} ijc_fmu_var_t;", "",
              "typedef struct { unsigned joint; unsigned col; const char *name; } ijc_fmu_incol_t;", "",
              f"static const double IJC_FMU_POS0[IJC_FMU_N_JOINTS] = {{ "
              + ", ".join(repr(v.start) for v in vs if v.kind == "POS0") + " };", "",
              "static const ijc_fmu_var_t IJC_FMU_VARS[] = {"]
    for vr, v in enumerate(vs):
        cfg = "0"
        if v.kind == "CFG" and v.type == "Real":
            cfg = f"&ijc_joint_config[{v.joint}].{v.cpath}"
        ival = f"0x{v.ival:08x}L" if v.kind == "BIT" else f"{v.ival}L"
        lines.append(f"    /* {vr:4d} */ {{ {types[v.type]}, {kinds[v.kind]}, {v.joint}, {v.col}, {cfg}, {ival} }},"
                     f" /* {v.name} */")
    lines += ["};", ""]
    ins = [v for v in vs if v.kind == "IN"]
    lines += ["static const ijc_fmu_incol_t IJC_FMU_INPUT_COLS[] = {"]
    lines += [f"    {{ {v.joint}u, {v.col}u, {_c_string(v.name.split('.', 1)[1])} }}," for v in ins]
    lines += ["};", f"#define IJC_FMU_N_INPUT_COLS {len(ins)}u", "", "#endif /* IJC_FMU_MODEL_H */", ""]
    return "\n".join(lines)


def unity_source(core_sources: list[str]) -> str:
    """The one translation unit of the FMU (as the cffi build: the core's .c files included)."""
    return "\n".join(["/* ijc_fmu_all.c -- the FMU's only translation unit (generated; do not edit).",
                      " * Build: cc -std=c99 -O2 -ffp-contract=off -fPIC -shared -fvisibility=hidden -I. "
                      f"{UNITY} -lm", " * (no FMA contraction: the results are those of the firmware build). */",
                      '#include "ijc_fmu_model.h"', '#include "ijc_rt.h"']
                     + [f'#include "{f}"' for f in core_sources] + ['#include "ijc_fmu2.c"', ""])


# ---- XML -------------------------------------------------------------------------------------
def _fmt(v: Any, typ: str) -> str:
    if typ == "Boolean":
        return "true" if v else "false"
    if typ == "Real":
        return repr(float(v))
    return str(int(v))


def model_description(vs: list[Var], *, model_name: str, model_id: str, guid: str, description: str,
                      T: float, stop: float, sources: list[str], enum_types: dict[str, dict[int, str]]) -> str:
    """``modelDescription.xml`` (FMI 2.0 co-simulation) of the variables ``vs``."""
    from .. import __version__

    units = sorted({v.unit for v in vs if v.unit})
    q = quoteattr
    x = ['<?xml version="1.0" encoding="UTF-8"?>',
         f'<fmiModelDescription fmiVersion="{FMI_VERSION}" modelName={q(model_name)} guid={q(guid)}',
         f'  description={q(description)}',
         f'  generationTool={q(f"ijc-rt {__version__} (export-fmu)")} variableNamingConvention="structured"'
         ' numberOfEventIndicators="0">',
         f'  <CoSimulation modelIdentifier={q(model_id)} canHandleVariableCommunicationStepSize="true"'
         ' canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false"'
         ' canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="false"'
         ' canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false">',
         '    <SourceFiles>'] + [f'      <File name={q(s)}/>' for s in sources] + [
         '    </SourceFiles>', '  </CoSimulation>', '  <UnitDefinitions>']
    for u in units:
        b = _base_units(u) or {}
        x.append(f'    <Unit name={q(u)}><BaseUnit ' + " ".join(f'{k}="{v}"' for k, v in sorted(b.items()))
                 + '/></Unit>')
    x.append('  </UnitDefinitions>')
    x.append('  <TypeDefinitions>')
    for name, items in sorted(enum_types.items()):
        x.append(f'    <SimpleType name={q(name)}><Enumeration>')
        x += [f'      <Item name={q(n)} value="{k}"/>' for k, n in sorted(items.items())]
        x.append('    </Enumeration></SimpleType>')
    x += ['  </TypeDefinitions>', '  <LogCategories>',
          '    <Category name="logStatusError" description="refused calls (e.g. a step that is not a multiple of T)"/>',
          '    <Category name="logFault" description="a servo latched a fault: joint, time, offending inputs"/>',
          '    <Category name="logAll" description="every communication step"/>',
          '  </LogCategories>',
          f'  <DefaultExperiment startTime="0.0" stopTime="{stop!r}" stepSize="{T!r}"/>',
          '  <ModelVariables>']
    for vr, v in enumerate(vs):
        attrs = (f'name={q(v.name)} valueReference="{vr}" description={q(v.description)} causality="{v.causality}" '
                 f'variability="{v.variability}"' + (f' initial="{v.initial}"' if v.initial else ""))
        inner = f'start="{_fmt(v.start, "Boolean" if v.type == "Boolean" else ("Real" if v.type == "Real" else "Integer"))}"'
        if v.type == "Real" and v.unit:
            inner = f'unit={q(v.unit)} ' + inner
        if v.type == "Enumeration":
            inner = f'declaredType={q(v.declared or "")} ' + inner
        x.append(f'    <ScalarVariable {attrs}><{v.type} {inner}/></ScalarVariable>')
    x += ['  </ModelVariables>', '  <ModelStructure>', '    <Outputs>']
    x += [f'      <Unknown index="{i + 1}"/>' for i, v in enumerate(vs) if v.causality == "output"]
    x += ['    </Outputs>', '    <InitialUnknowns>']
    x += [f'      <Unknown index="{i + 1}" dependencies=""/>' for i, v in enumerate(vs)
          if v.causality == "calculatedParameter"]
    x += ['    </InitialUnknowns>', '  </ModelStructure>', '</fmiModelDescription>', '']
    return "\n".join(x)


def build_description(model_id: str, precision: str) -> str:
    """``sources/buildDescription.xml`` (the FMI 3.0 build-description schema, also used by FMI 2.0.4)."""
    return "\n".join([
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<fmiBuildDescription fmiVersion="3.0">',
        f'  <BuildConfiguration modelIdentifier="{model_id}" description="the servo core of ijc_rt, real_t = {precision}">',
        f'    <SourceFileSet language="C99" compilerOptions="-O2 -ffp-contract=off -fno-fast-math -fvisibility=hidden">',
        f'      <SourceFile name="{UNITY}"/>',
        '      <IncludeDirectory name="."/>',
        '    </SourceFileSet>',
        '    <Library name="m" description="the C math library (-lm)"/>',
        '  </BuildConfiguration>',
        '</fmiBuildDescription>', ''])


# ---- the export --------------------------------------------------------------------------------
@dataclass
class FmuExport:
    """What :func:`export_fmu` wrote."""

    path: str
    model_identifier: str
    guid: str
    precision: str
    T: float
    joints: list[JointExport]
    variables: list[Var]
    forced: bool


def fmi_headers_dir() -> Path:
    """The FMI 2 C headers shipped by fmpy (the ``fmu`` extra)."""
    import fmpy  # noqa: F401  (MissingExtra is raised by the CLI when absent)

    d = Path(fmpy.__file__).parent / "c-code"
    if not all((d / h).is_file() for h in FMI_HEADERS):
        raise NotExportable(f"the FMI 2 headers {', '.join(FMI_HEADERS)} are not in {d} (fmpy installation)")
    return d


def _identifier(name: str, variant: str | None, precision: str) -> str:
    s = "_".join(x for x in ("ijc", name, variant or "", precision) if x)
    return re.sub(r"[^A-Za-z0-9_]", "_", s)


def compile_binary(src: Path, dest: Path, cc: str | None = None) -> None:
    """Compile the FMU sources in ``src`` into the shared object ``dest``."""
    cc = cc or os.environ.get("CC") or "cc"
    if shutil.which(cc) is None:
        raise NotExportable(f"no C compiler {cc!r} on PATH: the FMU's binary is built here "
                            "(install gcc, or set CC)")
    dest.parent.mkdir(parents=True, exist_ok=True)
    # run in the sources folder with relative names: no temporary path ends up in the binary
    cmd = [cc, *CFLAGS, "-I", ".", UNITY, "-o", str(dest.resolve()), "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=src)
    if r.returncode:
        raise NotExportable(f"compiling the FMU failed ({' '.join(cmd)}): {r.stderr.strip()[:2000]}")


def export_fmu(scenario: str, output: str, variant: str | None = None, precision: str = "double",
               force: bool = False, cc: str | None = None) -> FmuExport:
    """Export the servos of ``scenario`` as the FMU ``output``.

    Parameters
    ----------
    scenario : str
        A scenario file or a shipped name.
    output : str
        The ``.fmu`` file to write (replaced atomically).
    variant : str, optional
        Merge ``[variants.NAME]`` over the file.
    precision : {'double', 'float'}
        ``real_t`` of the FMU's core (float: what the Cortex-M4F runs).
    force : bool
        Export even when a discrete check fails (the description says so).
    cc : str, optional
        C compiler (default ``$CC``, else ``cc``).

    Raises
    ------
    ScenarioError, NotExportable, IjcConfigError
        Bad input (exit 2).
    CheckFailed
        A joint's discrete check failed and not ``force`` (exit 1).
    """
    from .. import scenario as S
    from .c_header import CheckFailed

    if precision not in ("double", "float"):
        raise ValueError(f"--precision must be 'double' or 'float', got {precision!r}")
    s = S.load(S.resolve(scenario), variant=variant)
    joints = joints_of(s)
    failed = [(je.joint, je.verdict) for je in joints if je.verdict is not None and not je.verdict.ok]
    if failed and not force:
        raise CheckFailed(failed)  # type: ignore[arg-type]
    Ts = {je.config.T for je in joints}
    if len(Ts) != 1:
        raise NotExportable(f"the joints have different periods {sorted(Ts)}: one FMU runs one period")
    T = float(Ts.pop())
    assert s.drives is not None and s.trajectory is not None
    q_d0 = s.trajectory.sample(np.zeros(1))[0][0]
    pos0 = np.asarray(s.drives.gear, float) * q_d0
    header = render(s, joints, forced=bool(failed), precision=precision)
    hd = header_docs()
    vs = variables(joints, precision, pos0, hd)
    model_id = _identifier(s.name, s.variant, precision)
    be = backend(precision)
    enum_types = {v.declared: dict(be.ffi.typeof(v.declared).elements) for v in vs if v.declared}
    csrc = core_dir()
    core_files = sorted(p.name for p in csrc.glob("*.c"))
    h = hashlib.sha256(header.encode() + "".join(v.name for v in vs).encode() + WRAPPER.read_bytes())
    for f in sorted(csrc.glob("*.[ch]")):
        h.update(f.read_bytes())
    digest = h.hexdigest()                   # same inputs, same GUID: the export is reproducible
    guid = "{" + str(uuid.UUID(digest[:32])) + "}"
    desc = (f"ijc_rt servo core, scenario {s.name}" + (f" variant {s.variant}" if s.variant else "")
            + f": {len(joints)} joint servos ({', '.join(je.config.scheme for je in joints)}), real_t = {precision},"
            f" control period T = {T!r} s; one communication step = whole periods (others refused)"
            + ("; WARNING: exported with --force although a discrete check FAILED" if failed else ""))
    sources = [UNITY]
    xml = model_description(vs, model_name=f"ijc_rt.{s.name}" + (f".{s.variant}" if s.variant else ""),
                            model_id=model_id, guid=guid, description=desc, T=T, stop=float(s.duration),
                            sources=sources, enum_types=enum_types)
    hdir = fmi_headers_dir()
    out = Path(output)
    with tempfile.TemporaryDirectory(prefix="ijc_fmu_") as tmp:
        root = Path(tmp)
        src = root / "sources"
        src.mkdir()
        for f in sorted(csrc.glob("*.[ch]")):
            shutil.copy2(f, src / f.name)
        for h in FMI_HEADERS:
            shutil.copy2(hdir / h, src / h)
        shutil.copy2(WRAPPER, src / WRAPPER.name)
        (src / "joint_config.h").write_text(header, encoding="ascii")
        (src / "ijc_fmu_model.h").write_text(model_header(vs, joints, precision, T, guid), encoding="ascii")
        (src / UNITY).write_text(unity_source(core_files), encoding="ascii")
        (src / "buildDescription.xml").write_text(build_description(model_id, precision), encoding="utf-8")
        (root / "modelDescription.xml").write_text(xml, encoding="utf-8")
        compile_binary(src, root / "binaries" / PLATFORM / f"{model_id}.so", cc)
        fd, part = tempfile.mkstemp(prefix=".export_fmu_", suffix=".fmu", dir=str(out.parent.resolve()))
        os.close(fd)
        try:
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zf:
                for f in sorted(root.rglob("*")):
                    if f.is_file():
                        info = zipfile.ZipInfo(f.relative_to(root).as_posix(), date_time=(1980, 1, 1, 0, 0, 0))
                        info.compress_type = zipfile.ZIP_DEFLATED
                        info.external_attr = (0o755 if f.suffix == ".so" else 0o644) << 16
                        zf.writestr(info, f.read_bytes())
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(part, 0o666 & ~umask)
            os.replace(part, out)
        finally:
            if os.path.exists(part):
                os.unlink(part)
    return FmuExport(str(out), model_id, guid, precision, T, joints, vs, bool(failed))


def step_count(h: float, T: float) -> int | None:
    """Periods one communication step ``h`` runs (the wrapper's rule), None when it is refused."""
    if not (math.isfinite(h) and h > 0):
        return None
    n = math.floor(h / T + 0.5)
    return n if n >= 1 and abs(h - n * T) <= STEP_RTOL * h else None
