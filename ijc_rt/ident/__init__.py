"""Identification and tuning of a joint drive: from a log (or an excitation experiment on the
simulated plant) to the drive model, and from it to a checked, exported servo.

:mod:`.logs` (read and check a log), :mod:`.model` (the ZOH drive model and its output-error
fit), :mod:`.report` (held-out fit, whiteness, intervals), :mod:`.excite` (excitation signals,
played on the simulated plant), :mod:`.tune` (design on the identified drive).
"""
from __future__ import annotations

from .logs import JointLog, LogError, load
from .model import DriveFit, IdentificationError, fit
from .report import MotorData, identify

__all__ = ["DriveFit", "IdentificationError", "JointLog", "LogError", "MotorData", "fit", "identify", "load"]
