"""Firmware exports of a configured scenario: the C header of per-joint configurations
(:mod:`.c_header`, ``ijc-rt export-c``)."""
from __future__ import annotations

from .c_header import CheckFailed, JointExport, NotExportable, export_c, joints_of, render

__all__ = ["CheckFailed", "JointExport", "NotExportable", "export_c", "joints_of", "render"]
