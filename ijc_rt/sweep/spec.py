"""Sweep files (TOML): parse and validate.

A sweep file names a base scenario, fixed overrides, axes and what to keep::

    [sweep]
    name = "payload_robustness"       # default: the file stem
    base = "thesis_5_3"               # shipped scenario name, or a path relative to this file
    chunk = 40                        # scenarios per chunk (one batched run, one Dask task)
    samples = 0                       # Monte Carlo samples per grid point (> 0 with a distribution axis)
    seed = 0                          # Monte Carlo seed
    metrics = ["cart_max_err", "max_err"]
    metrics_from = 0.0                # [s] metric window start, or "learn_time"

    [set]                             # overrides applied to every point
    "controller.sampled_check" = "warn"

    [axes]
    "payload.mass" = [1.0, 3.0, 5.4]                         # grid axis: any scenario key table.key
    "controller.zeta" = {dist = "uniform", lo = 0.6, hi = 1.0}  # Monte Carlo axis
    control = [{name = "fixed", ignore = ["controller.adaptive.lam"]},
               {name = "adaptive 1", set = {"controller.scheme" = "adaptive"}}]   # variant axis

Every value is checked against the scenario schema (:mod:`ijc_rt.scenario.schema`) by
:func:`ijc_rt.sweep.plan.check` before anything runs; this module checks the file's shape.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..scenario import SCENARIO_DIR

#: the keys of ``[sweep]``: key -> (type, default, meaning); docs/sweeps.md's table is generated from it
SWEEP_FIELDS: dict[str, tuple[str, str, str]] = {
    "name": ("string", "the file stem", "the sweep's name (default output directory out/sweeps/<name>)"),
    "description": ("string", '""', "one line for report.md"),
    "base": ("string", "required", "the base scenario: a shipped name (thesis_5_3) or a path relative to the file"),
    "chunk": ("integer >= 1", "50", "scenarios per chunk: one batched run, one Dask task, one Parquet file"),
    "samples": ("integer >= 0", "0", "Monte Carlo samples per grid point (>= 1 with a distribution axis)"),
    "seed": ("integer >= 0", "0", "Monte Carlo seed: sample i is drawn from numpy.random.default_rng([seed, i])"),
    "metrics": ("list of metric names", '["max_err", "cart_max_err"]', "the result columns (table below)"),
    "metrics_from": ('time >= 0 [s] or "learn_time"', "0.0", "start of the metric window; \"learn_time\": after "
                     "each point's adaptive learning period (0 for fixed-gain points)"),
}
SWEEP_KEYS = set(SWEEP_FIELDS)
DISTS = {"uniform": ("lo", "hi"), "loguniform": ("lo", "hi"), "normal": ("mean", "std")}
#: the fields of a distribution axis: field -> meaning
DIST_FIELDS: dict[str, str] = {
    "dist": '"uniform" (lo, hi), "loguniform" (lo > 0, hi) or "normal" (mean, std > 0)',
    "lo, hi": "bounds of uniform/loguniform draws; for normal, optional clipping bounds",
    "mean, std": "of a normal distribution",
    "integer": "true: every draw rounded to an integer (an integer key such as sensors.encoder_cpr)",
}
#: the fields of one variant of a variant axis: field -> meaning
VARIANT_FIELDS: dict[str, str] = {
    "name": "required, unique: the value recorded in the axis column",
    "set": "a table of overrides (dotted scenario keys) applied on top of [set] for this variant",
    "base": "another base scenario for this variant (a shipped name or a path)",
    "ignore": "names of other axes this variant does not depend on: taken once, recorded as empty",
}
#: the keys of ``[report]``: key -> meaning
REPORT_FIELDS: dict[str, str] = {
    "metric": "the metric column plotted (default: the first metric column)",
    "by": "an axis: one heatmap panel / one line / one histogram per value of it",
    "largest": "{axis = \"<grid axis>\", max = {<column> = bound, ...}}: per combination of the other grid "
               "axes, the largest value of that axis whose run is ok and within every bound",
}
#: metric families (per joint ones expand to ``<name>_j1`` ..) and their units
METRICS: dict[str, tuple[bool, str]] = {
    "max_err": (True, "rad, rad, m"), "rms_err": (True, "rad, rad, m"), "final_err": (True, "rad, rad, m"),
    "peak_voltage": (True, "V"), "sat_time": (True, "s"), "faults": (True, "samples"),
    "x_r_meas": (True, "- (V s/rad, motor side)"), "cart_max_err": (False, "m"),
    "err_trace": (True, "rad, rad, m"),
}
#: metric families stored as a list of floats per row (one per sample), not one float
LIST_METRICS = {"err_trace"}

#: what each metric family is
METRIC_DOCS: dict[str, str] = {
    "max_err": "largest |joint error| in the window, joint side",
    "rms_err": "RMS joint error in the window, joint side",
    "final_err": "joint error at the last sample",
    "peak_voltage": "largest |applied motor voltage|",
    "sat_time": "time the command spent saturated",
    "faults": "samples with a fault bit set",
    "x_r_meas": "measured disturbance rejection X_R = |V_d| / error area, per [[disturbance]] joint "
                "(0.2 s before vs during the step)",
    "cart_max_err": "largest gripper position error (Cartesian paths; NaN for joint-space paths)",
    "err_trace": "the joint-side error of every sample, stored as a list per row (from t = 0, whatever "
                 "metrics_from)",
}


def metric_unit(column: str) -> str:
    """The unit of a metric column (``max_err_j3`` -> ``m``)."""
    fam, _, j = column.rpartition("_j")
    if column in METRICS:
        fam, j = column, ""
    units = METRICS[fam][1]
    if fam == "x_r_meas":
        return units
    parts = [u.strip() for u in units.split(",")]
    return parts[int(j) - 1] if j and len(parts) == 3 else parts[0] if len(parts) == 1 else units
SWEEP_DIR = Path(__file__).resolve().parent / "files"
"""The shipped sweep files (package data; ``sweeps/`` at the repository root holds the same)."""


class SweepError(ValueError):
    """A sweep file problem, naming the field (``axes.payload.mass``), the value and why."""

    def __init__(self, field_: str, value: Any, why: str, source: str = "") -> None:
        self.field, self.value, self.why = field_, value, why
        where = f"{source}: " if source else ""
        super().__init__(f"{where}[{field_}] = {value!r}: {why}")


@dataclass
class Axis:
    """One axis: ``kind`` is ``grid`` (``values``), ``variant`` (``values`` are dicts with
    ``name``, ``set``, ``base``, ``ignore``) or ``dist`` (``dist`` with its parameters)."""

    name: str
    kind: str
    values: list[Any] = field(default_factory=list)
    dist: dict[str, Any] = field(default_factory=dict)


@dataclass
class SweepSpec:
    """A parsed sweep file (see the module docstring)."""

    name: str
    description: str
    base: str
    chunk: int
    samples: int
    seed: int
    metrics: list[str]
    metrics_from: float | str
    set: dict[str, Any]
    axes: list[Axis]
    report: dict[str, Any]
    source: str
    bases: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def columns(self) -> list[str]:
        """The metric columns of the result table."""
        out = []
        for m in self.metrics:
            fam = m.rsplit("_j", 1)[0] if m not in METRICS else m
            per_joint = METRICS[fam][0]
            out += [f"{m}_j{j}" for j in (1, 2, 3)] if (per_joint and m == fam) else [m]
        return out


def resolve_base(name: str, rel: Path) -> Path:
    """A base scenario: a shipped name (``thesis_5_3``) or a path (relative to ``rel``)."""
    for cand in (SCENARIO_DIR / f"{name}.toml", SCENARIO_DIR / name, rel / name, Path(name)):
        if cand.is_file():
            return cand
    shipped = ", ".join(sorted(p.stem for p in SCENARIO_DIR.glob("*.toml")))
    raise SweepError("sweep.base", name, f"no such scenario (shipped: {shipped}; or a file path)")


def _read_base(name: str, rel: Path) -> dict[str, Any]:
    p = resolve_base(name, rel)
    try:
        raw = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SweepError("sweep.base", name, f"not valid TOML: {exc}") from None
    raw.setdefault("scenario", {}).setdefault("name", p.stem)
    return raw


def _metric_ok(m: Any) -> bool:
    if not isinstance(m, str):
        return False
    if m in METRICS:
        return True
    fam, _, j = m.rpartition("_j")
    return fam in METRICS and METRICS[fam][0] and j in ("1", "2", "3")


def _axis(name: str, v: Any, src: str) -> Axis:
    f = f"axes.{name}"
    if isinstance(v, dict):
        d = v.get("dist")
        if d not in DISTS:
            raise SweepError(f, v, f"a distribution needs dist = one of {sorted(DISTS)}", src)
        need = DISTS[d]
        allowed = set(need) | {"dist", "lo", "hi", "integer"}
        for k in v:
            if k not in allowed:
                raise SweepError(f"{f}.{k}", v[k], f"unknown field (allowed: {', '.join(sorted(allowed))})", src)
        for k in need:
            x = v.get(k)
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise SweepError(f"{f}.{k}", x, "must be a finite number", src)
        if d != "normal" and not v["lo"] < v["hi"]:
            raise SweepError(f"{f}.hi", v["hi"], f"must be > lo = {v['lo']}", src)
        if d == "loguniform" and v["lo"] <= 0:
            raise SweepError(f"{f}.lo", v["lo"], "loguniform needs lo > 0", src)
        if d == "normal" and v["std"] <= 0:
            raise SweepError(f"{f}.std", v["std"], "must be > 0", src)
        if "." not in name:
            raise SweepError(f, v, "a distribution axis must be a scenario key (table.key)", src)
        return Axis(name, "dist", dist=dict(v))
    if not isinstance(v, list) or not v:
        raise SweepError(f, v, "an axis is a non-empty list of values, a list of variants or a "
                               "distribution {dist = ..., lo, hi}", src)
    if all(isinstance(x, dict) for x in v):
        names = []
        for i, x in enumerate(v):
            for k in x:
                if k not in ("name", "set", "base", "ignore"):
                    raise SweepError(f"{f}[{i}].{k}", x[k], "unknown field (allowed: base, ignore, name, set)", src)
            if not isinstance(x.get("name"), str) or not x["name"]:
                raise SweepError(f"{f}[{i}].name", x.get("name"), "every variant needs a name", src)
            if not isinstance(x.get("set", {}), dict):
                raise SweepError(f"{f}[{i}].set", x.get("set"), "must be a table of overrides", src)
            ign = x.get("ignore", [])
            if not isinstance(ign, list) or not all(isinstance(a, str) for a in ign):
                raise SweepError(f"{f}[{i}].ignore", ign, "must be a list of axis names", src)
            names.append(x["name"])
        if len(set(names)) != len(names):
            raise SweepError(f, names, "variant names must be unique", src)
        return Axis(name, "variant", values=[dict(x) for x in v])
    if any(isinstance(x, dict) for x in v):
        raise SweepError(f, v, "mixes variants (tables) and plain values", src)
    if "." not in name:
        raise SweepError(f, v, "not a scenario key (table.key such as controller.omega_n) and not a list "
                               "of variants", src)
    if len({repr(x) for x in v}) != len(v):
        raise SweepError(f, v, "repeated values", src)
    return Axis(name, "grid", values=list(v))


def parse(raw: dict[str, Any], source: str = "<dict>", rel: Path | None = None) -> SweepSpec:
    """Check the shape of a parsed sweep document (values are checked by :func:`ijc_rt.sweep.plan.check`)."""
    src = source
    rel = rel if rel is not None else Path(".")
    for k in raw:
        if k not in ("sweep", "set", "axes", "report"):
            raise SweepError(k, raw[k], "unknown table (allowed: axes, report, set, sweep)", src)
    sw = raw.get("sweep")
    if not isinstance(sw, dict):
        raise SweepError("sweep", sw, "a [sweep] table is required", src)
    for k in sw:
        if k not in SWEEP_KEYS:
            raise SweepError(f"sweep.{k}", sw[k], f"unknown key (allowed: {', '.join(sorted(SWEEP_KEYS))})", src)

    def num(k: str, default: int, lo: int) -> int:
        v = sw.get(k, default)
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise SweepError(f"sweep.{k}", v, f"must be an integer >= {lo}", src)
        return int(v)

    base = sw.get("base")
    if not isinstance(base, str):
        raise SweepError("sweep.base", base, "required: a shipped scenario name or a file path", src)
    metrics = sw.get("metrics", ["max_err", "cart_max_err"])
    if not isinstance(metrics, list) or not metrics or not all(_metric_ok(m) for m in metrics):
        bad = metrics if not isinstance(metrics, list) else [m for m in metrics if not _metric_ok(m)]
        raise SweepError("sweep.metrics", bad, f"metrics are names from {sorted(METRICS)} (per-joint ones "
                                               f"also as <name>_j1..3)", src)
    mf = sw.get("metrics_from", 0.0)
    if not (mf == "learn_time" or (isinstance(mf, (int, float)) and not isinstance(mf, bool)
                                    and math.isfinite(mf) and mf >= 0)):
        raise SweepError("sweep.metrics_from", mf, "must be a time >= 0 [s] or \"learn_time\"", src)
    sets = raw.get("set", {})
    if not isinstance(sets, dict):
        raise SweepError("set", sets, "must be a table of scenario overrides", src)
    ax_raw = raw.get("axes")
    if not isinstance(ax_raw, dict) or not ax_raw:
        raise SweepError("axes", ax_raw, "an [axes] table with at least one axis is required", src)
    axes = [_axis(n, v, src) for n, v in ax_raw.items()]
    samples = num("samples", 0, 0)
    if any(a.kind == "dist" for a in axes) and samples < 1:
        raise SweepError("sweep.samples", samples, "a distribution axis needs samples >= 1", src)
    if samples and not any(a.kind == "dist" for a in axes):
        raise SweepError("sweep.samples", samples, "samples without a distribution axis", src)
    names = {a.name for a in axes}
    for a in axes:
        for i, v in enumerate(a.values if a.kind == "variant" else []):
            for ig in v.get("ignore", []):
                if ig not in names or ig == a.name:
                    raise SweepError(f"axes.{a.name}[{i}].ignore", ig, f"not another axis ({sorted(names)})", src)
    rep = raw.get("report", {})
    if not isinstance(rep, dict):
        raise SweepError("report", rep, "must be a table", src)
    for k in rep:
        if k not in REPORT_FIELDS:
            raise SweepError(f"report.{k}", rep[k], f"unknown key (allowed: {', '.join(sorted(REPORT_FIELDS))})", src)
    if "by" in rep and rep["by"] not in names:
        raise SweepError("report.by", rep["by"], f"not an axis ({sorted(names)})", src)
    spec = SweepSpec(name=str(sw.get("name", Path(source).stem)), description=str(sw.get("description", "")),
                     base=base, chunk=num("chunk", 50, 1), samples=samples, seed=num("seed", 0, 0),
                     metrics=list(metrics), metrics_from=mf if isinstance(mf, str) else float(mf), set=dict(sets),
                     axes=axes, report=dict(rep), source=src)
    if "metric" in rep and rep["metric"] not in spec.columns:
        raise SweepError("report.metric", rep["metric"], f"not a metric column ({spec.columns})", src)
    lg = rep.get("largest")
    if lg is not None:
        if not isinstance(lg, dict) or lg.get("axis") not in names or set(lg) - {"axis", "max"} \
                or not isinstance(lg.get("max", {}), dict) or any(m not in spec.columns for m in lg.get("max", {})):
            raise SweepError("report.largest", lg, "must be {axis = <axis>, max = {<metric column> = bound}}", src)
    spec.bases[base] = _read_base(base, rel)
    for a in axes:
        for v in a.values if a.kind == "variant" else []:
            if "base" in v:
                if not isinstance(v["base"], str):
                    raise SweepError(f"axes.{a.name}.base", v["base"], "must be a scenario name or path", src)
                if v["base"] not in spec.bases:
                    spec.bases[v["base"]] = _read_base(v["base"], rel)
    return spec


def load_spec(path: str | Path) -> SweepSpec:
    """Read a sweep file: a path, or the name of a shipped sweep (``payload_robustness``).

    Raises
    ------
    SweepError
        Naming the field, the value and why (``file`` for a missing or malformed file).
    """
    p = Path(path)
    if not p.is_file():
        for cand in (SWEEP_DIR / f"{path}.toml", SWEEP_DIR / str(path)):
            if cand.is_file():
                p = cand
                break
        else:
            shipped = ", ".join(sorted(q.stem for q in SWEEP_DIR.glob("*.toml")))
            raise SweepError("file", str(path), f"no such sweep file (shipped: {shipped})")
    try:
        raw = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SweepError("file", str(p), f"not valid TOML: {exc}") from None
    return parse(raw, source=str(p), rel=p.parent)
