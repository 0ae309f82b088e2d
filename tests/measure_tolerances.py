"""Measure the spreads that the tolerances of the test-suite are derived from (not a test).

    .venv/bin/python tests/measure_tolerances.py pi        # test_pi.py TOL: PI vs scipy, random draws
    .venv/bin/python tests/measure_tolerances.py scenarios # test_scenarios.py: measured/predicted ratios

Each prints the figures that the comment beside the tolerance quotes.
"""
from __future__ import annotations

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def pi(draws: int = 400) -> None:
    """max |c - ref| / max |ref| of test_pi_matches_scipy over ``draws`` random draws of its domain."""
    from helpers import DT, rel_err, signal_for
    from ijc_rt import PI
    from test_pi import pi_reference

    rng = np.random.default_rng(12345)
    for prec in ("double", "float"):
        for disc in ("tustin", "backward_euler"):
            errs = []
            for _ in range(draws):
                K = rng.uniform(0.05, 200.0)
                Ti = 0.0 if rng.random() < 0.3 else rng.uniform(1e-3, 3.0)
                T = rng.uniform(1e-4, 0.1)
                K, Ti, T = (float(DT[prec](v)) for v in (K, Ti, T))
                e = signal_for(int(rng.integers(0, 2**32 - 1)), 1500, prec)
                u, _ = PI(K=K, Ti=Ti, T=T, disc=disc, precision=prec).run(e)
                errs.append(rel_err(u, pi_reference(K, Ti, T, disc, e)))
            a = np.array(errs)
            print(f"pi {prec:6s} {disc:14s} max {a.max():.3g}  p99 {np.quantile(a, 0.99):.3g}  "
                  f"median {np.median(a):.3g}  ({draws} draws, N = 1500)")


def scenarios() -> None:
    """measured / predicted max error per joint of the thesis runs (test_scenarios.py)."""
    from pathlib import Path

    from ijc_rt import scenario as S

    scen = Path(__file__).resolve().parents[1] / "firmware_sim" / "scenarios"
    for name in ("thesis_5_2", "thesis_5_4_2", "thesis_5_4_1"):
        s = S.load(scen / f"{name}.toml")
        r = S.run(s, progress=False)
        pred = np.max(np.abs(S.linear_prediction(r.built)), axis=0)
        meas = np.array([m["max_abs_err"] for m in r.metrics])
        big = pred > 1e-4           # the joints the test compares (the others are not excited)
        print(f"{name:14s} measured/predicted, excited joints: "
              + "  ".join(f"j{j + 1} {x:.4f}" for j, x in enumerate(meas / pred) if big[j]))
    s = S.load(scen / "thesis_5_3.toml")        # test_payload_grasp_droop_and_recovery's run
    s.trajectory.segments = s.trajectory.segments[:1]
    s.duration = 1.3
    r = S.run(s, progress=False)
    gear = np.asarray(s.drives.gear)
    e2 = (r.log.pos_d - r.log.pos)[:, 0, 1] / gear[1]
    k = int(round(0.75 / s.T))
    pred = S.linear_prediction(r.built)[:, 1]
    print(f"thesis_5_3 grasp droop measured/predicted: {np.max(np.abs(e2[k:k + 30])) / np.max(np.abs(pred[k:k + 30])):.4f}")
    for name in ("centralized_op_space_pd", "centralized_pd_gravity"):
        r = S.run(S.load(scen / f"{name}.toml"), progress=False)
        print(f"{name}: max|e| " + "  ".join(f"{m['max_abs_err']:.4g}" for m in r.metrics)
              + "  final e " + "  ".join(f"{m['final_err']:.3g}" for m in r.metrics))


if __name__ == "__main__":
    {"pi": pi, "scenarios": scenarios}[sys.argv[1]]()
