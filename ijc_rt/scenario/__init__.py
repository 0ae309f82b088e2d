"""Scenario files (TOML): plant, drives, sensors, controller, trajectory, payload,
disturbances, duration -- loaded, validated, built, predicted and run.

One module per job:

* reading a file: :mod:`.schema` (every key, unit, default and domain in one table),
  :mod:`.reader` (one table against the schema), :mod:`.parse` (TOML -> the typed dataclasses
  of :mod:`.model`, every variant validated), :mod:`.meaning` (in-domain values that still make
  no sense: refused), :mod:`.shipped` (the shipped files by name);
* building and running: :mod:`.build` (design glue: scenario -> servo configs, plant,
  references), :mod:`.coordinates` (the adaptive loop fed joint-side coordinates),
  :mod:`.joint_models` (per-joint drive models of an arm), :mod:`.resources` (the
  memory a run will record, refused up front), :mod:`.runner` (run and metrics),
  :mod:`.progress` (the progress line from the build on), :mod:`.predict` (linear sampled-data
  prediction), :mod:`.report` (text, faults and plots);
* soft joints: :mod:`.soft_parse` (their keys), :mod:`.soft_run` (dispatch),
  :mod:`.elastic_run` (the elastic Stanford arm), :mod:`.vsa_run` (the VSA bench studies),
  :mod:`.vsa_bench` (the closed-loop stiffness measurement behind them), :mod:`.soft_plots`.

>>> from ijc_rt.scenario import load, run, format_metrics     # doctest: +SKIP
>>> print(format_metrics(run(load("firmware_sim/scenarios/default.toml"))))
"""
from __future__ import annotations

from .build import Built, build, drive_model, effective_inertia, servo_configs
from .model import (AdaptiveSpec, Controller, Disturbance, DrivesSpec, ExplicitGains, Payload, PlantSpec,
                    Scenario, SegmentSpec, SensorsSpec, TrajectorySpec)
from .parse import deep_merge, from_dict, load, merge_variant, variant_names
from .predict import error_bound, linear_prediction
from .reader import ScenarioError
from .report import faults, format_faults, format_metrics, plot
from .runner import JOINT_UNITS, Result, run
from .schema import N_JOINTS
from .shipped import SCENARIO_DIR, describe, resolve, shipped

__all__ = [
    "AdaptiveSpec", "Built", "Controller", "Disturbance", "DrivesSpec", "ExplicitGains", "JOINT_UNITS",
    "N_JOINTS", "Payload", "PlantSpec", "Result", "SCENARIO_DIR", "Scenario", "ScenarioError", "SegmentSpec",
    "SensorsSpec", "TrajectorySpec", "build", "deep_merge", "describe", "drive_model", "effective_inertia",
    "error_bound", "faults", "format_faults", "format_metrics", "from_dict", "linear_prediction", "load",
    "merge_variant", "plot", "resolve", "run", "servo_configs", "shipped", "variant_names",
]
