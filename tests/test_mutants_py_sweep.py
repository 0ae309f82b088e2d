"""Cases for ``ijc_rt.sweep`` written for `make mutate-py` (group ``sweep``): the sweep-file
refusals of ``spec.parse`` pinned message by message (each names the field, the value and why:
the one line a user sees), the defaults a minimal file gets, and the unit of every metric column.
The expected strings are literals read against the sweep documentation (docs/sweeps.md)."""
from __future__ import annotations

import json
import math

import pytest

from ijc_rt.sweep import spec as S

AX = {'controller.omega_n': [10.0, 20.0]}     # a valid grid axis
# sweep documents (one fault each) and the exact one-line refusal
SPEC_REFUSALS = [
    pytest.param({'bogus': 1, 'sweep': {'base': 'thesis_5_3'}, 'axes': AX},
                 '<dict>: [bogus] = 1: unknown table (allowed: axes, report, set, sweep)', id='unknown table'),
    pytest.param({'axes': AX},
                 '<dict>: [sweep] = None: a [sweep] table is required', id='no sweep table'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'chunks': 3}, 'axes': AX},
                 '<dict>: [sweep.chunks] = 3: unknown key (allowed: base, chunk, description, metrics, metrics_from, name, samples, seed)', id='unknown sweep key'),
    pytest.param({'sweep': {}, 'axes': AX},
                 '<dict>: [sweep.base] = None: required: a shipped scenario name or a file path', id='no base'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'chunk': 0}, 'axes': AX},
                 '<dict>: [sweep.chunk] = 0: must be an integer >= 1', id='chunk 0'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'chunk': True}, 'axes': AX},
                 '<dict>: [sweep.chunk] = True: must be an integer >= 1', id='chunk bool'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'seed': -1}, 'axes': AX},
                 '<dict>: [sweep.seed] = -1: must be an integer >= 0', id='seed negative'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'metrics': ['max_err_j4']}, 'axes': AX},
                 "<dict>: [sweep.metrics] = ['max_err_j4']: metrics are names from ['cart_max_err', 'err_trace', 'faults', 'final_err', 'max_err', 'peak_voltage', 'rms_err', 'sat_time', 'x_r_meas'] (per-joint ones also as <name>_j1..3)", id='joint 4 metric'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'metrics': ['cart_max_err_j1']}, 'axes': AX},
                 "<dict>: [sweep.metrics] = ['cart_max_err_j1']: metrics are names from ['cart_max_err', 'err_trace', 'faults', 'final_err', 'max_err', 'peak_voltage', 'rms_err', 'sat_time', 'x_r_meas'] (per-joint ones also as <name>_j1..3)", id='cart metric per joint'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'metrics': []}, 'axes': AX},
                 "<dict>: [sweep.metrics] = []: metrics are names from ['cart_max_err', 'err_trace', 'faults', 'final_err', 'max_err', 'peak_voltage', 'rms_err', 'sat_time', 'x_r_meas'] (per-joint ones also as <name>_j1..3)", id='empty metrics'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'metrics': 'max_err'}, 'axes': AX},
                 "<dict>: [sweep.metrics] = 'max_err': metrics are names from ['cart_max_err', 'err_trace', 'faults', 'final_err', 'max_err', 'peak_voltage', 'rms_err', 'sat_time', 'x_r_meas'] (per-joint ones also as <name>_j1..3)", id='metrics not a list'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'metrics_from': -1.0}, 'axes': AX},
                 '<dict>: [sweep.metrics_from] = -1.0: must be a time >= 0 [s] or "learn_time"', id='negative metrics_from'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'metrics_from': True}, 'axes': AX},
                 '<dict>: [sweep.metrics_from] = True: must be a time >= 0 [s] or "learn_time"', id='bool metrics_from'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'metrics_from': math.inf}, 'axes': AX},
                 '<dict>: [sweep.metrics_from] = inf: must be a time >= 0 [s] or "learn_time"', id='inf metrics_from'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'set': [1], 'axes': AX},
                 '<dict>: [set] = [1]: must be a table of scenario overrides', id='set not a table'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {}},
                 '<dict>: [axes] = {}: an [axes] table with at least one axis is required', id='no axes'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'x': [1, 2]}},
                 '<dict>: [axes.x] = [1, 2]: not a scenario key (table.key such as controller.omega_n) and not a list of variants', id='plain axis not a key'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'a.b': [1, 1]}},
                 '<dict>: [axes.a.b] = [1, 1]: repeated values', id='repeated values'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'a.b': []}},
                 '<dict>: [axes.a.b] = []: an axis is a non-empty list of values, a list of variants or a distribution {dist = ..., lo, hi}', id='empty axis'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'a.b': [{'name': 'x'}, 2]}},
                 "<dict>: [axes.a.b] = [{'name': 'x'}, 2]: mixes variants (tables) and plain values", id='mixed axis'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'v': [{'name': 'x', 'foo': 1}]}},
                 '<dict>: [axes.v[0].foo] = 1: unknown field (allowed: base, ignore, name, set)', id='unknown variant field'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'v': [{'name': ''}]}},
                 "<dict>: [axes.v[0].name] = '': every variant needs a name", id='empty variant name'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'v': [{'name': 'x', 'set': 3}]}},
                 '<dict>: [axes.v[0].set] = 3: must be a table of overrides', id='variant set not a table'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'v': [{'name': 'x', 'ignore': 'a'}]}},
                 "<dict>: [axes.v[0].ignore] = 'a': must be a list of axis names", id='ignore not a list'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'v': [{'name': 'x', 'ignore': [1]}]}},
                 '<dict>: [axes.v[0].ignore] = [1]: must be a list of axis names', id='ignore not strings'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'v': [{'name': 'x'}, {'name': 'x'}]}},
                 "<dict>: [axes.v] = ['x', 'x']: variant names must be unique", id='duplicate variants'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'v': [{'name': 'x', 'ignore': ['v']}]}},
                 "<dict>: [axes.v[0].ignore] = 'v': not another axis (['v'])", id='ignore itself'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'v': [{'name': 'x', 'ignore': ['w']}], 'a.b': [1]}},
                 "<dict>: [axes.v[0].ignore] = 'w': not another axis (['a.b', 'v'])", id='ignore unknown axis'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'samples': 2}, 'axes': {'a.b': {'dist': 'gauss'}}},
                 "<dict>: [axes.a.b] = {'dist': 'gauss'}: a distribution needs dist = one of ['loguniform', 'normal', 'uniform']", id='unknown dist'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'samples': 2}, 'axes': {'a.b': {'dist': 'uniform', 'lo': 0, 'hi': 1, 'mean': 3}}},
                 '<dict>: [axes.a.b.mean] = 3: unknown field (allowed: dist, hi, integer, lo)', id='unknown dist field'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'samples': 2}, 'axes': {'a.b': {'dist': 'uniform', 'lo': 0, 'hi': math.nan}}},
                 '<dict>: [axes.a.b.hi] = nan: must be a finite number', id='nan bound'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'samples': 2}, 'axes': {'a.b': {'dist': 'uniform', 'lo': True, 'hi': 2}}},
                 '<dict>: [axes.a.b.lo] = True: must be a finite number', id='bool bound'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'samples': 2}, 'axes': {'a.b': {'dist': 'uniform', 'lo': 0}}},
                 '<dict>: [axes.a.b.hi] = None: must be a finite number', id='missing bound'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'samples': 2}, 'axes': {'a.b': {'dist': 'uniform', 'lo': 1, 'hi': 1}}},
                 '<dict>: [axes.a.b.hi] = 1: must be > lo = 1', id='empty range'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'samples': 2}, 'axes': {'a.b': {'dist': 'loguniform', 'lo': 0, 'hi': 1}}},
                 '<dict>: [axes.a.b.lo] = 0: loguniform needs lo > 0', id='loguniform from 0'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'samples': 2}, 'axes': {'a.b': {'dist': 'normal', 'mean': 0, 'std': 0}}},
                 '<dict>: [axes.a.b.std] = 0: must be > 0', id='normal std 0'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'samples': 2}, 'axes': {'ab': {'dist': 'normal', 'mean': 0, 'std': 1}}},
                 "<dict>: [axes.ab] = {'dist': 'normal', 'mean': 0, 'std': 1}: a distribution axis must be a scenario key (table.key)", id='dist axis not a key'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'a.b': {'dist': 'normal', 'mean': 0, 'std': 1}}},
                 '<dict>: [sweep.samples] = 0: a distribution axis needs samples >= 1', id='dist without samples'),
    pytest.param({'sweep': {'base': 'thesis_5_3', 'samples': 3}, 'axes': AX},
                 '<dict>: [sweep.samples] = 3: samples without a distribution axis', id='samples without dist'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': AX, 'report': [1]},
                 '<dict>: [report] = [1]: must be a table', id='report not a table'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': AX, 'report': {'color': 1}},
                 '<dict>: [report.color] = 1: unknown key (allowed: by, largest, metric)', id='unknown report key'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': AX, 'report': {'by': 'zz'}},
                 "<dict>: [report.by] = 'zz': not an axis (['controller.omega_n'])", id='report by unknown'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': AX, 'report': {'metric': 'rms_err'}},
                 "<dict>: [report.metric] = 'rms_err': not a metric column (['max_err_j1', 'max_err_j2', 'max_err_j3', 'cart_max_err'])", id='report metric unknown'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': AX, 'report': {'largest': {'axis': 'zz'}}},
                 "<dict>: [report.largest] = {'axis': 'zz'}: must be {axis = <axis>, max = {<metric column> = bound}}", id='largest unknown axis'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': AX, 'report': {'largest': {'axis': 'controller.omega_n', 'min': {}}}},
                 "<dict>: [report.largest] = {'axis': 'controller.omega_n', 'min': {}}: must be {axis = <axis>, max = {<metric column> = bound}}", id='largest extra key'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': AX, 'report': {'largest': {'axis': 'controller.omega_n', 'max': 3}}},
                 "<dict>: [report.largest] = {'axis': 'controller.omega_n', 'max': 3}: must be {axis = <axis>, max = {<metric column> = bound}}", id='largest max not a table'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': AX, 'report': {'largest': {'axis': 'controller.omega_n', 'max': {'rms_err_j1': 1}}}},
                 "<dict>: [report.largest] = {'axis': 'controller.omega_n', 'max': {'rms_err_j1': 1}}: must be {axis = <axis>, max = {<metric column> = bound}}", id='largest max unknown column'),
    pytest.param({'sweep': {'base': 'thesis_5_3'}, 'axes': {'v': [{'name': 'x', 'base': 3}]}},
                 '<dict>: [axes.v.base] = 3: must be a scenario name or path', id='variant base not a string'),
]


@pytest.mark.parametrize("raw,message", SPEC_REFUSALS)
def test_every_refusal_names_field_value_and_why(raw, message):
    with pytest.raises(S.SweepError) as ei:
        S.parse(raw)
    assert str(ei.value) == message


def test_refusal_carries_its_parts_and_the_source():
    e = S.SweepError("axes.a.b", [1, 1], "repeated values", "f.toml")
    assert (e.field, e.value, e.why) == ("axes.a.b", [1, 1], "repeated values")
    assert str(e) == "f.toml: [axes.a.b] = [1, 1]: repeated values" and isinstance(e, ValueError)
    assert str(S.SweepError("x", 1, "why")) == "[x] = 1: why"


def test_a_minimal_file_gets_the_documented_defaults():
    """[sweep] base + one axis: name = the file stem, chunk 50, no samples, seed 0, metrics
    max_err + cart_max_err from t = 0 (SWEEP_FIELDS' defaults)."""
    s = S.parse({"sweep": {"base": "thesis_5_3"}, "axes": {"controller.omega_n": [10.0, 20.0]}},
                source="dir/my_sweep.toml")
    assert (s.name, s.description, s.chunk, s.samples, s.seed) == ("my_sweep", "", 50, 0, 0)
    assert s.metrics == ["max_err", "cart_max_err"] and s.metrics_from == 0.0
    assert type(s.metrics_from) is float
    assert s.columns == ["max_err_j1", "max_err_j2", "max_err_j3", "cart_max_err"]
    assert [(a.name, a.kind, a.values) for a in s.axes] == [("controller.omega_n", "grid", [10.0, 20.0])]
    s = S.parse({"sweep": {"base": "thesis_5_3", "name": "n", "description": "d", "chunk": 7, "seed": 3,
                           "metrics": ["rms_err_j2"], "metrics_from": "learn_time"},
                 "axes": {"controller.omega_n": [10.0]}})
    assert (s.name, s.description, s.chunk, s.seed, s.metrics, s.metrics_from) == \
        ("n", "d", 7, 3, ["rms_err_j2"], "learn_time")


@pytest.mark.parametrize("column,unit", [
    ("max_err_j1", "rad"), ("max_err_j2", "rad"), ("max_err_j3", "m"), ("rms_err_j3", "m"), ("max_err", "rad, rad, m"),
    ("cart_max_err", "m"), ("peak_voltage_j2", "V"), ("sat_time_j1", "s"), ("faults", "samples"),
    ("x_r_meas_j1", "- (V s/rad, motor side)"), ("x_r_meas", "- (V s/rad, motor side)"), ("err_trace_j2", "rad")])
def test_metric_units(column, unit):
    assert S.metric_unit(column) == unit


def test_monte_carlo_report_text():
    """A grid axis x a distribution axis, 3 samples: per grid value the mean / 95th percentile of
    the ok rows (numpy's linear percentile: [0.1, 0.2, 0.3] -> 0.29, [0.4, 0.9] -> 0.875), the
    failed count, the largest omega_n within the bound, and the row that is not ok."""
    import pyarrow as pa
    from ijc_rt.sweep import report as R
    mc = S.parse({"sweep": {"base": "thesis_5_3", "name": "mc", "description": "d", "samples": 3,
                            "metrics": ["max_err_j1"]},
                  "axes": {"controller.omega_n": [10.0, 20.0], "payload.mass": {"dist": "uniform", "lo": 0.0, "hi": 1.0}},
                  "report": {"largest": {"axis": "controller.omega_n", "max": {"max_err_j1": 0.5}}}})
    rows, p = [], 0
    for w, errs in ((10.0, [0.1, 0.2, 0.3]), (20.0, [0.4, 0.9, None])):
        for e in errs:
            rows.append({"point": p, "controller.omega_n": w, "payload.mass": 0.5,
                         "status": "ok" if e is not None else "error", "reason": "" if e is not None else "boom",
                         "max_err_j1": e if e is not None else math.nan})
            p += 1
    assert R.text(mc, pa.Table.from_pylist(rows)) == (
        "# Sweep `mc`\n\nd\n\nBase scenario `thesis_5_3`; 6 scenarios; status: error 1, ok 5.\n\n"
        "## Monte Carlo: mean / 95th percentile of the ok runs\n\n"
        "| controller.omega_n | runs | failed | max_err_j1 |\n|---|---|---|---|\n"
        "| 10 | 3 | 0 | 0.2 / 0.29 |\n| 20 | 3 | 1 | 0.65 / 0.875 |\n\n"
        "## Largest `controller.omega_n` that runs ok with max_err_j1 <= 0.5\n\n"
        "| controller.omega_n | max_err_j1 |\n|---|---|\n| 20 | 0.4 |\n\n"
        "## Not ok\n\n- point 5 (controller.omega_n=20, payload.mass=0.5): error: boom\n")


def test_largest_per_combination_of_the_other_grid_axes():
    """zeta 0.7: omega_n 30 refused, 20 within the bound -> 20; zeta 1: 20 above the bound (0.6),
    30 within -> 30; zeta 1.3: nothing within -> '-'."""
    from ijc_rt.sweep import report as R
    g = S.parse({"sweep": {"base": "thesis_5_3", "name": "g", "metrics": ["max_err_j1"]},
                 "axes": {"controller.omega_n": [10.0, 20.0, 30.0], "controller.zeta": [0.7, 1.0, 1.3]},
                 "report": {"largest": {"axis": "controller.omega_n", "max": {"max_err_j1": 0.5}}}})
    errs = {0.7: (0.1, 0.4, 0.2), 1.0: (0.1, 0.6, 0.3), 1.3: (0.7, 0.8, 0.9)}
    rows = [{"point": 0, "controller.omega_n": w, "controller.zeta": z, "max_err_j1": e,
             "status": "refused" if (z, w) == (0.7, 30.0) else "ok", "reason": ""}
            for z, es in errs.items() for w, e in zip((10.0, 20.0, 30.0), es)]
    assert R.largest(g, rows) == (
        "## Largest `controller.omega_n` that runs ok with max_err_j1 <= 0.5\n\n"
        "| controller.zeta | controller.omega_n | max_err_j1 |\n|---|---|---|\n"
        "| 0.7 | 20 | 0.4 |\n| 1 | 30 | 0.3 |\n| 1.3 | - | - |\n")


def test_an_unknown_sweep_name_lists_the_shipped_ones():
    with pytest.raises(S.SweepError) as ei:
        S.load_spec("no_such_sweep")
    shipped = sorted(p.stem for p in S.SWEEP_DIR.glob("*.toml"))
    assert len(shipped) >= 3
    assert str(ei.value) == f"[file] = 'no_such_sweep': no such sweep file (shipped: {', '.join(shipped)})"


def test_monte_carlo_draws_follow_the_documented_seeding_and_stay_floats():
    """Sample i is drawn from numpy.random.default_rng([seed, i]) (docs: SWEEP_FIELDS["seed"]);
    a draw stays a float unless the axis says integer = true (then it is rounded)."""
    import numpy as np
    from ijc_rt.sweep import plan as P
    s = S.parse({"sweep": {"base": "thesis_5_3", "samples": 3, "seed": 7},
                 "axes": {"payload.mass": {"dist": "uniform", "lo": 0.0, "hi": 2.0}}})
    pts = P.points(s)
    want = [np.random.default_rng([7, i]).uniform(0.0, 2.0) for i in range(3)]
    assert [p.axes["payload.mass"] for p in pts] == want and [p.sample for p in pts] == [0, 1, 2]
    assert all(type(p.overrides["payload.mass"]) is float for p in pts)
    si = S.parse({"sweep": {"base": "thesis_5_3", "samples": 3, "seed": 7},
                  "axes": {"sensors.encoder_cpr": {"dist": "uniform", "lo": 1000, "hi": 2000, "integer": True}}})
    got = [p.axes["sensors.encoder_cpr"] for p in P.points(si)]
    assert got == [int(round(np.random.default_rng([7, i]).uniform(1000, 2000))) for i in range(3)]
    assert all(type(v) is int for v in got)


def test_the_lock_records_this_process_and_a_reused_pid_is_stale(tmp_path):
    """The lock file names the pid, host, plan, sweep, the process start time (/proc, field 22) and
    since when; a lock left with this pid but another start time is a reused pid: taken over."""
    import json
    import os
    import socket
    from pathlib import Path
    from ijc_rt.sweep import store as ST
    start = Path(f"/proc/{os.getpid()}/stat").read_text().rsplit(")", 1)[1].split()[19]
    with ST.lock(tmp_path, "plan1", "sw") as lk:
        held = json.loads((tmp_path / ".lock").read_text())
        assert {k: held[k] for k in ("pid", "host", "plan", "name", "start")} == \
            {"pid": os.getpid(), "host": socket.gethostname(), "plan": "plan1", "name": "sw", "start": start}
        assert lk.stale == ""
    assert not (tmp_path / ".lock").exists()
    (tmp_path / ".lock").write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "plan": "p0",
                                                "name": "old", "start": "1", "since": "then"}))
    with ST.lock(tmp_path, "plan1", "sw") as lk:
        assert lk.stale == f"pid {os.getpid()} (sweep 'old', since then)"
    (tmp_path / ".lock").write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "plan": "p0",
                                                "name": "live", "start": start, "since": "now"}))
    with pytest.raises(S.SweepError):
        with ST.lock(tmp_path, "plan1", "sw"):
            pass


def test_report_table_rows_and_the_files_written(tmp_path):
    """A grid sweep's report: the results table (list metrics such as err_trace are left out of
    it), written to report.md in the output directory."""
    import pyarrow as pa
    from ijc_rt.sweep import report as R
    g = S.parse({"sweep": {"base": "thesis_5_3", "name": "g", "metrics": ["max_err_j1", "err_trace_j1"]},
                 "axes": {"controller.omega_n": [10.0, 20.0]}})
    assert R.md_table([[1.0, None, "x"]], ["a", "b", "c"]) == "| a | b | c |\n|---|---|---|\n| 1 | - | x |"
    rows = [{"point": i, "controller.omega_n": w, "status": "ok", "reason": "", "max_err_j1": e,
             "err_trace_j1": [e, e]} for i, (w, e) in enumerate(((10.0, 0.25), (20.0, 0.125)))]
    R.write(g, pa.Table.from_pylist(rows), tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.md"]
    assert (tmp_path / "report.md").read_text(encoding="utf-8") == (
        "# Sweep `g`\n\n\n\nBase scenario `thesis_5_3`; 2 scenarios; status: ok 2.\n\n## Results\n\n"
        "| controller.omega_n | status | max_err_j1 |\n|---|---|---|\n| 10 | ok | 0.25 |\n| 20 | ok | 0.125 |\n")


@pytest.mark.parametrize("raw,message", [
    pytest.param({"sweep": {"base": "thesis_5_3"}, "set": {"controller.target": "pil"},
                  "axes": {"controller.omega_n": [10.0]}},
                 "<dict>: [set] = {'controller.target': 'pil'}: controller.target = 'pil': sweeps run on the host "
                 "only (the PIL target runs one scenario at a time with `ijc-rt run`)", id="pil target"),
    pytest.param({"sweep": {"base": "thesis_5_3"}, "axes": {"controller.omega_n": [-1.0]}},
                 "<dict>: [axes.controller.omega_n] = -1.0: every entry must be > 0 (finite, (0, 10000])",
                 id="axis value out of its domain"),
    pytest.param({"sweep": {"base": "thesis_5_3"}, "axes": {"controller.omegan": [10.0]}},
                 "<dict>: [axes.controller.omegan] = 10.0: not a scenario key (see docs/scenarios.md)",
                 id="unknown key"),
    pytest.param({"sweep": {"base": "thesis_5_3"}, "axes": {"v": [{"name": "a", "set": {"controller.zeta": -1.0}}]}},
                 "<dict>: [axes.v] = 'a': set.controller.zeta: [controller.zeta] = -1.0: every entry must be > 0 "
                 "(finite, (0, 100])", id="variant override out of its domain"),
])
def test_plan_check_refuses_points_the_scenarios_refuse(raw, message):
    """Values are checked against the scenario schema before anything runs (plan.check)."""
    from ijc_rt.sweep import plan as P
    s = S.parse(raw)
    with pytest.raises(S.SweepError) as ei:
        P.check(s, P.points(s))
    assert str(ei.value) == message


# --- sweep plots, read back from the figure (written for the survivors of report.plots) ---------

def _figure(monkeypatch, spec, rows, tmp_path):
    """Run report.plots on synthetic rows; return (files, the figure it saved)."""
    pytest.importorskip("matplotlib")
    import matplotlib.figure
    import pyarrow as pa
    from ijc_rt.sweep import report as R
    seen: dict = {}
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", lambda fig, *a, **k: seen.setdefault("fig", fig))
    files = R.plots(spec, pa.Table.from_pylist(rows), tmp_path)
    return [f.name for f in files], seen["fig"]


def test_heatmap_marks_the_refused_cell_and_labels_both_axes(monkeypatch, tmp_path):
    """omega_n x zeta, max_err_j1, (omega_n 20, zeta 1) refused: a red centred 'x' at column 1,
    row 1, the title counts it, tick labels are the axis values, axis labels carry the units."""
    s = S.parse({"sweep": {"base": "thesis_5_3", "name": "h", "metrics": ["max_err_j1"]},
                 "axes": {"controller.omega_n": [10.0, 20.0, 30.0], "controller.zeta": [0.7, 1.0]}})
    rows = [{"point": 0, "controller.omega_n": w, "controller.zeta": z,
             "status": "refused" if (w, z) == (20.0, 1.0) else "ok", "reason": "",
             "max_err_j1": None if (w, z) == (20.0, 1.0) else w / 100 + z}
            for z in (0.7, 1.0) for w in (10.0, 20.0, 30.0)]
    names, fig = _figure(monkeypatch, s, rows, tmp_path)
    assert names == ["heatmap.png"]
    (ax,) = [a for a in fig.axes if a.get_images()]
    assert ax.get_title() == "max_err_j1\nx = not ok (1)"
    marks = [(t.get_position(), t.get_text(), t.get_ha(), t.get_va(), t.get_color()) for t in ax.texts]
    assert marks == [((1, 1), "x", "center", "center", "red")]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["10", "20", "30"]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["0.7", "1"]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("controller.omega_n [rad/s]", "controller.zeta")
    assert ax.get_images()[0].get_clim() == (10.0 / 100 + 0.7, 30.0 / 100 + 1.0)     # the min and max ok cell


def test_heatmap_panels_share_the_colour_scale_of_all_panels(monkeypatch, tmp_path):
    """by = payload.mass (0, 1): two panels, each titled with its value, one colour limit pair
    (the min and max over both panels), the colour bar labelled with the metric's unit."""
    s = S.parse({"sweep": {"base": "thesis_5_3", "name": "h", "metrics": ["max_err_j1"]},
                 "axes": {"controller.omega_n": [10.0, 20.0], "controller.zeta": [0.7, 1.0],
                          "payload.mass": [0.0, 1.0]},
                 "report": {"by": "payload.mass"}})
    rows = [{"point": 0, "controller.omega_n": w, "controller.zeta": z, "payload.mass": m, "status": "ok",
             "reason": "", "max_err_j1": w / 10 + z + 10 * m}
            for m in (0.0, 1.0) for z in (0.7, 1.0) for w in (10.0, 20.0)]
    names, fig = _figure(monkeypatch, s, rows, tmp_path)
    panels = [a for a in fig.axes if a.get_images()]
    assert names == ["heatmap.png"] and len(panels) == 2
    assert [p.get_title() for p in panels] == ["max_err_j1\npayload.mass = 0.0", "max_err_j1\npayload.mass = 1.0"]
    assert [p.get_images()[0].get_clim() for p in panels] == [(1.7, 13.0)] * 2
    assert [a.get_ylabel() for a in fig.axes if not a.get_images()] == ["max_err_j1 [rad]"]


def test_line_plot_draws_one_line_per_variant_with_its_own_points(monkeypatch, tmp_path):
    """by = a variant axis: each line holds only its variant's (omega_n, metric) points."""
    s = S.parse({"sweep": {"base": "thesis_5_3", "name": "l", "metrics": ["max_err_j1"]},
                 "axes": {"controller.omega_n": [10.0, 20.0],
                          "v": [{"name": "a", "set": {"controller.zeta": 0.7}},
                                {"name": "b", "set": {"controller.zeta": 1.0}}]},
                 "report": {"by": "v"}})
    rows = [{"point": 0, "controller.omega_n": w, "v": v, "status": "ok", "reason": "",
             "max_err_j1": w / 10 + (0.5 if v == "b" else 0.0)} for v in ("a", "b") for w in (10.0, 20.0)]
    names, fig = _figure(monkeypatch, s, rows, tmp_path)
    (ax,) = fig.axes
    assert names == ["metric_vs_axis.png"]
    assert [(ln.get_label(), list(ln.get_xdata()), list(ln.get_ydata())) for ln in ax.get_lines()] == \
        [("a", [10.0, 20.0], [1.0, 2.0]), ("b", [10.0, 20.0], [1.5, 2.5])]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("controller.omega_n [rad/s]", "max_err_j1 [rad]")


def test_one_grid_axis_and_a_variant_axis_without_by_is_a_line_plot(monkeypatch, tmp_path):
    """Only grid axes make heatmap axes: a variant axis is not one (without by, one 'ok' line)."""
    s = S.parse({"sweep": {"base": "thesis_5_3", "name": "l", "metrics": ["max_err_j1"]},
                 "axes": {"controller.omega_n": [10.0, 20.0],
                          "v": [{"name": "a", "set": {"controller.zeta": 0.7}}]}})
    rows = [{"point": 0, "controller.omega_n": w, "v": "a", "status": "ok", "reason": "", "max_err_j1": w / 10}
            for w in (10.0, 20.0)]
    names, fig = _figure(monkeypatch, s, rows, tmp_path)
    assert names == ["metric_vs_axis.png"]
    assert [(ln.get_label(), list(ln.get_ydata())) for ln in fig.axes[0].get_lines()] == [("ok", [1.0, 2.0])]


def _mc_rows(masses, statuses):
    return [{"point": i, "payload.mass": m, "status": st, "reason": "", "max_err_j1": 0.1 * (i + 1)}
            for i, (m, st) in enumerate(zip(masses, statuses))]


def test_monte_carlo_histogram_and_status_counts(monkeypatch, tmp_path):
    """Left: histogram of the ok runs (x labelled with the unit, no legend without by); right: one
    bar per status at 0, 0.2, .. with its count, ticks labelled 'all'."""
    s = S.parse({"sweep": {"base": "thesis_5_3", "name": "mc", "samples": 4, "metrics": ["max_err_j1"]},
                 "axes": {"payload.mass": {"dist": "uniform", "lo": 0.0, "hi": 1.0}}})
    names, fig = _figure(monkeypatch, s, _mc_rows([0.1, 0.2, 0.3, 0.4], ["ok", "ok", "ok", "refused"]), tmp_path)
    h, b = fig.axes
    assert names == ["distribution.png"]
    assert (h.get_xlabel(), h.get_ylabel(), b.get_xlabel(), b.get_ylabel()) == \
        ("max_err_j1 [rad]", "runs (ok)", "", "runs by status")
    assert h.get_legend_handles_labels()[1] == [] and h.get_legend() is None
    assert sum(p.get_height() for p in h.patches) == 3
    bars = [(round(p.get_x() + p.get_width() / 2, 12), p.get_height()) for p in b.patches]
    assert bars == [(0.0, 3), (0.2, 1)]
    assert [t.get_text() for t in b.get_xticklabels()] == ["all"]
    assert b.get_legend_handles_labels()[1] == ["ok", "refused"]


def test_monte_carlo_by_the_distribution_axis_draws_one_histogram_per_value(monkeypatch, tmp_path):
    """by = the distribution axis itself: its drawn values, sorted, label the histograms and bars."""
    s = S.parse({"sweep": {"base": "thesis_5_3", "name": "mc", "samples": 4, "metrics": ["max_err_j1"]},
                 "axes": {"payload.mass": {"dist": "uniform", "lo": 0.0, "hi": 1.0}},
                 "report": {"by": "payload.mass"}})
    names, fig = _figure(monkeypatch, s, _mc_rows([0.75, 0.25, 0.75, 0.25], ["ok", "ok", "ok", "error"]), tmp_path)
    h, b = fig.axes
    assert h.get_legend_handles_labels()[1] == ["0.25", "0.75"]
    assert [t.get_text() for t in b.get_xticklabels()] == ["0.25", "0.75"]
    assert [p.get_height() for p in b.patches] == [1, 0, 1, 2]      # error at (0.25, 0.75), then ok


def test_report_lists_fifty_not_ok_points_and_counts_the_rest():
    import pyarrow as pa
    from ijc_rt.sweep import report as R
    s = S.parse({"sweep": {"base": "thesis_5_3", "name": "n", "metrics": ["max_err_j1"]},
                 "axes": {"controller.omega_n": [float(w) for w in range(1, 54)]}})
    rows = [{"point": i, "controller.omega_n": float(i + 1), "status": "refused", "reason": "r",
             "max_err_j1": None} for i in range(53)]
    lines = R.text(s, pa.Table.from_pylist(rows)).splitlines()
    assert lines[-1] == "- ... and 3 more"
    assert lines[-2] == "- point 49 (controller.omega_n=50): refused: r"


# --- the store: resume, checksums, the lock (written for the survivors of sweep.store) ----------

def _store_case(tmp_path, chunk=2):
    """A 4-point grid cut in chunks of ``chunk``; its plan hash, chunks and a writer of chunk i."""
    from ijc_rt.sweep import plan as P
    from ijc_rt.sweep import store as ST
    s = S.parse({"sweep": {"base": "thesis_5_3", "name": "st", "chunk": chunk, "metrics": ["max_err_j1"]},
                 "axes": {"controller.omega_n": [10.0, 20.0, 30.0, 40.0]}})
    h, chs = P.chunks(s, P.points(s))

    def write(i):
        ch = chs[i]
        rows = [{"point": p.id, "status": "ok", "reason": "", "fault_joint": None, "fault_time": None,
                 "max_err_j1": 0.5 * p.id} for p in ch.points]
        tab = ST.to_table(s, ch, rows, h)
        ST.write_atomic(tab, ST.chunk_path(tmp_path, ch.index))
        return tab
    return s, h, chs, write


def test_a_chunk_file_carries_plan_chunk_hash_index_format_and_checksum(tmp_path):
    from ijc_rt.sweep import store as ST
    s, h, chs, write = _store_case(tmp_path)
    tab = write(1)
    meta = tab.schema.metadata
    assert sorted(meta) == [b"chunk", b"chunk_hash", b"format", b"plan_hash", b"rows_sha256"]
    assert (meta[b"plan_hash"], meta[b"chunk_hash"], meta[b"chunk"], meta[b"format"]) == \
        (h.encode(), chs[1].hash.encode(), b"1", b"2")
    assert meta[b"rows_sha256"] == ST.content_hash(tab.replace_schema_metadata(None)).encode()


def test_a_resumed_run_keeps_the_finished_chunks_of_the_same_plan(tmp_path):
    from ijc_rt.sweep import store as ST
    s, h, chs, write = _store_case(tmp_path)
    assert [c.index for c in ST.prepare(tmp_path, h, chs, s).todo] == [0, 1]
    write(0)
    res = ST.prepare(tmp_path, h, chs, s)
    assert [c.index for c in res.todo] == [1] and (res.damaged, res.rechunked) == ([], "")
    assert sorted(f.name for f in (tmp_path / "chunks").iterdir()) == ["chunk-00000.parquet"]


def test_another_chunk_size_without_finished_chunks_is_not_reported(tmp_path):
    """plan.json says chunk = 2 but no chunk file is left: nothing is recomputed, no note."""
    from ijc_rt.sweep import store as ST
    s, h, chs, _ = _store_case(tmp_path, chunk=2)
    ST.prepare(tmp_path, h, chs, s)
    s4, h4, chs4, _ = _store_case(tmp_path, chunk=4)
    assert h4 == h                                           # the chunk size is not part of the plan
    res = ST.prepare(tmp_path, h4, chs4, s4)
    assert res.rechunked == "" and [c.index for c in res.todo] == [0]
    assert json.loads((tmp_path / "plan.json").read_text()) == {"plan_hash": h, "name": "st", "chunk": 4, "chunks": 1}


def test_results_of_another_plan_are_not_overwritten(tmp_path):
    """Only results.parquet is left (no chunk files): still another plan's results, refused."""
    from ijc_rt.sweep import store as ST
    s, h, chs, _ = _store_case(tmp_path)
    (tmp_path / "plan.json").write_text(json.dumps({"plan_hash": "f" * 64, "name": "other", "chunk": 2}))
    (tmp_path / "results.parquet").write_bytes(b"x")
    with pytest.raises(S.SweepError) as ei:
        ST.prepare(tmp_path, h, chs, s)
    assert str(ei.value) == (f"[--out] = {str(tmp_path)!r}: holds the results of another plan: sweep 'other' "
                             f"(plan ffffffffffff..); one directory holds one plan: give another --out, or "
                             f"--replace to discard them")


def test_an_altered_chunk_names_both_checksums(tmp_path):
    import pyarrow.parquet as pq
    from ijc_rt.sweep import store as ST
    s, h, chs, write = _store_case(tmp_path)
    tab = write(0)
    p = ST.chunk_path(tmp_path, 0)
    want = tab.schema.metadata[b"rows_sha256"].decode()
    bad = tab.set_column(tab.column_names.index("max_err_j1"), "max_err_j1",
                         pa_array([9.0] * tab.num_rows)).replace_schema_metadata(tab.schema.metadata)
    pq.write_table(bad, p)
    got = ST.content_hash(bad.replace_schema_metadata(None))
    with pytest.raises(ST.Damaged) as ei:
        ST.read_verified(p)
    assert ei.value.why == (f"its rows do not match their checksum (altered after they were written: "
                            f"sha256 {got[:12]}.. != {want[:12]}..)")


def pa_array(values):
    import pyarrow as pa
    return pa.array(values, pa.float64())


def test_content_hash_of_a_boolean_column_with_nulls():
    """Booleans are hashed by their bytes too: a null and a False differ (by the null mask)."""
    import pyarrow as pa
    from ijc_rt.sweep import store as ST
    a = ST.content_hash(pa.table({"b": pa.array([True, None], pa.bool_())}))
    b = ST.content_hash(pa.table({"b": pa.array([True, False], pa.bool_())}))
    assert len(a) == 64 and a != b


def test_a_live_lock_is_respected_where_the_start_time_cannot_be_read(tmp_path, monkeypatch):
    """Without /proc (macOS) a live pid's start time is unknown: the lock is not taken over, and
    the refusal names the sweep, plan, pid, host and since when."""
    import os
    import pathlib
    import socket
    from ijc_rt.sweep import store as ST
    real = pathlib.Path.read_text

    def no_proc(self, *a, **k):
        if str(self).startswith("/proc/"):
            raise OSError("no /proc")
        return real(self, *a, **k)

    held = {"pid": os.getpid(), "host": socket.gethostname(), "plan": "p0" * 8, "name": "other",
            "start": "12345", "since": "2026-01-02 03:04:05"}
    (tmp_path / ".lock").write_text(json.dumps(held))
    monkeypatch.setattr(pathlib.Path, "read_text", no_proc)
    who = f"pid {os.getpid()} on {socket.gethostname()}, since 2026-01-02 03:04:05"
    with pytest.raises(S.SweepError) as ei:
        with ST.lock(tmp_path, "plan1", "sw"):
            pass
    assert str(ei.value) == (f"[--out] = {str(tmp_path)!r}: is being written by sweep 'other' (plan "
                             f"p0p0p0p0p0p0.., {who}); one directory holds one plan: give another --out")
    with pytest.raises(S.SweepError) as ei:
        with ST.lock(tmp_path, "p0" * 8, "sw"):
            pass
    assert str(ei.value) == (f"[--out] = {str(tmp_path)!r}: another run of this same plan is writing it "
                             f"({who}); wait for it to finish, then re-run to resume")


# --- plan.check / apply and the base scenario (written for the survivors of sweep.plan, spec) ----

def test_apply_refuses_a_path_through_a_value():
    from ijc_rt.scenario.reader import ScenarioError
    from ijc_rt.sweep import plan as P
    with pytest.raises(ScenarioError) as ei:
        P.apply({"controller": 5}, {"controller.omega_n": 1.0})
    assert str(ei.value) == "[controller.omega_n] = 1.0: 'controller' is not a table in the base scenario"


def test_a_base_scenario_that_does_not_parse_is_named_as_sweep_base(tmp_path):
    """A base file whose duration is shorter than two periods (T = 0.01 s): [sweep.base]."""
    from ijc_rt.sweep import plan as P
    base = tmp_path / "short.toml"
    base.write_text((S.SCENARIO_DIR / "thesis_5_3.toml").read_text(encoding="utf-8")
                    .replace("duration = 1.8", "duration = 0.015"), encoding="utf-8")
    s = S.parse({"sweep": {"base": str(base)}, "axes": {"controller.omega_n": [10.0]}}, source="x.toml")
    with pytest.raises(S.SweepError) as ei:
        P.check(s, P.points(s))
    assert str(ei.value) == (f"x.toml: [sweep.base] = {str(base)!r}: {base} + sweep: [scenario.duration] = 0.015: "
                             f"must cover at least two control periods (T = 0.01 s)")


def test_a_refusal_of_the_built_scenario_drops_the_base_name_once():
    """The scenario's own 'thesis_5_3: ' prefix is replaced by 'thesis_5_3 + sweep: '."""
    from ijc_rt.sweep import plan as P
    s = S.parse({"sweep": {"base": "thesis_5_3"}, "axes": {"sensors.tach_bits": [2]}}, source="x.toml")
    with pytest.raises(S.SweepError) as ei:
        P.check(s, P.points(s))
    assert str(ei.value) == (
        "x.toml: [axes.sensors.tach_bits] = 2: thesis_5_3 + sweep: [sensors.tach_range] = 1000.0: joint 3: a 2-bit "
        "tachometer over ±1000 rad/s has an LSB of 500 rad/s, coarser than the path's peak motor speed 180.9 "
        "rad/s: every reading would be 0 (lower tach_range to <= 723.5 or raise tach_bits)")


def test_a_chunk_too_large_for_the_memory_names_the_chunk_size(monkeypatch):
    """5 points in chunks of 4 (batch 4): 180 steps x 4 x 3 joints x 40 signals x 8 B = 675 KiB
    against a limit of half of 1000 B of available memory."""
    from ijc_rt.scenario import resources as RS
    from ijc_rt.sweep import plan as P
    monkeypatch.setattr(RS, "available_memory", lambda: 1000)
    s = S.parse({"sweep": {"base": "thesis_5_3", "chunk": 4},
                 "axes": {"controller.omega_n": [10.0, 20.0, 30.0, 40.0, 50.0]}}, source="x.toml")
    with pytest.raises(S.SweepError) as ei:
        P.check(s, P.points(s))
    assert (ei.value.field, ei.value.value) == ("sweep.chunk", 4)
    assert str(ei.value) == (
        "x.toml: [sweep.chunk] = 4: a chunk of this size is too large: the run would record 675 KiB (180 steps x "
        "batch 4 x 3 joints x 40 signals x 8 B), above the limit of 500 B; shorten duration, lower batch, or raise "
        "--max-memory")


def test_a_payload_override_gets_its_own_batched_run():
    """payload.mass is batchable (two masses share a run), but points with and without a payload
    override do not share one."""
    from ijc_rt.sweep import plan as P
    sig = [P.Point(0, {}, "thesis_5_3", ov, -1, -1).signature()
           for ov in ({"payload.mass": 1.0}, {"payload.mass": 2.0}, {})]
    assert sig[0] == sig[1] and sig[0] != sig[2]
    assert json.loads(sig[0]) == ["thesis_5_3", [], ["payload.mass"]]
    assert json.loads(sig[2]) == ["thesis_5_3", []]


def test_an_unknown_or_unreadable_base_is_named_as_sweep_base(tmp_path):
    shipped = ", ".join(sorted(p.stem for p in S.SCENARIO_DIR.glob("*.toml")))
    with pytest.raises(S.SweepError) as ei:
        S.parse({"sweep": {"base": "no_such_base"}, "axes": AX})
    assert (ei.value.field, ei.value.value) == ("sweep.base", "no_such_base")
    assert ei.value.why == f"no such scenario (shipped: {shipped}; or a file path)"
    bad = tmp_path / "bad.toml"
    bad.write_text("[scenario\n", encoding="utf-8")
    with pytest.raises(S.SweepError) as ei:
        S.parse({"sweep": {"base": str(bad)}, "axes": AX})
    assert (ei.value.field, ei.value.value) == ("sweep.base", str(bad))
    assert ei.value.why.startswith("not valid TOML: ")


# --- run_sweep (written for the survivors of sweep/__init__.py) ----------------------------------

def _two_chunks():
    return S.parse({"sweep": {"name": "r", "base": "thesis_5_2", "chunk": 1, "metrics": ["max_err_j1"]},
                    "axes": {"controller.omega_n": [10.0, 20.0]}}, source="r.toml")


def test_run_sweep_reports_each_chunk_and_a_rerun_skips_them(tmp_path):
    from ijc_rt.sweep import run_sweep
    seen = []
    st = run_sweep(_two_chunks(), tmp_path, workers=1, progress=False, on_chunk=lambda i, p: seen.append((i, p)))
    assert sorted(seen) == [(0, tmp_path / "chunks" / "chunk-00000.parquet"),
                            (1, tmp_path / "chunks" / "chunk-00001.parquet")]
    assert (st.computed, st.scenarios, st.simulated, st.skipped) == (2, 2, 2, 0)
    st2 = run_sweep(_two_chunks(), tmp_path, workers=1, progress=False)
    assert (st2.computed, st2.scenarios, st2.skipped) == (0, 0, 2)


def test_run_sweep_draws_progress_on_a_terminal_by_default(tmp_path, monkeypatch):
    """progress defaults to on; on a terminal (stderr.isatty()) one '\\r' line per chunk with the
    chunk count, the rate and the ETA of the remaining scenarios (0 s at the end), then a newline."""
    import io
    import re
    import sys
    from ijc_rt.sweep import run_sweep

    class Tty(io.StringIO):
        def isatty(self):
            return True

    err = Tty()
    monkeypatch.setattr(sys, "stderr", err)
    run_sweep(_two_chunks(), tmp_path, workers=1)
    line = r"\rsweep: chunks {}/2 \| +\d+\.\d scenarios/s \| ETA +{} s "
    assert re.fullmatch(line.format(1, r"\d+") + line.format(2, "0") + "\n", err.getvalue()), err.getvalue()


def test_reach_bound_adds_the_stroke_of_prismatic_joints_only():
    """Stanford arm (R, R, P; only d2 nonzero, no tool offset): |q| bounds 5, 7 rad on the
    revolute joints do not lengthen the arm; the prismatic joint's 0.3 m does."""
    import numpy as np
    from ijc_rt.studies.thesis_runs import scenario
    from ijc_rt.sweep.batch import reach_bound
    arm = scenario("5.2", "fixed").arm
    assert [(lk.a, lk.joint) for lk in arm.links] == [(0.0, "R"), (0.0, "R"), (0.0, "P")]
    assert [arm.links[0].d, arm.links[2].d] == [0.0, 0.0] and np.linalg.norm(arm.tool) == 0.0
    assert reach_bound(arm, np.array([5.0, 7.0, 0.3])) == arm.links[1].d + 0.3
