"""The compiled Stanford RK4 kernel (firmware_sim._stanford_c) against the numpy reference path."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from firmware_sim import ckernel
from firmware_sim.plant import ManipulatorPlant
from firmware_sim.stanford import stanford_arm, stanford_drives
from helpers import examples

pytestmark = pytest.mark.skipif(not ckernel.AVAILABLE, reason="compiled kernel not built")
TOL = 1e-12


def _run(compiled: bool, seed: int, batch: int, drives: str | None, payload: bool,
         gravity: tuple[float, float, float], steps: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    arm = stanford_arm(gravity=gravity)
    dr = None if drives is None else stanford_drives(control=drives)
    q0 = np.column_stack([rng.uniform(-np.pi, np.pi, batch), rng.uniform(-np.pi, np.pi, batch),
                          rng.uniform(0.2, 1.0, batch)])
    qd0 = rng.uniform(-2.0, 2.0, (batch, 3))
    u = rng.uniform(-3.0, 3.0, (batch, 3))
    d = rng.uniform(-0.05, 0.05, (batch, 3))
    mass = rng.uniform(0.0, 5.0, batch)
    p = ManipulatorPlant(arm, dr, batch=batch, q0=q0, qd0=qd0, warn_limits=False)
    p.use_compiled_kernel = compiled
    if payload:
        p.set_payload(mass)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(steps):
            q, qd = p.step(u, d if dr is not None else None)
    return q, qd


def _rel(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per-scenario relative difference (max over joints, scaled by the reference's size)."""
    return np.max(np.abs(a - b), axis=1) / np.maximum(np.max(np.abs(b), axis=1), 1e-300)


@settings(max_examples=examples(25), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), batch=st.integers(1, 70),
       drives=st.sampled_from(["voltage", "current", None]), payload=st.booleans(),
       gravity=st.sampled_from([(0.0, 0.0, -9.81), (1.3, -2.0, -9.5), (0.0, 0.0, 0.0)]))
def test_compiled_step_matches_the_numpy_path_on_random_states(seed: int, batch: int, drives: str | None,
                                                               payload: bool, gravity: tuple) -> None:
    qc, wc = _run(True, seed, batch, drives, payload, gravity, steps=1)
    qn, wn = _run(False, seed, batch, drives, payload, gravity, steps=1)
    assert np.all(np.isfinite(qc)) and np.all(np.isfinite(wc))
    assert np.max(_rel(qc, qn)) < TOL and np.max(_rel(wc, wn)) < TOL
    assert not np.array_equal(qn, _run(False, seed + 1, batch, drives, payload, gravity, steps=1)[0])


def test_compiled_path_is_the_default_and_actually_runs() -> None:
    p = ManipulatorPlant(stanford_arm(), stanford_drives(), batch=4, q0=[0.1, 0.2, 0.5])
    assert p.use_compiled_kernel is True
    calls = []
    orig = ckernel.rk4_stanford

    def spy(*a, **kw):  # type: ignore[no-untyped-def]
        calls.append(1)
        return orig(*a, **kw)

    mp = pytest.MonkeyPatch()
    mp.setattr(ckernel, "rk4_stanford", spy)
    try:
        p.step(np.ones((4, 3)))
    finally:
        mp.undo()
    assert calls == [1]


def test_many_steps_stay_close_and_batch_equals_single_bit_for_bit() -> None:
    qc, wc = _run(True, 7, 40, "voltage", True, (0.5, 0.0, -9.81), steps=60)
    qn, wn = _run(False, 7, 40, "voltage", True, (0.5, 0.0, -9.81), steps=60)
    assert np.max(_rel(qc, qn)) < 1e-10 and np.max(_rel(wc, wn)) < 1e-10
    # scenario 5 alone through the compiled kernel: the same bits as inside the batch
    rng = np.random.default_rng(3)
    q0 = np.column_stack([rng.uniform(-1, 1, 8), rng.uniform(-1, 1, 8), rng.uniform(0.3, 0.9, 8)])
    u = rng.uniform(-2, 2, (8, 3))
    big = ManipulatorPlant(stanford_arm(), stanford_drives(), batch=8, q0=q0, warn_limits=False)
    one = ManipulatorPlant(stanford_arm(), stanford_drives(), batch=1, q0=q0[5], warn_limits=False)
    for _ in range(30):
        qb, _ = big.step(u)
        q1, _ = one.step(u[5])
    assert np.array_equal(qb[5], q1[0])


def test_coefficient_rows_follow_the_term_table() -> None:
    from firmware_sim._stanford_closed import _CF_OUTPUTS, _CF_TERMS
    from firmware_sim.stanford import closed_form_dynamics

    arm = stanford_arm()
    cf = closed_form_dynamics(arm)
    assert cf is not None
    assert cf.coeff_rows.shape == (sum(len(_CF_TERMS[n]) for n in _CF_OUTPUTS),)
    assert cf.coeff_rows[len(_CF_TERMS["B11"]) + len(_CF_TERMS["B12"]) + len(_CF_TERMS["B13"])
                         + len(_CF_TERMS["B22"]) + len(_CF_TERMS["B23"])] == pytest.approx(float(arm.masses[2]))
    loaded = closed_form_dynamics(arm.with_payload(np.array([0.0, 1.0, 2.0])))
    assert loaded is not None and loaded.coeff_rows.shape == (3, cf.coeff_rows.shape[0])
