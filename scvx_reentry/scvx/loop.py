"""The SCvx loop: linearize, solve the convex subproblem, ratio test, trust-region update.

Algorithm (Mao, Szmuk & Acikmese 2016, "Successive convexification of non-convex optimal
control problems and its convergence properties"), in the names of the code:

1. ``ref``: a reference trajectory (the projected guess), ``lin = linearize(ref)``,
   ``J_ref = nonlinear_cost(lin)``.
2. Solve the subproblem about ``ref`` with radius ``r`` -> candidate ``cand`` with
   virtual controls ``nu`` and buffers ``s``; ``L = linear_cost(cand)``.
3. ``lin_c = linearize(cand)``, ``J_c = nonlinear_cost(lin_c)``;
   ``rho = (J_ref - J_c) / (J_ref - L)``.
4. Stopping test on the candidate: a small step (``step <= tol_step``, or a step strictly
   inside the trust region whose predicted decrease ``J_ref - L`` is at most
   ``tol_cost * max(1, |J_ref|)``, on ``cost_test_passes`` iterations in a row) and
   ``max|nu| <= tol_virtual``,
   ``max s <= tol_buffer``, nonlinear defects ``<= tol_defect`` and violations
   ``<= tol_buffer``: CONVERGED. A small step that fails the feasibility part: INFEASIBLE.
5. Second-order corrections (up to ``second_order_correction`` of them): while
   ``rho < rho2``, solve the same subproblem again with each interval's linearization
   error at the latest candidate added to ``c_k``; keep a corrected candidate while its
   ratio (same prediction) improves. This
   removes the second-order defects that otherwise make the exact penalty reject good
   steps near a solution (the Maratos effect).
6. Objective-first acceptance (with the quasi-Newton model): a step still below ``rho1``
   whose objective fell by at least ``rho1`` times the model's prediction, with its
   infeasibility within ``max(theta_ref, theta_max)`` and not dominated by a point an
   earlier such step left, takes the objective's ratio (an f-type step).
7. ``update_radius(rho)``: accept (``ref = cand``) or reject, and resize ``r``.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any, Mapping

import numpy as np
from numpy.linalg import LinAlgError

from ..convex.data import (iteration_values, scaled_bounds, scaled_dynamics, scaled_reference,
                           static_values)
from ..convex.penalties import (infeasibility, linear_cost, model_cost_change, model_residuals,
                                nonlinear_cost)
from ..convex.subproblem import SubproblemResult, SubproblemStatus, get_subproblem
from ..errors import ModelTypeError, OptionsError
from ..model.builder import Model
from ..model.guess import guess_on_grid, project
from ..model.spec import ProblemSpec
from ..solution.history import IterationRecord, format_header, format_row
from ..solution.solution import Solution
from ..transcription.derivatives import FunctionEvaluator
from ..transcription.discretize import interior_steps, interval_blocks
from ..transcription.grid import Grid, continuation_sizes
from ..transcription.linearize import (Linearization, Reference, constraint_sides, evaluate,
                                       linearize)
from ..transcription.scaling import Scaling
from .curvature import BlockBFGS, cost_gradient_blocks, initial_block, refined_blocks
from .diagnostics import feasibility_report, nonfinite_location
from .options import Options
from .status import Status
from .trust_region import (Filter, another_correction, objective_ratio, ratio, round_off,
                           update_radius)
from .weights import adapted_weights

__all__ = ["solve"]


def solve(
    model: Model | ProblemSpec,
    *,
    nodes=50,
    guess: Any = None,
    parameters: Mapping[str, float] | None = None,
    options: Options | None = None,
    verbose: bool | None = None,
    **option_overrides,
) -> Solution:
    """Solve an optimal-control problem by successive convexification.

    Parameters
    ----------
    model : Model or ProblemSpec
        A declared model (frozen here) or an already frozen spec.
    nodes : int or array
        Grid size ``N`` (>= 3) of a uniform grid, or the normalized node times
        ``tau`` (N,) from 0 to 1 (e.g. ``Grid.clustered(N).tau``).
    guess : None, Guess or Solution
        Initial guess (interpolated onto the grid); default: the model's declared guess.
    parameters : mapping, optional
        Values of declared static parameters for this solve.
    options : Options or mapping, optional
        Solver options (a mapping is passed to ``Options(**options)``).
    verbose : bool, optional
        Print the iteration table (overrides ``options.verbose``).
    **option_overrides
        Individual options, e.g. ``max_iterations=30``.

    Returns
    -------
    Solution
        Always returned (never raises on non-convergence); check ``solution.status``.
    """
    if not isinstance(model, (Model, ProblemSpec)):
        raise ModelTypeError(f"solve(model=...): got {type(model).__name__}; pass a "
                             "scvx_reentry.Model (or its frozen ProblemSpec)")
    if options is not None and not isinstance(options, (Options, Mapping)):
        raise OptionsError(f"solve(options=...): got {type(options).__name__}; pass an "
                           "scvx_reentry.Options or a mapping of option names to values")
    spec = model.freeze() if isinstance(model, Model) else model
    opts = Options(**options) if isinstance(options, Mapping) else (options or Options())
    if option_overrides:
        opts = opts.replace(**option_overrides)
    if verbose is not None:
        opts = opts.replace(verbose=bool(verbose))
    params = spec.merged_parameters(parameters)
    grid = Grid.from_nodes(nodes)
    sizes = continuation_sizes(grid.N, opts.coarsest_nodes) if opts.grid_continuation else []
    if len(sizes) < 2:
        return _Loop(spec, grid, opts, params, guess).run()
    return _grid_continuation(spec, [grid.coarsened(n) for n in sizes[:-1]] + [grid], opts,
                              params, guess)


def _grid_continuation(spec: ProblemSpec, grids: list[Grid], opts: Options, params: dict,
                       guess) -> Solution:
    """Solve on each grid in turn (coarsest first), each from the previous solution and
    its quasi-Newton blocks (and penalty weights, if it ended INFEASIBLE at a stationary
    point; after an INFEASIBLE verdict of the stall test or of a collapsed trust region
    the next grid starts from ``guess`` again, with none of them), the coarse grids
    with ``Options.coarse_grid()`` (``tol_cost_coarse``, ``coarse_substeps``,
    ``coarse_path_points``; a coarse grid with fewer path points that ends INFEASIBLE by
    the stall test or a collapsed trust region is solved again with all of them, and a
    converged coarse grid whose solution has defects above ``COARSE_DEFECT_MAX`` with the
    last grid's ``substeps`` is solved again with those substeps; that defect is its
    summary's ``coarse_defect``, None where not checked), and return
    the last grid's solution with the whole history (iterations numbered across the grids,
    each record carrying its grid size ``nodes``), the times summed over the grids and
    ``timing['grids']``, one summary per grid."""
    history, stages, timings = [], [], []
    infeasible_handed_on = []  # the grids that ended INFEASIBLE and started the next one
    start, sol, curvature, penalty = guess, None, None, None
    coarse = opts.coarse_grid()
    coarse_all_points = opts.replace(coarse_path_points=None).coarse_grid()
    for i, grid in enumerate(grids):
        if opts.verbose:
            print(f"grid continuation: grid {i + 1} of {len(grids)}, N = {grid.N}")
        last = i == len(grids) - 1
        stage_opts = opts if last else coarse
        while True:
            loop = _Loop(spec, grid, stage_opts, params, start, curvature=curvature,
                         penalty=penalty)
            sol = loop.run()
            history += [replace(r, iteration=len(history) + j + 1)
                        for j, r in enumerate(sol.history)]
            timings.append(sol.timing)
            stages.append(dict(nodes=grid.N, status=sol.status.name,
                               iterations=sol.iterations, objective=sol.objective,
                               total_s=sol.timing["total_s"],
                               path_points=stage_opts.interior_points,
                               substeps=stage_opts.substeps))
            # a converged coarse grid with fewer substeps than the last grid's is
            # checked with the last grid's: from a poor guess it can converge to a
            # trajectory that exists only through the RK4 error of its few substeps (a
            # maneuver inside its last interval, scaled defects near 1 with 8 substeps),
            # from which the finer grid cannot recover; it is solved again, from the
            # same start, with all substeps
            defect = (loop.max_defect(opts.substeps)
                      if not last and sol.status is Status.CONVERGED
                      and stage_opts.substeps < opts.substeps else None)
            stages[-1]["coarse_defect"] = defect
            if defect is not None and defect > COARSE_DEFECT_MAX:
                if opts.verbose:
                    print(f"grid continuation: N = {grid.N} again with {opts.substeps} "
                          f"substeps: its solution's defects with them reach {defect:.2g} "
                          f"(scaled)")
                stage_opts = stage_opts.replace(substeps=opts.substeps)
                # the finer coarse grids too: where the few substeps let one grid's
                # optimum exploit their error, the next grid's did as well (the waverider
                # with the printed drag at N = 200: its 100-node grid took 87 iterations
                # to another such solution before it was solved again)
                coarse = coarse.replace(substeps=opts.substeps)
                coarse_all_points = coarse_all_points.replace(substeps=opts.substeps)
                continue
            # a coarse grid that imposed fewer path points than its substeps allow
            # (Options.coarse_path_points) and ended INFEASIBLE other than at a
            # stationary point is solved again with all of them, from the same start:
            # without the points it can miss the stationary point that lets the next
            # grid start from its trajectory instead of from the guess
            if (last or sol.status is not Status.INFEASIBLE or not loop.sides
                    or loop.infeasible_verdict == "stationary"
                    or stage_opts.interior_points >= coarse_all_points.interior_points):
                break
            if opts.verbose:
                print(f"grid continuation: N = {grid.N} again with "
                      f"{coarse_all_points.interior_points} path points inside each interval")
            stage_opts = coarse_all_points
        if sol.status is Status.INTERRUPTED:
            break
        # an INFEASIBLE grid hands on its trajectory only if its verdict came at a
        # stationary point. A verdict of the stall test (iterates still moving, slowly)
        # is weaker evidence: from a poor guess a coarse grid can crawl in a region that
        # a solve from the guess avoids (WB 1.0 continuation run 19 of docs/robustness.md
        # ended INFEASIBLE at 69 km that way, and converges to 799.2 km from the guess on
        # the next grid), so the next grid starts from the guess again
        handed_on = sol.status is Status.CONVERGED or (
            sol.status is Status.INFEASIBLE and loop.infeasible_verdict == "stationary")
        start = sol if handed_on else guess
        if handed_on and sol.status is Status.INFEASIBLE and not last:
            infeasible_handed_on.append(grid.N)
        # the quasi-Newton blocks go with the trajectory they were learnt on
        curvature = (refined_blocks(loop.bfgs.B, grid.tau, grids[i + 1].tau)
                     if not last and handed_on else None)
        # an infeasible grid also hands on its penalty weights and the infeasibility it
        # measured before raising them last: the finer grid repeats the test at those
        # weights instead of climbing to them again
        penalty = (loop.penalty_state() if handed_on and sol.status is Status.INFEASIBLE
                   else None)
    timing = dict(sol.timing)
    for key in ("total_s", "compile_s", "build_s"):
        timing[key] = float(sum(t[key] for t in timings))
    timing["cached_subproblem"] = all(t["cached_subproblem"] for t in timings)
    timing["first_linearize_s"] = timings[0]["first_linearize_s"]
    timing["grids"] = stages
    steps = " -> ".join(f"{st['iterations']} on N = {st['nodes']}" for st in stages)
    message = f"{sol.message} (grid continuation: {steps})"
    if sol.status is Status.INFEASIBLE and infeasible_handed_on:
        # the finer grids started where that grid stopped, a stationary point of the
        # coarse problem: a verdict about the problem only if a solve from the guess
        # agrees (docs/troubleshooting.md, section 4)
        message += (f"; the N = {infeasible_handed_on[0]} grid ended INFEASIBLE and the "
                    "finer ones started from its trajectory: solve again with "
                    "grid_continuation=False to test the problem from the guess itself")
    return replace(sol, history=tuple(history), timing=timing, message=message)


def _model_quadratic(chol: np.ndarray, dZ: np.ndarray, dtf: float, n: int) -> float:
    """The quasi-Newton term ``1/2 sum_k ||C_k' dw_k||^2`` of the scaled step ``dZ``,
    ``dtf`` (``chol`` the ``(K, d, d)`` factors of the blocks)."""
    Cs = np.einsum("kji,kj->ki", chol, interval_blocks(dZ, dtf, n))
    return 0.5 * float(np.sum(Cs ** 2))


def _buffers(res) -> np.ndarray:
    """All buffers of a subproblem solution, nodes and interval interiors, flattened."""
    return np.concatenate([res.s.ravel(), res.s_int.ravel()])


# largest scaled defect of a converged coarse grid's solution with the last grid's
# substeps (seed cases: at most 1.1e-3, on the coarse grids of N = 100, 200 and 400;
# the spurious coarse solutions of random guesses: 0.43 to 3.0)
COARSE_DEFECT_MAX = 1e-2
PINNED_ITERATIONS = 5  # accepted steps at radius_min before a trust-region reset


class _Loop:
    def __init__(self, spec: ProblemSpec, grid: Grid, opts: Options, params: dict, guess,
                 curvature: np.ndarray | None = None, penalty: dict | None = None):
        self.spec, self.grid, self.opts, self.params = spec, grid, opts, params
        self.sc = Scaling.from_spec(spec)
        self.ev = FunctionEvaluator(spec, params, compiled=opts.compiled_dynamics)
        X, U, tf = guess_on_grid(spec, grid.tau, guess)
        self.ref = Reference(X, U, tf)
        self.sides = constraint_sides(spec)
        # path constraints are also imposed at these substeps inside every interval
        self.interior = (interior_steps(opts.substeps, opts.interior_points)
                         if self.sides else [])
        self.history: list[IterationRecord] = []
        # penalty weights: raised by penalty_growth when the iterates are stationary but
        # infeasible, up to w_max (an exact penalty needs w above the multipliers)
        self.w_virtual, self.w_buffer = opts.w_virtual, opts.w_buffer
        # one virtual-control weight per state, at most w_virtual (scvx/weights.py)
        self.w_state = np.full(spec.n, opts.w_virtual)
        # (weight, sum of virtual controls and buffers, grid size) at the last infeasible
        # stationary point; (penalized cost, measure) of the current infeasible stretch
        # (stall test)
        self.infeasible_measure: tuple[float, float, int] | None = None
        if penalty is not None:  # from a coarser grid that ended INFEASIBLE
            self.w_virtual, self.w_buffer = penalty["w_virtual"], penalty["w_buffer"]
            self.w_state = np.array(penalty["w_state"], float)
            self.infeasible_measure = penalty["infeasible_measure"]
        self.resets = 0  # trust-region resets so far
        self.confirmed = False  # Options.confirm_convergence: the blocks were restarted
        self.pinned = 0  # accepted steps in a row at radius_min
        self.cost_passes = 0  # iterations in a row whose step passed the cost test
        self.filter = Filter()  # the points f-type steps left (trust_region.Filter)
        self.stall: list[tuple[float, float]] = []
        K, d = grid.N - 1, spec.n + 2 * spec.m + 1
        self.bfgs = BlockBFGS(K, initial_block(spec.n, spec.m, opts.hessian_initial,
                                               opts.control_smoothing), curvature,
                              opts.bfgs_damping)
        self.zero_chol = np.zeros((K, d, d))
        self._scaled_cache: list = []  # (disc, scaled_dynamics(disc)) of _scaled
        # how the last infeasibility test was reached: "stationary", "stalled" or
        # "collapsed" (the grid continuation hands an INFEASIBLE grid on only at the first)
        self.infeasible_verdict: str | None = None
        self.t_start = time.perf_counter()

    def _linearize(self, ref: Reference, evaluated: Linearization | None = None) -> Linearization:
        return linearize(self.spec, self.ev, self.grid, ref, self.opts.substeps, self.interior,
                         evaluated)

    def max_defect(self, substeps: int) -> float:
        """Largest scaled defect of the current reference propagated with ``substeps``
        RK4 steps per interval."""
        lin = evaluate(self.spec, self.ev, self.grid, self.ref, substeps, [])
        return float(np.max(np.abs(lin.disc.defect / self.sc.x_scale)))

    def _scaled(self, lin: Linearization) -> tuple[np.ndarray, np.ndarray]:
        """``scaled_dynamics`` of ``lin.disc``, kept for the last two linearizations (each
        is needed by the curvature update and by the next subproblem)."""
        for disc, value in self._scaled_cache:
            if disc is lin.disc:
                return value
        value = scaled_dynamics(self.sc, lin.disc)
        self._scaled_cache = [(lin.disc, value)] + self._scaled_cache[:1]
        return value

    def _cost(self, lin: Linearization) -> float:
        return nonlinear_cost(lin, self.sc.x_scale, self.w_state, self.w_buffer)

    def _say(self, text: str) -> None:
        if self.opts.verbose:
            print(text)

    def run(self) -> Solution:
        spec, opts, sc = self.spec, self.opts, self.sc
        sub, cached = get_subproblem(spec, self.grid.N, opts.trust_region_norm,
                                     len(self.interior), proximal=opts.w_proximal > 0)
        self.sub, self.cached = sub, cached
        sub.set_parameters(static_values(sub, spec, sc))
        sub.reset()  # no hot start from another solve
        bounds = scaled_bounds(spec, sc)
        settings = dict(opts.clarabel)
        self._say(f"scvx_reentry: {spec.name!r}, N={self.grid.N}, n={spec.n}, m={spec.m}, "
                  f"{len(self.sides)} buffered constraint sides, "
                  f"{'cached' if cached else 'new'} subproblem")
        t0 = time.perf_counter()
        lin = self._linearize(self.ref)
        self.t_first_linearize = time.perf_counter() - t0
        where = nonfinite_location(spec, self.grid, self.ref, lin, self.ev)
        if where:
            return self._finish(Status.NUMERICAL_ERROR, f"non-finite value at the initial guess: "
                                f"{where}", lin, None)
        J_ref = self._cost(lin)
        radius = opts.radius_initial
        failures = 0
        self._say(format_header())
        ref_res = None  # the subproblem result that produced the current reference
        try:
            for it in range(1, opts.max_iterations + 1):
                t_it = time.perf_counter()
                chol = self._chol()  # the quasi-Newton blocks of this iteration's model
                sub.set_parameters(iteration_values(sub, sc, self.ref, lin, radius,
                                                    self.w_state, self.w_buffer,
                                                    opts.w_proximal,
                                                    opts.state_radius_factor,
                                                    chol, bounds, self._scaled(lin)))
                res = self._solve_subproblem(settings,
                                             hot_start=opts.qp_hot_start and opts.qp_working_set)
                if res.status is SubproblemStatus.FAILED:
                    failures += 1
                    self._say(f"{it:4d}  subproblem failed ({res.message}); radius "
                              f"{radius:.2e} -> {radius / opts.shrink:.2e}")
                    radius /= opts.shrink
                    if failures > opts.max_subproblem_retries or radius < opts.radius_min:
                        return self._finish(Status.SUBPROBLEM_FAILED,
                                            f"Clarabel failed {failures} times in a row "
                                            f"(last: {res.message})", lin, ref_res)
                    continue
                failures = 0
                cand, lin_c, bad, J_c, dZ, dtf, step, t_disc = self._candidate(res)
                quadratic = _model_quadratic(chol, dZ, dtf, spec.n)
                nu_m, s_m = model_residuals(lin, dZ, dtf, sc.z_scale, sc.tf_scale)
                L = linear_cost(lin, dZ, dtf, sc.z_scale, sc.tf_scale, nu_m, s_m,
                                self.w_state, self.w_buffer, quadratic=quadratic)
                rho = -np.inf if bad else ratio(J_ref - J_c, J_ref - L, J_ref)
                t_solver, t_cvxpy = res.solve_time, max(res.wall_time - res.solve_time, 0.0)
                corrected = False
                solves, t_kkt = int(res.method == "clarabel"), res.active_set_time
                # second-order corrections: re-solve with each interval's linearization
                # error at the latest candidate added to c_k (same reference, same
                # prediction L); keep the best ratio
                c_base = sub.P["c"].value
                c_used, res_j, lin_j = c_base, res, lin_c
                for _ in range(opts.second_order_correction if not bad else 0):
                    if rho >= opts.rho2 or step <= opts.tol_step:
                        break
                    c_used = c_used + lin_j.disc.defect / sc.x_scale + res_j.nu
                    sub.set_parameters({"c": c_used})
                    res_j = self._solve_subproblem(settings, correction=opts.qp_working_set)
                    solves += res_j.method == "clarabel"
                    t_kkt += res_j.active_set_time
                    t_solver += res_j.solve_time
                    t_cvxpy += max(res_j.wall_time - res_j.solve_time, 0.0)
                    if res_j.status is SubproblemStatus.FAILED:
                        break
                    cj = self._candidate(res_j)
                    t_disc += cj[-1]
                    if cj[2]:
                        break
                    lin_j = cj[1]
                    rho_j = ratio(J_ref - cj[3], J_ref - L, J_ref)
                    if rho_j <= rho:
                        break
                    more = another_correction(rho, rho_j, opts.correction_progress)
                    cand, lin_c, bad, J_c, dZ, dtf, step, _ = cj
                    res, rho, corrected = res_j, rho_j, True
                    if not more:
                        break
                sub.set_parameters({"c": c_base})
                n = spec.n
                # size of the step relative to the trust region (1 = on its boundary)
                fraction = max(np.max(np.abs(dZ[:, n:]), initial=0.0) / radius,
                               np.max(np.abs(dZ[:, :n])) / (opts.state_radius_factor * radius),
                               abs(dtf) / radius) if not bad else 1.0
                predicted = J_ref - L
                step_length = 1.0
                # objective-first acceptance: a step whose objective gain is real but whose
                # second-order defects the exact penalty counts (trust_region.objective_ratio);
                # only with the quasi-Newton model, whose steps minimize it
                f_type = False
                if opts.quasi_newton and not bad and rho < opts.rho1 and step > opts.tol_step:
                    # the model's decrease of the cost alone, for the step taken (a
                    # correction changed the step)
                    if corrected:
                        quadratic = _model_quadratic(chol, dZ, dtf, spec.n)
                    predicted_cost = -model_cost_change(lin, dZ, dtf, sc.z_scale, sc.tf_scale,
                                                        quadratic)
                    theta_c, theta_ref = (infeasibility(lin_c, sc.x_scale),
                                          infeasibility(lin, sc.x_scale))
                    rho_f = objective_ratio(lin.cost - lin_c.cost, predicted_cost, lin.cost,
                                            theta_c, theta_ref, opts)
                    if (rho_f is not None and rho_f > rho
                            and self.filter.acceptable(theta_c, lin_c.cost)):
                        rho, f_type = rho_f, True
                        self.filter.add(theta_ref, lin.cost)
                if not bad and rho < opts.rho0 and step > opts.tol_step:
                    # backtracking along the step before shrinking the trust region
                    Xh_r, Uh_r, tfh_r = scaled_reference(sc, self.ref)
                    for _ in range(opts.backtracking):
                        a = step_length / 2
                        cj = self._candidate_scaled(Xh_r + a * (res.X - Xh_r),
                                                    Uh_r + a * (res.U - Uh_r),
                                                    tfh_r + a * (res.tf - tfh_r))
                        t_disc += cj[-1]
                        if cj[2]:
                            break
                        rho_a = ratio(J_ref - cj[3], a * predicted, J_ref)
                        step_length = a
                        if rho_a > max(opts.rho0, 1e-4):  # Armijo
                            cand, lin_c, bad, J_c, dZ, dtf, step, _ = cj
                            rho, predicted = rho_a, a * predicted
                            break
                    if rho < opts.rho0:
                        step_length = 1.0
                if not bad:
                    # trial points were only evaluated; the chosen candidate gets its
                    # derivatives (curvature update, and the next subproblem if accepted)
                    t1 = time.perf_counter()
                    lin_c = self._linearize(cand, lin_c)
                    t_disc += time.perf_counter() - t1
                    bad = nonfinite_location(spec, self.grid, cand, lin_c, self.ev)
                    if bad:
                        J_c, rho = np.inf, -np.inf
                if not bad and opts.quasi_newton and res.lam is not None:
                    self._update_curvature(lin, lin_c, res.lam, dZ, dtf)
                defect = float(np.max(np.abs(lin_c.disc.defect / sc.x_scale))) if not bad else np.inf
                violation = (max(float(np.max(lin_c.g, initial=0.0)),
                                 float(np.max(lin_c.g_int, initial=0.0))) if not bad else np.inf)
                vmax = float(np.max(np.abs(res.nu), initial=0.0))
                smax = float(np.max(_buffers(res), initial=0.0))
                if step_length < 1.0:
                    accepted = True
                    new_radius = max(step_length * fraction * radius, opts.radius_min)
                else:
                    accepted, new_radius = update_radius(rho, radius, opts, fraction)
                rec = IterationRecord(
                    iteration=it, objective=lin_c.objective_value if not bad else np.nan,
                    penalized_cost=J_c, predicted=predicted, actual=J_ref - J_c, rho=rho,
                    virtual=vmax, buffer=smax, defect=defect, violation=violation, step=step,
                    radius=radius, accepted=accepted, subproblem=res.status.value,
                    t_discretize=t_disc, t_solver=t_solver, t_cvxpy=t_cvxpy,
                    solver_iterations=res.iterations, corrected=corrected,
                    step_length=step_length, f_type=f_type, solves=solves, t_active_set=t_kkt,
                    t_iteration=time.perf_counter() - t_it, nodes=self.grid.N)
                self.history.append(rec)
                if opts.verbose:  # formatted only when printed
                    print(format_row(rec))
                # small step: tiny, or strictly inside the trust region (so L is the
                # model's own minimum) with a tiny predicted decrease, on
                # cost_test_passes iterations in a row
                inside = fraction < 0.99
                cost_small = (step_length == 1.0 and inside
                              and -round_off(J_ref) <= J_ref - L
                              <= opts.tol_cost * max(1.0, abs(J_ref)))
                self.cost_passes = self.cost_passes + 1 if cost_small else 0
                small = step_length == 1.0 and (
                    step <= opts.tol_step or self.cost_passes >= opts.cost_test_passes)
                # sum of virtual controls and buffers (scaled): the infeasibility measure
                measure = float(np.abs(res.nu).sum() + _buffers(res).sum())
                stalled = self._stalled(vmax, smax, J_ref if not accepted else J_c, measure)
                # a trust region collapsing on an infeasible reference: no step of the
                # penalty function is left, a stationary point for the infeasibility test
                collapsed = (not accepted and new_radius < opts.radius_min
                             and (vmax > opts.tol_virtual or smax > opts.tol_buffer))
                if not bad and (small or stalled or collapsed):
                    feasible = (vmax <= opts.tol_virtual and smax <= opts.tol_buffer
                                and defect <= opts.tol_defect and violation <= opts.tol_buffer)
                    if feasible and small and opts.confirm_convergence and not self.confirmed:
                        # the test passed on curvature learnt along the whole path, which
                        # can have grown stiff enough to hide the remaining gain: start it
                        # again from B0 and go on; the next pass ends the solve
                        self.confirmed = True
                        self.bfgs.reset()
                        self.cost_passes = 0
                        self._say("      stopping test passed: confirming with the "
                                  "quasi-Newton blocks started again")
                        self.ref, lin, J_ref, ref_res = cand, lin_c, J_c, res
                        radius = new_radius if accepted else radius
                        continue
                    if feasible and small:
                        self.ref, lin = cand, lin_c
                        return self._finish(Status.CONVERGED, f"converged in {it} iterations",
                                            lin, res)
                    if not feasible:
                        verdict = "stationary" if small else "stalled" if stalled else "collapsed"
                        self.infeasible_verdict = verdict
                        why = {"stationary": "stationary",
                               "stalled": f"stalled for {opts.stall_iterations} iterations",
                               "collapsed": "trust region collapsed"}[verdict]
                        w = max(self.w_virtual, self.w_buffer)
                        prev = self.infeasible_measure
                        if accepted:
                            self.ref, lin, ref_res = cand, lin_c, res
                        if prev is not None and measure > 0.5 * prev[1]:
                            where = ("" if prev[2] == self.grid.N else
                                     f" (on the N = {prev[2]} grid)")
                            return self._finish(
                                Status.INFEASIBLE,
                                f"{why} with nonzero virtual controls or buffers after {it} "
                                f"iterations; raising the penalty weights from {prev[0]:.3g} "
                                f"to {w:.3g} reduced their sum only from {prev[1]:.3g}{where} "
                                f"to {measure:.3g} (scaled)", lin, ref_res)
                        if w >= opts.w_max:
                            return self._finish(
                                Status.INFEASIBLE, f"{why} with nonzero virtual controls or "
                                f"buffers after {it} iterations at the largest penalty "
                                f"weight {opts.w_max:g}", lin, ref_res)
                        self.infeasible_measure = (w, measure, self.grid.N)
                        self.w_virtual = min(self.w_virtual * opts.penalty_growth, opts.w_max)
                        self.w_state = np.minimum(self.w_state * opts.penalty_growth,
                                                  self.w_virtual)
                        self.w_buffer = min(self.w_buffer * opts.penalty_growth, opts.w_max)
                        self._say(f"      {why} but infeasible: penalty weights -> "
                                  f"{self.w_virtual:.3g}, {self.w_buffer:.3g}")
                        J_ref = self._cost(lin)
                        self.stall = []
                        radius = max(new_radius if accepted else radius,
                                     opts.radius_initial * 1e-2)
                        continue
                # a trust region pinned at radius_min by steps that pass the ratio test
                # but hardly improve, or about to fall below it after a rejection: the
                # model is poor only locally; start again at radius_initial (a bounded
                # number of times) instead of crawling or stopping
                self.pinned = self.pinned + 1 if (
                    accepted and new_radius <= opts.radius_min * (1.0 + 1e-12)) else 0
                if (not bad and self.resets < opts.radius_resets
                        and (self.pinned >= PINNED_ITERATIONS
                             or (not accepted and new_radius < opts.radius_min))):
                    self.resets += 1
                    self.pinned = 0
                    self._say(f"      trust region reset {self.resets} of "
                              f"{opts.radius_resets}: radius {new_radius:.1e} -> "
                              f"{opts.radius_initial:.1e}")
                    new_radius = opts.radius_initial
                    # the curvature model is part of what failed: start it again too
                    self.bfgs.reset()
                if accepted:
                    self.ref, lin, J_ref = cand, lin_c, J_c
                    ref_res = res
                    if opts.adaptive_weights and res.lam is not None:
                        self.w_state = adapted_weights(res.lam, self.w_virtual,
                                                       opts.weight_margin, opts.weight_floor)
                        J_ref = self._cost(lin)  # the merit function of the new weights
                elif new_radius < opts.radius_min:
                    status = Status.NUMERICAL_ERROR if bad else Status.STALLED
                    msg = (f"non-finite values at every trial step: {bad}" if bad else
                           f"trust radius fell below radius_min={opts.radius_min:g} after a "
                           f"rejected step (rho = {rho:.3g})")
                    return self._finish(status, msg, lin, ref_res)
                radius = new_radius
        except KeyboardInterrupt:
            return self._finish(Status.INTERRUPTED, "interrupted; the best (last accepted) "
                                "iterate is returned", lin, ref_res)
        except (ArithmeticError, ValueError, TypeError, IndexError, LinAlgError) as exc:
            # a model function (or numpy inside it) failed on an iterate it accepted before
            return self._finish(Status.NUMERICAL_ERROR, f"{type(exc).__name__} raised while "
                                f"evaluating the model: {exc}; the last accepted iterate is "
                                "returned", lin, ref_res)
        return self._finish(Status.MAX_ITERATIONS, f"stopping test not passed after "
                            f"{opts.max_iterations} iterations", lin, ref_res)

    def _solve_subproblem(self, settings, correction: bool = False, hot_start: bool = False):
        """``Subproblem.solve``, with any exception of the convex solve mapped to FAILED
        (the loop retries with a smaller trust region)."""
        try:
            return self.sub.solve(settings, correction=correction, hot_start=hot_start,
                                  eliminate=self.opts.qp_eliminate_squares)
        except KeyboardInterrupt:
            raise
        except Exception as exc:  # a crash of CVXPY or Clarabel is a failed subproblem
            return SubproblemResult(SubproblemStatus.FAILED,
                                    f"{type(exc).__name__} in the convex solve: {exc}")

    def _chol(self) -> np.ndarray:
        return self.bfgs.cholesky() if self.opts.quasi_newton else self.zero_chol

    def _update_curvature(self, lin, lin_c, lam, dZ, dtf) -> None:
        """BFGS update of the interval blocks from the step and the change of the gradient
        of the Lagrangian ``J + sum lambda_k (x_{k+1} - F_k(w_k))`` (scaled)."""
        sc, n = self.sc, self.spec.n
        M_r, _ = self._scaled(lin)
        M_c, _ = self._scaled(lin_c)
        zs, ts = sc.z_scale, sc.tf_scale
        y = (-np.einsum("kij,ki->kj", M_c - M_r, lam)
             + cost_gradient_blocks(lin_c.cost_grad_z * zs, lin_c.cost_grad_tf * ts, n)
             - cost_gradient_blocks(lin.cost_grad_z * zs, lin.cost_grad_tf * ts, n))
        self.bfgs.update(interval_blocks(dZ, dtf, n), y)

    def penalty_state(self) -> dict:
        """The penalty weights and the last infeasibility measure, for a finer grid."""
        return dict(w_virtual=self.w_virtual, w_buffer=self.w_buffer,
                    w_state=self.w_state.copy(), infeasible_measure=self.infeasible_measure)

    def _stalled(self, vmax: float, smax: float, J_now: float, measure: float) -> bool:
        """Infeasible stall: virtual controls or buffers far above tolerance for
        ``stall_iterations`` iterations while the penalized cost, or the sum of the
        virtual controls and buffers (``measure``), hardly falls."""
        opts = self.opts
        if max(vmax / opts.tol_virtual, smax / opts.tol_buffer) <= 1e3:
            self.stall = []
            return False
        self.stall.append((J_now, measure))
        W = opts.stall_iterations
        if len(self.stall) <= W:
            return False
        (J0, m0), d = self.stall[-W - 1], opts.stall_decrease
        return J0 - J_now <= d * max(1.0, abs(J_now)) or m0 - measure <= d * m0

    def _candidate(self, res):
        """Candidate of a subproblem solution: ``(cand, lin_c, bad, J_c, dZ, dtf, step,
        t_discretize)`` with the scaled change ``dZ``, ``dtf`` from the reference."""
        return self._candidate_scaled(res.X, res.U, res.tf)

    def _candidate_scaled(self, Xs, Us, tfs):
        """:meth:`_candidate` of scaled values ``Xs (N, n)``, ``Us (N, m)``, ``tfs``."""
        sc = self.sc
        Xh_r, Uh_r, tfh_r = scaled_reference(sc, self.ref)
        dZ = np.hstack([Xs - Xh_r, Us - Uh_r])
        dtf = tfs - tfh_r
        step = max(float(np.max(np.abs(dZ))), abs(dtf))
        # the subproblem meets bounds and conditions to solver round-off: make them exact
        cand = Reference(*project(self.spec, sc.unscale_x(Xs), sc.unscale_u(Us),
                                  sc.unscale_tf(tfs)))
        t1 = time.perf_counter()
        lin_c = evaluate(self.spec, self.ev, self.grid, cand, self.opts.substeps, self.interior)
        t_disc = time.perf_counter() - t1
        bad = nonfinite_location(self.spec, self.grid, cand, lin_c, self.ev)
        J_c = np.inf if bad else self._cost(lin_c)
        return cand, lin_c, bad, J_c, dZ, dtf, step, t_disc

    def _finish(self, status: Status, message: str, lin: Linearization, res) -> Solution:
        spec, sc = self.spec, self.sc
        report = feasibility_report(spec, sc, self.grid, self.ref, lin, res, self.sides, self.opts)
        if status is Status.INFEASIBLE or (status is not Status.CONVERGED and report):
            shown = ([e for e in report if e["kind"] != "active"][:3]
                     + [e for e in report if e["kind"] == "active"][:2])
            message += "; " + "; ".join(e["summary"] for e in shown)
        self._say(f"status: {status.name}: {message}")
        total = time.perf_counter() - self.t_start
        timing = {
            "total_s": total,
            "compile_s": (self.sub.compile_time or 0.0) if not self.cached else 0.0,
            "cached_subproblem": self.cached,
            "build_s": self.sub.build_time if not self.cached else 0.0,
            "first_linearize_s": self.t_first_linearize,
        }
        return Solution(spec=spec, tau=self.grid.tau, X=self.ref.X, U=self.ref.U,
                        tf=float(self.ref.tf), status=status, message=message,
                        objective=float(lin.objective_value), history=tuple(self.history),
                        report=tuple(report), options=self.opts, parameters=dict(self.params),
                        timing=timing)
