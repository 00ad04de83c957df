"""Outcome of a solve: a status enum, each value with its meaning."""

from __future__ import annotations

from enum import Enum

__all__ = ["Status"]


class Status(Enum):
    """How a solve ended. Only ``CONVERGED`` means the stopping test passed."""

    CONVERGED = "converged"
    INFEASIBLE = "infeasible"
    MAX_ITERATIONS = "max_iterations"
    SUBPROBLEM_FAILED = "subproblem_failed"
    STALLED = "stalled"
    NUMERICAL_ERROR = "numerical_error"
    INTERRUPTED = "interrupted"

    @property
    def success(self) -> bool:
        return self is Status.CONVERGED

    @property
    def meaning(self) -> str:
        return _MEANING[self]


_MEANING = {
    Status.CONVERGED: "stopping test passed: small step, virtual controls and buffers at zero, "
                      "nonlinear defects below tolerance",
    Status.INFEASIBLE: "the iterates became stationary but virtual controls or buffers did not "
                       "vanish: the constraints cannot all be met, or not near these iterates "
                       "(a local verdict: see the report; try another guess or a continuation)",
    Status.MAX_ITERATIONS: "iteration limit reached before the stopping test passed",
    Status.SUBPROBLEM_FAILED: "Clarabel failed on the convex subproblem repeatedly, even with "
                              "smaller trust regions",
    Status.STALLED: "the trust region shrank below its minimum without an acceptable step",
    Status.NUMERICAL_ERROR: "NaN or inf appeared in the dynamics, constraints or cost",
    Status.INTERRUPTED: "interrupted by the user (KeyboardInterrupt); best iterate returned",
}
