"""Physical constants shared by the rig model, the vestibular model and the source checks."""

GRAVITY = 9.81
"""Magnitude of gravity [m/s^2] (the rig model's ``-z`` gravity, the rest stimulus ``f_z``)."""
