"""Test helpers shared by the packages' tests."""

import time
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

from cueing.mpc.controller import MpcCueing
from cueing.mpc.solvers import QPSolution, QPSolver, QPStatus

# Property tests run closed loops on the real plant (0.3 s an example). "ci" (the default)
# draws the same 12 examples everywhere; `pytest --hypothesis-profile=explore` draws 200
# fresh ones.
_SLOW = [HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
settings.register_profile("ci", max_examples=12, deadline=None, derandomize=True, suppress_health_check=_SLOW)
settings.register_profile("explore", max_examples=200, deadline=None, suppress_health_check=_SLOW)
settings.load_profile("ci")


class FaultySolver:
    """A real QP backend with injected faults, decided per call (1, 2, ...).

    Parameters
    ----------
    inner : QPSolver
        The backend that really solves.
    fail : callable
        ``fail(call) -> True`` makes that call report ``failure`` with a NaN solution.
    lie : callable, optional
        ``lie(call) -> True`` makes that call return NaN while claiming ``SOLVED``.
    sleep_s : callable, optional
        ``sleep_s(call)`` seconds of real extra wall time spent in that call (a slow solver;
        the reported solve time includes it).
    failure : QPStatus
        The status of a failed call (infeasible, iteration limit, numerical trouble).
    """

    name = "faulty"

    def __init__(
        self,
        inner: QPSolver,
        fail: Callable[[int], bool] = lambda call: False,
        lie: Callable[[int], bool] = lambda call: False,
        sleep_s: Callable[[int], float] = lambda call: 0.0,
        failure: QPStatus = QPStatus.NUMERICAL,
    ) -> None:
        self.inner, self.fail, self.lie, self.sleep_s, self.failure, self.calls = inner, fail, lie, sleep_s, failure, 0

    def setup(self, hessian, rows, x_lower, x_upper):
        self.inner.setup(hessian, rows, x_lower, x_upper)

    def solve(self, f, lower, upper):
        start = time.perf_counter()
        solution = self.inner.solve(f, lower, upper)
        self.calls += 1
        pause = self.sleep_s(self.calls)
        if pause > 0:
            time.sleep(pause)
        elapsed = time.perf_counter() - start
        nan = np.full_like(solution.x, np.nan)
        if self.fail(self.calls):
            return QPSolution(nan, self.failure, 0, elapsed, solution.row_multipliers, solution.bound_multipliers)
        if self.lie(self.calls):
            return QPSolution(
                nan, QPStatus.SOLVED, solution.iterations, elapsed, solution.row_multipliers, solution.bound_multipliers
            )
        return QPSolution(
            solution.x,
            solution.status,
            solution.iterations,
            elapsed,
            solution.row_multipliers,
            solution.bound_multipliers,
        )


@pytest.fixture
def faulty_solver():
    """The :class:`FaultySolver` class."""
    return FaultySolver


class PlainMpc(MpcCueing):
    """The MPC through the plain, step-by-step formulation: the oracle of its two composed products.

    The QP's vectors from Wang's augmented state by :meth:`CondensedQP.linear_term` and
    :meth:`CondensedQP.row_bounds`; the command and the next model state read from the prediction
    at the first step, as the fallback reads it later (``_follow_plan``).
    """

    def _qp_vectors(self, reference):
        model, x, u_prev = self.model, self._x, self._u_prev
        # Wang's increment: the step from the state that, driven by u(k-1), led to x
        dx = x - np.linalg.solve(model.a, x - model.b @ u_prev)
        x_aug = np.concatenate([dx, model.c @ x + model.d @ u_prev])
        return (self.qp.linear_term(x_aug, u_prev, reference), *self.qp.row_bounds(x_aug, u_prev))

    def _advance(self):
        return self._follow_plan(0)


@pytest.fixture(scope="session")
def plain_mpc():
    """The :class:`PlainMpc` class."""
    return PlainMpc
