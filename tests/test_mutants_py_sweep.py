"""Cases for ``ijc_rt.sweep`` written for `make mutate-py` (group ``sweep``): the sweep-file
refusals of ``spec.parse`` pinned message by message (each names the field, the value and why:
the one line a user sees), the defaults a minimal file gets, and the unit of every metric column.
The expected strings are literals read against the sweep documentation (docs/sweeps.md)."""
from __future__ import annotations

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
