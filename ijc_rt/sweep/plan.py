"""Sweep plan: the points (grid x variants x Monte Carlo samples), the up-front value check,
grouping into batchable chunks and the plan hash that resume compares.

A point's scenario is the base TOML document with ``[set]`` and the point's overrides applied
(:func:`apply`); every axis value is run through :func:`ijc_rt.scenario.from_dict` (the same
keys and domains as scenario files) before anything starts.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..scenario import ScenarioError
from ..scenario.reader import Table
from ..scenario.schema import TABLES
from ..scenario.schema import key as schema_key
from .spec import Axis, SweepError, SweepSpec

PLAN_VERSION = 2
#: keys that may differ between the scenarios of ONE batched run (servo configs, payload mass);
#: any other override splits a chunk into groups that run separately
BATCH_PREFIXES = ("controller.",)
BATCH_EXCLUDE = {"controller.type", "controller.precision", "controller.target"}
BATCH_KEYS = {"payload.mass"}


def batchable(path: str) -> bool:
    """Whether scenarios differing only in key ``path`` can share one batched run."""
    return path in BATCH_KEYS or (path.startswith(BATCH_PREFIXES) and path not in BATCH_EXCLUDE)


def apply(raw: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """The TOML document ``raw`` with dotted-path ``overrides`` set, in order
    (``"controller.adaptive.lam"`` -> ``raw["controller"]["adaptive"]["lam"]``, tables created
    where missing; a table value replaces the whole table): the document a user would write
    with those values in one scenario file.

    Neither ``raw`` nor the values are changed: the tables on each override's path are copied
    (copy on write), everything else is shared with ``raw`` and ``overrides`` (the scenario
    parser only reads documents).

    Raises
    ------
    ScenarioError
        When a path runs through a key of the base that is not a table.
    """
    out = dict(raw)
    mine = {id(out)}                      # tables of ``out`` that are copies made here
    for path, v in overrides.items():
        parts = path.split(".")
        d = out
        for p in parts[:-1]:
            nxt = d.get(p)
            if nxt is None:
                nxt = {}
            elif not isinstance(nxt, dict):
                raise ScenarioError(path, v, f"{p!r} is not a table in the base scenario")
            elif id(nxt) not in mine:
                nxt = dict(nxt)
            mine.add(id(nxt))
            d[p] = nxt
            d = nxt
        d[parts[-1]] = v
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
        """Points with equal signatures can share one batched run (computed once per point: the
        plan orders by it and each chunk groups by it; a point's overrides are not changed)."""
        got = self.__dict__.get("_signature")
        if got is None:
            fixed = {k: v for k, v in self.overrides.items() if not batchable(k)}
            sig: list[Any] = [self.base, sorted(fixed.items())]
            pay = sorted(k for k in self.overrides if k.startswith("payload."))
            if pay:              # with and without a payload override do not share a run
                sig.append(pay)
            got = self.__dict__["_signature"] = json.dumps(sig, default=str)
        return got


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


def _runnable(s: Any, field: str, value: Any, src: str) -> None:
    """Refuse, before anything runs, a scenario kind sweeps do not run (soft joints, PIL)."""
    if s.plant.type != "rigid":
        raise SweepError(field, value, f"plant.type = {s.plant.type!r} (a soft-joint scenario): sweeps run "
                                       f"rigid-arm scenarios only; run it alone with `ijc-rt run`", src)
    if s.controller.target != "host":
        raise SweepError(field, value, f"controller.target = {s.controller.target!r}: sweeps run on the host "
                                       f"only (the PIL target runs one scenario at a time with `ijc-rt run`)", src)


def check(spec: SweepSpec, pts: list[Point]) -> None:
    """Check every axis value before anything runs: each variant combination with the base and
    ``[set]`` through the scenario parser, then each grid value (with that combination) and
    the extreme Monte Carlo draws as the point's scenario, every draw against its key's domain.
    Soft-joint and PIL scenarios are refused (sweeps run rigid arms on the host), and so is a
    chunk too large for the memory.

    A point's scenario is read as the sweep engine reads it (:func:`ijc_rt.sweep.batch.point_scenario`:
    only the ``[controller]``/``[payload]`` tables of a value of those re-read), which equals the
    full scenario parse; the parsed groups stay cached for the run in this process.

    Raises
    ------
    SweepError
        ``axes.<name>`` (or ``set.<key>``, ``sweep.base``, ``sweep.chunk``) with the value and the reason.
    """
    from ..scenario.resources import check_memory
    from . import batch as Bt

    src = spec.source
    task = Bt.Task(-1, [], spec.bases, spec.metrics, spec.metrics_from)
    bkeys = Bt.base_keys(task)

    def scenario(base: str, ov: dict[str, Any], field: str, value: Any, ref: dict[str, Any] | None = None) -> Any:
        p = Point(-1, {}, base, ov, -1, -1)
        try:
            if ref is not None:          # a value of a batchable key: read as the engine does
                g = Bt.group_of(task, Point(-1, {}, base, ref, -1, -1), bkeys)
                s = Bt.point_scenario(task, g, p)
            else:
                s = Bt.group_of(task, p, bkeys).s0
        except ScenarioError as exc:
            msg = str(exc)
            msg = msg[len(base) + 2:] if msg.startswith(f"{base}: ") else msg
            raise SweepError(field, value, f"{base} + sweep: {msg}", src) from None
        _runnable(s, field, value, src)
        return s

    for k, v in spec.set.items():
        try:
            _domain(k, v)
        except ScenarioError as exc:
            raise SweepError(f"set.{k}", v, exc.why, src) from None
    s_set = scenario(spec.base, dict(spec.set), "set" if spec.set else "sweep.base",
                     spec.set if spec.set else spec.base)
    try:
        check_memory(s_set.duration, s_set.T, min(spec.chunk, max(len(pts), 1)), None)
    except ScenarioError as exc:
        raise SweepError("sweep.chunk", spec.chunk, f"a chunk of this size is too large: {exc.why}", src) from None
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
        scenario(base, ov, field, names or spec.set)
        for a in plain:
            if a.name in ignored:
                continue
            if a.kind == "grid":
                values = list(a.values)
                for x in values:
                    try:
                        _domain(a.name, x)
                    except ScenarioError as exc:
                        raise SweepError(f"axes.{a.name}", x, exc.why, src) from None
            else:
                draws = [p.overrides[a.name] for p in pts]
                for x in draws:
                    try:
                        _domain(a.name, x)
                    except ScenarioError as exc:
                        raise SweepError(f"axes.{a.name}", x, f"a draw of {a.dist}: {exc.why}", src) from None
                values = [min(draws), max(draws)]
            for x in values:
                scenario(base, {**ov, a.name: x}, f"axes.{a.name}", x, ref=ov if batchable(a.name) else None)


@dataclass
class Chunk:
    """One task: ``index``, the points it runs and ``hash`` (plan hash + index + point ids)."""

    index: int
    points: list[Point]
    hash: str


def plan_hash(spec: SweepSpec, pts: list[Point]) -> str:
    """SHA-256 of everything that determines the results (bases, points, metrics); the chunk
    size is not part of it (it is part of each chunk's hash)."""
    doc = {"version": PLAN_VERSION, "bases": spec.bases, "metrics": spec.metrics,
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
        ch = hashlib.sha256(f"{h}:{spec.chunk}:{i // spec.chunk}:{[p.id for p in part]}".encode()).hexdigest()[:16]
        out.append(Chunk(i // spec.chunk, part, ch))
    return h, out
