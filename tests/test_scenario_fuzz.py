"""Mutated shipped scenario files (keys deleted or renamed, wrong types, NaN/inf,
huge and tiny numbers, long integers, unicode) either run meaningfully or are refused naming a
key: exit 2 with one line from the CLI, a ScenarioError from Python; never a traceback."""
from __future__ import annotations

import contextlib
import io
import json
import math
import re
import tomllib
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ijc_rt import scenario as S
from ijc_rt.cli import main
from ijc_rt.scenario import schema
from helpers import examples

SCEN = Path(__file__).resolve().parents[1] / "firmware_sim" / "scenarios"
SHIPPED = {p.stem: tomllib.loads(p.read_text(encoding="utf-8")) for p in sorted(SCEN.glob("*.toml"))}
#: runs longer than this many control periods are only parsed (a valid but long run is not
#: what this test is about; the memory guard for them is part A's)
MAX_RUN_STEPS = 400

WEIRD: list[Any] = [math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -5e-324, 0, -1, 0.0, 1,
                    10 ** 400, -(10 ** 400), 2 ** 63, 4096.5, 1e19, "", "ω→∞ ☃", "scheme3", True, False,
                    [], [1.0], [1.0, 2.0, 3.0, 4.0], [math.nan, 1.0, 2.0], {"x": 1}, [{"a": 1}]]


# ---------------------------------------------------------------- a small TOML writer
def _q(k: str) -> str:
    return json.dumps(k, ensure_ascii=False)


def _val(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_q(k)} = {_val(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def _is_aot(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def dumps(d: dict[str, Any], path: tuple[str, ...] = ()) -> str:
    """TOML for a parsed document (tables and arrays of tables as headers, the rest inline)."""
    lines = [f"{_q(k)} = {_val(v)}" for k, v in d.items() if not isinstance(v, dict) and not _is_aot(v)]
    out = "\n".join(lines) + "\n"
    for k, v in d.items():
        if isinstance(v, dict):
            out += f"\n[{'.'.join(_q(p) for p in path + (k,))}]\n" + dumps(v, path + (k,))
        elif _is_aot(v):
            for item in v:
                out += f"\n[[{'.'.join(_q(p) for p in path + (k,))}]]\n" + dumps(item, path + (k,))
    return out


def test_the_writer_round_trips_every_shipped_file():
    for raw in SHIPPED.values():
        assert tomllib.loads(dumps(raw)) == raw


# ---------------------------------------------------------------- mutations
def _slots(d: Any, path: tuple = ()) -> list[tuple]:
    """Every (container path, key) of the document, nested tables and array items included."""
    out = []
    items = d.items() if isinstance(d, dict) else enumerate(d)
    for k, v in items:
        out.append(path + (k,))
        if isinstance(v, dict) or _is_aot(v):
            out += _slots(v, path + (k,))
    return out


def _get(d: Any, path: tuple) -> Any:
    for p in path:
        d = d[p]
    return d


@st.composite
def mutated(draw: Any) -> tuple[str, dict[str, Any], list[str]]:
    name = draw(st.sampled_from(sorted(SHIPPED)))
    raw = json.loads(json.dumps(SHIPPED[name]))          # deep copy (the shipped files have no NaN)
    log = []
    for _ in range(draw(st.integers(1, 3))):
        slots = _slots(raw)
        if not slots:
            break
        path = draw(st.sampled_from(slots))
        parent, key = _get(raw, path[:-1]), path[-1]
        op = draw(st.sampled_from(["delete", "rename", "value", "value", "value", "scale"]))
        if op == "delete":
            del parent[key]
        elif op == "rename" and isinstance(parent, dict):
            new = draw(st.sampled_from([f"{key}_x", key.upper(), f"{key}ω", "", " "]))
            parent[new] = parent.pop(key)
        elif op == "scale" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
            parent[key] = parent[key] * draw(st.sampled_from([-1, 1e-300, 1e-3, 10, 1e6, 1e300]))
        else:
            parent[key] = draw(st.sampled_from(WEIRD) | st.floats(allow_nan=True) | st.integers() |
                               st.text(max_size=5))
        log.append(f"{op} {'.'.join(map(str, path))}")
    return name, raw, log


KNOWN = set(schema.TABLES) | {k.path for k in schema.KEYS} | {"file"}


def _file_keys(d: Any) -> set[str]:
    out: set[str] = set()
    for v in (d.values() if isinstance(d, dict) else d if isinstance(d, list) else ()):
        out |= _file_keys(v)
    return out | (set(d) if isinstance(d, dict) else set())


def _names_a_key(key: str, raw: dict[str, Any]) -> bool:
    """A ScenarioError key names a schema key or table, or a key the (mutated) file has."""
    bare = re.sub(r"\[\d+\]", "", key).split(" (joint")[0]
    return bare in KNOWN or bare.rpartition(".")[2] in _file_keys(raw) | {k.name for k in schema.KEYS}


def _meaningful(r: Any) -> None:
    if hasattr(r, "rows"):                  # soft-joint results: per-preset / per-run table rows
        assert r.rows
        nums = [v for row in r.rows for v in (row.values() if isinstance(row, dict) else row)
                if isinstance(v, float)]
        assert nums and all(np.isfinite(nums)), r.rows
        return
    assert r.metrics and all(np.isfinite(m["max_abs_err"]) for m in r.metrics)


SLOW = settings(max_examples=examples(60), deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SLOW
@given(mutated())
def test_python_api_runs_or_names_a_key(case):
    name, raw, log = case
    try:
        s = S.from_dict(raw, source=f"{name}.toml")
        if s.steps > MAX_RUN_STEPS:
            return
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = S.run(s, progress=False)
    except S.ScenarioError as exc:
        assert _names_a_key(exc.key, raw), (log, str(exc))
        assert len(str(exc).splitlines()) == 1 and len(str(exc)) < 2000, log
        return
    _meaningful(r)


@settings(max_examples=examples(30), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_cli_exits_0_or_2_naming_a_key(tmp_path_factory, case):
    name, raw, log = case
    p = tmp_path_factory.mktemp("fuzz") / f"{name}.toml"
    p.write_text(dumps(raw), encoding="utf-8")
    try:
        s = S.load(p)
        long_run = s.steps > MAX_RUN_STEPS
    except S.ScenarioError:
        long_run = False
    if long_run:
        return
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rc = main(["run", str(p), "--quiet", "--json"])
    e = err.getvalue().strip()
    assert "Traceback" not in e, (log, e)
    if rc == 0:
        doc = json.loads(out.getvalue())
        assert all(j["max_abs_err"] is not None for j in doc["joints"]), log
    else:
        assert rc == 2, (log, rc, e)
        last = e.splitlines()[-1]
        m = re.match(r"ijc-rt: error: .*?: \[(.*?)\] = ", last)
        assert m and _names_a_key(m.group(1), raw), (log, last)
