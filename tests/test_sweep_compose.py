"""A sweep point's scenario is the scenario a user would write by hand: the base file with the
``[set]`` and axis values written into it.  Property over the shipped rigid-arm scenarios:
random key sets drawn from the scenario schema for ``[set]`` and ``[axes]`` (random values in
each key's domain); every point the engine reads (:func:`ijc_rt.sweep.batch.point_scenario`,
grouped as the engine groups them) equals ``from_dict`` of that hand-written TOML text, or
both refuse it with the same message."""
from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from typing import Any

import numpy as np
import pytest

pytest.importorskip("pyarrow", reason="the sweep extra (ijc_rt[sweep]) is installed by make test")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from ijc_rt import scenario as S  # noqa: E402
from ijc_rt.scenario import schema  # noqa: E402
from ijc_rt.sweep import SweepError, parse  # noqa: E402
from ijc_rt.sweep import batch as B  # noqa: E402
from ijc_rt.sweep.plan import batchable, points  # noqa: E402

RIGID = ["default", "thesis_5_2", "thesis_5_3", "thesis_5_4_1", "thesis_5_4_2", "centralized_pd_gravity"]
TABLES = ("scenario", "controller", "controller.adaptive", "payload", "sensors", "drives")
POOL = [k for k in schema.KEYS if k.table in TABLES and k.kind in ("num", "int", "bool", "str", "joint")
        and k.path not in ("scenario.name", "scenario.description", "scenario.variant")
        and (k.kind != "str" or k.choices)]
#: the keys points of one batched run differ in (the engine re-reads only their tables)
BATCHABLE = [k for k in POOL if batchable(k.path)]


def value(k: schema.Key) -> st.SearchStrategy:
    """A value of key ``k`` inside its domain (bounds, choices, integer-valued)."""
    if k.kind == "bool":
        return st.booleans()
    if k.kind == "str":
        return st.sampled_from(k.choices)
    lo = k.lo if k.lo is not None else -10.0
    hi = k.hi if k.hi is not None else max(lo + 10.0, 10.0)
    hi = min(hi, lo + 1e3)
    if k.kind == "int" or k.integer:
        return st.integers(int(math.ceil(lo)) + (1 if k.lo_open else 0), int(math.floor(hi)))
    d = k.default
    d = d[0] if isinstance(d, (list, tuple)) and d else d
    if isinstance(d, (int, float)) and not isinstance(d, bool) and d:
        # near the default (0.6 .. 1.6 of it), inside the domain: mostly runnable scenarios
        a, b = max(lo, 0.6 * d if d > 0 else 1.6 * d), min(hi, 1.6 * d if d > 0 else 0.6 * d)
        if a < b:
            lo, hi = a, b
    x = st.floats(lo, hi, exclude_min=k.lo_open, exclude_max=k.hi_open, allow_nan=False, allow_subnormal=False)
    return st.one_of(x, st.lists(x, min_size=3, max_size=3)) if k.kind == "joint" else x


@st.composite
def sweep_doc(draw: Any) -> dict[str, Any]:
    base = draw(st.sampled_from(RIGID))
    keys = draw(st.lists(st.sampled_from(POOL), min_size=1, max_size=4, unique_by=lambda k: k.path))
    n_set = draw(st.integers(0, len(keys) - 1))
    sets = {k.path: draw(value(k)) for k in keys[:n_set]}
    axes = {}
    for k in keys[n_set:]:
        vals = draw(st.lists(value(k), min_size=1, max_size=2, unique_by=repr))
        axes[k.path] = vals
    kb = draw(st.one_of(st.just(schema.key("payload.mass")), st.sampled_from(BATCHABLE)))
    axes[kb.path] = draw(st.lists(value(kb), min_size=2, max_size=3, unique_by=repr))   # one batched axis
    sets.pop(kb.path, None)
    if any(p.startswith("controller.adaptive.") for p in [*sets, *axes]):
        sets["controller.scheme"] = "adaptive"  # an [controller.adaptive] table needs the scheme
        axes.pop("controller.scheme", None)
    if kb.path == "payload.mass" and draw(st.booleans()):
        sets.setdefault("payload.time", 0.5)    # the issue's case: a base without [payload]
    return {"sweep": {"base": base, "chunk": 3}, "set": sets, "axes": axes}


def by_hand(base_raw: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """The test's own writing of the values into the document (nested tables, replaced keys)."""
    doc = json.loads(json.dumps(base_raw))
    for path, v in overrides.items():
        *tabs, last = path.split(".")
        d = doc
        for t in tabs:
            d = d.setdefault(t, {})
        d[last] = v
    return doc


def toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v) if math.isfinite(v) else ("nan" if v != v else ("inf" if v > 0 else "-inf"))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"


def toml_text(doc: dict[str, Any]) -> str:
    """The document as a TOML file (one inline value per top-level key)."""
    return "\n".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in doc.items()) + "\n"


def same(a: Any, b: Any) -> bool:
    """Deep equality of parsed scenarios (dataclasses, arrays, NaN equal to NaN)."""
    if dataclasses.is_dataclass(a) and dataclasses.is_dataclass(b):
        return type(a) is type(b) and all(same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True
    return bool(a == b)


FIELDS = ("name", "description", "duration", "T", "substep", "plant", "controller", "payload", "disturbances",
          "drive_spec", "sensor_spec", "trajectory_spec", "cartesian")


def outcome(f: Any) -> Any:
    try:
        return f()
    except S.ScenarioError as exc:
        return ("refused", str(exc))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sweep_doc())
def test_every_point_equals_the_scenario_written_by_hand(doc):
    try:
        spec = parse(doc, source="drawn.toml", rel=S.SCENARIO_DIR)
    except SweepError:
        return                                  # e.g. two drawn values equal as repr: not a sweep
    task = B.Task(0, [], spec.bases, spec.metrics, spec.metrics_from)
    bkeys = B.base_keys(task)
    pts = points(spec)[:6]
    groups: dict[str, list] = {}
    for p in pts:
        groups.setdefault(p.signature(), []).append(p)
    for grp in groups.values():
        try:
            g = B.group_of(task, grp[0], bkeys)
        except S.ScenarioError:
            continue                            # the engine reads such a group point by point, in full
        for p in grp:
            text = toml_text(by_hand(spec.bases[p.base], p.overrides))
            want = outcome(lambda: S.from_dict(tomllib.loads(text), source=p.base))
            got = outcome(lambda: B.point_scenario(task, g, p))
            if isinstance(want, tuple) or isinstance(got, tuple):
                assert got == want, (p.overrides, got, want)
            else:
                for f in FIELDS:
                    assert same(getattr(got, f), getattr(want, f)), (f, p.overrides)


def test_the_issue_case_payload_time_and_mass_in_set_with_a_mass_axis(tmp_path):
    """thesis_5_2 has no [payload]: "payload.time"/"payload.mass" in [set], an axis over
    "payload.mass" -- every point runs with its mass (every row used to fail)."""
    from ijc_rt.sweep import load_results, run_sweep

    spec = parse({"sweep": {"base": "thesis_5_2", "chunk": 3, "metrics": ["max_err"]},
                  "set": {"payload.time": 0.5, "payload.mass": 1.0},
                  "axes": {"payload.mass": [0.5, 2.0, 4.0]}}, source="issue.toml")
    run_sweep(spec, tmp_path, workers=1, progress=False)
    rows = load_results(tmp_path).to_pylist()
    assert [r["status"] for r in rows] == ["ok"] * 3
    errs = [r["max_err_j1"] for r in rows]
    assert len(set(errs)) == 3                  # three masses, three different runs
    raw = tomllib.loads((S.SCENARIO_DIR / "thesis_5_2.toml").read_text())
    raw["payload"] = {"time": 0.5, "mass": 2.0}
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = S.run(S.from_dict(raw, source="thesis_5_2"), progress=False)
    assert rows[1]["max_err_j1"] == res.metrics[0]["max_abs_err"]
