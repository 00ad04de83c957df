"""The point kernel of the 3-DOF dynamics and the compiled RK4 propagation
(scvx_reentry.transcription.compiled, the optional ``fast`` extra).

References: the numpy dynamics ``point_mass_3dof`` (eqs. 6-11 of Rizvi et al. 2012, tested
in test_physics.py) and the numpy RK4 ``propagate_stages`` (tested against matrix
exponentials and solve_ivp in test_discretize.py).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np
import pytest

import scvx_reentry as sr
from scvx_reentry import physics, reentry
from scvx_reentry.errors import ModelError, ModelTypeError
from scvx_reentry.transcription import FunctionEvaluator
from scvx_reentry.transcription.discretize import discretize, propagate_stages


def _points(count: int, seed: int = 3):
    """States and controls spread over the seed study's flight envelope."""
    rng = np.random.default_rng(seed)
    R = physics.R_EARTH
    X = np.column_stack([R + rng.uniform(25e3, 85e3, count), rng.uniform(-0.2, 0.5, count),
                         rng.uniform(-0.3, 0.6, count), rng.uniform(800.0, 4200.0, count),
                         rng.uniform(-0.3, 0.1, count), rng.uniform(0.2, 2.5, count)])
    U = np.column_stack([rng.uniform(0.0, 0.7, count), rng.uniform(-1.4, 1.4, count)])
    return X, U


@pytest.mark.parametrize("name", ["WB", "WR"])
def test_point_kernel_equals_the_numpy_dynamics(name):
    veh = physics.vehicle(name)
    c = physics.point_mass_3dof_constants(veh)
    X, U = _points(200)
    ref = physics.point_mass_3dof(*X.T, *U.T, vehicle=veh)
    out = np.empty(6)
    for k in range(X.shape[0]):
        physics.point_mass_3dof_point(X[k], U[k], c, out)
        want = np.array([ref[s][k] for s in physics.STATE_NAMES])
        np.testing.assert_allclose(out, want, rtol=1e-13, atol=0.0)


def test_no_constants_for_a_model_the_kernel_does_not_hard_code():
    @dataclass(frozen=True)
    class TwoLayer:  # any other atmosphere: the numpy dynamics only
        def density(self, h):
            return 1.2 * np.exp(-h / 7000.0) + 1e-9

    veh = physics.vehicle("WB")
    assert physics.point_mass_3dof_constants(veh) is not None
    assert physics.point_mass_3dof_constants(veh, atmosphere=TwoLayer()) is None
    model = reentry.reentry_model(veh)
    assert model.freeze().dynamics_kernel is not None
    other = reentry.reentry_model(veh, atmosphere=TwoLayer())
    assert other.freeze().dynamics_kernel is None


def _one_state_model(kernel):
    m = sr.Model("decay")
    m.state("x", initial=1.0, scale=1.0)
    m.control("u", bounds=(-1.0, 1.0), scale=1.0)
    m.final_time(fixed=1.0)
    m.dynamics(lambda s, c, p: {"x": -s.x + c.u}, kernel=kernel)
    m.minimize(lagrange=lambda s, c, p: c.u**2)
    return m


def _decay(x, u, c, out):
    out[0] = -c[0] * x[0] + u[0]


def test_kernel_is_checked_against_the_dynamics_at_freeze():
    assert _one_state_model((_decay, [1.0])).freeze().dynamics_kernel[1][0] == 1.0
    with pytest.raises(ModelError, match=r"dynamics kernel: derivative of 'x'.*same dynamics"):
        _one_state_model((_decay, [2.0])).freeze()


@pytest.mark.parametrize("kernel", [_decay, (_decay,), ("not callable", [1.0]),
                                    (_decay, [[1.0]])])
def test_malformed_kernel_is_refused(kernel):
    with pytest.raises(ModelTypeError, match="dynamics kernel must be a pair"):
        _one_state_model(kernel)


def test_kernel_that_raises_is_named():
    def broken(x, u, c, out):
        out[0] = x[0] / c[5]  # no such constant

    with pytest.raises(ModelError, match="dynamics kernel raised IndexError"):
        _one_state_model((broken, [1.0])).freeze()


def test_without_numba_every_propagation_is_numpys(monkeypatch):
    from scvx_reentry.transcription import compiled

    monkeypatch.setitem(sys.modules, "numba", None)  # import numba now fails
    monkeypatch.setattr(compiled, "_COMPILED", {})
    assert not compiled.available()
    spec = reentry.reentry_model(physics.vehicle("WB")).freeze()
    ev = FunctionEvaluator(spec, {})
    assert ev.kernel_propagator is None
    X, U = _points(5)
    prop = propagate_stages(ev, np.linspace(0.0, 1.0, 5), X, U, 100.0, 2)
    assert np.all(np.isfinite(prop.x_prop))


numba = pytest.importorskip("numba", reason="the compiled propagation needs the fast extra")


@pytest.mark.parametrize("substeps", [1, 4, 8])
def test_compiled_propagation_equals_numpy(substeps):
    veh = physics.vehicle("WR")
    spec = reentry.reentry_model(veh).freeze()
    N = 40
    X, U = _points(N, seed=substeps)
    X[:, 0] = np.sort(X[:, 0])[::-1]
    tau = np.linspace(0.0, 1.0, N) ** 1.5  # intervals of 1-56 s
    fast = FunctionEvaluator(spec, {})
    slow = FunctionEvaluator(spec, {}, compiled=False)
    assert fast.kernel_propagator is not None and slow.kernel_propagator is None
    a = propagate_stages(fast, tau, X, U, 1500.0, substeps)
    b = propagate_stages(slow, tau, X, U, 1500.0, substeps)
    # rounding only (the transcendental functions come from other libraries), grown
    # through the stages from scattered states
    scale = 1.0 + np.abs(b.x_stage)
    assert np.max(np.abs(a.x_stage - b.x_stage) / scale) < 1e-12
    assert np.max(np.abs(a.x_prop - b.x_prop) / (1.0 + np.abs(b.x_prop))) < 1e-12
    assert a.x_stage.shape == b.x_stage.shape == (substeps, 4, N - 1, 6)


def test_compiled_propagation_keeps_the_kernels_derivatives_at_its_stage_points():
    # the compiled discretization reads them instead of calling the kernel again
    veh = physics.vehicle("WB")
    spec = reentry.reentry_model(veh).freeze()
    X, U = _points(12, seed=2)
    prop = propagate_stages(FunctionEvaluator(spec, {}), np.linspace(0.0, 1.0, 12), X, U,
                            900.0, 3)
    assert prop.f_stage.shape == prop.x_stage.shape == (3, 4, 11, 6)
    fun, c, _ = spec.dynamics_kernel
    out = np.empty(6)
    for j, i, k in [(0, 0, 0), (1, 2, 5), (2, 3, 10)]:
        fr = (j + (0.0, 0.5, 0.5, 1.0)[i]) / 3
        fun(prop.x_stage[j, i, k], (1.0 - fr) * U[k] + fr * U[k + 1], np.asarray(c), out)
        np.testing.assert_allclose(prop.f_stage[j, i, k], out, rtol=1e-14)
    # a numpy propagation has none: the compiled discretization propagates again
    slow = propagate_stages(FunctionEvaluator(spec, {}, compiled=False),
                            np.linspace(0.0, 1.0, 12), X, U, 900.0, 3)
    assert slow.f_stage is None
    a = discretize(FunctionEvaluator(spec, {}), np.linspace(0.0, 1.0, 12), X, U, 900.0, 3,
                   propagation=slow)
    b = discretize(FunctionEvaluator(spec, {}), np.linspace(0.0, 1.0, 12), X, U, 900.0, 3)
    assert np.array_equal(a.A, b.A) and np.array_equal(a.c, b.c)


def test_compiled_loops_refuse_arrays_of_other_sizes():
    from scvx_reentry.transcription import compiled

    prop = compiled.rk4_propagator(physics.point_mass_3dof_point,
                                   physics.point_mass_3dof_point_jacobian, n=6, m=2)
    c = np.asarray(reentry.reentry_model(physics.vehicle("WB")).freeze().dynamics_kernel[1])
    X, U = _points(5)
    tau = np.linspace(0.0, 1.0, 5)
    assert prop(X, U, tau, 100.0, 2, c)[0].shape == (4, 6)
    with pytest.raises(ValueError, match="n = 6 states and m = 2 controls called with "
                                         "arrays of 5 states and 2 controls"):
        prop(np.ascontiguousarray(X[:, :5]), U, tau, 100.0, 2, c)
    with pytest.raises(ValueError, match="arrays of 6 states and 1 controls"):
        prop(X, np.ascontiguousarray(U[:, :1]), tau, 100.0, 2, c)


def test_compiled_and_numpy_solves_agree():
    model = reentry.reentry_model(physics.vehicle("WB"), heat_rate_limit=1.5e6)
    guess = reentry.constant_control_guess(physics.vehicle("WB"))
    fast = sr.solve(model, nodes=40, guess=guess)
    slow = sr.solve(model, nodes=40, guess=guess, options=sr.Options(compiled_dynamics=False))
    assert fast.status is slow.status is sr.Status.CONVERGED
    # paths that differ by round-off stop anywhere within the gain the stopping test leaves,
    # tol_cost * max(1, |J|) scaled = 1e-7 rad here (objective scale 0.1 rad), 1e-6 of the
    # objective: 4e-7 apart with the old ground-track bounds, 1.1e-6 with the wide ones
    assert abs(fast.objective - slow.objective) <= 5e-6 * abs(slow.objective)


def test_kernel_numba_cannot_compile_is_named():
    def helper(v):  # a plain Python function: numba cannot type a call to it
        return -v

    def uncompilable(x, u, c, out):
        out[0] = helper(c[0] * x[0]) + u[0]

    spec = _one_state_model((uncompilable, [1.0])).freeze()
    ev = FunctionEvaluator(spec, {})
    X, U = np.ones((3, 1)), np.zeros((3, 1))
    with pytest.raises(ModelError, match="could not be compiled by numba"):
        propagate_stages(ev, np.linspace(0.0, 1.0, 3), X, U, 1.0, 2)


def test_compiled_discretization_equals_numpy():
    veh = physics.vehicle("WB")
    spec = reentry.reentry_model(veh).freeze()
    N = 30
    X, U = _points(N, seed=5)
    X[:, 0] = np.sort(X[:, 0])[::-1]
    tau = np.linspace(0.0, 1.0, N) ** 1.5
    fast = FunctionEvaluator(spec, {})
    slow = FunctionEvaluator(spec, {}, compiled=False)
    assert fast.kernel_discretizer is not None and slow.kernel_discretizer is None
    for interior in ([], [2, 4, 6]):
        a = discretize(fast, tau, X, U, 1200.0, 8, interior)
        b = discretize(slow, tau, X, U, 1200.0, 8, interior)
        for name in ("A", "Bm", "Bp", "S", "c", "x_prop", "defect"):
            x, y = getattr(a, name), getattr(b, name)
            assert np.max(np.abs(x - y)) <= 1e-13 * np.max(np.abs(y)), name
        if interior:
            assert a.y_interior.shape == b.y_interior.shape
            assert (np.max(np.abs(a.y_interior - b.y_interior))
                    <= 1e-13 * np.max(np.abs(b.y_interior)))


def test_point_jacobian_equals_the_numpy_jacobian():
    veh = physics.vehicle("WR")
    c = physics.point_mass_3dof_constants(veh)
    X, U = _points(100, seed=11)
    A_ref, B_ref = physics.point_mass_3dof_jacobian(*X.T, *U.T, vehicle=veh)
    A, B = np.empty((6, 6)), np.empty((6, 2))
    for k in range(X.shape[0]):
        physics.point_mass_3dof_point_jacobian(X[k], U[k], c, A, B)
        np.testing.assert_allclose(A, A_ref[:, :, k], rtol=1e-12, atol=0.0)
        np.testing.assert_allclose(B, B_ref[:, :, k], rtol=1e-12, atol=0.0)


def test_kernel_jacobian_is_checked_at_freeze():
    def wrong(x, u, c, A, B):
        A[0, 0], B[0, 0] = -2.0 * c[0], 1.0  # d(-x + u)/dx is -1

    def right(x, u, c, A, B):
        A[0, 0], B[0, 0] = -c[0], 1.0

    assert _one_state_model((_decay, [1.0], right)).freeze().dynamics_kernel[2] is right
    with pytest.raises(ModelError, match=r"dynamics kernel jacobian: A\[0, 0\]"):
        _one_state_model((_decay, [1.0], wrong)).freeze()


def test_importable_kernels_are_compiled_in_a_generated_cached_module(tmp_path, monkeypatch):
    from scvx_reentry.transcription import compiled

    monkeypatch.setenv("SCVX_REENTRY_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(compiled, "_COMPILED", {})
    assert compiled.rk4_propagator(physics.point_mass_3dof_point,
                                   physics.point_mass_3dof_point_jacobian, n=6, m=2) is not None
    (module,) = tmp_path.glob("scvx_reentry_kernels_*.py")
    text = module.read_text()
    # a file of that name with other content is replaced, not imported
    module.write_text("raise RuntimeError('not the generated module')\n")
    monkeypatch.setattr(compiled, "_COMPILED", {})
    assert compiled.rk4_propagator(physics.point_mass_3dof_point,
                                   physics.point_mass_3dof_point_jacobian, n=6, m=2) is not None
    assert module.read_text() == text
    assert "from scvx_reentry.physics.eom import point_mass_3dof_point as _point_fun" in text
    assert "cache=True" in text and "def _sensitivities" in text
    # a local kernel cannot be imported again: compiled in memory, nothing written
    def local(x, u, c, out):
        out[0] = -x[0]

    monkeypatch.setattr(compiled, "_COMPILED", {})
    assert compiled.rk4_propagator(local, n=1, m=1) is not None
    assert len(list(tmp_path.glob("scvx_reentry_kernels_*.py"))) == 1


def test_kernel_that_ignores_a_changed_parameter_is_refused():
    m = sr.Model("decay-rate")
    m.state("x", initial=1.0, scale=1.0)
    m.control("u", bounds=(-1.0, 1.0), scale=1.0)
    m.parameter("a", 1.0)
    m.final_time(fixed=1.0)
    m.dynamics(lambda s, c, p: {"x": -p.a * s.x + c.u}, kernel=(_decay, [1.0]))
    m.minimize(lagrange=lambda s, c, p: c.u**2)
    assert "point kernel" in m.summary()
    assert sr.solve(m, nodes=11).status is sr.Status.CONVERGED  # the declared a = 1
    with pytest.raises(ModelError, match=r"with the parameters \{'a': 2.0\}"):
        sr.solve(m, nodes=11, parameters={"a": 2.0})
    slow = sr.solve(m, nodes=11, parameters={"a": 2.0},
                    options=sr.Options(compiled_dynamics=False))
    assert slow.status is sr.Status.CONVERGED


def test_heat_limit_overrides_keep_the_reentry_kernel():
    # the heat-rate limit is a parameter of the path constraint, not of the dynamics
    veh = physics.vehicle("WB")
    spec = reentry.reentry_model(veh, heat_rate_limit=1.5e6).freeze()
    ev = FunctionEvaluator(spec, spec.merged_parameters({"qdot_max": 1.0e6}))
    assert ev.kernel_propagator is not None
