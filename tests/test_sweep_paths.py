"""The sweep engine's batched runs take the fused C rig period (payload grasps included) and give
the rows of the numpy reference loop bit for bit: every metric family (per joint, the Cartesian
error and the whole error trace), status, reason and fault columns, with payload masses per
copy, seeded sensor noise, a disturbance, an adaptive loop and a design refusal in the batch."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("pyarrow", reason="the sweep extra (ijc_rt[sweep]) is installed by make test")

from ijc_rt.sweep import batch as Bt  # noqa: E402
from ijc_rt.sweep import load_results, parse, run_sweep  # noqa: E402
from ijc_rt.sweep.spec import METRICS  # noqa: E402

ALL = sorted(METRICS)          # every family: max/rms/final error, voltage, saturation, faults, X_R, Cartesian, trace

DOCS = {
    # payload masses differ per copy of one batched run (the loaded arm is batched), zeta per copy;
    # zeta = 0.05 is refused by the sampled-data check (a refused copy leaves the batch)
    "payload": {"sweep": {"base": "thesis_5_2", "chunk": 7, "metrics": ALL},
                "set": {"payload": {"time": 0.25, "mass": 1.0},
                        "sensors.pos_noise": 2e-4, "sensors.vel_noise": 0.02,
                        "disturbance": [{"joint": 2, "time": 1.2, "until": 1.3, "torque": 5.0}]},
                "axes": {"payload.mass": [0.5, 2.0, 4.5], "controller.zeta": [0.05, 0.7, 1.0]}},
    # the adaptive loop (its RLS outputs recorded by the fused period) with a payload axis
    "adaptive": {"sweep": {"base": "thesis_5_3", "chunk": 4, "metrics": ALL},
                 "set": {"controller.scheme": "adaptive",
                         "controller.adaptive.learn_closed": True, "payload": {"time": 0.2, "mass": 1.0}},
                 "axes": {"payload.mass": [1.0, 5.4], "controller.adaptive.lam": [0.9, 0.98]}},
}


def rows(name: str, mode: str, tmp_path, monkeypatch) -> list[dict]:
    monkeypatch.setattr(Bt, "RIG_MODE", mode)
    Bt.clear_caches()
    doc = DOCS[name]
    spec = parse(json.loads(json.dumps({**doc, "sweep": {"name": name, **doc["sweep"]}})), source=f"{name}.toml")
    out = tmp_path / f"{name}_{mode}"
    run_sweep(spec, out, workers=1, progress=False)
    assert Bt.PATHS and set(Bt.PATHS) == {"fused" if mode == "auto" else "reference"}, dict(Bt.PATHS)
    return load_results(out).to_pylist()


def hexed(v):
    """A row value compared bit for bit (NaN equal to NaN; lists item by item)."""
    if isinstance(v, float):
        return "nan" if math.isnan(v) else v.hex()
    if isinstance(v, list):
        return [hexed(x) for x in v]
    return v


@pytest.mark.parametrize("name", sorted(DOCS))
def test_the_fused_period_gives_the_rows_of_the_numpy_loop(name, tmp_path, monkeypatch):
    fused = rows(name, "auto", tmp_path, monkeypatch)
    ref = rows(name, "reference", tmp_path, monkeypatch)
    assert len(fused) == len(ref) > 0
    for a, b in zip(fused, ref):
        assert {k: hexed(v) for k, v in a.items()} == {k: hexed(v) for k, v in b.items()}, f"point {a['point']}"
    statuses = {r["status"] for r in fused}
    assert "ok" in statuses
    if name == "payload":            # the batch really mixes masses, a refusal and a measured X_R
        assert "refused" in statuses
        ok = [r for r in fused if r["status"] == "ok"]
        assert len({r["cart_max_err"] for r in ok}) == len(ok)
        assert all(np.isfinite(r["x_r_meas_j2"]) for r in ok)
        assert len(ok[0]["err_trace_j1"]) == 150


@pytest.fixture(scope="module")
def arm():
    from ijc_rt import scenario as S

    return S.load(S.SCENARIO_DIR / "thesis_5_2.toml").arm


def whole(arm, pos, gear, q_d, m):
    """The Cartesian error as the engine computed it before (every pose, one call)."""
    e = np.where(m, np.linalg.norm(arm.fkine(pos / gear) - arm.fkine(q_d)[:, None, :], axis=-1), 0.0)
    return e.max(axis=0)


@pytest.mark.parametrize("scale", [1e-5, 1e-3, 0.05, 0.5, 3.0])
def test_cartesian_error_equals_every_pose_evaluated_at_once(arm, scale):
    # tracking errors from tiny to several radians (where the bound keeps many candidate samples);
    # windows that leave a copy no sample; one copy; one sample
    rng = np.random.default_rng(int(scale * 1e5))
    gear = np.array([2.0, 3.0, 5.0])
    for n, B in [(150, 500), (7, 1), (1, 3), (301, 37)]:
        q_d = rng.uniform(-1.5, 1.5, (n, 3))
        q_d[:, 2] = rng.uniform(0.2, 1.0, n)
        pos = (q_d[:, None, :] + rng.normal(0, scale, (n, B, 3))) * gear
        m = rng.uniform(size=(n, B)) > 0.3
        if B > 2:
            m[:, 1] = False
        want = whole(arm, pos, gear, q_d, m)
        assert np.array_equal(Bt.cartesian_max_err_all(arm, pos, gear, q_d, m), want)
        assert np.array_equal(Bt.cartesian_max_err(arm, pos, gear, q_d, m), want)


def test_cartesian_error_with_non_finite_positions_is_every_pose(arm):
    rng = np.random.default_rng(5)
    gear = np.array([2.0, 3.0, 5.0])
    q_d = rng.uniform(-1, 1, (40, 3))
    pos = (q_d[:, None, :] + rng.normal(0, 1e-3, (40, 4, 3))) * gear
    pos[10, 1, 0], pos[20, 2, 2] = np.nan, np.inf
    m = np.ones((40, 4), bool)
    got, want = Bt.cartesian_max_err(arm, pos, gear, q_d, m), whole(arm, pos, gear, q_d, m)
    assert np.array_equal(got, want, equal_nan=True) and np.isnan(got[1])


def test_the_reach_bound_holds_the_tool_to_every_axis(arm):
    # |p - o_i| over random configurations never exceeds the bound (the Taylor slack relies on it)
    rng = np.random.default_rng(11)
    q = rng.uniform(-3, 3, (2000, 3))
    R = Bt.reach_bound(arm, np.abs(q).max(axis=0))
    J = arm.jacobian(q)                      # revolute columns z_i x (p - o_i): |.| <= |p - o_i|
    assert np.all(np.linalg.norm(J, axis=1) <= R)
    assert np.all(np.linalg.norm(arm.fkine(q), axis=-1) <= R + 1e-12)
