"""The sweep engine's identity-keyed shortcuts: the servo bank's conversion cache
(``ServoBank(converted=)``, kept per process so a memoised design is converted to its C struct once,
not once per chunk) is reused only for the very same config object, with the same outputs as an
uncached bank; ``plan.sign`` gives every point its own signature text."""
from __future__ import annotations

import numpy as np


def _outputs(bank) -> np.ndarray:
    bank.reset(0.0)
    rows = []
    for k in range(5):                     # a step of the position command: the gains show in the outputs
        inp = np.zeros((len(bank), 7))
        inp[:, 0] = 1.0
        out, _ = bank.step(inp)
        rows.append(out.copy())
    return np.array(rows)


def test_servo_bank_conversion_cache_is_reused_only_for_the_same_object(monkeypatch):
    """``ServoBank(converted=)`` (the engine's per-process cache): a second bank of the same config
    objects converts none of them again and steps like an uncached bank; a cache entry under the
    same id but of another object (an id reused after garbage collection) is not taken."""
    from ijc_rt.core.config import ServoConfig
    from ijc_rt.core.servo import ServoBank

    a = ServoConfig(scheme="scheme2", K_P=3.0, K_V=2.0, T_V=0.5, T=0.01)
    b = ServoConfig(scheme="scheme2", K_P=1.0, K_V=0.5, T_V=0.2, T=0.01)
    cfgs = [a, b, a, b, a]
    want = _outputs(ServoBank(cfgs))
    cache: dict = {}
    ServoBank(cfgs, converted=cache)
    assert set(cache) == {id(a), id(b)}
    calls = []
    real = ServoConfig.to_c
    monkeypatch.setattr(ServoConfig, "to_c", lambda self, be=None: calls.append(self) or real(self, be))
    got = _outputs(ServoBank(cfgs, converted=cache))
    assert calls == [] and np.array_equal(got, want)
    cache[id(a)] = (b, cache[id(b)][1])    # a's id holding b's conversion: must not be used for a
    got = _outputs(ServoBank(cfgs, converted=cache))
    assert calls == [a] and np.array_equal(got, want)
    assert not np.array_equal(want[:, 0], want[:, 1])     # the two configs do step differently


def test_signatures_encoded_once_per_distinct_objects_equal_each_points_own():
    """``plan.sign`` (each distinct signature encoded once, keyed by the parts' identity) gives
    every point the text its own :meth:`Point.signature` computes, with several groups (a
    non-batchable axis, with and without equal-valued but distinct objects)."""
    from ijc_rt.sweep import parse, points
    from ijc_rt.sweep.plan import Point, sign

    doc = {"sweep": {"name": "sig", "base": "thesis_5_2", "chunk": 5, "metrics": ["max_err"]},
           "set": {"payload": {"time": 0.5, "mass": 1.0}},
           "axes": {"payload.mass": [0.5, 2.0], "controller.zeta": [0.7, 0.8],
                    "sensors.pos_noise": [0.0, 1e-4, 2e-4]}}
    pts = points(parse(doc, source="sig.toml"))
    fresh = [Point(p.id, p.axes, p.base, dict(p.overrides), p.seed, p.sample) for p in pts]
    fresh[0].overrides["payload"] = {"time": 0.5, "mass": 1.0}    # equal value, another object
    fresh[1].overrides["sensors.pos_noise"] = 3e-4                 # another value: another group
    want = [Point(p.id, p.axes, p.base, dict(p.overrides), p.seed, p.sample).signature() for p in fresh]
    sign(fresh)
    assert [p.signature() for p in fresh] == want
    assert len(set(want)) == 4                                     # 3 noise values + the changed one
