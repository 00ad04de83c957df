"""Options of the SCvx method: one frozen, keyword-only, validated object."""

from __future__ import annotations

import functools
import math
import numbers
from dataclasses import dataclass, field, fields, replace
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from ..errors import OptionsError

__all__ = ["Options"]


@dataclass(frozen=True, kw_only=True)
class Options:
    """SCvx settings; the defaults work on the seed problems without tuning.

    All distances are in scaled units (every variable scaled to order one).

    Parameters
    ----------
    max_iterations : int
        SCvx iterations (accepted or rejected) before MAX_ITERATIONS.
    radius_initial, radius_min, radius_max : float
        Trust-region radius ``r``: start, floor and cap. ``radius_min`` must exceed
        ``tol_step`` so that a converged step lies strictly inside the trust region.
    radius_resets : int
        Times the radius may start again at ``radius_initial`` when a rejection would
        take it below ``radius_min``, or when 5 accepted steps in a row stay at
        ``radius_min`` without passing the stopping test (a model poor only around the
        iterate, not a stationary point); after that, the solve STALLS below
        ``radius_min``. 0 disables the resets.
    state_radius_factor : float
        The states' trust radius is this factor times the controls' (and t_f's): a small
        change of the controls moves the states of a long trajectory by much more, so a
        common radius would let the states' box block every useful control step.
    rho0, rho1, rho2 : float
        Ratio-test thresholds ``rho0 < rho1 < rho2`` (Mao, Szmuk, Acikmese 2016):
        reject below ``rho0``; accept and shrink below ``rho1``; keep below ``rho2``;
        grow above.
    shrink, grow : float
        Factors (> 1) dividing / multiplying the radius.
    w_virtual, w_buffer : float
        Initial exact L1 penalty weights on virtual controls and constraint buffers
        (relative to the objective scaled by its declared scale). Small weights keep the
        penalty of each step's second-order defects from blocking progress; when the
        iterates are stationary with nonzero virtual controls or buffers, both weights
        are multiplied by ``penalty_growth`` (up to ``w_max``) before INFEASIBLE is
        declared.
    penalty_growth, w_max : float
        Growth factor (> 1) and cap of the penalty weights.
    adaptive_weights : bool
        Give each state its own virtual-control weight, following the multipliers of its
        dynamics rows (Powell's rule for an exact L1 merit function: a weight only needs
        to exceed the multiplier): after every accepted step,
        ``w_i = min(w, max(weight_floor * w, weight_margin * max_k |lambda_k,i|))``
        with ``w`` the current ``w_virtual`` (scvx/weights.py). A state whose multipliers
        are small (a free downrange angle, a well-damped altitude) then no longer turns
        each step's second-order defect into a rejection. Off by default: on the
        waverider without a heat limit (N = 100, no grid continuation) it cut the rejected
        steps from 28 to 8 and the solve time from 7.7 to 4.9 s, but with the grid
        continuation 3 of the 20 wing-body robustness guesses of docs/robustness.md ended
        more than 0.5 % below the best crossrange (0 of 20 with one weight). False: every
        state has ``w``.
    weight_margin : float
        Factor (> 1) by which an adaptive weight exceeds its state's largest multiplier.
    weight_floor : float
        Smallest adaptive weight as a fraction of ``w_virtual``, in (0, 1].
    w_proximal : float
        Weight of the proximal term ``||z - z_ref||^2`` (scaled) added to the
        subproblem cost: makes the step unique and shrink to zero at convergence instead
        of chattering on the trust-region boundary. Not part of the model cost of the
        ratio test. 0 disables it.
    tol_step : float
        Stopping test, "small step": max scaled change of every variable.
    tol_cost : float
        Stopping test, "small step" in cost: a step strictly inside the trust region
        (so the quadratic model's own minimum) whose predicted decrease of the penalized
        cost is at most ``tol_cost * max(1, |J|)`` (Mao et al.'s ``Delta L`` criterion,
        here a Newton decrement of the quasi-Newton model).
    cost_test_passes : int
        Consecutive iterations whose step must pass that cost test before it counts (1,
        the default: the first). A model stiffer than the Lagrangian predicts less of
        the remaining gain than there is, and one small prediction can stop a solve
        short: with 1, the brachistochrone with a linear wall (docs/quickstart.md,
        section 5) stops 3e-4 s above its optimum; with 2 it reaches it, for 4 % more
        iterations on the seed study (docs/algorithm.md, section 9).
    confirm_convergence : bool
        When the stopping test first passes on the last grid, start the quasi-Newton
        blocks again from their initial matrix and go on; the solve ends the next time
        the test passes. BFGS blocks that have grown much stiffer than the problem make
        the steps and their predicted gains tiny, and the test then passes short of a
        stationary point: the Space Shuttle with its heat limit from one of ten random
        guesses ended CONVERGED 0.38 % below Betts's latitude, where IPOPT, or scvx
        restarted from it, goes on to the optimum (docs/shuttle.md, which also gives
        these ten runs with this option). Each solve that uses it costs a few more
        iterations. Off by default (docs/algorithm.md, section 9).
    tol_cost_coarse : float
        ``tol_cost`` on every grid of a grid continuation but the last (the larger of
        the two). A coarse grid only starts the next one, whose optimum differs from its
        own by the discretization error (the seed cases' crossranges on 50 nodes are
        0.01-0.5 % below those on 100), so its last, linearly converging iterations buy
        nothing.
    tol_virtual, tol_buffer, tol_defect : float
        Stopping test: max |virtual control|, max buffer / scaled constraint violation,
        max scaled nonlinear defect.
    path_points_per_interval : int or None
        Points inside every interval (at RK4 substeps) where each nonconvex path
        constraint is also imposed, so the trajectory cannot cross a limit between nodes;
        at most ``substeps - 1``; None (default) means every substep (``substeps - 1``);
        0 imposes them at the nodes only.
    second_order_correction : int
        At most this many corrections per iteration: while the ratio is below ``rho2``,
        re-solve with the latest candidate's linearization errors added to the dynamics
        (the step keeps its prediction); 0 disables them.
    correction_progress : float
        A correction that raises the ratio from ``rho`` to ``rho_c`` is kept if
        ``rho_c > rho``; another correction follows only if it closed at least this
        fraction of the gap, ``rho_c - rho >= correction_progress * (1 - rho)`` (for
        ``rho > -1``; below, any gain continues). On an infeasible case each correction
        raised the ratio a little and cost a Clarabel solve: with 0 (every gain
        continues) the waverider at 5 MW/m^2 took 13.5 s to be declared INFEASIBLE, with
        0.3 it takes 4.8 s. In [0, 1).
    theta_max : float
        Objective-first acceptance (f-type steps, docs/algorithm.md section 8): a step
        that the ratio test rejects or accepts with ``rho < rho1`` is accepted with the
        ratio ``min(df / dq, 1)`` of its objective instead, when the model predicts an
        objective decrease ``dq > 0``, the nonlinear objective falls by ``df >= rho1 * dq``,
        and the candidate's infeasibility ``theta`` (sum of the scaled defects and path
        violations, ``convex.penalties.infeasibility``) stays within ``max(theta_ref,
        theta_max)``. The exact penalty counts each step's second-order defects, which the
        next linearization removes; this keeps such steps from collapsing the trust
        region; a filter of the points such steps left keeps them from cycling
        (``scvx.trust_region.Filter``). On 24 seeded guesses of three seed cases
        (``python -m problems.rizvi2012.robustness --cases WB_1.5 WR_inf WR_7.5 --guesses
        8``) it cut the iterations from 2653 to 2278 at 22763c1, every run at its case's
        best crossrange; without the bound one wing-body run ended INFEASIBLE. Only with
        ``quasi_newton``: the linear model's steps sit on the trust-region boundary, where
        its predicted objective gain grows with the radius, and accepting them on it kept
        the radius too large (the lunar brachistochrone with the linear model and
        backtracking took 137 iterations instead of 45). 0 disables it.
    qp_hot_start : bool
        Solve each subproblem first by the working-set method of ``convex/active_set.py``
        started at the active set of the previous subproblem's solution (as SQP codes
        hot-start their QPs); Clarabel solves it when that method finds no point that
        meets the QP's KKT conditions within its few working-set changes. Needs
        ``qp_working_set``.
    qp_working_set : bool
        Use the working-set method at all: for the second-order corrections (from the
        active set of the step they correct) and, with ``qp_hot_start``, for every
        subproblem. It only saves time: an answer it returns meets the QP's KKT
        conditions, as Clarabel's does. False: Clarabel solves every QP (what
        benchmarks/bench_engine.py compares the engine's overhead with).
    qp_eliminate_squares : bool
        Give Clarabel each QP without the variables CVXPY adds for its sums of squares
        (the quasi-Newton model, the proximal term): ``t = H w - r`` is substituted into
        the objective (``convex/elimination.py``), so at N = 100 its KKT matrix has 10140
        rows instead of 12318, and its solution is expanded back for the working-set
        method, which keeps the full QP (on the reduced one it failed from N = 200 on).
        The same QP, so the same solution up to the solvers' tolerances, not to the bit
        (docs/algorithm.md, section 6). Off by default: on 432 random-guess runs it saved
        no time (979 s against 957 s off; all CONVERGED in both).
    backtracking : int
        When the (corrected) step fails the ratio test, try up to this many shorter steps
        ``z_ref + a dz`` with ``a = 1/2, 1/4, ...`` along it (Armijo test, ratio above max(rho0, 1e-4), on the penalized
        cost with the model's decrease ``a (J_ref - L)``, a lower bound by convexity)
        before rejecting; each costs one linearization and no Clarabel solve
        (Nocedal & Yuan 1998). 0 disables it.
    stall_iterations : int
        Infeasible stall: when the subproblems keep virtual controls or buffers above
        ``1e3 * tol_virtual`` for this many iterations in a row while the penalized cost,
        or the sum of the virtual controls and buffers, falls by less than
        ``stall_decrease`` (relative), the iterates are treated as stationary but
        infeasible (penalty weights grow, then INFEASIBLE if that does not halve the sum).
    stall_decrease : float
        Relative decrease over ``stall_iterations`` below which an infeasible run counts
        as stalled.
    quasi_newton : bool
        Add a convex quadratic model ``1/2 sum_k dw_k' B_k dw_k`` of the Lagrangian's
        curvature, one damped-BFGS block per interval (scvx/curvature.py), to the
        subproblem and to the ratio test's prediction.
    hessian_initial : float
        Initial blocks ``B_k = hessian_initial * I + control_smoothing * D' D`` (scaled
        units).
    bfgs_damping : float
        Powell's damping threshold of the BFGS update, in (0, 1): a block whose curvature
        along its step ``s' y`` is below ``bfgs_damping * s' B s`` is updated with ``y``
        moved towards ``B s`` until it equals that (Nocedal & Wright, Procedure 18.2, with
        0.2). The Lagrangian's blocks are indefinite (docs/algorithm.md, section 9), so
        the threshold sets how much curvature a block keeps along a step where it has
        none. 0.3 against the default 0.2 on the seed study: 208 instead of 206 of 216
        random-guess runs within 0.5 %, 4 % fewer iterations; but the stiffer model lets
        the stopping test pass early elsewhere: the brachistochrone on 51 nodes stops 1e-4
        above its optimal time with its control 0.1 rad off at two nodes
        (docs/algorithm.md, section 9).
    control_smoothing : float
        Curvature of the initial quasi-Newton blocks against steps whose control change
        differs between an interval's two nodes (``D w_k = du_{k+1} - du_k``, scaled
        units; scvx/curvature.py). It keeps the first, nearly linear subproblems from
        making the controls jump between their bounds from node to node, pulses that can
        survive as local optima; it vanishes with the step, so it does not move the
        stationary points (a stiffer model can make the cost test stop slightly earlier).
        0 disables it.
    grid_continuation : bool
        Solve first on coarser grids and start each finer grid from the coarser solution
        (interpolated), ending on the requested grid: the node count is halved (rounded
        up) while the half has at least ``coarsest_nodes`` nodes, so 100 nodes are solved
        as 50 -> 100 and 400 as 50 -> 100 -> 200 -> 400; a clustered grid keeps its
        distribution (``Grid.coarsened``). Most of the iterations, those that find the
        shape of the trajectory, then cost what a coarse grid costs. Each grid gets
        ``max_iterations``; the coarse ones stop at ``tol_cost_coarse``. A coarse grid
        that ends CONVERGED or INFEASIBLE hands on its trajectory and its quasi-Newton
        blocks (``scvx.curvature.refined_blocks``), an INFEASIBLE one also its penalty
        weights and last infeasibility sum (the next grid repeats the infeasibility test
        at those weights); any other status hands the original guess and the initial
        blocks to the next grid. False: the requested grid only.
    coarsest_nodes : int
        Smallest grid of a grid continuation (>= 3).
    coarse_substeps : int or None
        ``substeps`` on every grid of a grid continuation but the last (at most
        ``substeps``; the path points inside the intervals at most ``coarse_substeps - 1``);
        None: ``substeps`` on every grid. Only the last grid's integration is the answer;
        a coarse grid's trajectory only starts the next one. A coarse grid that
        converged is checked with ``substeps``: if its defects then exceed
        ``scvx.loop.COARSE_DEFECT_MAX`` (scaled), a trajectory only the few substeps
        allow, it is solved again with
        ``substeps`` from the same start. With 4 instead of 8, the 24
        seeded random guesses of ``problems.rizvi2012.robustness`` took 1715 iterations
        and 64 s instead of 1811 and 97 s (docs/algorithm.md, section 9, "Grid
        continuation").
    coarse_path_points : int or None
        Path-constraint points inside every interval on the coarse grids of a grid
        continuation (at most ``coarse_substeps - 1`` and at most the last grid's); 0
        (default): the nodes only; None: as many as the substeps allow
        (``min(path_points_per_interval, coarse_substeps - 1)``). The last grid imposes
        ``path_points_per_interval`` whatever this is. A coarse grid with fewer points
        that ends INFEASIBLE other than at a stationary point is solved again with all
        of them. Each interior point is a row and a buffer of the subproblem: with 0, a
        coarse iteration of the feasible seed cases cost 7-45 % less, and 216 seeded
        random guesses took 11 % less time (docs/algorithm.md, section 9, "Grid
        continuation").
    substeps : int
        Fixed RK4 steps per interval in the discretization.
    compiled_dynamics : bool
        Run the RK4 propagations (and, with a kernel Jacobian, the discretizations)
        compiled when the dynamics come with a point kernel (``model.dynamics(...,
        kernel=...)``, as the built-in reentry model does) and numba is installed (``pip
        install scvx-reentry[fast]``); False: always numpy. The two agree to rounding, not
        to the bit, so iteration histories can differ slightly.
    trust_region_norm : {"inf", "2"}
        Box trust region, or per-node 2-norm ball.
    max_subproblem_retries : int
        Consecutive Clarabel failures (each retried with radius / shrink) before
        SUBPROBLEM_FAILED.
    clarabel : Mapping
        Extra Clarabel settings passed through CVXPY (e.g. ``{"tol_gap_abs": 1e-9}``); they
        override the library's ``convex.subproblem.CLARABEL_DEFAULTS`` (iterative
        refinement off: it doubled Clarabel's time without changing the results).
    verbose : bool
        Print the iteration table.
    """

    max_iterations: int = 500
    radius_initial: float = 1.0
    radius_min: float = 1e-6
    radius_max: float = 10.0
    radius_resets: int = 3
    state_radius_factor: float = 10.0
    rho0: float = 0.0
    rho1: float = 0.25
    rho2: float = 0.7
    shrink: float = 2.0
    grow: float = 2.0
    w_virtual: float = 30.0
    w_buffer: float = 30.0
    penalty_growth: float = 10.0
    w_max: float = 1e5
    adaptive_weights: bool = False
    weight_margin: float = 3.0
    weight_floor: float = 0.01
    w_proximal: float = 0.0
    tol_step: float = 1e-7
    tol_cost: float = 1e-6
    cost_test_passes: int = 1
    confirm_convergence: bool = False
    tol_cost_coarse: float = 1e-4
    tol_virtual: float = 1e-6
    tol_buffer: float = 1e-6
    tol_defect: float = 1e-6
    second_order_correction: int = 4
    correction_progress: float = 0.3
    theta_max: float = 0.1
    qp_hot_start: bool = True
    qp_working_set: bool = True
    qp_eliminate_squares: bool = False
    backtracking: int = 2
    stall_iterations: int = 15
    stall_decrease: float = 0.02
    path_points_per_interval: int | None = None
    quasi_newton: bool = True
    hessian_initial: float = 1e-3
    bfgs_damping: float = 0.2
    control_smoothing: float = 1.0
    grid_continuation: bool = True
    coarsest_nodes: int = 40
    coarse_substeps: int | None = 4
    coarse_path_points: int | None = 0
    substeps: int = 8
    compiled_dynamics: bool = True
    trust_region_norm: str = "inf"
    max_subproblem_retries: int = 5
    clarabel: Mapping[str, Any] = field(default_factory=dict)
    verbose: bool = False

    def __post_init__(self):
        _check_types(self)
        def need(cond, name, rule, fix):
            if not cond:
                raise OptionsError(f"option {name} = {getattr(self, name)!r}: {rule}; {fix}")

        need(isinstance(self.second_order_correction, int)
             and not isinstance(self.second_order_correction, bool)
             and self.second_order_correction >= 0, "second_order_correction",
             "must be an integer >= 0", "e.g. 3, or 0 to disable")
        need(isinstance(self.backtracking, int) and not isinstance(self.backtracking, bool)
             and self.backtracking >= 0, "backtracking", "must be an integer >= 0",
             "e.g. 2, or 0 to disable")
        need(isinstance(self.radius_resets, int) and not isinstance(self.radius_resets, bool)
             and self.radius_resets >= 0, "radius_resets", "must be an integer >= 0",
             "e.g. 3, or 0 to disable")
        need(isinstance(self.correction_progress, (int, float))
             and 0 <= self.correction_progress < 1, "correction_progress",
             "must be a number in [0, 1)", "e.g. 0.3, or 0 to continue on any gain")
        need(isinstance(self.theta_max, (int, float)) and math.isfinite(self.theta_max)
             and self.theta_max >= 0, "theta_max", "must be a finite number >= 0",
             "e.g. 0.1, or 0 to disable the objective-first acceptance")
        need(isinstance(self.weight_margin, (int, float)) and math.isfinite(self.weight_margin)
             and self.weight_margin > 1, "weight_margin", "must be a finite number > 1",
             "e.g. 3.0")
        need(isinstance(self.weight_floor, (int, float)) and 0 < self.weight_floor <= 1,
             "weight_floor", "must be a number in (0, 1]", "e.g. 0.01, or 1 for fixed weights")
        need(isinstance(self.stall_decrease, (int, float)) and 0 < self.stall_decrease < 1,
             "stall_decrease", "must be a number in (0, 1)", "e.g. 0.02")
        need(isinstance(self.coarsest_nodes, int) and not isinstance(self.coarsest_nodes, bool)
             and self.coarsest_nodes >= 3, "coarsest_nodes", "must be an integer >= 3",
             "e.g. 40")
        need(self.coarse_substeps is None
             or (isinstance(self.coarse_substeps, int)
                 and not isinstance(self.coarse_substeps, bool) and self.coarse_substeps >= 1),
             "coarse_substeps", "must be an integer >= 1 or None",
             "e.g. 4, or None for substeps on every grid")
        need(self.coarse_path_points is None
             or (isinstance(self.coarse_path_points, int)
                 and not isinstance(self.coarse_path_points, bool)
                 and self.coarse_path_points >= 0),
             "coarse_path_points", "must be an integer >= 0 or None",
             "e.g. 0 (the nodes only), or None for as many as coarse_substeps allow")
        for f in ("max_iterations", "substeps", "max_subproblem_retries", "stall_iterations"):
            v = getattr(self, f)
            need(isinstance(v, int) and not isinstance(v, bool) and v >= 1, f,
                 "must be an integer >= 1", "give a positive whole number")
        need(self.path_points_per_interval is None
             or (isinstance(self.path_points_per_interval, int)
                 and not isinstance(self.path_points_per_interval, bool)
                 and 0 <= self.path_points_per_interval < max(self.substeps, 1)),
             "path_points_per_interval", f"must be an integer in [0, substeps - 1 = "
             f"{self.substeps - 1}]", "lower it or raise substeps")
        positive = ("hessian_initial", "state_radius_factor", "radius_initial", "radius_min",
                    "radius_max", "w_virtual", "w_buffer", "tol_step", "tol_cost",
                    "tol_cost_coarse", "w_max", "tol_virtual", "tol_buffer", "tol_defect")
        for f in positive:
            v = getattr(self, f)
            need(isinstance(v, (int, float)) and math.isfinite(v) and v > 0, f,
                 "must be a positive finite number", "see the Options docstring for defaults")
        need(self.radius_min <= self.radius_initial <= self.radius_max, "radius_initial",
             f"must satisfy radius_min ({self.radius_min}) <= radius_initial <= radius_max "
             f"({self.radius_max})", "adjust the three radii")
        need(self.radius_min > self.tol_step, "radius_min",
             f"must exceed tol_step ({self.tol_step}) so a converged step is strictly inside "
             "the trust region", "raise radius_min or lower tol_step")
        need(all(isinstance(getattr(self, f), (int, float)) for f in ("rho0", "rho1", "rho2"))
             and self.rho0 < self.rho1 < self.rho2 <= 1.0 + 1e-12 and self.rho0 >= -1.0,
             "rho0", f"thresholds must increase: rho0 < rho1 < rho2 <= 1 (got {self.rho0}, "
             f"{self.rho1}, {self.rho2})", "e.g. rho0=0, rho1=0.25, rho2=0.7")
        need(isinstance(self.cost_test_passes, int) and not isinstance(self.cost_test_passes, bool)
             and self.cost_test_passes >= 1, "cost_test_passes", "must be an integer >= 1",
             "e.g. 1 (the default) or 2")
        need(isinstance(self.bfgs_damping, (int, float)) and not isinstance(self.bfgs_damping, bool)
             and 0 < self.bfgs_damping < 1, "bfgs_damping", "must be a number in (0, 1)",
             "e.g. 0.2 (the default, Powell's)")
        need(isinstance(self.control_smoothing, (int, float))
             and math.isfinite(self.control_smoothing) and self.control_smoothing >= 0,
             "control_smoothing", "must be a finite number >= 0", "e.g. 1.0, or 0 to disable")
        need(isinstance(self.w_proximal, (int, float)) and math.isfinite(self.w_proximal)
             and self.w_proximal >= 0, "w_proximal", "must be a finite number >= 0", "e.g. 0.1")
        need(self.w_max >= max(self.w_virtual, self.w_buffer), "w_max",
             "must be at least w_virtual and w_buffer", "raise w_max")
        for f in ("shrink", "grow", "penalty_growth"):
            v = getattr(self, f)
            need(isinstance(v, (int, float)) and math.isfinite(v) and v > 1.0, f,
                 "must be a finite factor > 1", "e.g. 2.0")
        need(self.trust_region_norm in ("inf", "2"), "trust_region_norm",
             "must be 'inf' (box) or '2' (per-node ball)", "choose one of them")
        need(isinstance(self.clarabel, Mapping), "clarabel", "must be a mapping of settings",
             "e.g. {'max_iter': 200}")
        _check_clarabel(self.clarabel)
        object.__setattr__(self, "clarabel", MappingProxyType(dict(self.clarabel)))

    @property
    def interior_points(self) -> int:
        """Path-constraint points inside every interval (resolves the None default)."""
        if self.path_points_per_interval is None:
            return self.substeps - 1
        return self.path_points_per_interval

    def coarse_grid(self) -> "Options":
        """The options of the coarse grids of a grid continuation: ``tol_cost_coarse``
        (if looser than ``tol_cost``) and ``coarse_substeps`` (if fewer than ``substeps``),
        with the path points inside the intervals limited to the coarse substeps and to
        ``coarse_path_points``, and no ``confirm_convergence`` (a coarse grid only starts
        the next)."""
        S = self.substeps if self.coarse_substeps is None else min(self.coarse_substeps,
                                                                   self.substeps)
        points = min(self.interior_points, S - 1)
        if self.coarse_path_points is not None:
            points = min(points, self.coarse_path_points)
        return self.replace(tol_cost=max(self.tol_cost, self.tol_cost_coarse), substeps=S,
                            path_points_per_interval=points, confirm_convergence=False)

    def replace(self, **changes) -> "Options":
        """A copy with some options changed (validated)."""
        known = {f.name for f in fields(self)}
        bad = sorted(set(changes) - known)
        if bad:
            raise OptionsError(f"unknown option(s) {bad}; known options: {sorted(known)}")
        return replace(self, **changes)


def _check_types(opts: Options) -> None:
    """Refuse values of the wrong kind (a bool or a string for a number, a number for a
    bool) with the option's name and default; convert numpy scalars to Python numbers, so
    that ``Options(max_iterations=np.int64(50))`` works and the options stay JSON-writable.
    The domain of each value is checked afterwards, in ``__post_init__``."""
    for f in fields(opts):
        v = getattr(opts, f.name)
        kind = str(f.type).replace(" ", "")
        default = f.default

        def refuse(rule):
            raise OptionsError(f"option {f.name} = {v!r}: {rule}; e.g. {f.name}={default!r} "
                               "(the default)")

        if kind in ("int", "int|None") and isinstance(v, numbers.Integral) \
                and not isinstance(v, (bool, int, np.bool_)):
            object.__setattr__(opts, f.name, int(v))
        elif kind == "float":
            if isinstance(v, (bool, np.bool_, str, bytes)) or not isinstance(v, numbers.Real):
                refuse("must be a real number")
            object.__setattr__(opts, f.name, float(v))
        elif kind == "bool":
            if not isinstance(v, (bool, np.bool_)):
                refuse("must be True or False")
            object.__setattr__(opts, f.name, bool(v))
        elif kind == "str" and not isinstance(v, str):
            refuse("must be a string")


def _clarabel_settings() -> frozenset:
    import clarabel

    s = clarabel.DefaultSettings()
    names = {a for a in dir(s) if not a.startswith("_") and not callable(getattr(s, a))}
    # read by CVXPY itself, not passed on to Clarabel
    return frozenset(names | {"use_quad_obj", "accept_unknown"})


def _check_clarabel(settings: Mapping) -> None:
    """Every entry of ``clarabel`` must be a Clarabel setting of the right type; otherwise
    CVXPY would raise a bare TypeError in the middle of the solve."""
    if not settings:
        return
    import clarabel

    known = _clarabel_settings()
    unknown = sorted(str(k) for k in settings if k not in known)
    if unknown:
        raise OptionsError(f"option clarabel: unknown Clarabel setting(s) {unknown}; known "
                           f"settings: {sorted(known)}")
    probe = clarabel.DefaultSettings()
    for k, v in settings.items():
        if k in ("use_quad_obj", "accept_unknown"):
            continue
        try:
            setattr(probe, k, v)
        except Exception as exc:  # TypeError, OverflowError from the Rust bindings
            raise OptionsError(
                f"option clarabel: setting {k!r} = {v!r} is not accepted by Clarabel "
                f"({type(exc).__name__}: {exc}); its default is {getattr(probe, k)!r}"
            ) from None


_KNOWN = frozenset(f.name for f in fields(Options))
_dataclass_init = Options.__init__


@functools.wraps(_dataclass_init)
def _init(self, *args, **kwargs):
    unknown = sorted(set(kwargs) - _KNOWN)
    if unknown and not args:
        raise OptionsError(f"unknown option(s) {unknown}; known options: {sorted(_KNOWN)}")
    _dataclass_init(self, *args, **kwargs)


Options.__init__ = _init
