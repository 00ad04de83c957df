"""End-to-end solves of small problems with known answers (each a second or less).

Every test cites where its reference answer comes from. Tolerances are justified by the
grid in a comment next to them.
"""

from __future__ import annotations

import math
import re

import cvxpy as cp
import numpy as np
import pytest

import scvx_reentry as sr
from problems.brachistochrone import brachistochrone, cycloid


# --- brachistochrone (problems/brachistochrone.py) --------------------------------------------
def brachistochrone_model() -> sr.Model:
    return brachistochrone()


@pytest.fixture(scope="module", name="brachistochrone_solution")
def _brachistochrone_solution():
    return sr.solve(brachistochrone_model(), nodes=51)


def test_brachistochrone_free_final_time(brachistochrone_solution):
    sol = brachistochrone_solution
    assert sol.status is sr.Status.CONVERGED, sol.message
    phi_f, R, T = cycloid(10.0, -5.0, 9.81)
    assert T == pytest.approx(1.80130, abs=5e-6)  # the reference value itself
    # tf: the FOH + RK4 transcription on 51 nodes is accurate far below 1e-3 (the control
    # theta = phi/2 is linear in time, which FOH represents exactly)
    assert sol.tf == pytest.approx(T, rel=1e-3)
    # the path at the node times, within 1e-3 of the 10 m scale
    phi = sol.t * math.sqrt(9.81 / R)
    np.testing.assert_allclose(sol["x"], R * (phi - np.sin(phi)), atol=1e-2)
    np.testing.assert_allclose(sol["y"], -R * (1 - np.cos(phi)), atol=1e-2)
    np.testing.assert_allclose(sol["v"], np.sqrt(2 * 9.81 * R * (1 - np.cos(phi))), atol=1e-2)
    np.testing.assert_allclose(sol["theta"], phi / 2, atol=1e-2)
    ver = sol.verify()
    assert ver.success
    assert set(ver.terminal_errors) == {"x", "y"}
    assert ver.max_terminal_error() < 1e-3
    assert all(v == 0.0 for v in ver.bounds.values())


def test_max_iterations_is_not_converged():
    sol = sr.solve(brachistochrone_model(), nodes=51, max_iterations=2)
    assert sol.status is sr.Status.MAX_ITERATIONS
    assert not sol.success
    assert sol.iterations == 2
    assert "after 2 iterations" in sol.message


def test_a_second_cost_test_pass_takes_the_walled_brachistochrone_to_its_optimum():
    """docs/quickstart.md section 5: with a linear wall the quasi-Newton model, still
    stiffer than the Lagrangian, predicts too little of the remaining gain, and the first
    small prediction stops the solve 3e-4 s above the optimum of the same 51-node
    transcription (found with tol_cost=1e-9). Requiring the cost test on two consecutive
    iterations (Options.cost_test_passes) reaches that optimum to the 1e-6 s that
    tol_cost allows, at the price of more iterations."""
    def wall_model():
        m = brachistochrone("brachistochrone-wall")
        m.minimize(m.tf)
        m.linear_constraint("wall", {"y": 1.0, "x": 0.5}, lower=-1.5)
        return m

    optimum = sr.solve(wall_model(), nodes=51, tol_cost=1e-9)
    once = sr.solve(wall_model(), nodes=51)
    twice = sr.solve(wall_model(), nodes=51, cost_test_passes=2)
    assert all(s.status is sr.Status.CONVERGED for s in (optimum, once, twice))
    assert once.tf - optimum.tf > 1e-4  # the early stop this option is for
    assert twice.tf == pytest.approx(optimum.tf, abs=2e-6)
    assert twice.iterations > once.iterations


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_cost_test_passes_must_be_a_positive_integer(bad):
    with pytest.raises(sr.OptionsError, match="cost_test_passes"):
        sr.Options(cost_test_passes=bad)


# --- keep-out circle: a nonconvex path constraint active on an arc -----------------------------
A_END, R_OBST, C_OFF = 2.0, 1.0, 0.2  # from (-A, 0) to (A, 0) around a circle at (0, -C)


def keepout_model() -> sr.Model:
    m = sr.Model("keepout")
    m.state("x", bounds=(-3, 3), initial=-A_END, final=A_END)
    m.state("y", bounds=(-3, 3), initial=0.0, final=0.0)
    m.control("heading", bounds=(-np.pi, np.pi))
    m.final_time(bounds=(1, 10))
    m.dynamics(lambda s, c, p: {"x": np.cos(c.heading), "y": np.sin(c.heading)})  # speed 1
    m.path_constraint("keepout", lambda s, c, p: s.x ** 2 + (s.y + C_OFF) ** 2,
                      lower=R_OBST ** 2)
    m.minimize(m.tf)
    return m


def keepout_geodesic():
    """Shortest path from (-A, 0) to (A, 0) outside the disc of radius R at (0, -C).

    Reference: elementary geometry of shortest paths around a convex obstacle (the
    geodesic is the tangent segment from each end point to the circle plus the arc of the
    circle between the tangent points, e.g. LaValle, "Planning Algorithms" (2006), Sec.
    on shortest paths / visibility graphs). Both end points are at distance d = sqrt(A^2
    + C^2) from the centre; each tangent segment has length sqrt(d^2 - R^2); the angle at
    the centre between the end points (over the top, C > 0 makes it the shorter side) is
    acos((C^2 - A^2)/d^2), of which acos(R/d) on each side is cut off by the tangent.
    At speed 1 the minimum time equals the length.
    """
    d = math.hypot(A_END, C_OFF)
    tangent = math.sqrt(d * d - R_OBST ** 2)
    arc = R_OBST * (math.acos((C_OFF ** 2 - A_END ** 2) / d ** 2) - 2 * math.acos(R_OBST / d))
    return tangent, arc, 2 * tangent + arc


# FINDING (reported): with the default options this problem ends STALLED at every grid
# tried (N = 31..101, C = 0.2 and 0.5) although t_f is then within 1e-6 of the answer:
# the steps stay on the trust-region boundary and the radius falls below radius_min = 1e-4
# before the stopping test can pass. A smaller radius floor (radius_min must exceed
# tol_step, so both move) makes it converge on every grid tried.
KEEPOUT_OPTIONS = dict(radius_min=1e-6, tol_step=1e-7)
KEEPOUT_NODES = 51


@pytest.fixture(scope="module")
def keepout():
    return sr.solve(keepout_model(), nodes=KEEPOUT_NODES, **KEEPOUT_OPTIONS)


def test_keepout_minimum_time_around_circle(keepout):
    sol = keepout
    assert sol.status is sr.Status.CONVERGED, sol.message
    tangent, arc, L = keepout_geodesic()
    # grid: 51 nodes, uniform in time, node spacing ds = L/50 = 0.087 at unit speed. The
    # constraint is imposed at the nodes only, so the discrete path may cut the circle
    # between nodes: a chord of length ds shortens an arc by ~ds^3/(24 R^2), i.e. at most
    # (arc/ds) ds^3/(24 R^2) = 3e-4, and the FOH heading smooths the curvature jump at
    # the two tangent points, an O(ds^3) effect: both are well below 1e-3 relative.
    assert sol.tf == pytest.approx(L, rel=1e-3)
    assert sol.objective == pytest.approx(sol.tf)


def test_keepout_constraint_is_active_on_the_arc(keepout):
    sol = keepout
    tangent, arc, L = keepout_geodesic()
    g = sol["x"] ** 2 + (sol["y"] + C_OFF) ** 2 - R_OBST ** 2
    dt = sol.tf / (KEEPOUT_NODES - 1)
    t = sol.t
    on_arc = (t > tangent + dt) & (t < tangent + arc - dt)
    on_segments = (t < tangent - 2 * dt) | (t > tangent + arc + 2 * dt)
    assert on_arc.sum() >= int(arc / dt) - 2  # an arc of nodes, not a touch point
    # active: at the limit within the buffer tolerance (scaled by the constraint's scale 1)
    assert np.all(np.abs(g[on_arc]) < 1e-5), g[on_arc]
    # inactive on the tangent segments: the squared distance along the tangent from the
    # tangent point, > (2 ds)^2 there
    assert np.all(g[on_segments] > 0.5 * (2 * dt) ** 2)
    # the nodes satisfy the constraint (buffers vanish at convergence)
    assert g.min() > -1e-6
    # the straight segments point at the tangent points: heading of the first segment
    d = math.hypot(A_END, C_OFF)
    ang = math.atan2(C_OFF, -A_END) - math.acos(R_OBST / d)  # centre -> first tangent point
    T1 = np.array([R_OBST * math.cos(ang), -C_OFF + R_OBST * math.sin(ang)])
    head = math.atan2(T1[1], T1[0] + A_END)
    first = t < tangent - 2 * dt
    np.testing.assert_allclose(sol["heading"][first], head, atol=1e-2)


def test_keepout_verified_on_dense_grid(keepout):
    sol = keepout
    ver = sol.verify(points_per_interval=20)
    assert ver.success
    assert ver.max_terminal_error() < 1e-3
    # between nodes the path may cut the circle at most by a chord's sagitta: for nodes on
    # the circle a chord of length ds reaches radius sqrt(R^2 - ds^2/4), i.e. a violation
    # of x^2 + y^2 >= R^2 of at most ds^2/4 (= 1.9e-3 here)
    ds = sol.tf / (KEEPOUT_NODES - 1)
    pc = ver.path["keepout"]
    assert pc["lower"] == R_OBST ** 2
    assert pc["max_violation"] <= ds ** 2 / 4
    assert pc["min"] >= R_OBST ** 2 - ds ** 2 / 4


def test_keepout_verification_summary_shows_the_lower_limit(keepout):
    # (regression: the summary used to print only the upper limit, "limit inf" here)
    text = keepout.verify().summary()
    line = next(s for s in text.splitlines() if "keepout" in s)
    # the lower limit 1 appears as a number of its own
    assert re.search(r"(?<![\d.e-])1(?![\d.e])", line.split("max", 1)[1]), line


# --- Lagrange cost: minimum-energy double integrator -------------------------------------------
ENERGY_NODES = 101


def energy_model() -> sr.Model:
    m = sr.Model("min_energy")
    m.state("x", initial=0.0, final=1.0)
    m.state("v", initial=0.0, final=0.0)
    m.control("u")
    m.final_time(fixed=1.0)
    m.dynamics(lambda s, c, p: {"x": s.v, "v": c.u})
    m.minimize(lagrange=lambda s, c, p: c.u ** 2)
    return m


def energy_discrete_optimum(N: int):
    """The same transcription solved directly as a QP (independent of the library).

    Exact FOH discretization of x'' = u (x_{k+1} = x_k + h v_k + h^2 (u_k/3 + u_{k+1}/6),
    v_{k+1} = v_k + h (u_k + u_{k+1})/2) and the trapezoidal rule for the integral.
    """
    h = 1.0 / (N - 1)
    u, x, v = cp.Variable(N), cp.Variable(N), cp.Variable(N)
    w = np.full(N, h)
    w[[0, -1]] = h / 2
    cons = [x[0] == 0, v[0] == 0, x[-1] == 1, v[-1] == 0,
            x[1:] == x[:-1] + h * v[:-1] + h ** 2 * (u[:-1] / 3 + u[1:] / 6),
            v[1:] == v[:-1] + h * (u[:-1] + u[1:]) / 2]
    prob = cp.Problem(cp.Minimize(w @ cp.square(u)), cons)
    prob.solve(solver=cp.CLARABEL)
    return prob.value, u.value


def test_minimum_energy_double_integrator():
    # the end-node controls carry little cost (half trapezoid weights), so checking them to
    # 1e-2 needs the cost converged tighter than the default tol_cost = 1e-6
    sol = sr.solve(energy_model(), nodes=ENERGY_NODES, tol_cost=1e-8)
    assert sol.status is sr.Status.CONVERGED, sol.message
    # Reference: minimum-energy transfer of a double integrator (e.g. Bryson & Ho 1975;
    # derived here): Pontryagin gives u linear in t; x(0)=v(0)=0, x(1)=1, v(1)=0 give
    # u*(t) = 6 - 12 t (v = 6t - 6t^2, x = 3t^2 - 2t^3) and J* = int_0^1 u*^2 dt = 12.
    #
    # Grid bound: u* is linear, so it is exactly FOH-representable and feasible for the
    # discrete problem, whose trapezoidal cost of it exceeds J* by sum_k h^3 u'^2/6 =
    # 24 h^2. A discrete optimum is a feasible FOH control, whose true integral is >= J*,
    # and the trapezoidal rule over-estimates the integral of the convex u^2. Hence
    # 12 <= J_N <= 12 + 24 h^2 = 12.0024 for h = 1/100: within 2e-4 relative.
    h = 1.0 / (ENERGY_NODES - 1)
    assert 12.0 - 1e-6 <= sol.objective <= 12.0 + 24 * h ** 2 + 1e-6
    assert sol.objective == pytest.approx(12.0, rel=1e-3)
    # the library found the optimum of its transcription (independent QP of it)
    J_N, u_N = energy_discrete_optimum(ENERGY_NODES)
    assert sol.objective == pytest.approx(J_N, rel=1e-6)
    # control at the nodes: within 1e-2 of 6 - 12 t at the interior nodes. At the two
    # end nodes the trapezoidal half weights make even the exact optimum of the
    # transcription (u_N) differ from u* by ~3.9 h = 0.039; allow 6 h there.
    u_star = 6.0 - 12.0 * sol.t
    err = np.abs(sol["u"] - u_star)
    assert np.all(err[1:-1] < 1e-2), err.max()
    assert np.all(err[[0, -1]] < 6 * h)
    assert np.all(np.abs(u_N - u_star)[[0, -1]] > 3 * h)  # the end effect is the transcription's
    ver = sol.verify()
    assert ver.max_terminal_error() < 1e-6


# --- infeasible problem ---------------------------------------------------------------------------
def infeasible_model() -> sr.Model:
    m = sr.Model("unreachable")
    m.state("x", initial=0.0, final=10.0)
    m.state("v", initial=0.0)
    m.control("u", bounds=(-1, 1))
    m.final_time(fixed=1.0)
    m.dynamics(lambda s, c, p: {"x": s.v, "v": c.u})
    m.minimize(lagrange=lambda s, c, p: c.u ** 2)
    return m


def test_contradictory_constraints_are_reported_infeasible():
    # Reference: from rest with |u| <= 1, x(1) = int_0^1 (1 - t) u dt <= 1/2 < 10.
    sol = sr.solve(infeasible_model(), nodes=21)  # no exception
    assert sol.status is sr.Status.INFEASIBLE, sol.message
    assert not sol.success
    dyn = [e for e in sol.report if e["kind"] == "dynamics"]
    assert dyn, sol.report
    assert all(e["constraint"] in ("dynamics of x", "dynamics of v") for e in dyn)
    assert max(e["max"] for e in dyn) > 0.1  # a real virtual control, in m or m/s
    assert dyn[0]["summary"] in sol.message
    # the returned controls, simulated, indeed fall short of x = 10 by at least 9.5 m
    ver = sol.verify()
    assert ver.terminal_errors["x"] <= -9.5 + 1e-6
    assert np.max(np.abs(sol["u"])) <= 1.0 + 1e-7
