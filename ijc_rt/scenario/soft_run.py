"""Dispatch of the soft-joint scenarios (elastic arm, VSA bench) from :func:`ijc_rt.scenario.run`."""
from __future__ import annotations

from typing import Any, Callable

from .model import Scenario

__all__ = ["run_soft"]


def run_soft(s: Scenario, batch: int = 1, progress: bool = True,
             servo_factory: Callable[..., Any] | None = None) -> Any:
    """Run ``s`` with ``plant.type`` elastic (:mod:`.elastic_run`) or vsa (:mod:`.vsa_run`)."""
    if s.plant.type == "elastic":
        from .elastic_run import run_elastic
        return run_elastic(s, batch, progress, servo_factory)
    if s.plant.type == "vsa":
        from .vsa_run import run_vsa
        return run_vsa(s, batch, progress, servo_factory)
    raise ValueError(f"plant.type {s.plant.type!r} is not a soft plant")
