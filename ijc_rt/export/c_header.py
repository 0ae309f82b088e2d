"""Generated firmware configuration: a scenario's servos as a C99 header (``ijc-rt export-c``).

For each joint of a decentralized scenario the header holds one ``ijc_servo_cfg_t`` designated
initializer (the adaptive loop, ``ijc_adapt_cfg_t``, is its ``adaptive`` member) listing EVERY
field of the struct -- the field list is walked from the cffi type
(``ffi.typeof("ijc_servo_cfg_t").fields``, recursively), so a field added to the C header is
exported without touching this module.  Values are those of the host FLOAT build (the firmware's
``real_t``), printed with ``%.9g`` and an ``f`` suffix, which round-trips every binary32 exactly.

Nothing is written that the core would not accept: each config is validated with
``ijc_servo_validate`` in the double build, in the float build, and as the exported (float-rounded)
values in the double build.  A comment block per joint records the design (omega_n, zeta, X_R),
the predicted poles of the sampled-data loop and the discrete check's verdict; the file header
records the scenario file, its SHA-256 and the tool version.

Firmware use: ``firmware_sim/mcu/main.c`` compiled with ``-DIJC_JOINT_CONFIG_H='"joint_config.h"'``
configures its servos from :data:`ARRAY` at boot (docs/porting.md, ``make cross-export``).
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core import Backend, backend
from ..core.config import ServoConfig
from ..design.gains import Gains
from ..core.errors import IjcConfigError, raise_for_code
from ..design.sampled import Verdict, check, sampled_loop

#: the C struct exported per joint
CTYPE = "ijc_servo_cfg_t"
#: name of the generated array (``static const ijc_servo_cfg_t ARRAY[IJC_JOINT_CONFIG_N]``)
ARRAY = "ijc_joint_config"
#: include guard of the generated header (NOT ``IJC_JOINT_CONFIG_H``: that macro names the file)
GUARD = "IJC_JOINT_CONFIG_GENERATED_H"


class NotExportable(ValueError):
    """The scenario has no per-joint servo configs to export (the message says why; exit 2)."""


class CheckFailed(Exception):
    """The discrete check of a joint's design failed (exit 1 unless ``--force``).

    Parameters
    ----------
    failed : list of (int, Verdict)
        Joint number (from 1) and its failed verdict.
    """

    def __init__(self, failed: list[tuple[int, Verdict]]) -> None:
        self.failed = failed
        super().__init__("; ".join(f"joint {j}: {v.message}" for j, v in failed)
                         + " -- not exported (--force exports anyway)")


# ---- the struct, walked from cffi ------------------------------------------------------------
def leaf_fields(ffi: Any, ctype: str = CTYPE) -> list[tuple[str, Any]]:
    """Every scalar member of ``ctype`` as ``(dotted path, cffi type)``, in declaration order.

    Nested structs are walked recursively (``sat_u.lo``, ``adaptive.rls.lambda``); an array
    member is one leaf per element (``x[0]``).

    Parameters
    ----------
    ffi : cffi.FFI
        The FFI of a build of the core.
    ctype : str
        Struct type name.

    Returns
    -------
    list of (str, cffi type)
    """
    out: list[tuple[str, Any]] = []

    def walk(t: Any, prefix: str) -> None:
        if t.kind == "struct":
            for name, f in t.fields:
                walk(f.type, f"{prefix}.{name}" if prefix else name)
        elif t.kind == "array":
            for i in range(t.length):
                walk(t.item, f"{prefix}[{i}]")
        else:
            out.append((prefix, t))

    walk(ffi.typeof(ctype), "")
    return out


def _get(c: Any, path: str) -> Any:
    for part in path.replace("[", ".[").split("."):
        c = c[int(part[1:-1])] if part.startswith("[") else getattr(c, part)
    return c


def _set(c: Any, path: str, value: Any) -> None:
    head, _, last = path.rpartition(".")
    obj = _get(c, head) if head else c
    if last.endswith("]"):
        name, idx = last[:-1].split("[")
        (getattr(obj, name) if name else obj)[int(idx)] = value
    else:
        setattr(obj, last, value)


def cfg_values(be: Backend, c: Any) -> dict[str, Any]:
    """Dotted path -> value of every leaf of an ``ijc_servo_cfg_t`` cdata (enums as ints)."""
    return {p: _get(c, p) for p, _ in leaf_fields(be.ffi)}


def c_float(v: float, field: str = "value") -> str:
    """A binary32 value as a C float constant that converts back to exactly ``v``.

    Raises
    ------
    NotExportable
        Naming ``field`` when ``v`` is not finite (the core validates only finite configs).
    """
    if not math.isfinite(v):
        raise NotExportable(f"{field} = {v} is not finite: no C constant is exported for it")
    s = f"{v:.9g}"
    if not any(ch in s for ch in ".e"):
        s += ".0"
    assert float(np.float32(s)) == float(np.float32(v)), (field, v, s)
    return s + "f"


def c_double(v: float, field: str = "value") -> str:
    """A binary64 value as a C double constant that converts back to exactly ``v`` (``repr``).

    Raises
    ------
    NotExportable
        Naming ``field`` when ``v`` is not finite.
    """
    if not math.isfinite(v):
        raise NotExportable(f"{field} = {v} is not finite: no C constant is exported for it")
    s = repr(float(v))
    if not any(ch in s for ch in ".e"):
        s += ".0"
    return s


def c_literal(t: Any, v: Any, field: str) -> str:
    """The C constant of the leaf ``field`` of cffi type ``t`` holding ``v``."""
    if t.kind == "enum":
        if int(v) not in t.elements:
            raise NotExportable(f"{field} = {v} is no enumerator of {t.cname}")
        return str(t.elements[int(v)])
    if t.kind == "primitive" and t.cname == "float":
        return c_float(float(v), field)
    if t.kind == "primitive" and t.cname == "double":
        return c_double(float(v), field)
    if t.kind == "primitive" and t.cname == "_Bool":
        return "true" if v else "false"
    if t.kind == "primitive" and t.cname.startswith("uint"):
        return f"{int(v)}u"
    if t.kind == "primitive":
        return str(int(v))
    raise NotExportable(f"{field}: cannot export a member of type {t.cname}")  # pragma: no cover


def initializer(be: Backend, c: Any, indent: str = "        ") -> str:
    """C99 designated initializer (``{ .T = ..., .sat_v = { ... }, ... }``) of every member of the
    ``ijc_servo_cfg_t`` cdata ``c``; the nesting follows the cffi struct type."""

    def walk(t: Any, obj: Any, path: str, ind: str) -> str:
        if t.kind == "struct":
            inner = ind + "    "
            parts = [f"{inner}.{name} = {walk(f.type, getattr(obj, name), f'{path}.{name}'.lstrip('.'), inner)}"
                     for name, f in t.fields]
            return "{\n" + ",\n".join(parts) + f"\n{ind}}}"
        if t.kind == "array":
            return "{ " + ", ".join(walk(t.item, obj[i], f"{path}[{i}]", ind) for i in range(t.length)) + " }"
        return c_literal(t, obj, path)

    return walk(be.ffi.typeof(CTYPE), c, "", indent)


# ---- the scenario's joints -------------------------------------------------------------------
@dataclass
class JointExport:
    """One exported joint.

    Attributes
    ----------
    joint : int
        Joint number, from 1.
    config : ServoConfig
        The servo config the scenario builds (host values).
    gains : Gains or None
        The design (None: explicit gains or adaptive).
    verdict : Verdict or None
        The discrete check (None for the adaptive servo: no fixed linear loop).
    s_poles : ndarray or None
        Equivalent continuous poles ln(z)/T [rad/s] of the relevant discrete poles.
    k_m, T_m : float
        Drive model designed for [rad/(V s)], [s].
    """

    joint: int
    config: ServoConfig
    gains: Gains | None
    verdict: Verdict | None
    s_poles: np.ndarray | None
    k_m: float
    T_m: float


def joints_of(s: Any) -> list[JointExport]:
    """Per-joint configs, designs and discrete checks of a loaded scenario ``s``.

    The check runs for every fixed-gain joint whatever ``controller.sampled_check`` says (a
    firmware header is the real thing); its outcome is in each :attr:`JointExport.verdict`.

    Raises
    ------
    NotExportable
        For a centralized controller or a soft-joint plant.
    ScenarioError
        When a design is infeasible or a config invalid (from :func:`ijc_rt.scenario.build`).
    """
    from ..scenario.build import drive_model, effective_inertia, servo_configs

    c = s.controller
    if c.type != "decentralized":
        raise NotExportable(f"controller.type = {c.type!r}: a centralized controller computes every joint's "
                            "torque together from the arm model; it has no per-joint ijc_servo_cfg_t "
                            "to export (export-c and export-fmu need controller.type = 'decentralized')")
    if s.plant.type != "rigid":
        raise NotExportable(f"plant.type = {s.plant.type!r}: soft-joint scenarios build their servos in the "
                            "soft-joint runner; export-c and export-fmu export rigid-arm scenarios only")
    if getattr(c, "schedule", "none") != "none":
        raise NotExportable(f"controller.schedule = {c.schedule!r}: the gains change at run time "
                            "(ijc_servo_set_gains), and a header holds one configuration per joint; export "
                            "the gains before or after the switch as their own scenario (schedule = 'none')")
    if c.adaptive is not None and c.adaptive.coordinates == "joint" and "adaptive" in c.scheme:
        raise NotExportable("controller.adaptive.coordinates = 'joint': the rig divides the motor-side "
                            "measurements by the gear before the servo (a host study of the thesis's "
                            "coordinates); the firmware is fed motor-side angles: export with 'motor'")
    t = np.arange(s.steps) * s.T
    q_d = s.trajectory.sample(t)[0]
    b_bar = effective_inertia(s, q_d)
    quiet = s.replace(controller=c.replace(sampled_check="off"))   # checked below, for every joint
    cfgs, gains = servo_configs(quiet, b_bar)
    k_m, T_m = drive_model(s.drives, b_bar)
    delay = bool(s.sensors.delay) if s.sensors is not None else False
    out = []
    for j, (cfg, g) in enumerate(zip(cfgs, gains)):
        verdict, poles = None, None
        if cfg.scheme != "adaptive":
            verdict = check(cfg, float(k_m[j]), float(T_m[j]), delay=delay, min_damping=c.min_damping,
                            on_fail="ignore")
            poles = sampled_loop(cfg, float(k_m[j]), float(T_m[j]), delay).s_poles()
        out.append(JointExport(j + 1, cfg, g, verdict, poles, float(k_m[j]), float(T_m[j])))
    return out


def validated_float_cfg(je: JointExport) -> Any:
    """The float-build ``ijc_servo_cfg_t`` of a joint, validated in BOTH precisions.

    Checks: the config in the double build, in the float build, and the float-rounded values
    (what the header holds) copied into the double build.

    Raises
    ------
    IjcConfigError
        Naming the joint and the field the core rejects.
    """
    where = f"joint {je.joint}"
    for prec in ("double", "float"):
        try:
            je.config.validate(prec)
        except IjcConfigError as exc:
            raise IjcConfigError(exc.code, exc.field, exc.value, exc.requirement,
                                 f"{where} ({prec} build)") from None
    fb, db = backend("float"), backend("double")
    cf = je.config.to_c(fb)
    cd = db.ffi.new(f"{CTYPE} *")
    db.lib.ijc_servo_cfg_default(cd)
    for p, v in cfg_values(fb, cf[0]).items():
        _set(cd[0], p, v)
    raise_for_code(int(db.lib.ijc_servo_validate(cd)), je.config.values(),
                   where=f"{where} (exported float values, double build)")
    return cf


def _fmt_poles(p: np.ndarray | None) -> str:
    if p is None or p.size == 0:
        return "-"
    p = sorted(p, key=lambda z: (abs(z), z.imag))
    seen: list[str] = []
    for z in p:
        if z.imag < -1e-9:
            continue
        seen.append(f"{z.real:.4g} +- {z.imag:.4g}j" if z.imag > 1e-9 else f"{z.real:.4g}")
    return ", ".join(seen)


def design_comment(je: JointExport) -> list[str]:
    """The comment lines of joint ``je``: scheme, drive, design figures, predicted poles, check verdict."""
    cfg, g, v = je.config, je.gains, je.verdict
    lines = [f"joint {je.joint}: scheme {cfg.scheme}, T = {cfg.T} s, drive k_m = {je.k_m:.6g} rad/(V s), "
             f"T_m = {je.T_m:.6g} s"]
    if g is not None:
        lines.append(f"  design: omega_n = {g.omega_n:.6g} rad/s, zeta = {g.zeta:.6g}, X_R = {g.X_R:.6g}, "
                     f"T_R = {g.T_R:.4g} s" + (f", real pole -{g.real_pole:.6g} rad/s" if g.real_pole else ""))
    elif cfg.scheme == "adaptive":
        a = cfg.adaptive
        lines.append(f"  adaptive velocity loop: model {a.model if a else '?'}, position gain c = K_P k_tp = "
                     f"{cfg.K_P * cfg.k_tp:.6g} 1/s (no fixed linear loop: no discrete check)")
    else:
        lines.append("  explicit gains from [controller.gains] (no design figures)")
    if v is not None:
        lines.append(f"  predicted poles (sampled-data loop, ln z / T) [rad/s]: {_fmt_poles(je.s_poles)}")
        lines.append(f"  discrete check: {'PASS' if v.ok else 'FAIL'} -- {v.message}")
    return lines


def scenario_file_text(source: str) -> str:
    """How the header names the scenario file: relative to the project for a shipped file."""
    from ..scenario.shipped import SCENARIO_DIR

    p = Path(source).resolve()
    try:
        return f"{p.relative_to(SCENARIO_DIR.parents[1])} (shipped)"
    except ValueError:
        return str(source)


def render(s: Any, joints: list[JointExport], forced: bool = False, precision: str = "float",
           notes: tuple[str, ...] = ()) -> str:
    """The header text for scenario ``s`` (loaded from a file) and its :func:`joints_of`
    (``notes``: extra lines for the file comment, e.g. where a tuned joint's model came from).

    ``precision='float'`` (the firmware's): float values, ``%.9g``; ``'double'`` (the host double
    build, e.g. inside a double FMU): double values, ``repr``, and an ``#error`` in a float build."""
    from .. import __version__

    fb = backend(precision)
    lib = fb.lib
    digest = hashlib.sha256(Path(s.source).read_bytes()).hexdigest()
    if fb.precision == "float":
        cfgs = [validated_float_cfg(je) for je in joints]
        values = "values of the float build (real_t = float), %.9g: exact binary32"
    else:
        for je in joints:
            validated_float_cfg(je)          # the same checks in both builds
        cfgs = [je.config.to_c(fb) for je in joints]
        values = "values of the double build (real_t = double), repr: exact binary64"
    n_leaf = len(leaf_fields(fb.ffi))
    adaptive = sum(1 << (je.joint - 1) for je in joints if je.config.scheme == "adaptive")
    top = [
        f"joint_config.h -- generated by ijc-rt {__version__} (ijc-rt export-c); do not edit.",
        f"scenario: {s.name}" + (f", variant {s.variant}" if s.variant else ""),
        f"file:     {scenario_file_text(s.source)}",
        f"sha256:   {digest}",
        f"core:     ijc_rt.h {int(lib.IJC_VERSION_MAJOR)}.{int(lib.IJC_VERSION_MINOR)}; {values}",
        f"Every one of the {n_leaf} members of {CTYPE} is set, for every joint; each config passed",
        "ijc_servo_validate in the double and the float build before this file was written.",
    ]
    top += list(notes)
    if forced:
        top.append("WARNING: exported with --force although a discrete check FAILED (see the joints).")
    out = ["/*"] + [f" * {ln}".rstrip() for ln in top] + [" */", f"#ifndef {GUARD}", f"#define {GUARD}",
                                                           '#include "ijc_rt.h"', ""]
    if fb.precision == "double":
        out += ["#if IJC_REAL_IS_FLOAT", '#error "these configs hold double values: build with real_t = double"',
                "#endif", ""]
    out += [f"#define IJC_JOINT_CONFIG_N {len(joints)}u",
            f"#define IJC_JOINT_CONFIG_ADAPTIVE_MASK 0x{adaptive:x}u   /* bit j: joint j+1 is adaptive */",
            "", f"static const {CTYPE} {ARRAY}[IJC_JOINT_CONFIG_N] = {{"]
    for je, cf in zip(joints, cfgs):
        out += ["    /*"] + [f"     * {ln}" for ln in design_comment(je)] + ["     */"]
        out.append(f"    [{je.joint - 1}] = {initializer(fb, cf[0], '    ')},")
    out += ["};", "", f"#endif /* {GUARD} */", ""]
    return "\n".join(out)


def export_c(scenario: str, variant: str | None = None, force: bool = False) -> tuple[str, list[JointExport]]:
    """Load ``scenario`` (a path or a shipped name), check and validate it, return the header text.

    Parameters
    ----------
    scenario : str
        A scenario file or a shipped name (:func:`ijc_rt.scenario.resolve`).
    variant : str, optional
        Merge ``[variants.NAME]`` over the file.
    force : bool
        Export even when a discrete check fails (the header says so).

    Returns
    -------
    (str, list of JointExport)

    Raises
    ------
    ScenarioError
        Unknown scenario or bad file (exit 2).
    NotExportable
        Centralized controller, soft plant, a non-finite value (exit 2).
    IjcConfigError
        A config the core rejects, naming joint and field (exit 2).
    CheckFailed
        A discrete check failed and not ``force`` (exit 1).
    """
    from .. import scenario as S

    s = S.load(S.resolve(scenario), variant=variant)
    joints = joints_of(s)
    failed = [(je.joint, je.verdict) for je in joints if je.verdict is not None and not je.verdict.ok]
    if failed and not force:
        raise CheckFailed(failed)  # type: ignore[arg-type]
    return render(s, joints, forced=bool(failed)), joints
