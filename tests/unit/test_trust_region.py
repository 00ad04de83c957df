"""The trust-region rule (Mao, Szmuk & Acikmese 2016) as pure functions, and Options
validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

import scvx_reentry as sr
from scvx_reentry import Options, OptionsError
from scvx_reentry.scvx import ratio, update_radius

OPTS = Options(rho0=0.1, rho1=0.3, rho2=0.8, shrink=2.0, grow=3.0, radius_min=1e-3,
               radius_max=5.0, radius_initial=1.0)


# --- update_radius: the four branches ----------------------------------------------------
@pytest.mark.parametrize("rho", [-math.inf, -3.0, 0.0, 0.0999])
def test_reject_and_shrink_below_rho0(rho):
    assert update_radius(rho, 0.8, OPTS) == (False, 0.4)


def test_reject_is_not_floored_at_radius_min():
    # the loop detects the stall from the unfloored radius
    accepted, r = update_radius(-1.0, 1.5e-3, OPTS)
    assert not accepted and r == pytest.approx(0.75e-3) and r < OPTS.radius_min


@pytest.mark.parametrize("rho", [0.1, 0.2, 0.2999])
def test_accept_and_shrink_between_rho0_and_rho1(rho):
    assert update_radius(rho, 0.8, OPTS) == (True, 0.4)


def test_accept_and_shrink_is_floored_at_radius_min():
    assert update_radius(0.2, 1.5e-3, OPTS) == (True, OPTS.radius_min)


@pytest.mark.parametrize("rho", [0.3, 0.5, 0.7999])
def test_accept_and_keep_between_rho1_and_rho2(rho):
    assert update_radius(rho, 0.8, OPTS) == (True, 0.8)


@pytest.mark.parametrize("rho", [0.8, 1.0, 7.0, math.inf])
def test_accept_and_grow_above_rho2(rho):
    assert update_radius(rho, 0.8, OPTS) == (True, pytest.approx(2.4))


def test_grow_is_capped_at_radius_max():
    assert update_radius(0.9, 2.0, OPTS) == (True, 5.0)
    assert update_radius(0.9, 5.0, OPTS) == (True, 5.0)


def test_shrink_starts_from_a_step_inside_the_trust_region():
    # a rejected step of a tenth of the radius: the next radius is half of that step,
    # not half of the radius (which would not constrain the next step at all)
    accepted, r = update_radius(-1.0, 0.8, OPTS, step_fraction=0.1)
    assert not accepted and r == pytest.approx(0.04)
    accepted, r = update_radius(0.2, 0.8, OPTS, step_fraction=0.1)
    assert accepted and r == pytest.approx(0.04)


def test_no_growth_for_a_step_inside_the_trust_region():
    assert update_radius(0.95, 0.8, OPTS, step_fraction=0.5) == (True, 0.8)
    assert update_radius(0.95, 0.8, OPTS, step_fraction=1.0) == (True, pytest.approx(2.4))


def test_update_radius_uses_default_options():
    d = Options()
    assert update_radius(d.rho0 - 1e-9, 1.0, d) == (False, 1.0 / d.shrink)
    assert update_radius(d.rho2, 1.0, d) == (True, min(d.grow, d.radius_max))


# --- ratio ----------------------------------------------------------------------------------
def test_ratio_is_actual_over_predicted():
    assert ratio(0.3, 0.6, 10.0) == pytest.approx(0.5)
    assert ratio(-0.3, 0.6, 10.0) == pytest.approx(-0.5)


@pytest.mark.parametrize("predicted", [0.0, 1e-13, -1e-13, 5e-12])
def test_ratio_with_near_zero_predicted_decrease_is_one(predicted):
    # |predicted| <= 1e-12 * max(1, |J_ref|) is round-off: the step is accepted as is
    assert ratio(-1e-3, predicted, 10.0) == 1.0


def test_ratio_with_negative_predicted_decrease_rejects():
    # the model itself got worse: the step must be rejected whatever the actual change
    assert ratio(0.5, -1e-3, 1.0) == -math.inf
    assert ratio(-0.5, -1e-3, 1.0) == -math.inf
    assert update_radius(ratio(-0.5, -1e-3, 1.0), 0.8, OPTS) == (False, 0.4)


@pytest.mark.parametrize("predicted", [0.5, 0.0, -1e-3])
def test_ratio_of_a_nan_actual_change_rejects(predicted):
    # every comparison with NaN is false: a NaN ratio would have been accepted by
    # update_radius (it did, for a NaN cost from an interior path point of the shuttle)
    assert ratio(float("nan"), predicted, 1.0) == -math.inf
    assert ratio(predicted, float("nan"), 1.0) == -math.inf
    assert update_radius(ratio(float("nan"), predicted, 1.0), 0.8, OPTS) == (False, 0.4)


def test_a_nan_ratio_is_a_rejection():
    assert update_radius(float("nan"), 0.8, OPTS) == (False, 0.4)


def test_ratio_round_off_threshold_scales_with_reference_cost():
    assert ratio(2.5e-7, 5e-7, 1e3) == 1.0  # 5e-7 <= 1e-9 * 1e3 (round_off)
    assert ratio(2.5e-7, 5e-7, -1e3) == 1.0  # |J_ref| counts
    assert ratio(2.5e-7, 5e-7, 1.0) == pytest.approx(0.5)  # 5e-7 > 1e-9 * 1


# --- Options validation -----------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, match", [
    (dict(rho0=0.5, rho1=0.25, rho2=0.7), "thresholds must increase"),
    (dict(rho0=0.0, rho1=0.7, rho2=0.7), "thresholds must increase"),
    (dict(rho0=0.0, rho1=0.25, rho2=1.5), "thresholds must increase"),
    (dict(w_virtual=-1.0), "w_virtual.*positive finite"),
    (dict(w_buffer=0.0), "w_buffer.*positive finite"),
    (dict(w_virtual=math.inf), "w_virtual.*positive finite"),
    (dict(w_proximal=-1e-3), "w_proximal.*>= 0"),
    (dict(control_smoothing=-1.0), "control_smoothing.*>= 0"),
    (dict(control_smoothing=math.nan), "control_smoothing.*>= 0"),
    (dict(radius_min=1e-8), "radius_min.*must exceed tol_step"),
    (dict(radius_min=2e-5, tol_step=2e-5), "radius_min.*must exceed tol_step"),
    (dict(radius_initial=20.0), "radius_initial.*radius_min.*radius_max"),
    (dict(max_iterations=0), "max_iterations.*integer >= 1"),
    (dict(max_iterations=2.5), "max_iterations.*integer >= 1"),
    (dict(substeps=True), "substeps.*integer >= 1"),
    (dict(shrink=1.0), "shrink.*factor > 1"),
    (dict(trust_region_norm="1"), "trust_region_norm"),
    (dict(clarabel=[("max_iter", 10)]), "clarabel.*mapping"),
    (dict(theta_max=-0.1), "theta_max.*>= 0"),
    (dict(theta_max=math.inf), "theta_max.*finite"),
])
def test_invalid_options_raise(kwargs, match):
    with pytest.raises(OptionsError, match=match):
        Options(**kwargs)


def test_options_error_is_a_value_error():
    with pytest.raises(ValueError):
        Options(w_virtual=-1.0)


def test_replace_validates_and_rejects_unknown_options():
    o = Options().replace(max_iterations=7)
    assert o.max_iterations == 7 and Options().max_iterations == 500
    with pytest.raises(OptionsError, match=r"unknown option\(s\) \['max_iter'\]"):
        Options().replace(max_iter=7)
    with pytest.raises(OptionsError, match="thresholds must increase"):
        Options().replace(rho1=0.9)


def test_options_are_keyword_only_and_frozen():
    with pytest.raises(TypeError):
        Options(10)  # noqa
    with pytest.raises(AttributeError):
        Options().max_iterations = 3
    with pytest.raises(TypeError):
        Options(clarabel={"max_iter": 5}).clarabel["max_iter"] = 6


def test_solve_rejects_unknown_option_before_solving():
    m = sr.Model("tiny")
    m.state("x", initial=0.0, final=1.0)
    m.control("u", bounds=(-2, 2))
    m.final_time(fixed=1.0)
    m.dynamics(lambda s, c, p: {"x": c.u})
    m.minimize(lagrange=lambda s, c, p: c.u ** 2)
    with pytest.raises(OptionsError, match="unknown option"):
        sr.solve(m, nodes=5, tolerance=1e-3)
    with pytest.raises(OptionsError, match="tol_step"):
        sr.solve(m, nodes=5, tol_step=-1.0)


def test_trust_region_resets_before_a_stall():
    """The stalling brachistochrone of docs/troubleshooting.md section 6: with the resets
    off it stalls at the first fall below radius_min; with two resets the radius starts
    again at radius_initial twice (the iteration after each fall) before the stall."""
    from problems.brachistochrone import brachistochrone

    m = brachistochrone()
    stall = dict(quasi_newton=False, second_order_correction=0, backtracking=0,
                 radius_min=1e-4, tol_step=2e-5, parameters={"g": 1.62})
    none = sr.solve(m, nodes=51, radius_resets=0, **stall)
    two = sr.solve(m, nodes=51, radius_resets=2, **stall)
    assert none.status is sr.Status.STALLED and two.status is sr.Status.STALLED

    def restarts(sol):
        h = sol.history
        return [i for i in range(1, len(h)) if h[i].radius == 1.0 and h[i - 1].radius < 1e-3]

    assert restarts(none) == []
    assert len(restarts(two)) == 2
    assert two.iterations > none.iterations


def test_radius_resets_must_be_a_nonnegative_integer():
    with pytest.raises(OptionsError, match="radius_resets"):
        Options(radius_resets=-1)
    with pytest.raises(OptionsError, match="radius_resets"):
        Options(radius_resets=1.5)


def test_initial_curvature_block_smooths_only_control_differences():
    """B0 = b0 I + beta D'D on a block [x_k, u_k, u_{k+1}, t_f]: a step that changes both
    nodes' controls alike, or the states or t_f, sees b0 only; a step whose control change
    differs between the nodes pays beta |du_{k+1} - du_k|^2 more."""
    from scvx_reentry.scvx.curvature import BlockBFGS, initial_block

    n, m, b0, beta = 3, 2, 1e-3, 1.0
    B0 = initial_block(n, m, b0, beta)
    d = n + 2 * m + 1
    assert B0.shape == (d, d) and np.allclose(B0, B0.T)
    assert np.all(np.linalg.eigvalsh(B0) >= b0 - 1e-15)
    even = np.zeros(d)
    even[:n], even[n:n + m], even[n + m:n + 2 * m], even[-1] = 1.0, [0.5, -2.0], [0.5, -2.0], 3.0
    assert even @ B0 @ even == pytest.approx(b0 * even @ even)
    odd = np.zeros(d)
    odd[n], odd[n + m] = 1.0, -1.0  # u_k up, u_{k+1} down
    assert odd @ B0 @ odd == pytest.approx(b0 * 2 + beta * 4)
    np.testing.assert_array_equal(initial_block(n, m, b0, 0.0), b0 * np.eye(d))
    bfgs = BlockBFGS(4, B0)
    bfgs.update(np.ones((4, d)), 2 * np.ones((4, d)))
    assert not np.allclose(bfgs.B[0], B0)
    bfgs.reset()
    np.testing.assert_array_equal(bfgs.B, np.broadcast_to(B0, (4, d, d)))


def test_refined_blocks_share_each_coarse_block_by_interval_length():
    """A fine interval takes the block of the coarse interval holding its midpoint, times
    the ratio of their lengths, so the children of a split interval add up to it."""
    from scvx_reentry.scvx.curvature import refined_blocks

    rng = np.random.default_rng(3)
    d = 4
    A = rng.normal(size=(2, d, d))
    B = np.einsum("kij,klj->kil", A, A) + np.eye(d)  # two SPD blocks
    coarse = np.array([0.0, 0.3, 1.0])
    fine = np.array([0.0, 0.1, 0.3, 0.65, 0.8, 1.0])  # 1/3 + 2/3, then 1/2 + 3/14 + 2/7
    Bf = refined_blocks(B, coarse, fine)
    assert Bf.shape == (5, d, d)
    np.testing.assert_allclose(Bf[0], B[0] / 3)
    np.testing.assert_allclose(Bf[1], 2 * B[0] / 3)
    np.testing.assert_allclose(Bf[0] + Bf[1], B[0])
    np.testing.assert_allclose(Bf[2] + Bf[3] + Bf[4], B[1])
    np.testing.assert_allclose(Bf[3], B[1] * 0.15 / 0.7)
    assert np.all(np.linalg.eigvalsh(Bf) > 0)
    # a grid that does not nest in the coarse one (50 nodes -> 100): every block from the
    # parent under its midpoint
    c50, f100 = np.linspace(0, 1, 50), np.linspace(0, 1, 100)
    Bc = np.arange(49.0)[:, None, None] * np.ones((49, 1, 1)) + 1.0
    Bn = refined_blocks(Bc, c50, f100)
    mid = 0.5 * (f100[1:] + f100[:-1])
    parent = np.floor(mid * 49).astype(int)
    np.testing.assert_allclose(Bn[:, 0, 0], (parent + 1.0) * 49 / 99)
    from scvx_reentry.scvx.curvature import BlockBFGS

    bfgs = BlockBFGS(5, np.eye(d), start=Bf)
    np.testing.assert_array_equal(bfgs.B, Bf)
    bfgs.reset()  # a reset goes back to B0, not to the carried start
    np.testing.assert_array_equal(bfgs.B, np.broadcast_to(np.eye(d), (5, d, d)))


@pytest.mark.parametrize("rho, rho_c, progress, expected", [
    (0.2, 0.5, 0.3, True),      # closed 0.3 of the gap 0.8 (needs 0.24)
    (0.2, 0.4, 0.3, False),     # 0.2 < 0.24
    (0.6, 0.65, 0.0, True),     # progress 0: any gain continues
    (-5.0, -4.9, 0.3, True),    # a badly wrong step: any gain continues
    (-float("inf"), -3.0, 0.3, True),
    (0.69, 0.699, 0.3, False),
])
def test_another_correction_needs_progress_on_the_gap(rho, rho_c, progress, expected):
    from scvx_reentry.scvx.trust_region import another_correction

    assert another_correction(rho, rho_c, progress) is expected


# --- objective-first acceptance (f-type steps) --------------------------------------------
@pytest.mark.parametrize("actual, predicted, theta, theta_ref, theta_max, expected", [
    (0.3, 0.2, 0.05, 1e-4, 0.1, 1.0),     # objective beats the model: ratio capped at 1
    (0.1, 0.2, 0.05, 1e-4, 0.1, 0.5),     # half the predicted objective gain
    (0.04, 0.2, 0.05, 1e-4, 0.1, None),   # below rho1 = 0.25 of the prediction
    (0.3, 0.2, 0.2, 1e-4, 0.1, None),     # infeasibility above theta_max
    (0.3, 0.2, 0.2, 0.5, 0.1, 1.0),       # ... but within the reference's own
    (0.3, -0.2, 0.05, 1e-4, 0.1, None),   # the model predicts no objective decrease
    (0.3, 1e-12, 0.05, 1e-4, 0.1, None),  # ... or one within round-off
    (0.3, 0.2, 0.05, 1e-4, 0.0, None),    # theta_max = 0: off
])
def test_objective_ratio(actual, predicted, theta, theta_ref, theta_max, expected):
    from scvx_reentry.scvx.trust_region import objective_ratio

    got = objective_ratio(actual, predicted, -2.5, theta, theta_ref,
                          Options(theta_max=theta_max))
    assert got == (None if expected is None else pytest.approx(expected))


def test_infeasibility_is_the_penalty_with_unit_weights():
    """theta = P(defect / x_scale, violations) with unit weights, so the penalized cost is
    cost + w theta when every weight is w."""
    from types import SimpleNamespace

    from scvx_reentry.convex.penalties import infeasibility, nonlinear_cost

    rng = np.random.default_rng(3)
    x_scale = np.array([2.0, 0.5, 10.0])
    lin = SimpleNamespace(cost=-1.25, disc=SimpleNamespace(defect=rng.normal(size=(7, 3))),
                          g=rng.normal(size=(2, 8)), g_int=rng.normal(size=(2, 7, 3)))
    theta = (np.abs(lin.disc.defect / x_scale).sum() + np.maximum(lin.g, 0).sum()
             + np.maximum(lin.g_int, 0).sum())
    assert infeasibility(lin, x_scale) == pytest.approx(theta, rel=1e-14)
    assert nonlinear_cost(lin, x_scale, 30.0, 30.0) == pytest.approx(-1.25 + 30.0 * theta,
                                                                    rel=1e-14)
    lin.g_int = None  # no interior points
    assert infeasibility(lin, x_scale) == pytest.approx(
        np.abs(lin.disc.defect / x_scale).sum() + np.maximum(lin.g, 0).sum(), rel=1e-14)


def test_filter_refuses_points_that_an_entry_dominates():
    from scvx_reentry.scvx.trust_region import Filter

    flt = Filter()
    assert flt.acceptable(1.0, 5.0)  # empty
    flt.add(0.01, -2.0)
    assert flt.acceptable(0.02, -2.1)       # more infeasible, lower cost
    assert flt.acceptable(0.005, -1.0)      # higher cost, less infeasible
    assert not flt.acceptable(0.01, -2.0)   # the entry itself (a cycle back to it)
    assert not flt.acceptable(0.02, -1.9)   # worse in both
    flt.add(0.03, -2.5)
    assert not flt.acceptable(0.04, -2.4)   # dominated by the second entry


@pytest.mark.parametrize("gufunc", [True, False])
def test_cholesky_resets_exactly_the_blocks_that_lost_definiteness(gufunc, monkeypatch):
    """Blocks whose factorization fails (a zero or a round-off negative eigenvalue) go back
    to B0, the others keep their values; with numpy's gufunc (failures as NaN blocks, one
    call) and without it (failures found block by block) the factors are the same, bit for
    bit, and those of np.linalg.cholesky."""
    from scvx_reentry.scvx import curvature
    from scvx_reentry.scvx.curvature import BlockBFGS

    if not gufunc:
        monkeypatch.setattr(curvature, "_CHOLESKY_LO", None)
    rng = np.random.default_rng(5)
    d, K = 5, 6
    A = rng.normal(size=(K, d, d))
    B = np.einsum("kij,klj->kil", A, A) + 1e-2 * np.eye(d)
    v = rng.normal(size=d)
    B[1] = 1e4 * np.outer(v, v)  # rank one: fails
    B[4] = -1e-3 * np.eye(d)  # negative definite: fails
    B0 = 2.0 * np.eye(d)
    bfgs = BlockBFGS(K, B0, start=B)
    C = bfgs.cholesky()
    np.testing.assert_allclose(np.einsum("kij,klj->kil", C, C), bfgs.B, rtol=1e-12, atol=1e-12)
    for k in range(K):
        np.testing.assert_array_equal(bfgs.B[k], B0 if k in (1, 4) else B[k])
    np.testing.assert_array_equal(C, np.linalg.cholesky(bfgs.B))
    np.testing.assert_array_equal(bfgs.cholesky(), C)  # nothing left to reset


@pytest.mark.parametrize("damping", [0.2, 0.3, 0.6])
def test_bfgs_damping_sets_the_curvature_kept_along_a_step_with_too_little(damping):
    """Powell's rule: where ``s'y < c s'Bs`` the updated block has ``s'B+s = c s'Bs``
    (``c = damping``); where ``s'y`` is large enough it is the plain BFGS secant
    ``B+ s = y``."""
    from scvx_reentry.scvx.curvature import BlockBFGS

    rng = np.random.default_rng(7)
    d = 4
    A = rng.normal(size=(d, d))
    B0 = A @ A.T + np.eye(d)
    s = rng.normal(size=(2, d))
    y = np.vstack([-0.5 * B0 @ s[0], 3.0 * B0 @ s[1]])  # negative / ample curvature
    bfgs = BlockBFGS(2, B0, damping=damping)
    bfgs.update(s, y)
    sBs = s[0] @ B0 @ s[0]
    assert s[0] @ bfgs.B[0] @ s[0] == pytest.approx(damping * sBs, rel=1e-10)
    np.testing.assert_allclose(bfgs.B[1] @ s[1], y[1], rtol=1e-10)
    assert np.all(np.linalg.eigvalsh(bfgs.B) > 0)


@pytest.mark.parametrize("bad", [0.0, 1.0, -0.1, True, "0.2"])
def test_bfgs_damping_must_lie_strictly_between_0_and_1(bad):
    with pytest.raises(OptionsError, match="bfgs_damping"):
        Options(bfgs_damping=bad)


def test_confirm_convergence_restarts_the_blocks_once_on_the_last_grid():
    from problems.brachistochrone import brachistochrone

    plain = sr.solve(brachistochrone(), nodes=101)
    confirmed = sr.solve(brachistochrone(), nodes=101, confirm_convergence=True)
    assert plain.status is confirmed.status is sr.Status.CONVERGED
    # the coarse grid is not confirmed: its iterations are the same
    coarse = [r.nodes for r in plain.history].count(51)
    assert [r.nodes for r in confirmed.history].count(51) == coarse
    assert confirmed.iterations > plain.iterations
    assert confirmed.tf == pytest.approx(plain.tf, rel=1e-5)
    assert Options(confirm_convergence=True).coarse_grid().confirm_convergence is False
    with pytest.raises(OptionsError, match="confirm_convergence"):
        Options(confirm_convergence="yes")
