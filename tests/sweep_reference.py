"""The reference sweeps whose rows are saved in ``tests/data/sweep_reference.json``.

The JSON was written by the sweep engine as it was before its rework for speed (commit d9d15a1);
``tests/test_sweep_results.py`` requires today's engine to give the same rows bit for bit
(floats compared by their hex form).  Rewrite the JSON (``python tests/sweep_reference.py``)
only for an intended change of results, and say so in the commit.
"""
from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path
from typing import Any

DATA = Path(__file__).resolve().parent / "data" / "sweep_reference.json"

#: short runs covering every path of the engine: batched controller and payload axes, variants
#: with ignore and their own bases, adaptive loops with metrics after the learning time, a
#: non-batchable axis (T), design refusals, Monte Carlo, disturbances and X_R, centralized laws
DOCS: dict[str, dict[str, Any]] = {
    "grid_payload": {
        "sweep": {"base": "thesis_5_2", "chunk": 5, "metrics": ["cart_max_err", "max_err", "rms_err", "final_err",
                                                               "peak_voltage", "sat_time", "faults"]},
        "set": {"payload": {"time": 0.3, "mass": 1.0}},
        "axes": {"payload.mass": [0.5, 3.0], "controller.zeta": [0.7, 0.85, 1.0]}},
    "variants": {
        "sweep": {"base": "thesis_5_3", "chunk": 4, "metrics": ["cart_max_err", "max_err", "peak_voltage", "faults"]},
        "set": {},
        "axes": {"control": [{"name": "fixed scheme 3", "ignore": ["controller.adaptive.lam"]},
                             {"name": "adaptive 1", "set": {"controller.scheme": "adaptive",
                                                            "controller.adaptive.model": 1,
                                                            "controller.adaptive.learn_closed": True}},
                             {"name": "adaptive 3", "set": {"controller.scheme": "adaptive",
                                                            "controller.adaptive.model": 3,
                                                            "controller.adaptive.learn_closed": True}}],
                 "payload.mass": [1.0, 5.4], "controller.adaptive.lam": [0.9, 0.98]}},
    "bases_learn_time": {
        "sweep": {"base": "thesis_5_2", "chunk": 3, "metrics": ["cart_max_err", "max_err"],
                  "metrics_from": "learn_time"},
        "set": {"controller.scheme": "adaptive", "controller.adaptive.learn_closed": True},
        "axes": {"experiment": [{"name": "5.2", "base": "thesis_5_2"},
                                {"name": "5.4.1", "base": "thesis_5_4_1",
                                 "set": {"controller.adaptive.learn_amp": 0.3, "controller.adaptive.learn_time": 0.2}}],
                 "controller.adaptive.model": [1, 2], "controller.adaptive.lam": [0.9, 1.0]}},
    "period_refusals": {
        "sweep": {"base": "thesis_5_2", "chunk": 6, "metrics": ["max_err", "x_r_meas_j2", "faults"]},
        "set": {"scenario.duration": 1.8, "controller.vel_source": "svf", "controller.svf_wn": 120.0,
                "disturbance": [{"joint": 2, "time": 1.6, "torque": 10.0}]},
        "axes": {"scenario.T": [0.005, 0.02], "sensors.encoder_cpr": [1024, 16384],
                 "controller.omega_n": [10.0, 40.0]}},
    "monte_carlo": {
        "sweep": {"base": "thesis_5_4_1", "chunk": 4, "samples": 6, "seed": 3, "metrics": ["max_err", "faults"]},
        "set": {"controller.sampled_check": "warn"},
        "axes": {"controller.zeta": {"dist": "uniform", "lo": 0.6, "hi": 1.0},
                 "controller.omega_n": {"dist": "loguniform", "lo": 8.0, "hi": 25.0}}},
    "centralized": {
        "sweep": {"base": "centralized_pd_gravity", "chunk": 2, "metrics": ["max_err", "peak_voltage"]},
        "set": {"payload": {"time": 0.5, "mass": 1.0}},
        "axes": {"payload.mass": [0.5, 2.0]}},
}


def encode(v: Any) -> Any:
    """A row value in JSON, floats by their exact hex form."""
    return {"hex": float(v).hex()} if isinstance(v, float) else v


def run_all() -> dict[str, list[dict[str, Any]]]:
    """Every reference sweep run in this process; rows without the ``chunk`` column."""
    from ijc_rt.sweep import load_results, parse, run_sweep

    out: dict[str, list[dict[str, Any]]] = {}
    for name, doc in DOCS.items():
        spec = parse(json.loads(json.dumps({**doc, "sweep": {"name": name, **doc["sweep"]}})), source=f"{name}.toml")
        with tempfile.TemporaryDirectory() as d:
            run_sweep(spec, d, workers=1, progress=False)
            rows = load_results(d).to_pylist()
        out[name] = [{k: encode(v) for k, v in r.items() if k != "chunk"} for r in rows]
    return out


if __name__ == "__main__":
    DATA.write_text(json.dumps(run_all(), indent=1, sort_keys=True) + "\n")
    print(f"written {DATA}", file=sys.stderr)
