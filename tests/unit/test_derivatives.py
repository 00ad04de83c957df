"""Complex-step derivatives of FunctionEvaluator against finite differences and analytic
Jacobians (Squire & Trapp 1998: df/dx = Im f(x + ih)/h, exact to round-off for analytic f).

Central differences have truncation error O(h^2 f''') and round-off O(eps f / h); with
h = 1e-6 * max(1, |x|) both are ~1e-10 relative here, so 1e-6 relative is a safe bound.
"""

from __future__ import annotations

import numpy as np
import pytest

import scvx_reentry as sr
from scvx_reentry.model.spec import Namespace
from scvx_reentry.transcription import FunctionEvaluator

G = 9.81
H = 7.0


def brachistochrone_f(s, c, p):
    return {"x": s.v * np.sin(c.theta), "y": -s.v * np.cos(c.theta),
            "v": p.g * np.cos(c.theta)}


def brachistochrone(jacobian: bool = False) -> sr.Model:
    m = sr.Model("brachistochrone")
    m.state("x", bounds=(0, 20), initial=0.0, final=10.0, scale=10)
    m.state("y", bounds=(-20, 0), initial=0.0, final=-5.0, scale=10)
    m.state("v", bounds=(0, 30), initial=0.0, scale=10)
    m.control("theta", bounds=(0, np.pi))
    m.parameter("g", G)
    m.final_time(bounds=(0.1, 10), guess=2.0)

    def jac(s, c, p):
        z = np.zeros_like(s.v)
        A = np.array([[z, z, np.sin(c.theta)],
                      [z, z, -np.cos(c.theta)],
                      [z, z, z]])
        B = np.array([[s.v * np.cos(c.theta)],
                      [s.v * np.sin(c.theta)],
                      [-p.g * np.sin(c.theta)]])
        return A, B

    m.dynamics(brachistochrone_f, jacobian=jac if jacobian else None)
    m.minimize(m.tf)
    return m


def flight_f(s, c, p):
    """Uses exp, sin, cos, sqrt and real powers of states and controls."""
    E = np.exp(-s.h / H)
    return {
        "h": s.V * np.sin(s.gam),
        "V": -p.k * E * s.V ** 2 * (1 + 2 * c.a ** 2) - G * np.sin(s.gam),
        "gam": (0.5 * E * s.V * c.a * np.cos(c.b) - G * np.cos(s.gam) / s.V
                + 0.02 * np.sqrt(s.V) * c.b ** 3 + 1e-3 * (s.V / 10) ** 1.5),
    }


def flight_jac(s, c, p):
    E = np.exp(-s.h / H)
    h, V, gam, a, b = s.h, s.V, s.gam, c.a, c.b
    z = np.zeros_like(h)
    A = np.array([
        [z, np.sin(gam), V * np.cos(gam)],
        [p.k / H * E * V ** 2 * (1 + 2 * a ** 2), -2 * p.k * E * V * (1 + 2 * a ** 2),
         -G * np.cos(gam)],
        [-0.5 / H * E * V * a * np.cos(b),
         0.5 * E * a * np.cos(b) + G * np.cos(gam) / V ** 2 + 0.01 / np.sqrt(V) * b ** 3
         + 1.5e-4 * (V / 10) ** 0.5,
         G * np.sin(gam) / V],
    ])
    B = np.array([
        [z, z],
        [-4 * p.k * E * V ** 2 * a, z],
        [0.5 * E * V * np.cos(b), -0.5 * E * V * a * np.sin(b) + 0.06 * np.sqrt(V) * b ** 2],
    ])
    return A, B


def flight(jacobian: bool = False) -> sr.Model:
    m = sr.Model("flight")
    m.state("h", bounds=(0, 50), initial=40.0)
    m.state("V", bounds=(1, 30), initial=20.0)
    m.state("gam", bounds=(-1.5, 1.5), initial=-0.1)
    m.control("a", bounds=(-1, 1))
    m.control("b", bounds=(-2, 2))
    m.parameter("k", 0.01)
    m.final_time(fixed=10.0)
    m.dynamics(flight_f, jacobian=flight_jac if jacobian else None)
    m.path_constraint("load", lambda s, c, p: s.V ** 2 * np.exp(-s.h / H) * np.cos(c.a)
                      + np.sqrt(s.V) * c.b ** 2, upper=100.0)
    m.minimize(lambda xf, tf, p: xf.h ** 2 * np.exp(-tf / 10) + p.k * np.sin(xf.gam) * xf.V ** 1.5,
               lagrange=lambda s, c, p: c.a ** 2 + np.cos(c.b) * s.V)
    return m


def random_points(spec, K, seed):
    """K points strictly inside the bounds, shapes (n, K), (m, K)."""
    rng = np.random.default_rng(seed)

    def draw(seq):
        lo = np.array([v.lower for v in seq])
        hi = np.array([v.upper for v in seq])
        return lo[:, None] + (hi - lo)[:, None] * rng.uniform(0.1, 0.9, (len(seq), K))

    return draw(spec.states), draw(spec.controls)


def central_fd_jacobian(fun, X, U):
    """d fun / d [x, u] by central differences; fun(X, U) -> (r, K); out (K, r, n+m)."""
    Z = np.vstack([X, U])
    n = X.shape[0]
    cols = []
    for j in range(Z.shape[0]):
        h = 1e-6 * np.maximum(1.0, np.abs(Z[j]))
        Zp, Zm = Z.copy(), Z.copy()
        Zp[j] += h
        Zm[j] -= h
        cols.append((fun(Zp[:n], Zp[n:]) - fun(Zm[:n], Zm[n:])) / (2 * h))
    return np.stack(cols, axis=-1).transpose(1, 0, 2)  # (K, r, n+m)


def assert_rel(actual, desired, rtol):
    scale = max(1.0, float(np.max(np.abs(desired))))
    np.testing.assert_allclose(actual, desired, rtol=rtol, atol=rtol * scale)


MODELS = {"brachistochrone": brachistochrone, "flight": flight}


@pytest.mark.parametrize("name", sorted(MODELS))
def test_complex_step_jacobian_matches_central_differences(name):
    spec = MODELS[name]().freeze()
    ev = FunctionEvaluator(spec, dict(spec.parameters))
    X, U = random_points(spec, 11, seed=1)
    f, A, B = ev.dynamics_jacobian(X, U)
    K = X.shape[1]
    assert f.shape == (spec.n, K)
    assert A.shape == (K, spec.n, spec.n) and B.shape == (K, spec.n, spec.m)
    # complex arithmetic rounds differently: the real part equals f to round-off
    np.testing.assert_allclose(f, ev.dynamics(X, U), rtol=1e-14, atol=1e-14)
    J_fd = central_fd_jacobian(ev.dynamics, X, U)
    assert_rel(A, J_fd[:, :, :spec.n], 1e-6)
    assert_rel(B, J_fd[:, :, spec.n:], 1e-6)
    assert np.count_nonzero(np.abs(B) > 1e-3) >= K  # not a vacuous comparison


@pytest.mark.parametrize("name", sorted(MODELS))
def test_complex_step_jacobian_matches_analytic_jacobian(name):
    spec_cs = MODELS[name](jacobian=False).freeze()
    spec_an = MODELS[name](jacobian=True).freeze()
    assert spec_cs.dynamics_jacobian is None and spec_an.dynamics_jacobian is not None
    X, U = random_points(spec_cs, 13, seed=2)
    f1, A1, B1 = FunctionEvaluator(spec_cs, dict(spec_cs.parameters)).dynamics_jacobian(X, U)
    f2, A2, B2 = FunctionEvaluator(spec_an, dict(spec_an.parameters)).dynamics_jacobian(X, U)
    np.testing.assert_allclose(f1, f2, rtol=1e-14, atol=1e-14)
    assert_rel(A1, A2, 1e-12)
    assert_rel(B1, B2, 1e-12)


def test_analytic_jacobian_is_used_when_given():
    # a deliberately wrong analytic Jacobian is returned as is: proof that the
    # evaluator takes the user's Jacobian instead of complex-stepping
    m = brachistochrone()
    m.dynamics(brachistochrone_f,
               jacobian=lambda s, c, p: (np.ones((3, 3, 1)), 2 * np.ones((3, 1, 1))))
    spec = m.freeze()
    X, U = random_points(spec, 4, seed=3)
    _, A, B = FunctionEvaluator(spec, {"g": G}).dynamics_jacobian(X, U)
    np.testing.assert_array_equal(A, np.ones((4, 3, 3)))
    np.testing.assert_array_equal(B, 2 * np.ones((4, 3, 1)))


def test_parameter_value_enters_the_jacobian():
    spec = brachistochrone().freeze()
    X, U = random_points(spec, 5, seed=4)
    _, _, B1 = FunctionEvaluator(spec, {"g": 9.81}).dynamics_jacobian(X, U)
    _, _, B2 = FunctionEvaluator(spec, {"g": 1.62}).dynamics_jacobian(X, U)
    np.testing.assert_allclose(B2[:, 2, 0], B1[:, 2, 0] * 1.62 / 9.81, rtol=1e-14)
    np.testing.assert_array_equal(B1[:, :2], B2[:, :2])


def test_pointwise_gradient_of_path_constraint():
    spec = flight().freeze()
    ev = FunctionEvaluator(spec, dict(spec.parameters))
    pc = spec.path_constraints[0]
    X, U = random_points(spec, 9, seed=5)
    g, Gz = ev.pointwise_gradient(pc.fun, X, U)
    assert g.shape == (9,) and Gz.shape == (9, spec.n + spec.m)
    np.testing.assert_allclose(g, ev.pointwise(pc.fun, X, U), rtol=1e-14)
    fd = central_fd_jacobian(lambda x, u: ev.pointwise(pc.fun, x, u)[None, :], X, U)[:, 0, :]
    assert_rel(Gz, fd, 1e-6)
    h, V, gam = X
    a, b = U
    E = np.exp(-h / H)
    analytic = np.stack([-V ** 2 / H * E * np.cos(a),
                         2 * V * E * np.cos(a) + 0.5 / np.sqrt(V) * b ** 2,
                         np.zeros_like(h),
                         -V ** 2 * E * np.sin(a),
                         2 * np.sqrt(V) * b], axis=1)
    assert_rel(Gz, analytic, 1e-12)


def test_pointwise_gradient_of_lagrange_integrand():
    spec = flight().freeze()
    ev = FunctionEvaluator(spec, dict(spec.parameters))
    X, U = random_points(spec, 6, seed=6)
    L, dL = ev.pointwise_gradient(spec.objective.lagrange, X, U)
    V, a, b = X[1], U[0], U[1]
    np.testing.assert_allclose(L, a ** 2 + np.cos(b) * V, rtol=1e-15)
    analytic = np.stack([np.zeros_like(V), np.cos(b), np.zeros_like(V), 2 * a, -np.sin(b) * V],
                        axis=1)
    assert_rel(dL, analytic, 1e-12)


def test_pointwise_gradient_of_constant_function_is_zero():
    # a constant (scalar) return broadcasts to the points with a zero gradient
    spec = flight().freeze()
    ev = FunctionEvaluator(spec, dict(spec.parameters))
    X, U = random_points(spec, 4, seed=7)
    g, Gz = ev.pointwise_gradient(lambda s, c, p: 3.0, X, U)
    np.testing.assert_array_equal(g, np.full(4, 3.0))
    np.testing.assert_array_equal(Gz, np.zeros((4, 5)))


def test_mayer_gradient_of_callable():
    spec = flight().freeze()
    ev = FunctionEvaluator(spec, dict(spec.parameters))
    k = spec.parameters["k"]
    xf = np.array([12.0, 7.0, 0.3])
    tf = 4.0
    phi, dx, dtf = ev.mayer_gradient(xf, tf)
    h, V, gam = xf
    assert phi == pytest.approx(h ** 2 * np.exp(-tf / 10) + k * np.sin(gam) * V ** 1.5, rel=1e-15)
    assert phi == pytest.approx(ev.mayer(xf, tf), rel=1e-15)
    np.testing.assert_allclose(dx, [2 * h * np.exp(-tf / 10), 1.5 * k * np.sin(gam) * V ** 0.5,
                                    k * np.cos(gam) * V ** 1.5], rtol=1e-12)
    assert dtf == pytest.approx(-h ** 2 / 10 * np.exp(-tf / 10), rel=1e-12)
    # against central differences too
    eps = 1e-6
    for i in range(3):
        e = np.zeros(3)
        e[i] = eps
        fd = (ev.mayer(xf + e, tf) - ev.mayer(xf - e, tf)) / (2 * eps)
        assert dx[i] == pytest.approx(fd, rel=1e-6, abs=1e-8)
    fd = (ev.mayer(xf, tf + eps) - ev.mayer(xf, tf - eps)) / (2 * eps)
    assert dtf == pytest.approx(fd, rel=1e-6)


def test_mayer_gradient_of_symbols():
    # minimize t_f: gradient (0, 1); maximize a state: its unit vector, 0 for t_f
    spec = brachistochrone().freeze()
    ev = FunctionEvaluator(spec, {"g": G})
    phi, dx, dtf = ev.mayer_gradient(np.array([10.0, -5.0, 9.0]), 1.8)
    assert (phi, dtf) == (1.8, 1.0)
    np.testing.assert_array_equal(dx, np.zeros(3))
    m = brachistochrone()
    m.maximize(sr.Symbol("state", "v"))
    spec = m.freeze()
    ev = FunctionEvaluator(spec, {"g": G})
    phi, dx, dtf = ev.mayer_gradient(np.array([10.0, -5.0, 9.0]), 1.8)
    assert (phi, dtf) == (9.0, 0.0)
    np.testing.assert_array_equal(dx, [0.0, 0.0, 1.0])


def _all_directions(ev, fun, X, U):
    """The complex step of ``fun`` in every direction (what pointwise_gradient did before
    it learnt which variables a function reads)."""
    Xc, Uc = ev._perturbed(X, U)
    g = np.broadcast_to(np.asarray(ev._call(fun, Xc, Uc)), (ev.n + ev.m, X.shape[-1]))
    return g[0].real, np.imag(g).T / 1e-30


@pytest.mark.parametrize("fun, reads", [
    (lambda s, c, p: s.V ** 2 * np.exp(-s.h / H) * np.cos(c.a), [0, 1, 3]),  # attributes
    (lambda s, c, p: s["gam"] * c["b"] ** 3, [2, 4]),  # items
    (lambda s, c, p: np.sin(c.a) + p.k, [3]),  # a parameter is not a direction
    (lambda s, c, p: s.h + (c.b if p.k > 0 else c.a), [0, 4]),  # the branch taken
])
def test_gradient_only_in_the_variables_read_is_the_full_complex_step_to_the_bit(fun, reads):
    spec = flight().freeze()
    ev = FunctionEvaluator(spec, dict(spec.parameters))
    X, U = random_points(spec, 7, seed=8)
    np.testing.assert_array_equal(ev.read_variables(fun, X, U), reads)
    g, Gz = ev.pointwise_gradient(fun, X, U)
    g_all, G_all = _all_directions(ev, fun, X, U)
    assert np.array_equal(g, g_all) and np.array_equal(Gz, G_all)
    assert not np.any(np.delete(Gz, reads, axis=1))


@pytest.mark.parametrize("fun", [
    lambda s, c, p: sum(s[k] for k in s.keys()) * c.a,  # the whole namespace
    lambda s, c, p: (s.h if "h" in s else s.V) * c.a,
    lambda s, c, p: np.ones_like(vars(s)["h"]) * c.a,
    lambda s, c, p: s.h * c.a if type(s) is Namespace else c.b,  # another value on the probe
    lambda s, c, p: s.h * c.a if type(s) is Namespace else s.q,  # fails on the probe
])
def test_a_function_that_reads_a_namespace_as_a_whole_is_differentiated_in_everything(fun):
    spec = flight().freeze()
    ev = FunctionEvaluator(spec, dict(spec.parameters))
    X, U = random_points(spec, 5, seed=9)
    np.testing.assert_array_equal(ev.read_variables(fun, X, U), np.arange(5))
    g, Gz = ev.pointwise_gradient(fun, X, U)
    g_all, G_all = _all_directions(ev, fun, X, U)
    assert np.array_equal(g, g_all) and np.array_equal(Gz, G_all)


def test_an_unknown_name_still_raises_the_namespace_error():
    spec = flight().freeze()
    ev = FunctionEvaluator(spec, dict(spec.parameters))
    X, U = random_points(spec, 3, seed=10)
    with pytest.raises(AttributeError, match="no variable named 'q'"):
        ev.pointwise_gradient(lambda s, c, p: s.q * c.a, X, U)


def test_a_variable_read_only_on_other_data_gets_its_derivative():
    """A branch on the data can make a function read a variable the first evaluation did
    not: that evaluation is done again in every direction, and so are the later ones."""
    spec = flight().freeze()
    ev = FunctionEvaluator(spec, dict(spec.parameters))
    X, U = random_points(spec, 4, seed=11)  # h in (5, 45)

    def fun(s, c, p):
        return 2.0 * s.h if np.all(s.h.real < 46.0) else 2.0 * s.h + 3.0 * s.V

    g, Gz = ev.pointwise_gradient(fun, X, U)
    np.testing.assert_array_equal(ev.read_variables(fun, X, U), [0])
    np.testing.assert_array_equal(Gz[:, 0], 2.0)
    np.testing.assert_array_equal(Gz[:, 1], 0.0)
    X2 = X.copy()
    X2[0, 0] = 48.0
    g2, G2 = ev.pointwise_gradient(fun, X2, U)
    np.testing.assert_array_equal(G2[:, 1], 3.0)  # the derivative in V, read this time
    np.testing.assert_array_equal(ev.read_variables(fun, X2, U), np.arange(5))
    np.testing.assert_allclose(g2, 2.0 * X2[0] + 3.0 * X2[1], rtol=1e-15)
