"""Sweep plan: the points (grid x variants x Monte Carlo samples), the up-front value check,
grouping into batchable chunks and the plan hash that resume compares.

A point's scenario is the base TOML document with ``[set]`` and the point's overrides applied
(:func:`apply`); every axis value is run through :func:`ijc_rt.scenario.from_dict` (the same
keys and domains as scenario files) before anything starts.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..scenario import ScenarioError, from_dict
from ..scenario.reader import Table
from ..scenario.schema import TABLES
from ..scenario.schema import key as schema_key
from .spec import Axis, SweepError, SweepSpec

PLAN_VERSION = 1
#: keys that may differ between the scenarios of ONE batched run (servo configs, payload mass);
#: any other override splits a chunk into groups that run separately
BATCH_PREFIXES = ("controller.",)
BATCH_EXCLUDE = {"controller.type", "controller.precision", "controller.target"}
BATCH_KEYS = {"payload.mass"}


def batchable(path: str) -> bool:
    """Whether scenarios differing only in key ``path`` can share one batched run."""
    return path in BATCH_KEYS or (path.startswith(BATCH_PREFIXES) and path not in BATCH_EXCLUDE)


def apply(raw: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """A deep copy of the TOML document ``raw`` with dotted-path ``overrides`` set
    (``"controller.adaptive.lam"`` -> ``raw["controller"]["adaptive"]["lam"]``)."""
    out = copy.deepcopy(raw)
    for path, v in overrides.items():
        parts = path.split(".")
        d = out
        for p in parts[:-1]:
            nxt = d.setdefault(p, {})
            if not isinstance(nxt, dict):
                raise ScenarioError(path, v, f"{p!r} is not a table in the base scenario")
            d = nxt
        d[parts[-1]] = copy.deepcopy(v)
    return out


@dataclass
class Point:
    """One scenario of the sweep: ``id`` (plan order), ``axes`` (axis name -> recorded value,
    None where a variant ignores the axis), ``base`` name, ``overrides`` (dotted path -> value),
    ``seed`` and ``sample`` (Monte Carlo; -1 on a pure grid)."""

    id: int
    axes: dict[str, Any]
    base: str
    overrides: dict[str, Any]
    seed: int
    sample: int

    def signature(self) -> str:
        """Points with equal signatures can share one batched run."""
        fixed = {k: v for k, v in self.overrides.items() if not batchable(k)}
        return json.dumps([self.base, sorted(fixed.items())], default=str)


def _draw(a: Axis, rng: np.random.Generator) -> float:
    d = a.dist
    if d["dist"] == "uniform":
        x = rng.uniform(d["lo"], d["hi"])
    elif d["dist"] == "loguniform":
        x = math.exp(rng.uniform(math.log(d["lo"]), math.log(d["hi"])))
    else:
        x = rng.normal(d["mean"], d["std"])
        x = min(max(x, d.get("lo", -math.inf)), d.get("hi", math.inf))
    return int(round(x)) if d.get("integer") else float(x)


def points(spec: SweepSpec) -> list[Point]:
    """Every point: the product of the grid and variant axes (axes a variant ignores taken once),
    times ``samples`` Monte Carlo draws of the distribution axes (sample ``i`` drawn from
    ``numpy.random.default_rng([seed, i])``, so a draw does not depend on the sample count)."""
    grid = [a for a in spec.axes if a.kind != "dist"]
    dist = [a for a in spec.axes if a.kind == "dist"]
    combos: list[dict[str, Any]] = []
    seen: set[str] = set()
    for vals in itertools.product(*[a.values for a in grid]):
        chosen = dict(zip([a.name for a in grid], vals))
        ignored = {ig for a in grid if a.kind == "variant" for ig in chosen[a.name].get("ignore", [])}
        for ig in ignored:
            chosen[ig] = None
        k = json.dumps([(n, v) for n, v in chosen.items()], default=str, sort_keys=True)
        if k not in seen:
            seen.add(k)
            combos.append(chosen)
    out: list[Point] = []
    n_samples = spec.samples if dist else 1
    for chosen in combos:
        for i in range(n_samples):
            base, ov, rec = spec.base, dict(spec.set), {}
            for a in grid:
                v = chosen[a.name]
                if v is None:
                    rec[a.name] = None
                elif a.kind == "variant":
                    base = v.get("base", base)
                    ov.update(v.get("set", {}))
                    rec[a.name] = v["name"]
                else:
                    ov[a.name] = v
                    rec[a.name] = v
            if dist:
                rng = np.random.default_rng([spec.seed, i])
                for a in dist:
                    rec[a.name] = ov[a.name] = _draw(a, rng)
            out.append(Point(len(out), rec, base, ov, spec.seed if dist else -1, i if dist else -1))
    return out


def _domain(path: str, v: Any) -> None:
    """Check one value against the schema key at ``path`` (raises ScenarioError); a whole
    table (``disturbance``, ``trajectory.segment``) is left to the scenario parser."""
    if path in TABLES:
        return
    try:
        k = schema_key(path)
    except KeyError:
        raise ScenarioError(path, v, "not a scenario key (see docs/scenarios.md)") from None
    if k.kind in ("table", "list", "schemes"):   # read by the parser itself (checked by from_dict)
        return
    Table({k.name: v}, k.table, "").get(k.name)


def check(spec: SweepSpec, pts: list[Point]) -> None:
    """Check every axis value before anything runs: each grid value and each variant with the
    base and ``[set]`` through the scenario parser, every Monte Carlo draw against its key's
    domain, and the extreme draws through the parser.

    Raises
    ------
    SweepError
        ``axes.<name>`` (or ``set.<key>``) with the value and the scenario parser's reason.
    """
    src = spec.source

    def parse(base: str, ov: dict[str, Any], field: str, value: Any) -> None:
        try:
            from_dict(apply(spec.bases[base], ov), source=f"{base} + sweep")
        except ScenarioError as exc:
            raise SweepError(field, value, str(exc), src) from None

    for k, v in spec.set.items():
        try:
            _domain(k, v)
        except ScenarioError as exc:
            raise SweepError(f"set.{k}", v, exc.why, src) from None
    parse(spec.base, dict(spec.set), "set", spec.set)
    variants = [a for a in spec.axes if a.kind == "variant"]
    plain = [a for a in spec.axes if a.kind != "variant"]
    for vv in itertools.product(*[a.values for a in variants]) if variants else [()]:
        base, ov, names = spec.base, dict(spec.set), []
        ignored = {ig for v in vv for ig in v.get("ignore", [])}
        for a, v in zip(variants, vv):
            if a.name in ignored:                      # a variant axis another variant ignores (as points())
                continue
            base = v.get("base", base)
            ov.update(v.get("set", {}))
            names.append(v["name"])
            for k, x in v.get("set", {}).items():
                try:
                    _domain(k, x)
                except ScenarioError as exc:
                    raise SweepError(f"axes.{a.name}", v["name"], f"set.{k}: {exc}", src) from None
        field = "axes." + "/".join(a.name for a in variants) if variants else "set"
        parse(base, ov, field, names or spec.set)
        for a in plain:
            if a.name in ignored:
                continue
            if a.kind == "grid":
                for x in a.values:
                    try:
                        _domain(a.name, x)
                    except ScenarioError as exc:
                        raise SweepError(f"axes.{a.name}", x, exc.why, src) from None
                    parse(base, {**ov, a.name: x}, f"axes.{a.name}", x)
            else:
                draws = [p.overrides[a.name] for p in pts]
                for x in draws:
                    try:
                        _domain(a.name, x)
                    except ScenarioError as exc:
                        raise SweepError(f"axes.{a.name}", x, f"a draw of {a.dist}: {exc.why}", src) from None
                for x in (min(draws), max(draws)):
                    parse(base, {**ov, a.name: x}, f"axes.{a.name}", x)


@dataclass
class Chunk:
    """One task: ``index``, the points it runs and ``hash`` (plan hash + index + point ids)."""

    index: int
    points: list[Point]
    hash: str


def plan_hash(spec: SweepSpec, pts: list[Point]) -> str:
    """SHA-256 of everything that determines the results (bases, points, metrics, chunking)."""
    doc = {"version": PLAN_VERSION, "bases": spec.bases, "chunk": spec.chunk, "metrics": spec.metrics,
           "metrics_from": spec.metrics_from,
           "points": [(p.id, p.base, sorted(p.overrides.items()), p.seed, p.sample) for p in pts]}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=repr).encode()).hexdigest()


def chunks(spec: SweepSpec, pts: list[Point]) -> tuple[str, list[Chunk]]:
    """The plan hash and the chunks: points ordered by batch signature (stable), cut every
    ``spec.chunk`` points; a chunk may hold several signatures (each one batched run)."""
    h = plan_hash(spec, pts)
    order = sorted(pts, key=lambda p: p.signature())
    out = []
    for i in range(0, len(order), spec.chunk):
        part = order[i:i + spec.chunk]
        ch = hashlib.sha256(f"{h}:{i // spec.chunk}:{[p.id for p in part]}".encode()).hexdigest()[:16]
        out.append(Chunk(i // spec.chunk, part, ch))
    return h, out
