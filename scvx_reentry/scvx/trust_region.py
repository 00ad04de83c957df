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
"""

from __future__ import annotations

from .options import Options

__all__ = ["ratio", "update_radius", "round_off", "another_correction"]


def round_off(reference_cost: float) -> float:
    """Size of a change of the penalized cost that the subproblem's solution accuracy
    (Clarabel's relative tolerances, ~1e-8) cannot resolve."""
    return 1e-9 * max(1.0, abs(reference_cost))


def ratio(actual: float, predicted: float, reference_cost: float) -> float:
    """``actual / predicted``; a predicted decrease within round-off of zero gives 1.

    A negative predicted decrease (the model itself got worse, e.g. a reference violating
    an exact linear constraint) gives ``-inf``: the step is rejected.
    """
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
    if rho < opts.rho0:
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
