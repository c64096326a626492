"""Checks shared by the cueing configurations' ``__post_init__``."""

from __future__ import annotations

import math


def require_positive(owner: object, *names: str) -> None:
    """Raise ValueError unless every named field of ``owner`` is finite and > 0.

    Parameters
    ----------
    owner : object
        A configuration dataclass.
    *names : str
        Names of its fields to check.
    """
    for name in names:
        value = getattr(owner, name)
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{type(owner).__name__}.{name} must be finite and > 0, got {value!r}")
