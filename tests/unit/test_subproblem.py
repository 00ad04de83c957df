"""The DPP convex subproblem and its structure cache (scvx_reentry.convex.subproblem)."""

from __future__ import annotations

import numpy as np
import pytest

import scvx_reentry as sr
from scvx_reentry.convex import clear_cache, get_subproblem

N = 21  # a small grid: the cache is keyed by grid size too

# These tests are about the cache, not the defaults, so they fix their own stopping
# options (the options do not enter the cache key). (An early version of the defaults
# ended this brachistochrone STALLED at N = 17, 21, 31; with the current defaults it
# converges at those N for g = 9.81 and 1.62.)
OPTS = dict(radius_min=1e-6, tol_step=1e-7, tol_cost=1e-9)  # time accuracy ~1e-8 (see below)


def brachistochrone(xf=10.0, yf=-5.0, x_upper=20.0, g=9.81, path=False) -> sr.Model:
    m = sr.Model("brachistochrone")
    m.state("x", bounds=(0, x_upper), initial=0.0, final=xf, scale=10)
    m.state("y", bounds=(-20, 0), initial=0.0, final=yf, scale=10)
    m.state("v", bounds=(0, 30), initial=0.0, scale=10)
    m.control("theta", bounds=(0, np.pi))
    m.parameter("g", g)
    m.final_time(bounds=(0.1, 10), guess=2.0)
    m.dynamics(lambda s, c, p: {"x": s.v * np.sin(c.theta), "y": -s.v * np.cos(c.theta),
                                "v": p.g * np.cos(c.theta)})
    if path:
        m.path_constraint("speed", lambda s, c, p: s.v ** 2, upper=400.0)
    m.minimize(m.tf)
    return m


@pytest.fixture(autouse=True)
def empty_cache():
    clear_cache()
    yield


@pytest.mark.parametrize("norm", ["inf", "2"])
def test_subproblem_is_dpp(norm):
    sub, cached = get_subproblem(brachistochrone(path=True).freeze(), N, norm)
    assert cached is False
    assert sub.problem.is_dpp()
    assert (sub.N, sub.n, sub.m, sub.q) == (N, 3, 1, 1)
    assert sub.trust_region_norm == norm


def test_same_structure_is_cached():
    sub1, c1 = get_subproblem(brachistochrone().freeze(), N, "inf")
    # other bound values, boundary values and parameter values: same structure
    other = brachistochrone(xf=8.0, yf=-3.0, x_upper=25.0, g=1.62).freeze()
    assert other.fingerprint() != brachistochrone().freeze().fingerprint()
    sub2, c2 = get_subproblem(other, N, "inf")
    assert (c1, c2) == (False, True)
    assert sub2 is sub1


@pytest.mark.parametrize("change", ["path constraint", "infinite bound", "grid", "norm",
                                    "fixed final time"])
def test_different_structure_is_not_cached(change):
    sub1, _ = get_subproblem(brachistochrone().freeze(), N, "inf")
    n, norm = N, "inf"
    if change == "path constraint":
        spec = brachistochrone(path=True).freeze()
    elif change == "infinite bound":
        spec = brachistochrone(x_upper=np.inf).freeze()
    elif change == "fixed final time":
        m = brachistochrone()
        m.final_time(fixed=2.0)
        spec = m.freeze()
    else:
        spec = brachistochrone().freeze()
        n, norm = (N + 1, "inf") if change == "grid" else (N, "2")
    sub2, cached = get_subproblem(spec, n, norm)
    assert cached is False
    assert sub2 is not sub1
    # and it is cached from now on
    assert get_subproblem(spec, n, norm) == (sub2, True)


def test_clear_cache_forgets():
    spec = brachistochrone().freeze()
    sub1, _ = get_subproblem(spec, N, "inf")
    clear_cache()
    sub2, cached = get_subproblem(spec, N, "inf")
    assert cached is False and sub2 is not sub1


def test_second_solve_reuses_compiled_problem_with_new_parameters():
    m = brachistochrone()
    sol1 = sr.solve(m, nodes=N, **OPTS)
    sol2 = sr.solve(m, nodes=N, parameters={"g": 1.62}, **OPTS)
    assert sol1.status is sr.Status.CONVERGED and sol2.status is sr.Status.CONVERGED
    assert sol1.timing["cached_subproblem"] is False
    assert sol1.timing["compile_s"] > 0
    assert sol2.timing["cached_subproblem"] is True
    assert sol2.timing["compile_s"] == 0
    assert sol2.timing["build_s"] == 0
    assert sol2.parameters == {"g": 1.62}
    # the new parameter value took effect: the optimal path does not depend on g and the
    # time scales as g^(-1/2) (dimensional analysis of the brachistochrone)
    assert sol2.tf / sol1.tf == pytest.approx(np.sqrt(9.81 / 1.62), rel=1e-6)
    # (the time is stationary in the path: a 1e-8 time accuracy is a ~1e-4 path accuracy)
    np.testing.assert_allclose(sol2["x"], sol1["x"], atol=1e-3)
    np.testing.assert_allclose(sol2["y"], sol1["y"], atol=1e-3)


def test_cached_solve_equals_fresh_solve_with_new_bounds():
    # a cached problem must take the new bound and boundary values, not the old ones
    sr.solve(brachistochrone(), nodes=N, **OPTS)
    other = brachistochrone(xf=8.0, yf=-3.0, x_upper=25.0)
    cached = sr.solve(other, nodes=N, **OPTS)
    assert cached.timing["cached_subproblem"] is True
    clear_cache()
    fresh = sr.solve(other, nodes=N, **OPTS)
    assert fresh.timing["cached_subproblem"] is False
    assert cached.status is sr.Status.CONVERGED and fresh.status is sr.Status.CONVERGED
    assert cached.final["x"] == pytest.approx(8.0, abs=1e-9)
    assert cached.final["y"] == pytest.approx(-3.0, abs=1e-9)
    assert cached.iterations == fresh.iterations
    np.testing.assert_allclose(cached.X, fresh.X, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(cached.U, fresh.U, rtol=1e-8, atol=1e-8)
    assert cached.tf == pytest.approx(fresh.tf, rel=1e-10)


def test_model_residuals_are_the_subproblem_virtual_controls_and_buffers():
    """penalties.model_residuals evaluates the linear model at a subproblem solution: its
    virtual controls and buffers (nodes and interval interiors) equal those of an accurate
    QP solve (Clarabel), in the same scaled units."""
    from scvx_reentry import physics, reentry
    from scvx_reentry.convex.data import (iteration_values, scaled_bounds, scaled_reference,
                                          static_values)
    from scvx_reentry.convex.penalties import model_residuals
    from scvx_reentry.scvx.loop import _Loop, _buffers
    from scvx_reentry.transcription import Grid

    veh = physics.WING_BODY
    # a heat limit the guess breaks by far, and a small trust region: buffers in play
    spec = reentry.reentry_model(veh, heat_rate_limit=0.5e6).freeze()
    opts = sr.Options(qp_hot_start=False)
    loop = _Loop(spec, Grid.uniform(15), opts, spec.merged_parameters(None),
                 reentry.constant_control_guess(veh))
    sub, _ = get_subproblem(spec, 15, "inf", len(loop.interior), False)
    sub.set_parameters(static_values(sub, spec, loop.sc))
    lin = loop._linearize(loop.ref)
    sub.set_parameters(iteration_values(sub, loop.sc, loop.ref, lin, 0.05, 30.0, 30.0, 0.0,
                                        opts.state_radius_factor, loop._chol(),
                                        scaled_bounds(spec, loop.sc)))
    res = sub.solve({})
    assert res.method == "clarabel" and res.status.name == "SOLVED"
    Xh, Uh, tfh = scaled_reference(loop.sc, loop.ref)
    dZ = np.hstack([res.X - Xh, res.U - Uh])
    nu, s = model_residuals(lin, dZ, res.tf - tfh, loop.sc.z_scale, loop.sc.tf_scale)
    buffers = _buffers(res)
    assert np.max(np.abs(res.nu)) > 1e-3 and np.max(buffers) > 1e-3  # both in play
    np.testing.assert_allclose(nu, res.nu, atol=1e-9)
    np.testing.assert_allclose(np.sort(s), np.sort(buffers), atol=1e-9)


@pytest.mark.parametrize("norm, eliminate", [("inf", False), ("inf", True), ("2", False)])
def test_a_solution_read_by_index_equals_cvxpys_inversion(norm, eliminate):
    """Subproblem._read takes the variables and the dynamics multipliers straight from the
    solver's x and z (index maps found once by inverting a probe); they equal CVXPY's own
    chain.invert to the bit, with path-constraint buffers in play, also for a solution of
    Clarabel's reduced QP (convex/elimination.py) expanded back."""
    import cvxpy as cp

    spec = brachistochrone(path=True).freeze()
    opts = dict(OPTS, qp_eliminate_squares=eliminate)
    sol = sr.solve(spec, nodes=N, max_iterations=3, **opts)
    assert sol.iterations == 3
    sub, cached = get_subproblem(spec, N, "inf", sr.Options().interior_points, False)
    assert cached
    if eliminate:
        assert sub._elim and sub._elim.columns.size > 0
    if norm == "2":  # the ball trust region: SOC rows, read the same way
        sol = sr.solve(spec, nodes=N, max_iterations=3, trust_region_norm="2", **opts)
        sub, _ = get_subproblem(spec, N, "2", sr.Options().interior_points, False)
    last = sub._last
    raw, chain, inv = last["raw"], last["chain"], last["inv"]
    fast = sub._read(raw, chain, inv)
    assert fast is not None and sub._x_map
    full = chain.invert(raw, inv)
    assert fast[0] == full.status == cp.OPTIMAL
    X, U, tf, nu, s, s_int, lam = fast[2]
    pv = full.primal_vars
    for got, var in ((X, sub.X), (U, sub.U), (tf, sub.tf), (nu, sub.nu), (s, sub.s),
                     (s_int, sub.s_int)):
        np.testing.assert_array_equal(got, pv[var.id])
    np.testing.assert_array_equal(lam, full.dual_vars[sub._dynamics.id])
    assert np.max(np.abs(lam)) > 0
    # a status it does not read goes through CVXPY
    from types import SimpleNamespace
    assert sub._read(SimpleNamespace(status="PrimalInfeasible", x=raw.x, z=raw.z),
                     chain, inv) is None


def test_without_the_index_maps_cvxpy_inverts_every_solve_to_the_same_history():
    spec = brachistochrone(path=True).freeze()
    fast = sr.solve(spec, nodes=N, **OPTS)
    sub, _ = get_subproblem(spec, N, "inf", sr.Options().interior_points, False)
    assert sub._x_map
    sub._x_map = False  # as if the chain did more than select entries
    assert sub._read(sub._last["raw"], sub._last["chain"], sub._last["inv"]) is None
    slow = sr.solve(spec, nodes=N, **OPTS)
    assert [r.penalized_cost for r in slow.history] == [r.penalized_cost
                                                         for r in fast.history]
    np.testing.assert_array_equal(slow.X, fast.X)
