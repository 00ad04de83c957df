"""Per-state weights of the virtual controls, adapted to the dynamics multipliers.

The L1 penalty ``sum_i w_i sum_k |nu_k,i|`` is exact when every weight exceeds the
magnitude of its rows' Lagrange multipliers (Han 1977; Nocedal & Wright, *Numerical
Optimization*, Theorem 17.3). One common weight must exceed the LARGEST multiplier of all
states, so it over-penalizes the defects of every other state: in the waverider study the
multipliers of the latitude rows are about 10 (the objective is the crossrange), those of
the longitude about 1e-7 (the downrange is free), and with one weight of 30 the
second-order defects of a step in longitude or radius cost as much as those in latitude,
and good steps were rejected. Powell's rule (1978) gives each constraint its own weight,
kept above its multiplier:

    w_i = min(w, max(floor * w, margin * max_k |lambda_k,i|))

with ``w`` the global weight (``Options.w_virtual``, raised by ``penalty_growth`` while
the iterates are infeasible), ``margin = Options.weight_margin`` and
``floor = Options.weight_floor``. While a state's virtual control is nonzero its
multipliers equal its weight, so the rule raises that weight by ``margin`` per step up to
``w``: weights fall only where the dynamics are met.
"""

from __future__ import annotations

import numpy as np

__all__ = ["adapted_weights"]


def adapted_weights(lam: np.ndarray, w: float, margin: float, floor: float) -> np.ndarray:
    """Per-state weights ``(n,)`` from the multipliers ``lam (K, n)`` of the dynamics rows
    (scaled units), the global weight ``w``, ``margin > 1`` and ``floor`` in (0, 1]."""
    lam_max = np.max(np.abs(np.asarray(lam, float)), axis=0)
    return np.minimum(w, np.maximum(floor * w, margin * lam_max))
