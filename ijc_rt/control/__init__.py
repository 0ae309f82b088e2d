"""Controllers written in Python around the C servo core.

* :mod:`~ijc_rt.control.feedforward` -- the computed-torque feedforward voltage of docs/theory.md §6
  from the arm's inverse dynamics and the drive data.
* :mod:`~ijc_rt.control.centralized` -- centralized PD + gravity (joint space) and
  operational-space PD references, with the batch interface of :class:`ijc_rt.ServoBank`.
"""
