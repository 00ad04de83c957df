"""The trust-region rule of SCvx (Mao, Szmuk & Acikmese 2016), as a pure function.

With ``rho = actual / predicted`` decrease of the penalized cost:

    rho <  rho0          reject the step,        r <- r / shrink
    rho0 <= rho < rho1   accept,                  r <- max(r / shrink, radius_min)
    rho1 <= rho < rho2   accept,                  r unchanged
    rho >= rho2          accept,                  r <- min(r * grow, radius_max)

where a shrink starts from the step actually taken (``min(r, step)``, the step measured
in radius units) rather than from ``r``: a step well inside the trust region that the
ratio test rejects would otherwise need several halvings before the radius binds at all
(Nocedal & Wright, Numerical Optimization, Algorithm 4.1 and section 4.1). The radius
grows only when the step reached the trust-region boundary.

A step that this test rejects, or accepts with ``rho < rho1``, gets a second chance on its
objective alone (``objective_ratio``): the f-type steps of filter methods (Fletcher &
Leyffer 2002; Waechter & Biegler 2006), with the infeasibility bounded by ``theta_max`` and
a ``Filter`` of the points such steps left, which keeps them from cycling.
"""

from __future__ import annotations

import math

from .options import Options

__all__ = ["ratio", "update_radius", "round_off", "another_correction", "objective_ratio",
           "Filter"]


def round_off(reference_cost: float) -> float:
    """Size of a change of the penalized cost that the subproblem's solution accuracy
    (Clarabel's relative tolerances, ~1e-8) cannot resolve."""
    return 1e-9 * max(1.0, abs(reference_cost))


def ratio(actual: float, predicted: float, reference_cost: float) -> float:
    """``actual / predicted``; a predicted decrease within round-off of zero gives 1.

    A negative predicted decrease (the model itself got worse, e.g. a reference violating
    an exact linear constraint) gives ``-inf``: the step is rejected. So does an actual
    or predicted decrease that is not a number (every comparison with NaN is false; a NaN
    ratio is rejected by :func:`update_radius` too).
    """
    if math.isnan(actual) or math.isnan(predicted):
        return -float("inf")
    eps = round_off(reference_cost)
    if abs(predicted) <= eps:
        return 1.0
    if predicted < 0:
        return -float("inf")
    return actual / predicted


def update_radius(rho: float, radius: float, opts: Options,
                  step_fraction: float = 1.0) -> tuple[bool, float]:
    """Return ``(accepted, new_radius)`` for ratio ``rho`` at radius ``radius``.

    ``step_fraction`` is the step's size relative to the trust region (its largest
    component divided by that component's radius, in [0, 1]; 1 = on the boundary).
    An accepted shrink is floored at ``opts.radius_min``; a rejection is not, and the
    loop stops (STALLED) when a rejection takes the radius below ``opts.radius_min``.
    """
    taken = radius * min(max(step_fraction, 0.0), 1.0)
    if not rho >= opts.rho0:  # written so that a NaN ratio is a rejection too
        return False, taken / opts.shrink
    if rho < opts.rho1:
        return True, max(taken / opts.shrink, opts.radius_min)
    if rho < opts.rho2 or step_fraction < 0.99:
        return True, radius
    return True, min(radius * opts.grow, opts.radius_max)


def another_correction(rho: float, rho_corrected: float, progress: float) -> bool:
    """Whether a second-order correction that raised the ratio from ``rho`` to
    ``rho_corrected`` (> ``rho``) is followed by another: only if it closed at least the
    fraction ``progress`` of the gap to a perfect model, ``rho_corrected - rho >=
    progress * (1 - rho)`` (``Options.correction_progress``); below ``rho = -1`` (a step
    the model got badly wrong, or non-finite) any gain continues."""
    return rho <= -1.0 or rho_corrected - rho >= progress * (1.0 - rho)


def objective_ratio(actual: float, predicted: float, reference_cost: float, theta: float,
                    theta_ref: float, opts: Options) -> float | None:
    """Ratio of a step judged on its objective alone (an f-type step), or None.

    ``actual`` and ``predicted`` are the decreases of the cost without the penalty (the
    nonlinear one, and the model's: linearized cost plus quasi-Newton term) from the
    reference's cost ``reference_cost``, ``theta`` and
    ``theta_ref`` the infeasibility (``convex.penalties.infeasibility``) of the candidate
    and of the reference. The step qualifies when the model predicts a decrease of the
    objective (``predicted`` above round-off), the objective falls by at least ``rho1``
    times it, and the candidate's infeasibility stays within
    ``max(theta_ref, opts.theta_max)``; its ratio is then ``min(actual / predicted, 1)``.
    ``opts.theta_max = 0`` turns the test off.

    Why: with an exact L1 penalty, a step of radius ``r`` leaves defects of order ``r^2``
    whose penalty can outweigh a real gain of the objective; the next linearization removes
    them to the next order. Accepting such a step while the infeasibility stays bounded
    keeps the trust region from collapsing onto the steps whose defects the penalty
    tolerates (the Maratos effect that the second-order corrections only partly remove).
    """
    if opts.theta_max <= 0 or predicted <= round_off(reference_cost):
        return None
    if actual < opts.rho1 * predicted or theta > max(theta_ref, opts.theta_max):
        return None
    return min(actual / predicted, 1.0)


class Filter:
    """The points ``(theta_j, f_j)`` (infeasibility, cost) from which an f-type step was
    taken. Another f-type step must reach a point that none of them dominates:
    ``theta <= (1 - GAMMA) theta_j`` or ``f <= f_j - GAMMA theta_j`` for every entry (the
    filter of Fletcher & Leyffer 2002, with IPOPT's margin). Without it, f-type steps that
    trade infeasibility for objective and the penalty steps that trade it back can cycle:
    the stalling brachistochrone of docs/troubleshooting.md (the linear model, when f-type
    steps were also taken with it) repeated a cycle of 12 iterations to MAX_ITERATIONS."""

    GAMMA = 1e-5

    def __init__(self):
        self.entries: list[tuple[float, float]] = []

    def acceptable(self, theta: float, f: float) -> bool:
        """Whether no entry dominates the point ``(theta, f)`` (scaled units)."""
        g = self.GAMMA
        return all(theta <= (1.0 - g) * t or f <= c - g * t for t, c in self.entries)

    def add(self, theta: float, f: float) -> None:
        """Add the starting point ``(theta, f)`` of an f-type step."""
        self.entries.append((theta, f))
