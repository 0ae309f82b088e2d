"""Durations become sample counts with integer arithmetic (issue 20 item 6): firmware_sim.timing,
and the windows that use it (the vsa_impact pulse, disturbance windows, the thesis claims' windows)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from firmware_sim.timing import sample_count, sample_index, sample_window


def test_a_20_ms_pulse_at_1_ms_is_20_samples():
    # the float comparison this replaces: t < time + width on np.arange(3000) * 1e-3 gives 21 samples
    t = np.arange(3000) * 1e-3
    assert int(((t >= 0.1) & (t < 0.1 + 0.02)).sum()) == 21
    w = sample_window(0.1, 0.1 + 0.02, 1e-3)
    assert (w.start, w.stop) == (100, 120)
    assert sample_count(0.02, 1e-3) == 20 and sample_index(0.1, 1e-3) == 100


def test_named_cases():
    assert sample_index(0.12, 1e-3) == 120            # 0.12 / 1e-3 = 119.99999999999999
    assert sample_index(0.0, 0.01) == 0
    assert sample_index(0.755, 0.01) == 76             # between samples: the next one
    assert sample_index(0.75, 0.01) == 75 and sample_count(0.2, 0.01) == 20
    assert sample_window(0.5, float("inf"), 0.01) == slice(50, None)
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match="finite"):
            sample_index(bad, 0.01)
    with pytest.raises(ValueError, match="T = 0"):
        sample_index(1.0, 0.0)
    with pytest.raises(ValueError, match=">= 0"):
        sample_count(-0.01, 0.01)


@given(st.integers(0, 10**6), st.sampled_from([1e-3, 2.5e-3, 0.01, 0.02]))
def test_a_sample_instant_maps_back_to_its_index(k, T):
    # k T computed in double is within 1e-6 samples of k for every k < 1e6: the index is k exactly.  The
    # conversion runs once, in Python double, whatever the C core's precision (float or double build).
    assert sample_index(k * T, T) == k and sample_count(k * T, T) == k


def test_vsa_impact_pulse_lasts_its_width(monkeypatch):
    """The shipped vsa_impact: a 20 ms pulse at T = 1 ms is 20 samples of external torque, not 21."""
    from ijc_rt import scenario as S
    from ijc_rt.scenario import vsa_run

    s = S.load(S.SCENARIO_DIR / "vsa_impact.toml")
    seen = []
    real = vsa_run._simulate

    def spy(s_, bank, ref, theta0, ext, progress):
        seen.append(sum(1 for k in range(ref.shape[0]) if np.any(ext(k) != 0.0)))
        return real(s_, bank, ref, theta0, ext, progress)

    monkeypatch.setattr(vsa_run, "_simulate", spy)
    S.run(s, progress=False)
    assert seen == [sample_count(s.vsa.width, s.T)]
    assert s.vsa.width == pytest.approx(0.02) and s.T == pytest.approx(1e-3) and seen == [20]


def test_disturbance_window_is_integer_indices(tmp_path):
    """[[disturbance]] on [0.07, 0.13) at T = 10 ms: samples 7..12 (0.07 / 0.01 = 7.000000000000001)."""
    from ijc_rt import scenario as S
    p = tmp_path / "d.toml"
    p.write_text((S.SCENARIO_DIR / "default.toml").read_text()
                 + "\n[[disturbance]]\njoint = 2\ntime = 0.07\nuntil = 0.13\ntorque = 1.0\n")
    b = S.build(S.load(p))
    on = np.nonzero(b.dist[:, 0, 1])[0]
    assert on.tolist() == list(range(7, 13))
