"""The fused control period (firmware_sim/_fused_period.c via firmware_sim.fused) against the
reference numpy loop of firmware_sim.rig.run_loop.

* With the compiled plant kernel both paths execute the same floating-point operations in the same
  order (the same servo C function, the same RK4 kernel, quantisers written as numpy's
  clip/round), so every recorded signal, the final plant state and the limit warnings are
  compared for exact equality over random scenarios.
* Against the all-numpy plant (``use_compiled_kernel = False``) only the plant's acceleration
  kernel differs (the C one is sympy-CSE'd, the numpy one is the term table): a tolerance, derived
  in :func:`test_fused_equals_the_numpy_plant_within_the_kernel_rounding`.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from firmware_sim import fused
from firmware_sim.drives import DriveParams
from firmware_sim.plant import ManipulatorPlant
from firmware_sim.rig import SIGNALS, LogBuffers, Reference, SensorSuite, run_loop
from firmware_sim.sensors import Noise, Quantizer
from firmware_sim.stanford import closed_form_dynamics, stanford_arm, stanford_cube_payload, stanford_drives
from ijc_rt import scenario as sc
from ijc_rt.core.servo import ServoBank
from ijc_rt.scenario.shipped import shipped

SIGNAL_FIELDS = [s for s in SIGNALS if s != "extra"]
N_STEPS = 40


@pytest.fixture(scope="module")
def built():
    """Thesis 5.2 (scheme 3, tachometer) and its adaptive variant (bus, RLS) at batch 1."""
    fixed = sc.build(sc.load(shipped()["thesis_5_2"]), batch=1)
    adapt = sc.build(sc.load(shipped()["thesis_5_2"], variant="control3"), batch=1)
    return {"fixed": fixed, "adaptive": adapt}


def _drives(kind: str) -> DriveParams | None:
    if kind == "none":
        return None
    if kind == "current":
        return stanford_drives(control="current", G_i=0.5, i_max=8.0)
    return stanford_drives(v_supply=60.0 if kind == "voltage_low" else 150.0)


def _case(built, *, scheme: str, precision: str, batch: int, drives: str, sensors: SensorSuite,
          payload: str, masses: tuple[float, ...], k_switch: int, q_off: float, dist: bool, steps: int):
    """Everything one run_loop call needs, freshly built (plant, servo bank, references)."""
    b = built[scheme]
    s = b.scenario
    gear = np.asarray(s.drives.gear, float)
    arm = stanford_arm() if s.arm is None else s.arm
    q0 = b.q_d[0] + np.array([0.0, 0.0, q_off])
    plant = ManipulatorPlant(arm, _drives(drives), batch=batch, dt_control=s.T, substep=s.substep, q0=q0)
    arms = []
    if payload == "per_scenario":
        plant.set_payload(np.resize(np.asarray(masses, float), batch))
    elif payload == "grasp":
        arms = [(k_switch, stanford_cube_payload(arm, masses[0], 0.1))]
    servos = ServoBank(b.configs * batch, precision=precision)
    servos.reset(np.tile(gear * q0, batch))
    ref = Reference(*(np.broadcast_to(x[:steps], (steps, batch, 3)) for x in (b.ref.pos, b.ref.vel,
                                                                              b.ref.acc, b.ref.jerk)))
    v_ff = np.broadcast_to(b.v_ff[:steps], (steps, batch, 3))
    d = None
    if dist:
        d = np.zeros((steps, batch, 3))
        d[steps // 3:, :, 1] = 0.05 * (1 + np.arange(batch))
    return dict(servos=servos, plant=plant, ref=ref, T=s.T, sensors=sensors, v_ff=v_ff, disturbance=d,
                arms=arms)


def _run(case: dict, mode: str, compiled: bool = True) -> tuple:
    case["plant"].use_compiled_kernel = compiled
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        log = run_loop(case["servos"], case["plant"], case["ref"], case["T"], sensors=case["sensors"],
                       v_ff=case["v_ff"], disturbance=case["disturbance"], arms=case["arms"], mode=mode)
    return log, [str(x.message) for x in w], case["plant"]


sensor_suites = st.builds(
    SensorSuite,
    encoder_cpr=st.sampled_from([None, 4096.0, 500.0, [4096.0, None, 2000.0]]),
    tach=st.sampled_from([None, Quantizer(14, 1000.0), Quantizer(8, 300.0), [Quantizer(12, 500.0), None, None]]),
    dac=st.sampled_from([None, Quantizer(16, 150.0), Quantizer(10, 40.0), [None, Quantizer(12, 150.0), None]]),
    pos_noise=st.sampled_from([0.0, 1e-4]), vel_noise=st.sampled_from([0.0, 0.05]),
    seed=st.integers(0, 2**16), delay=st.booleans())


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(scheme=st.sampled_from(["fixed", "adaptive"]), precision=st.sampled_from(["double", "float"]),
       batch=st.integers(1, 4), drives=st.sampled_from(["voltage", "voltage_low", "current", "none"]),
       sensors=sensor_suites, payload=st.sampled_from(["none", "per_scenario", "grasp"]),
       masses=st.tuples(st.floats(0.0, 5.0), st.floats(0.0, 5.0)), k_switch=st.integers(0, N_STEPS + 2),
       q_off=st.sampled_from([0.0, 0.6]), dist=st.booleans())
def test_fused_period_is_bit_identical_to_the_reference_loop(built, scheme, precision, batch, drives, sensors,
                                                             payload, masses, k_switch, q_off, dist) -> None:
    if scheme == "adaptive" and sensors.tach is None:
        sensors = SensorSuite(**{**vars(sensors), "tach": Quantizer(14, 1000.0)})
    kw = dict(scheme=scheme, precision=precision, batch=batch, drives=drives, sensors=sensors, payload=payload,
              masses=masses, k_switch=k_switch, q_off=q_off, dist=dist, steps=N_STEPS)
    ref_log, ref_warn, ref_plant = _run(_case(built, **kw), "reference")
    fus_log, fus_warn, fus_plant = _run(_case(built, **kw), "fused")
    assert (ref_log.path, fus_log.path) == ("reference", "fused")
    for name in SIGNAL_FIELDS:
        a, b = getattr(ref_log, name), getattr(fus_log, name)
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True), name
    assert sorted(ref_log.extra) == sorted(fus_log.extra) == ["b0_est", "eps", "trace_f"]
    for name in ref_log.extra:
        assert np.array_equal(ref_log.extra[name], fus_log.extra[name], equal_nan=True), name
    assert ref_warn == fus_warn
    for attr in ("q", "qd", "current"):
        assert np.array_equal(getattr(ref_plant, attr), getattr(fus_plant, attr)), attr
    assert ref_plant.t == fus_plant.t
    assert np.array_equal(ref_plant.arm.fingerprint()[-1][1], fus_plant.arm.fingerprint()[-1][1])


def test_the_properties_reach_limits_and_faults(built) -> None:
    """The random cases above include runs that leave the stroke (warnings compared) and that
    saturate: pinned on one such case, so that the comparison cannot pass on empty lists."""
    kw = dict(scheme="fixed", precision="double", batch=2, drives="voltage_low", sensors=SensorSuite(delay=True),
              payload="grasp", masses=(4.0, 0.0), k_switch=5, q_off=0.6, dist=True, steps=N_STEPS)
    ref_log, ref_warn, _ = _run(_case(built, **kw), "reference")
    fus_log, fus_warn, _ = _run(_case(built, **kw), "fused")
    assert len(ref_warn) == 1 and ref_warn[0].startswith("joint 3 left its stroke") and fus_warn == ref_warn
    assert np.array_equal(ref_log.u_applied, fus_log.u_applied)


def test_fused_equals_the_numpy_plant_within_the_kernel_rounding(built) -> None:
    """Against the all-numpy plant.  Error analysis: the two acceleration kernels evaluate the same
    closed form in a different operation order, each to a few ulps: tests/test_compiled_kernel.py
    bounds one RK4 period's relative difference by 1e-12 (measured there: ~1e-15).  The loop is
    stable (it contracts state errors) and ideal sensors keep the map continuous (a quantiser could
    turn a 1-ulp difference into one count), so over N periods the difference stays below N x the
    per-period bound: 40 x 1e-12 = 4e-11 relative to each signal's size (measured: 3e-16)."""
    kw = dict(scheme="fixed", precision="double", batch=3, drives="voltage", sensors=SensorSuite(),
              payload="per_scenario", masses=(1.0, 3.0), k_switch=0, q_off=0.0, dist=True, steps=N_STEPS)
    fus_log, _, fp = _run(_case(built, **kw), "fused")
    ref_log, _, rp = _run(_case(built, **kw), "reference", compiled=False)
    for name in ("pos", "vel", "u_cmd", "u_applied", "vel_est"):
        a, b = getattr(ref_log, name), getattr(fus_log, name)
        scale = np.max(np.abs(a), axis=0)
        assert np.all(np.abs(a - b) <= 4e-11 * scale + 1e-300), name
    # the two kernels really round differently (measured: up to 3e-16 relative on vel, u)
    assert not np.array_equal(ref_log.vel, fus_log.vel)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(masses=st.lists(st.floats(0.0, 5.0), min_size=2, max_size=5), precision=st.sampled_from(["double", "float"]))
def test_fused_batch_copy_equals_the_single_run(built, masses, precision) -> None:
    """Scenario b of a batch (its own payload) gives the bits of the same scenario run alone."""
    sens = SensorSuite(encoder_cpr=4096.0, tach=Quantizer(14, 1000.0), dac=Quantizer(16, 150.0), delay=True)
    kw = dict(scheme="adaptive", precision=precision, drives="voltage", sensors=sens, payload="per_scenario",
              k_switch=0, q_off=0.0, dist=False, steps=N_STEPS)
    batch_log = _run(_case(built, batch=len(masses), masses=tuple(masses), **kw), "fused")[0]
    for i, m in enumerate(masses):
        one = _run(_case(built, batch=1, masses=(m,), **kw), "fused")[0]
        for name in SIGNAL_FIELDS:
            assert np.array_equal(getattr(batch_log, name)[:, i], getattr(one, name)[:, 0]), (name, i)


def _shipped_cases() -> list[tuple[str, str | None]]:
    out = []
    for name, path in shipped().items():
        if sc.load(path).plant.type != "rigid":
            continue
        out += [(name, None)] + [(name, v) for v in sc.variant_names(path)]
    return out


#: which path the runner takes for each shipped rigid scenario (pinned, not recomputed)
EXPECTED_PATH = {"centralized_op_space_pd": "reference", "centralized_pd_gravity": "reference"}


@pytest.mark.parametrize("name,variant", _shipped_cases())
def test_shipped_scenario_metrics_are_unchanged_by_the_fused_path(name: str, variant: str | None) -> None:
    s = sc.load(shipped()[name], variant=variant)
    with warnings.catch_warnings(record=True) as w_ref:
        warnings.simplefilter("always")
        ref = sc.run(s, progress=False, mode="reference")
    with warnings.catch_warnings(record=True) as w_auto:
        warnings.simplefilter("always")
        auto = sc.run(s, progress=False)
    # a gain schedule switches gains from Python at one period (ServoBank.set_gains / reinit)
    scheduled = name == "gain_schedule" and variant != "unscheduled"
    assert auto.log.path == ("reference" if scheduled else EXPECTED_PATH.get(name, "fused"))
    assert repr(ref.metrics) == repr(auto.metrics)        # repr: NaN entries compare equal
    assert ref.cartesian_max_err == auto.cartesian_max_err
    assert [str(x.message) for x in w_ref] == [str(x.message) for x in w_auto]


def test_mode_fused_names_why_it_cannot_run_and_bad_modes_are_refused() -> None:
    s = sc.load(shipped()["centralized_pd_gravity"])
    with pytest.raises(ValueError, match="mode='fused' cannot run this loop: .*no C batch step"):
        sc.run(s, progress=False, mode="fused")
    s2 = sc.load(shipped()["thesis_5_2"])
    with pytest.raises(ValueError, match="mode must be 'auto', 'fused' or 'reference', got 'fast'"):
        sc.run(s2, progress=False, mode="fast")
    with pytest.raises(ValueError, match="unknown signal 'poss'"):
        sc.run(s2, progress=False, signals=("poss",))
    b = sc.build(s2)
    with pytest.raises(ValueError, match="Python callback"):
        run_loop(b.servos, b.plant, b.ref, s2.T, sensors=s2.sensors, v_ff=b.v_ff, on_tick=lambda k: None,
                 mode="fused")
    b.plant.use_compiled_kernel = False
    with pytest.raises(ValueError, match="not the compiled Stanford fast path"):
        run_loop(b.servos, b.plant, b.ref, s2.T, sensors=s2.sensors, v_ff=b.v_ff, mode="fused")


@pytest.mark.parametrize("mode", ["fused", "reference"])
def test_signals_subset_and_reused_buffers(mode: str) -> None:
    s = sc.load(shipped()["thesis_5_3"])
    full = sc.run(s, progress=False, mode=mode)
    pool = LogBuffers()
    lean = sc.run(s, progress=False, mode=mode, signals=("vel_est",), buffers=pool)
    assert lean.log.vel_est is not None and lean.log.u_cmd is None and lean.log.extra == {}
    for name in ("pos", "u_applied", "status", "vel_est"):      # the metrics' signals are always kept
        assert np.array_equal(getattr(lean.log, name), getattr(full.log, name))
    assert repr(lean.metrics) == repr(full.metrics)
    again = sc.run(s, progress=False, mode=mode, signals=("vel_est",), buffers=pool)
    assert again.log.pos is lean.log.pos                          # the same memory, rewritten
    assert np.array_equal(again.log.pos, full.log.pos)
    with pytest.raises(ValueError, match="did not record 'pos'"):
        run_loop(*_bare(s), signals=("u_cmd",)).err


def _bare(s):
    b = sc.build(s)
    return b.servos, b.plant, b.ref, s.T


@settings(max_examples=20, deadline=None)
@given(sigma=st.floats(1e-6, 10.0), seed=st.integers(0, 2**32 - 1), n=st.integers(1, 20),
       shape=st.sampled_from([(1, 3), (4, 3), (2, 1)]))
def test_noise_drawn_per_chunk_equals_noise_drawn_per_period(sigma, seed, n, shape) -> None:
    a, b = Noise(sigma, seed), Noise(sigma, seed)
    x = np.zeros(shape)
    per_period = np.stack([a(x) for _ in range(n)])
    assert np.array_equal(b.draw((n,) + shape), per_period)
    assert np.array_equal(b.draw(shape), a(x))                     # and the streams stay in step


def test_closed_form_is_built_once_per_parameter_set() -> None:
    arm = stanford_arm()
    a, b = closed_form_dynamics(arm), closed_form_dynamics(stanford_arm())
    assert a is b                                                  # equal parameters, one build
    loaded = stanford_cube_payload(arm, 2.0, 0.1)
    c = closed_form_dynamics(loaded)
    assert c is not a and arm.fingerprint() != loaded.fingerprint()
    assert not np.array_equal(c.coeff_rows, a.coeff_rows)
    assert closed_form_dynamics(arm, extra_diag=[1.0, 0.0, 0.0]) is not a
    with pytest.raises(ValueError):
        a.coeff_rows[0] = 1.0                                      # shared, so read-only


def test_fused_is_available_in_this_build() -> None:
    """make test builds the extension: the fused path must exist (not skip)."""
    assert fused.AVAILABLE
