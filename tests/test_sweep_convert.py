"""The servo bank's conversion cache (``ServoBank(converted=)``, which the sweep engine keeps per
process so a memoised design is converted to its C struct once, not once per chunk): reused only
for the very same config object, with the same outputs as an uncached bank."""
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
