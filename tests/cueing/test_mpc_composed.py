"""The composed MPC step (one matrix product per QP vector and per command) against the plain,
step-by-step formulation of ``cueing.mpc.prediction`` and ``cueing.mpc.qp``: the oracle."""

from dataclasses import dataclass

import numpy as np
import pyarrow.parquet as pq

from cueing.mpc.controller import MpcCueing
from cueing.mpc.solvers import BACKENDS
from scenarios.apps.run import run_scenario
from scenarios.scenario import MpcSpec, load_scenario


class PlainMpc(MpcCueing):
    """The MPC with its QP vectors and its command built step by step (the oracle)."""

    def _qp_vectors(self, reference):
        x_aug = self.augmented_state(self._x)
        lower, upper = self.qp.row_bounds(x_aug, self._u_prev)
        return self.qp.linear_term(x_aug, self._u_prev, reference), lower, upper

    def _first_command(self, z, moves):
        return self._planned_command(z, moves, 0)


@dataclass(frozen=True)
class _Spec:
    """The scenario's MPC, composed or plain (an algorithm specification for build_loop)."""

    spec: MpcSpec
    cls: type

    def build(self, workspace, control_period_s):
        return self.cls(self.spec.config, workspace, BACKENDS[self.spec.backend_name]())


def test_the_composed_step_gives_the_plain_closed_loop_trace(tmp_path):
    scenario = load_scenario("lap", ["duration_s=15", "output.record=false"])
    traces = {}
    for cls in (MpcCueing, PlainMpc):
        result = run_scenario(scenario, tmp_path / cls.__name__, algorithm=_Spec(scenario.algorithm, cls))
        traces[cls] = pq.read_table(result.trace_path)
    composed, plain = traces[MpcCueing], traces[PlainMpc]
    for name in composed.column_names:
        if name in ("solve_time_s", "solver_iterations"):
            continue
        expected = plain.column(name).to_numpy()
        np.testing.assert_allclose(composed.column(name).to_numpy(), expected, atol=1e-6, err_msg=name)
