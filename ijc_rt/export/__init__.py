"""Firmware exports of a configured scenario: the C header of per-joint configurations
(:mod:`.c_header`, ``ijc-rt export-c``) and the FMI 2.0 co-simulation FMU of its servos
(:mod:`.fmu`, ``ijc-rt export-fmu``; :mod:`.fmu_sim` steps one from Python through fmpy)."""
from __future__ import annotations

from .c_header import CheckFailed, JointExport, NotExportable, export_c, joints_of, render
from .fmu import export_fmu

__all__ = ["CheckFailed", "JointExport", "NotExportable", "export_c", "export_fmu", "joints_of", "render"]
