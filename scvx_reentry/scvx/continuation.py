"""Parameter continuation (homotopy): a sequence of solves along one static parameter.

A problem with many local optima is often solved more reliably by starting where a
limit is loose and tightening it step by step, each solve starting from the previous
solution (for the wing-body at a 1 MW/m^2 heat limit, since ``Options.control_smoothing``,
the direct solve is as reliable: docs/robustness.md). This is the classic continuation of trajectory optimization practice; every
stage is an ordinary :func:`~scvx_reentry.solve` with its own stopping test.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

from ..errors import ModelError, ModelTypeError
from ..model.builder import Model
from ..model.spec import ProblemSpec
from ..solution.solution import Solution
from .loop import solve
from .status import Status

__all__ = ["solve_continuation"]


def solve_continuation(
    model: Model | ProblemSpec,
    parameter: str,
    values: Sequence[float],
    *,
    guess: Any = None,
    parameters: Mapping[str, float] | None = None,
    nodes=50,
    **solve_kwargs,
) -> list[Solution]:
    """Solve ``model`` for each value of ``parameter`` in turn, each from the last solution.

    Parameters
    ----------
    model : Model or ProblemSpec
        The problem; ``parameter`` must be one of its declared static parameters.
    parameter : str
        Name of the parameter to move (e.g. ``"qdot_max"``, W/m^2).
    values : sequence of float
        Its values in order, from the easiest problem to the one wanted (the last).
    guess : None, Guess or Solution
        Initial guess of the first stage (default: the model's declared guess).
    parameters : mapping, optional
        Values of the other parameters, held fixed.
    nodes : int or array
        Grid of every stage (see :func:`~scvx_reentry.solve`).
    **solve_kwargs
        Passed to every :func:`~scvx_reentry.solve` (``options=``, ``verbose=``, single
        options such as ``max_iterations=``).

    Returns
    -------
    list of Solution
        One per stage solved. The sequence stops at the first stage that does not end
        CONVERGED (its solution is the last element), so ``result[-1]`` is the answer
        for ``values[-1]`` only when ``len(result) == len(values)`` and its status is
        CONVERGED.
    """
    spec = model.freeze() if isinstance(model, Model) else model
    if not isinstance(spec, ProblemSpec):
        raise ModelTypeError(f"solve_continuation(model=...): got {type(model).__name__}; "
                             "pass a scvx_reentry.Model (or its frozen ProblemSpec)")
    if parameter not in spec.parameters:
        raise ModelError(f"continuation parameter {parameter!r} is not declared in model "
                         f"{spec.name!r}; declared: {sorted(spec.parameters)}. Declare it with "
                         f"model.parameter({parameter!r}, value=...).")
    try:
        vals = [float(v) for v in values]
    except (TypeError, ValueError):
        raise ModelTypeError(f"continuation values of {parameter!r} = {values!r}: must be a "
                             "sequence of real numbers, e.g. [3e6, 2e6, 1e6]") from None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise ModelError(f"continuation values of {parameter!r} = {values!r}: need at least "
                         "one value, all finite; e.g. [3e6, 2e6, 1e6]")
    fixed = dict(parameters or {})
    stages: list[Solution] = []
    start = guess
    for v in vals:
        sol = solve(spec, nodes=nodes, guess=start, parameters={**fixed, parameter: v},
                    **solve_kwargs)
        stages.append(sol)
        if sol.status is not Status.CONVERGED:
            break
        start = sol
    return stages
