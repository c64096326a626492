"""One number for a run's cue tracking, and every run's as a multiple of the offline optimum's.

The *cue error* is the weighted RMS of the perceived error, platform against target, over
the run: ``sqrt(mean_k sum_c w_c (p_c(k) - t_c(k))^2)``, with ``w`` the MPC's weights on the
perceived channels (:class:`cueing.mpc.config.MpcWeights`), the weights the optimum's
objective uses. It is measured in the plant (trace columns ``platform_perceived_*`` and
``target_perceived_*``), so every algorithm, the optimum included, is judged where its cues
are felt. Dividing by the optimum's (the run named ``optimal``) makes the optimum 1.0.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import numpy as np

from cueing.mpc.config import MpcWeights
from cueing.vestibular import CHANNELS
from scenarios.outputs.trace import read_column

OPTIMUM = "optimal"
"""Name of the run the others are measured against."""


class _HasTrace(Protocol):
    @property
    def trace_path(self) -> Path: ...


def cue_error(trace: str | Path, weights: MpcWeights = MpcWeights()) -> float:
    """The weighted RMS perceived error of a run (module docstring) [-]."""
    total = None
    for c, w in zip(CHANNELS, weights.perceived, strict=True):
        error = read_column(trace, f"platform_perceived_{c}") - read_column(trace, f"target_perceived_{c}")
        total = w * error**2 if total is None else total + w * error**2
    return float(np.sqrt(np.mean(total))) if total is not None and len(total) else 0.0


def relative_to_optimum(results: dict[str, _HasTrace]) -> dict[str, float] | None:
    """Each run's cue error over the optimum's, or None when there is no ``optimal`` run."""
    if OPTIMUM not in results:
        return None
    errors = {name: cue_error(r.trace_path) for name, r in results.items()}
    best = errors[OPTIMUM]
    return {name: (e / best if best > 0 else float("inf")) for name, e in errors.items()}
