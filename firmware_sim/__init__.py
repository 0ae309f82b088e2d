"""Python plant models for the ijc_rt runtime: serial-arm rigid-body dynamics
(:mod:`firmware_sim.arm`), the Stanford arm (:mod:`firmware_sim.stanford`), DC drives
(:mod:`firmware_sim.drives`) and the complete manipulator plant (:mod:`firmware_sim.plant`).

Modelling choices are recorded in ``docs/decisions.md``.
"""
