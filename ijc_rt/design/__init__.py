"""Design and sampled-data analysis: gain design of the three schemes (:mod:`.gains`, re-exported
here so ``from ijc_rt.design import Drive, design`` works), the shared design defaults
(:mod:`.defaults`), the sampled-data check of a designed loop (:mod:`.sampled`,
:mod:`.sampled_elastic`), remedies for a refused design (:mod:`.remedy`), response metrics
(:mod:`.metrics`) and linear-analysis helpers (:mod:`.linear`)."""
from __future__ import annotations

from .gains import (DesignError, Drive, Gains, Limit, Prediction, design, drive_from_motor,
                    max_omega_scheme1, predict)

__all__ = ["Drive", "Gains", "DesignError", "Prediction", "design", "predict", "drive_from_motor",
           "max_omega_scheme1", "Limit"]
