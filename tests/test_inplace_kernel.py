"""The in-place rewrite of the closed-form kernels is element for element the allocating kernel."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from firmware_sim.inplace_kernel import compile_inplace
from firmware_sim.stanford import closed_form_dynamics, stanford_arm, stanford_cube_payload
from helpers import examples


@settings(max_examples=examples(25), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), tilted=st.booleans(), batched=st.booleans())
def test_inplace_accel_kernel_is_bit_identical(seed, tilted, batched):
    rng = np.random.default_rng(seed)
    B = 37
    arm = stanford_arm(gravity=(1.5, -2.0, -9.5) if tilted else (0.0, 0.0, -9.81))
    if batched:
        arm = stanford_cube_payload(arm, rng.uniform(0.0, 6.0, B))
    cf = closed_form_dynamics(arm, extra_diag=(0.5, 2.3, 17.0))
    damp = tuple(rng.uniform(0.0, 800.0, 3))
    args = [rng.uniform(-1, 1, B) for _ in range(4)] + [rng.uniform(0.1, 1.3, B)] + \
        [rng.uniform(-4, 4, B) for _ in range(6)]
    ref = cf.accel_kernel(damp)(*args, *cf.consts)
    ik = cf.accel_kernel_inplace(damp)
    outs = [np.full(B, np.nan) for _ in range(3)]
    ik.fn(*args, *cf.consts, *outs, *ik.rows(B))
    for o, r in zip(outs, ref):
        np.testing.assert_array_equal(o, r)
    assert ik.n_rows < 40      # rows are reused, not one per operation


def test_inplace_rewrite_of_a_small_kernel_and_its_limits():
    src = "def kernel(a, b):\n    t = -(a * b) + 2.0\n    u = t / b - a\n    return u, t, a\n"
    ik = compile_inplace(src)
    a, b = np.array([1.0, -2.0, 3.0]), np.array([0.5, 4.0, -1.5])
    o = [np.empty(3) for _ in range(3)]
    ik.fn(a, b, *o, *ik.rows(3))
    t = -(a * b) + 2.0
    np.testing.assert_array_equal(o[1], t)
    np.testing.assert_array_equal(o[0], t / b - a)
    np.testing.assert_array_equal(o[2], a)
    with pytest.raises(ValueError, match="unsupported kernel expression"):
        compile_inplace("def kernel(a):\n    t = a ** 2\n    return t\n")
    with pytest.raises(ValueError, match="before assigning"):
        compile_inplace("def kernel(a):\n    t = a * z\n    return t\n")
