"""Small helpers shared by several test files: the closed loop on the linear drive, the
precision tables, reference signals and comparison checks of the block tests."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import settings
from hypothesis import strategies as st

from firmware_sim.linear_joint import LinearDrive, LinearJointPlant
from firmware_sim.rig import Reference, RunLog, SensorSuite, run_loop
from ijc_rt import IjcConfigError, ServoBank, ServoConfig

PRECISIONS = ["double", "float"]
DT = {"double": np.float64, "float": np.float32}
TOL_EXACT = {"double": 1e-14, "float": 2e-6}     # hand-computed values: a few roundings / float ulps


def examples(n: int) -> int:
    """``max_examples`` of a ``@given``: ``n`` at the scale of the loaded hypothesis profile.

    The profiles of ``conftest.py`` set ``max_examples`` to 100 (``default``, ``ci``) or 2000
    (``thorough``); a test's count is its ``n`` times that / 100, so ``make test-thorough``
    (``HYPOTHESIS_PROFILE=thorough``) runs every property 20 times longer."""
    return max(1, n * settings.default.max_examples // 100)


def closed_loop(configs: list[ServoConfig], drive: LinearDrive, T: float, n: int,
                pos_d: np.ndarray | None = None, vel_d: np.ndarray | None = None,
                acc_d: np.ndarray | None = None, dist: np.ndarray | None = None,
                sensors: SensorSuite | None = None, precision: str = "double") -> RunLog:
    """Run ``configs`` (one scenario each) on the linear drive for n samples."""
    B = len(configs)

    def col(x: np.ndarray | None) -> np.ndarray:
        if x is None:
            return np.zeros((n, B, 1))
        x = np.asarray(x, dtype=float)
        return (x.reshape(n, 1, 1) if x.ndim == 1 else x.reshape(n, B, 1)) * np.ones((1, B, 1))

    bank = ServoBank(configs, precision=precision)
    bank.reset(0.0)
    plant = LinearJointPlant(drive, T=T, batch=B)
    ref = Reference(col(pos_d), col(vel_d), col(acc_d))
    return run_loop(bank, plant, ref, T, sensors=sensors,
                    disturbance=None if dist is None else col(dist))


def approx(expected, precision):
    """``pytest.approx`` at the hand-computed-value tolerance ``TOL_EXACT`` of ``precision``."""
    return pytest.approx(expected, rel=TOL_EXACT[precision], abs=TOL_EXACT[precision])


def r(x, precision):
    """x as the C build stores it."""
    return float(DT[precision](x))


def finite_inputs(precision, max_size=120, bound=None):
    """Hypothesis strategy: lists of finite floats, huge for the precision unless ``bound``."""
    bound = bound if bound is not None else (1e300 if precision == "double" else 1e37)
    return st.lists(st.floats(-bound, bound, allow_nan=False, allow_infinity=False),
                    min_size=1, max_size=max_size)


def rel_err(c: np.ndarray, ref: np.ndarray) -> float:
    """max |c - ref| / max |ref| (ref must not be all zero)."""
    scale = float(np.max(np.abs(ref)))
    assert scale > 0
    return float(np.max(np.abs(np.asarray(c, dtype=float) - ref))) / scale


def signal_for(seed: int, n: int, precision: str) -> np.ndarray:
    """A random test signal: white noise plus steps plus a ramp, as the C build sees it."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n)
    x += np.repeat(rng.uniform(-3, 3, n // 50 + 1), 50)[:n]
    x += np.linspace(0, rng.uniform(-2, 2), n)
    return x.astype(DT[precision]).astype(np.float64)


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def check_error(exc: IjcConfigError, code: int, field: str, value=None, check_value=True):
    """Assert that ``exc`` carries ``code``, ``field`` (and ``value``) and its message names them."""
    assert exc.code == code, f"code {exc.code} != {code}: {exc}"
    assert exc.field == field, f"field {exc.field!r} != {field!r}: {exc}"
    if check_value:
        assert _same(exc.value, value), f"value {exc.value!r} != {value!r}"
    msg = str(exc)
    assert field in msg, msg
    if check_value:
        assert repr(value) in msg, msg
    assert f"ijc_err_t {code}" in msg, msg
    assert isinstance(exc, ValueError)


def pil_toolchain() -> bool:
    """The cross toolchain and emulator are there (installed with ``make cross-toolchain`` when
    missing): the skip condition of the PIL test files (a failure under ``make test``)."""
    import subprocess

    from ijc_rt import pil
    if pil.toolchain_available():
        return True
    subprocess.run(["make", "-C", pil.ROOT, "-s", "cross-toolchain"], capture_output=True)
    return pil.toolchain_available()
