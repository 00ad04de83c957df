"""Grid continuation (Options.grid_continuation): coarse grids first, each from the last."""

from dataclasses import replace

import numpy as np
import pytest

import scvx_reentry as sr
from problems.brachistochrone import brachistochrone, cycloid
from scvx_reentry.scvx.loop import _Loop
from scvx_reentry.transcription.grid import Grid, continuation_sizes


@pytest.mark.parametrize("nodes, sizes", [
    (100, [50, 100]), (200, [50, 100, 200]), (400, [50, 100, 200, 400]),
    (101, [51, 101]), (79, [40, 79]), (78, [78]), (51, [51]),
])
def test_grid_sizes_halve_down_to_the_coarsest(nodes, sizes):
    assert continuation_sizes(nodes, 40) == sizes


def test_a_coarsened_grid_keeps_the_ends_and_the_clustering():
    fine = Grid.clustered(101, 0.5)
    coarse = fine.coarsened(51)
    assert coarse.N == 51 and coarse.tau[0] == 0.0 and coarse.tau[-1] == 1.0
    assert np.all(np.diff(coarse.tau) > 0)
    # every second fine node: the same clustered times
    np.testing.assert_allclose(coarse.tau, fine.tau[::2], atol=1e-15)
    np.testing.assert_allclose(Grid.uniform(101).coarsened(26).tau, np.linspace(0, 1, 26),
                               atol=1e-15)


def test_a_solve_on_101_nodes_goes_through_51_and_keeps_both_histories():
    sol = sr.solve(brachistochrone(), nodes=101)
    assert sol.status is sr.Status.CONVERGED and sol.N == 101
    grids = sol.timing["grids"]
    assert [g["nodes"] for g in grids] == [51, 101]
    assert [g["status"] for g in grids] == ["CONVERGED", "CONVERGED"]
    nodes = [r.nodes for r in sol.history]
    assert nodes == [51] * grids[0]["iterations"] + [101] * grids[1]["iterations"]
    assert [r.iteration for r in sol.history] == list(range(1, sol.iterations + 1))
    assert sol.timing["total_s"] == pytest.approx(sum(g["total_s"] for g in grids))
    assert "grid continuation: " in sol.message
    assert sol.tf == pytest.approx(cycloid(10.0, -5.0, 9.81)[2], rel=1e-3)
    direct = sr.solve(brachistochrone(), nodes=101, grid_continuation=False)
    assert {r.nodes for r in direct.history} == {101} and "grids" not in direct.timing
    assert direct.tf == pytest.approx(sol.tf, rel=1e-5)


def test_a_coarse_grid_that_does_not_converge_hands_on_the_original_guess():
    sol = sr.solve(brachistochrone(), nodes=101, max_iterations=3)
    assert [g["status"] for g in sol.timing["grids"]] == ["MAX_ITERATIONS", "MAX_ITERATIONS"]
    # the fine grid started from the declared guess, as a direct solve does
    direct = sr.solve(brachistochrone(), nodes=101, max_iterations=3, grid_continuation=False)
    assert sol.history[3].objective == pytest.approx(direct.history[0].objective, rel=1e-12)


def test_a_continued_solution_saves_and_loads_with_its_grids(tmp_path):
    sol = sr.solve(brachistochrone(), nodes=101)
    sol.save(tmp_path / "b.npz")
    back = sr.Solution.load(tmp_path / "b.npz", model=brachistochrone())
    assert [r.nodes for r in back.history] == [r.nodes for r in sol.history]
    assert back.timing["grids"] == sol.timing["grids"]
    np.testing.assert_array_equal(back.X, sol.X)


def test_the_coarse_grid_stops_at_tol_cost_coarse_and_hands_on_its_curvature(monkeypatch):
    """The coarse grid's last step predicts at most tol_cost_coarse * max(1, |J|); the fine
    grid starts from the coarse grid's quasi-Newton blocks, carried by refined_blocks."""
    from scvx_reentry.scvx import loop

    carried = []
    real = loop.refined_blocks

    def spy(B, tau_coarse, tau_fine):
        out = real(B, tau_coarse, tau_fine)
        carried.append((B.copy(), out))
        return out

    monkeypatch.setattr(loop, "refined_blocks", spy)
    loose = sr.solve(brachistochrone(), nodes=101, tol_cost_coarse=1e-2)
    assert loose.status is sr.Status.CONVERGED
    coarse = [r for r in loose.history if r.nodes == 51]
    last = coarse[-1]
    assert last.predicted <= 1e-2 * max(1.0, abs(last.penalized_cost + last.actual))
    assert len(carried) == 1
    B, Bf = carried[0]
    assert B.shape[0] == 50 and Bf.shape[0] == 100
    d = B.shape[1]
    assert not np.allclose(B, B[0, 0, 0] * np.eye(d))  # BFGS had changed the blocks
    strict = sr.solve(brachistochrone(), nodes=101, tol_cost_coarse=1e-6)
    assert len([r for r in strict.history if r.nodes == 51]) > len(coarse)
    assert loose.tf == pytest.approx(strict.tf, rel=1e-5)
    # a coarse grid that hands on the guess hands on no curvature either
    carried.clear()
    sr.solve(brachistochrone(), nodes=101, max_iterations=3)
    assert carried == []


def test_an_infeasible_coarse_grid_hands_on_its_penalty_weights():
    """The fine grid starts at the weights the coarse grid ended with and repeats its test
    (did raising the weights halve the infeasibility?) with its own measure, so it needs
    one stationary point, not two; the message says on which grid the first sum was."""
    m = brachistochrone("brachistochrone-rush")
    m.final_time(bounds=(0.1, 1.0), guess=1.0)  # the fastest descent takes 1.80 s
    m.minimize(m.tf)
    sol = sr.solve(m, nodes=101)
    assert [g["status"] for g in sol.timing["grids"]] == ["INFEASIBLE", "INFEASIBLE"]
    assert "raising the penalty weights from 30 to 300" in sol.message
    assert "(on the N = 51 grid)" in sol.message
    # and says how to test the verdict from the guess itself
    assert sol.message.endswith("the N = 51 grid ended INFEASIBLE and the finer ones started "
                                "from its trajectory: solve again with "
                                "grid_continuation=False to test the problem from the guess "
                                "itself")
    fine = [r for r in sol.history if r.nodes == 101]
    direct = sr.solve(m, nodes=101, grid_continuation=False)
    assert direct.status is sr.Status.INFEASIBLE and "(on the N" not in direct.message
    # the virtual controls are weighted 300 from the fine grid's first iteration: its
    # penalized cost is about ten times the direct solve's first (weight 30), both
    # dominated by the same infeasibility
    assert fine[0].penalized_cost > 5 * direct.history[0].penalized_cost
    assert len(fine) < direct.iterations
    # the same verdict on the same infeasibility
    assert sol.report[0]["constraint"] == direct.report[0]["constraint"]


def test_the_coarse_grids_integrate_with_coarse_substeps(monkeypatch):
    """Every grid but the last uses Options.coarse_substeps RK4 steps per interval and
    Options.coarse_path_points path points inside each interval (0 by default, at most
    the substeps allow); the last uses substeps and path_points_per_interval; None keeps
    them everywhere."""
    from scvx_reentry.scvx import loop

    seen = []
    real = loop._Loop.__init__

    def spy(self, spec, grid, opts, *args, **kwargs):
        real(self, spec, grid, opts, *args, **kwargs)
        seen.append((grid.N, opts.substeps, opts.interior_points, opts.tol_cost))

    monkeypatch.setattr(loop._Loop, "__init__", spy)
    sol = sr.solve(brachistochrone(), nodes=201)
    assert sol.status is sr.Status.CONVERGED
    assert seen == [(51, 4, 0, 1e-4), (101, 4, 0, 1e-4), (201, 8, 7, 1e-6)]
    seen.clear()
    sr.solve(brachistochrone(), nodes=201, coarse_path_points=None)
    assert [s[1:3] for s in seen] == [(4, 3), (4, 3), (8, 7)]  # as the substeps allow
    seen.clear()
    same = sr.solve(brachistochrone(), nodes=201, coarse_substeps=None,
                    coarse_path_points=None)
    assert [s[1:3] for s in seen] == [(8, 7)] * 3
    assert same.tf == pytest.approx(sol.tf, rel=1e-6)
    seen.clear()
    sr.solve(brachistochrone(), nodes=101, substeps=3, path_points_per_interval=2,
             coarse_path_points=5)
    assert [s[1:3] for s in seen] == [(3, 2), (3, 2)]  # never more than substeps


def test_coarse_grid_options():
    o = sr.Options(substeps=8, path_points_per_interval=5, coarse_substeps=2)
    c = o.coarse_grid()
    assert (c.substeps, c.path_points_per_interval, c.tol_cost) == (2, 0, o.tol_cost_coarse)
    c = o.replace(coarse_path_points=None).coarse_grid()
    assert (c.substeps, c.path_points_per_interval) == (2, 1)  # as the substeps allow
    c = o.replace(coarse_substeps=None, coarse_path_points=3).coarse_grid()
    assert (c.substeps, c.path_points_per_interval) == (8, 3)
    assert sr.Options(tol_cost=1e-3).coarse_grid().tol_cost == 1e-3  # never tighter
    with pytest.raises(sr.OptionsError, match="coarse_substeps"):
        sr.Options(coarse_substeps=0)
    for bad in (-1, 1.5, True):
        with pytest.raises(sr.OptionsError, match="coarse_path_points"):
            sr.Options(coarse_path_points=bad)


def test_a_coarse_grid_infeasible_by_the_stall_test_hands_on_the_guess(monkeypatch):
    """An INFEASIBLE verdict reached at a stationary point hands the coarse trajectory,
    weights and curvature on; one of the stall test (relabelled here on the rush problem,
    whose coarse grid ends at a stationary point) does not: the fine grid then starts
    from the guess with the defaults, so its history is that of a direct solve."""
    m = brachistochrone("brachistochrone-rush")
    m.final_time(bounds=(0.1, 1.0), guess=1.0)
    m.minimize(m.tf)
    run = _Loop.run

    def stalled_coarse(self):
        sol = run(self)
        if self.grid.N == 51:
            assert self.infeasible_verdict == "stationary"
            self.infeasible_verdict = "stalled"
        return sol

    monkeypatch.setattr(_Loop, "run", stalled_coarse)
    sol = sr.solve(m, nodes=101)
    assert [g["status"] for g in sol.timing["grids"]] == ["INFEASIBLE", "INFEASIBLE"]
    direct = sr.solve(m, nodes=101, grid_continuation=False)
    fine = [r.penalized_cost for r in sol.history if r.nodes == 101]
    assert fine == [r.penalized_cost for r in direct.history]
    assert "finer ones started from its trajectory" not in sol.message


def _floor_model(name: str) -> sr.Model:
    """The brachistochrone with a path constraint (a floor above the free optimum's
    lowest point), so that its subproblems have path-constraint rows."""
    m = brachistochrone(name)
    m.path_constraint("floor", lambda s, c, p: s.y, lower=-5.1)
    return m


def _force_coarse_verdict(monkeypatch, verdict: str) -> list:
    """Make every 51-node grid end INFEASIBLE with ``verdict``; returns the list that
    collects ``(N, interior points)`` of each grid solved."""
    run = _Loop.run
    seen = []

    def infeasible_coarse(self):
        sol = run(self)
        seen.append((self.grid.N, self.opts.interior_points))
        if self.grid.N == 51:
            self.infeasible_verdict = verdict
            sol = replace(sol, status=sr.Status.INFEASIBLE)
        return sol

    monkeypatch.setattr(_Loop, "run", infeasible_coarse)
    return seen


@pytest.mark.parametrize("verdict, repeated", [("stalled", True), ("stationary", False)])
def test_a_coarse_grid_with_fewer_path_points_is_solved_again_before_a_stall_verdict(
        monkeypatch, verdict, repeated):
    """A coarse grid that imposed fewer path points than its substeps allow
    (coarse_path_points = 0) and ended INFEASIBLE other than at a stationary point is
    solved again with all of them, from the same start; a stationary verdict is handed on
    as it is. (The verdicts are forced here on a feasible problem.)"""
    seen = _force_coarse_verdict(monkeypatch, verdict)
    sol = sr.solve(_floor_model(f"floor-{verdict}"), nodes=101)
    points = [(g["nodes"], g["path_points"]) for g in sol.timing["grids"]]
    if repeated:
        assert seen == points == [(51, 0), (51, 3), (101, 7)]
    else:
        assert seen == points == [(51, 0), (101, 7)]
    assert sol.status is sr.Status.CONVERGED
    assert sol.iterations == sum(g["iterations"] for g in sol.timing["grids"])
    assert sol["y"].min() >= -5.1 - 1e-6 and sol.tf > 1.8013  # the floor binds


def test_no_repeat_without_path_constraints(monkeypatch):
    """Without path constraints the point count changes nothing: no repeat."""
    seen = _force_coarse_verdict(monkeypatch, "stalled")
    sr.solve(brachistochrone(), nodes=101)
    assert [N for N, _ in seen] == [51, 101]


def _record_grids(monkeypatch) -> list:
    """Collect ``(N, substeps, t_f of the start)`` of every grid solved."""
    run = _Loop.run
    seen = []

    def recording(self):
        seen.append((self.grid.N, self.opts.substeps, float(self.ref.tf)))
        return run(self)

    monkeypatch.setattr(_Loop, "run", recording)
    return seen


def test_a_coarse_solution_is_checked_with_the_last_grids_substeps(monkeypatch):
    """A converged coarse grid (coarse_substeps = 4) whose solution has large defects
    with the last grid's 8 substeps is solved again with 8, from the same start, before
    the finer grid starts from it. (The limit is forced to 0 here, so the check fires
    on a sound coarse solution; the real limit lets it pass, as on the seed cases.)"""
    import scvx_reentry.scvx.loop as loop_module

    seen = _record_grids(monkeypatch)
    sol = sr.solve(brachistochrone("defect-check-real"), nodes=101)
    assert [(N, S) for N, S, _ in seen] == [(51, 4), (101, 8)]
    checked = sol.timing["grids"][0]["coarse_defect"]
    assert 0.0 < checked < loop_module.COARSE_DEFECT_MAX
    assert sol.timing["grids"][1]["coarse_defect"] is None  # the last grid: not checked
    seen.clear()
    monkeypatch.setattr(loop_module, "COARSE_DEFECT_MAX", 0.0)
    again = sr.solve(brachistochrone("defect-check-forced"), nodes=101)
    assert [(N, S) for N, S, _ in seen] == [(51, 4), (51, 8), (101, 8)]
    assert seen[0][2] == seen[1][2]  # the repeat starts where the first coarse solve did
    grids = again.timing["grids"]
    assert [(g["nodes"], g["substeps"]) for g in grids] == [(51, 4), (51, 8), (101, 8)]
    assert grids[0]["coarse_defect"] == pytest.approx(checked, rel=1e-9)
    assert grids[1]["coarse_defect"] is None  # already with all substeps
    assert again.iterations == sum(g["iterations"] for g in grids)
    assert again.status is sr.Status.CONVERGED
    assert again.tf == pytest.approx(sol.tf, rel=1e-6)


def test_after_a_coarse_grid_is_solved_again_the_finer_coarse_grids_use_all_substeps(
        monkeypatch):
    """Once a coarse grid's solution failed the check with the last grid's substeps, the
    coarse grids after it start with those substeps instead of failing it again."""
    import scvx_reentry.scvx.loop as loop_module

    seen = _record_grids(monkeypatch)
    monkeypatch.setattr(loop_module, "COARSE_DEFECT_MAX", 0.0)
    sol = sr.solve(brachistochrone("defect-check-three-grids"), nodes=201)
    assert [(N, S) for N, S, _ in seen] == [(51, 4), (51, 8), (101, 8), (201, 8)]
    grids = sol.timing["grids"]
    assert [(g["nodes"], g["substeps"]) for g in grids] == [(51, 4), (51, 8), (101, 8),
                                                            (201, 8)]
    assert [g["coarse_defect"] is None for g in grids] == [False, True, True, True]
    assert sol.status is sr.Status.CONVERGED


def test_max_defect_is_that_of_the_reference_with_the_given_substeps():
    """``_Loop.max_defect``: at round-off on a solution converged with 8 substeps, RK4
    error with other numbers of substeps, large for a reference that is no trajectory."""
    spec = brachistochrone("max-defect").freeze()
    sol = sr.solve(spec, nodes=6, grid_continuation=False)
    loop = _Loop(spec, Grid.uniform(6), sol.options, sol.parameters, sol)
    d1, d2, d8, d32 = (loop.max_defect(S) for S in (1, 2, 8, 32))
    assert d8 < 1e-11 and d32 < d2 / 100 and d2 < d1 / 10 and d1 < 1e-4
    loop.ref = replace(loop.ref, tf=loop.ref.tf * 1.1)  # not a trajectory any more
    assert loop.max_defect(8) > 1e-2
