"""FOH discretization (scvx_reentry.transcription.discretize) against exact references.

Reference for a linear time-invariant (LTI) system: the first-order-hold discretization
by the matrix exponential of an augmented matrix (Van Loan 1978, "Computing integrals
involving the matrix exponential", IEEE TAC 23(3); Franklin, Powell & Workman, "Digital
Control of Dynamic Systems", 3rd ed., Sec. 6.3.2). With ``u(s) = u_k + (u_{k+1}-u_k) s/dt``
on an interval of physical length ``dt``, the augmented autonomous system
``[x; u; w]' = [[A, B, 0], [0, 0, I], [0, 0, 0]] [x; u; w]`` (``w`` the control slope)
gives ``expm(M dt) = [[Phi, G1, G2], ...]`` and

    x(dt) = Phi x_k + G1 u_k + G2 (u_{k+1} - u_k)/dt
    =>  A_d = Phi,   Bm = G1 - G2/dt,   Bp = G2/dt.
"""

from __future__ import annotations


import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

import scvx_reentry as sr
from scvx_reentry.transcription import FunctionEvaluator, discretize, propagate

# --- an LTI system: a damped oscillator (x1, x2) driven by u1, coupled to a first-order
# lag x3 driven by u2, so that the 3x3 A is not block-diagonal (n = 3, m = 2) ---------
A_LTI = np.array([[0.0, 1.0, 0.0],
                  [-4.0, -0.5, 0.3],
                  [0.2, 0.0, -1.5]])
B_LTI = np.array([[0.0, 0.0],
                  [1.0, 0.0],
                  [0.5, 2.0]])
TF = 2.0
# non-uniform grid: every interval has its own length (checks the per-interval dtau)
TAU = np.concatenate([[0.0], np.cumsum(np.linspace(1.0, 2.0, 12))])
TAU /= TAU[-1]
SUBSTEPS = 50


def lti_model(tf_fixed: bool = True) -> sr.Model:
    m = sr.Model("lti")
    for name in ("x1", "x2", "x3"):
        m.state(name, scale=1.0)
    m.control("u1", scale=1.0)
    m.control("u2", scale=1.0)
    if tf_fixed:
        m.final_time(fixed=TF)
    else:
        m.final_time(bounds=(0.5, 5.0), guess=TF)

    def f(s, c, p):
        x = (s.x1, s.x2, s.x3)
        u = (c.u1, c.u2)
        out = {}
        for i, name in enumerate(("x1", "x2", "x3")):
            out[name] = (sum(A_LTI[i, j] * x[j] for j in range(3))
                         + sum(B_LTI[i, j] * u[j] for j in range(2)))
        return out

    m.dynamics(f)
    m.minimize(m.tf)
    return m


def reference_point(N: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(N, 3))
    U = rng.normal(size=(N, 2))
    return X, U


def van_loan_foh(dt: float):
    """(A_d, Bm, Bp) of the FOH discretization over an interval of length dt."""
    n, m = B_LTI.shape
    E = expm(augmented_matrix() * dt)
    Phi, G1, G2 = E[:n, :n], E[:n, n:n + m], E[:n, n + m:]
    return Phi, G1 - G2 / dt, G2 / dt


def exact_flow(x0, u0, u1, dt):
    Phi, Bm, Bp = van_loan_foh(dt)
    return Phi @ x0 + Bm @ u0 + Bp @ u1


def augmented_matrix() -> np.ndarray:
    n, m = B_LTI.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A_LTI
    M[:n, n:n + m] = B_LTI
    M[n:n + m, n + m:] = np.eye(m)
    return M


def rk4_foh(dt: float):
    """(A_d, Bm, Bp) that RK4 with SUBSTEPS steps gives, in exact arithmetic."""
    n, m = B_LTI.shape
    hM = augmented_matrix() * dt / SUBSTEPS
    T4 = np.eye(hM.shape[0])
    term = np.eye(hM.shape[0])
    for j in range(1, 5):
        term = term @ hM / j
        T4 = T4 + term
    E = np.linalg.matrix_power(T4, SUBSTEPS)
    return E[:n, :n], E[:n, n:n + m] - E[:n, n + m:] / dt, E[:n, n + m:] / dt


def rk4_error() -> float:
    """The exact RK4 error of the FOH quantities for this system and grid.

    The FOH control is linear in time, so RK4 on the non-autonomous x-equation is RK4 on
    the autonomous augmented system z' = M z, which advances each substep of length h by
    the degree-4 Taylor polynomial T4(hM) of expm(hM). The RK4 discretization of one
    interval is therefore exactly T4(hM)^substeps; its distance to expm(M dt) is the
    truncation error. A priori, per substep ||expm(hM) - T4(hM)|| <= (h||M||)^5/5!
    exp(h||M||), so the global error is at most substeps (h||M||)^5/5! exp(h||M||)
    exp(dt||M||) = 2.4e-9 here (dt <= 0.222 s, h <= 4.4e-3, ||M||_2 = 4.17), and Bm, Bp
    (which divide G2 by dt >= 0.111 s) up to ~10x that. The bound is far from tight: the
    exact value computed below is 2.1e-11, and it is what justifies a 1e-10 tolerance.
    Returned: the largest error of the entries of A_d, Bm, Bp over the intervals.
    """
    worst = 0.0
    for dtau in np.diff(TAU):
        dt = TF * dtau
        for a, b in zip(rk4_foh(dt), van_loan_foh(dt)):
            worst = max(worst, float(np.max(np.abs(a - b))))
    return worst


@pytest.fixture(scope="module")
def lti():
    spec = lti_model().freeze()
    ev = FunctionEvaluator(spec, dict(spec.parameters))
    X, U = reference_point(TAU.size)
    disc = discretize(ev, TAU, X, U, TF, SUBSTEPS)
    return spec, ev, X, U, disc


def test_foh_matrices_equal_matrix_exponential(lti):
    # the 1e-10 tolerance is justified by the RK4 truncation error of this grid
    assert rk4_error() < 0.5e-10
    _, _, _, _, disc = lti
    K = TAU.size - 1
    assert disc.A.shape == (K, 3, 3)
    assert disc.Bm.shape == (K, 3, 2) and disc.Bp.shape == (K, 3, 2)
    for k, dtau in enumerate(np.diff(TAU)):
        Phi, Bm, Bp = van_loan_foh(TF * dtau)
        np.testing.assert_allclose(disc.A[k], Phi, rtol=0, atol=1e-10)
        np.testing.assert_allclose(disc.Bm[k], Bm, rtol=0, atol=1e-10)
        np.testing.assert_allclose(disc.Bp[k], Bp, rtol=0, atol=1e-10)


def test_foh_matrices_equal_rk4_polynomial_to_round_off(lti):
    # the implementation is exactly RK4: it equals T4(hM)^substeps to round-off
    _, _, _, _, disc = lti
    for k, dtau in enumerate(np.diff(TAU)):
        Ad, Bm, Bp = rk4_foh(TF * dtau)
        np.testing.assert_allclose(disc.A[k], Ad, rtol=0, atol=1e-13)
        np.testing.assert_allclose(disc.Bm[k], Bm, rtol=0, atol=1e-13)
        np.testing.assert_allclose(disc.Bp[k], Bp, rtol=0, atol=1e-13)


def test_foh_matrices_are_not_zero_order_hold(lti):
    # guard: Bm and Bp differ from the zero-order-hold split, so the test above would
    # catch a FOH/ZOH mix-up (both Bm + Bp equal the ZOH input matrix).
    _, _, _, _, disc = lti
    dt = TF * (TAU[1] - TAU[0])
    Phi, Bm, Bp = van_loan_foh(dt)
    zoh = np.linalg.solve(A_LTI, (Phi - np.eye(3))) @ B_LTI
    np.testing.assert_allclose(disc.Bm[0] + disc.Bp[0], zoh, atol=1e-10)
    assert np.max(np.abs(disc.Bm[0] - disc.Bp[0])) > 1e-3


def test_sensitivity_to_final_time_matches_finite_difference_of_exact_flow():
    # free final time so that t_f is a variable (S_k is computed either way)
    spec = lti_model(tf_fixed=False).freeze()
    ev = FunctionEvaluator(spec, dict(spec.parameters))
    X, U = reference_point(TAU.size, seed=1)
    disc = discretize(ev, TAU, X, U, TF, SUBSTEPS)
    # central difference of the exact (matrix-exponential) flow in t_f; truncation
    # error h^2/6 |x'''| ~ 1e-11 and round-off eps/h ~ 1e-11 for h = 1e-5
    h = 1e-5
    for k, dtau in enumerate(np.diff(TAU)):
        xp = exact_flow(X[k], U[k], U[k + 1], (TF + h) * dtau)
        xm = exact_flow(X[k], U[k], U[k + 1], (TF - h) * dtau)
        fd = (xp - xm) / (2 * h)
        np.testing.assert_allclose(disc.S[k], fd, rtol=1e-7, atol=1e-8)
    assert np.max(np.abs(disc.S)) > 1e-2  # the check above is not vacuous


def test_affine_term_reproduces_propagation_at_reference(lti):
    _, ev, X, U, disc = lti
    model = (np.einsum("kij,kj->ki", disc.A, X[:-1]) + np.einsum("kij,kj->ki", disc.Bm, U[:-1])
             + np.einsum("kij,kj->ki", disc.Bp, U[1:]) + disc.S * TF + disc.c)
    np.testing.assert_allclose(model, disc.x_prop, rtol=0, atol=1e-13)
    # x_prop is the exact flow of each interval (to the RK4 error)
    for k, dtau in enumerate(np.diff(TAU)):
        np.testing.assert_allclose(disc.x_prop[k], exact_flow(X[k], U[k], U[k + 1], TF * dtau),
                                   atol=1e-10)


def test_affine_model_is_exact_away_from_reference_for_lti(lti):
    # for an LTI system without drift the flow is linear in (x_k, u_k, u_{k+1}) at fixed
    # t_f, so c_k = -S_k t_f and the affine model equals the propagation of ANY point
    _, ev, X, U, disc = lti
    np.testing.assert_allclose(disc.c, -disc.S * TF, atol=1e-12)
    X2, U2 = reference_point(TAU.size, seed=7)
    model = (np.einsum("kij,kj->ki", disc.A, X2[:-1]) + np.einsum("kij,kj->ki", disc.Bm, U2[:-1])
             + np.einsum("kij,kj->ki", disc.Bp, U2[1:]) + disc.S * TF + disc.c)
    np.testing.assert_allclose(model, propagate(ev, TAU, X2, U2, TF, SUBSTEPS), atol=1e-12)


# --- nonlinear defect -----------------------------------------------------------------
def pendulum_cart_model() -> sr.Model:
    m = sr.Model("nonlinear")
    m.state("a", bounds=(-3, 3))
    m.state("w", bounds=(-5, 5))
    m.state("r", bounds=(0.5, 3))
    m.control("T", bounds=(-2, 2))
    m.final_time(fixed=1.7)
    m.parameter("g", 9.81)
    m.dynamics(lambda s, c, p: {"a": s.w,
                                "w": -p.g / s.r * np.sin(s.a) + c.T * np.cos(s.a),
                                "r": 0.3 * np.sqrt(s.r) * np.exp(-s.w ** 2 / 10) + 0.1 * c.T})
    m.minimize(m.tf)
    return m


def pendulum_point(N: int, seed: int):
    """The nonlinear model's evaluator and a random reference ``(X (N, 3), U (N, 1))``."""
    spec = pendulum_cart_model().freeze()
    ev = FunctionEvaluator(spec, dict(spec.parameters))
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.uniform(-1, 1, N), rng.uniform(-1, 1, N), rng.uniform(1, 2, N)])
    U = rng.uniform(-1, 1, (N, 1))
    return ev, X, U


def test_nonlinear_defect_is_propagation_minus_next_node():
    N = 9
    tau = np.linspace(0.0, 1.0, N)
    ev, X, U = pendulum_point(N, 3)
    tf = 1.7
    disc = discretize(ev, tau, X, U, tf, 40)
    np.testing.assert_array_equal(disc.defect, disc.x_prop - X[1:])
    # the state part of the augmented RK4 is the plain propagation
    np.testing.assert_allclose(disc.x_prop, propagate(ev, tau, X, U, tf, 40), rtol=0, atol=1e-13)
    # and the propagation is the flow: compare with an independent adaptive integrator
    for k in range(N - 1):
        t0, t1 = tf * tau[k], tf * tau[k + 1]

        def rhs(t, x, k=k, t0=t0, t1=t1):
            lam = (t - t0) / (t1 - t0)
            u = (1 - lam) * U[k] + lam * U[k + 1]
            return ev.dynamics(x[:, None], u[:, None])[:, 0]

        r = solve_ivp(rhs, (t0, t1), X[k], method="DOP853", rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(disc.x_prop[k], r.y[:, -1], atol=1e-9)
        np.testing.assert_allclose(disc.defect[k], r.y[:, -1] - X[k + 1], atol=1e-9)
    assert np.max(np.abs(disc.defect)) > 1e-2  # a random reference is far from dynamic


def test_nonlinear_jacobians_match_finite_difference_of_propagation():
    # A_k, Bm_k, Bp_k, S_k are the derivatives of the (RK4) flow map of each interval
    N = 5
    tau = np.linspace(0.0, 1.0, N)
    ev, X, U = pendulum_point(N, 4)
    tf, sub = 1.7, 20
    disc = discretize(ev, tau, X, U, tf, sub)
    h = 1e-6
    for j in range(3):
        Xp, Xm = X.copy(), X.copy()
        Xp[:, j] += h
        Xm[:, j] -= h
        fd = (propagate(ev, tau, Xp, U, tf, sub) - propagate(ev, tau, Xm, U, tf, sub)) / (2 * h)
        np.testing.assert_allclose(disc.A[:, :, j], fd, atol=1e-7)
    # perturb one node control at a time: u_j enters interval j (Bm) and j-1 (Bp)
    for j in range(N):
        Up, Um = U.copy(), U.copy()
        Up[j] += h
        Um[j] -= h
        fd = (propagate(ev, tau, X, Up, tf, sub) - propagate(ev, tau, X, Um, tf, sub)) / (2 * h)
        if j < N - 1:
            np.testing.assert_allclose(disc.Bm[j, :, 0], fd[j], atol=1e-7)
        if j > 0:
            np.testing.assert_allclose(disc.Bp[j - 1, :, 0], fd[j - 1], atol=1e-7)
    fd = (propagate(ev, tau, X, U, tf + h, sub) - propagate(ev, tau, X, U, tf - h, sub)) / (2 * h)
    np.testing.assert_allclose(disc.S, fd, atol=1e-7)


# --- the stage-batched computation against the augmented RK4 it stands for ----------------
def augmented_rk4(ev, tau, X, U, tf, substeps, interior):
    """The variational equations integrated stage by stage: RK4 of ``y = [x | Psi]`` with
    ``Psi = [Phi, Gm, Gp, s]`` (the discretize module docstring), the direct form of what
    ``discretize`` computes from the stage Jacobians. Returns ``(y_end, [y at interior])``."""
    N, n = X.shape
    m = U.shape[1]
    K, d = N - 1, n + 2 * m + 1
    U0, U1 = U[:-1], U[1:]
    y = np.zeros((K, n, 1 + d))
    y[:, :, 0] = X[:-1]
    y[:, :, 1:1 + n] = np.eye(n)

    def rhs(frac, yy):
        u = (1.0 - frac) * U0 + frac * U1
        f, A, B = ev.dynamics_jacobian(yy[:, :, 0].T, u.T)
        dy = np.empty_like(yy)
        dy[:, :, 0] = tf * f.T
        dy[:, :, 1:] = tf * (A @ yy[:, :, 1:])
        dy[:, :, 1 + n:1 + n + m] += (1.0 - frac) * tf * B
        dy[:, :, 1 + n + m:1 + n + 2 * m] += frac * tf * B
        dy[:, :, -1] += f.T
        return dy

    h = (np.diff(tau) / substeps)[:, None, None]
    saved = []
    for j in range(substeps):
        if j in interior:
            saved.append(y)
        f0 = j / substeps
        k1 = rhs(f0, y)
        k2 = rhs(f0 + 0.5 / substeps, y + 0.5 * h * k1)
        k3 = rhs(f0 + 0.5 / substeps, y + 0.5 * h * k2)
        k4 = rhs(f0 + 1.0 / substeps, y + h * k3)
        y = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y, saved


@pytest.mark.parametrize("substeps, interior", [(8, [1, 2, 3, 4, 5, 6, 7]), (5, [2, 4]), (3, [])])
def test_stage_batched_discretization_equals_augmented_rk4(substeps, interior):
    N = 11
    tau = np.sort(np.concatenate([[0.0, 1.0], np.random.default_rng(5).uniform(0, 1, N - 2)]))
    ev, X, U = pendulum_point(N, 6)
    tf = 1.7
    disc = discretize(ev, tau, X, U, tf, substeps, interior)
    y, saved = augmented_rk4(ev, tau, X, U, tf, substeps, interior)
    n, m = 3, 1
    # the same state RK4 (the stage times rounded differently: j/S + 0.5/S, (j + 0.5)/S)
    np.testing.assert_allclose(disc.x_prop, y[:, :, 0], rtol=1e-15, atol=1e-15)
    for got, want in ((disc.A, y[:, :, 1:1 + n]), (disc.Bm, y[:, :, 1 + n:1 + n + m]),
                      (disc.Bp, y[:, :, 1 + n + m:1 + n + 2 * m]), (disc.S, y[:, :, -1])):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * (1 + np.max(np.abs(want))))
    if interior:
        np.testing.assert_allclose(disc.y_interior, np.stack(saved, axis=1), rtol=0, atol=1e-13)
        np.testing.assert_array_equal(disc.fractions, np.array(interior) / substeps)
    else:
        assert disc.y_interior is None


def test_discretize_reuses_only_the_propagation_of_its_own_reference():
    from scvx_reentry.transcription.discretize import propagate_stages

    N = 7
    tau = np.linspace(0.0, 1.0, N)
    ev, X, U = pendulum_point(N, 8)
    fresh = discretize(ev, tau, X, U, 1.7, 6, [2, 4])
    own = discretize(ev, tau, X, U, 1.7, 6, [2, 4],
                     propagation=propagate_stages(ev, tau, X, U, 1.7, 6))
    for name in ("A", "Bm", "Bp", "S", "c", "x_prop", "y_interior"):
        np.testing.assert_array_equal(getattr(own, name), getattr(fresh, name))
    # a propagation of another reference (other U, other t_f, other substeps) is not used
    for other in (propagate_stages(ev, tau, X, U + 0.1, 1.7, 6),
                  propagate_stages(ev, tau, X, U, 1.8, 6),
                  propagate_stages(ev, tau, X, U, 1.7, 5)):
        d = discretize(ev, tau, X, U, 1.7, 6, [2, 4], propagation=other)
        np.testing.assert_array_equal(d.x_prop, fresh.x_prop)
        np.testing.assert_array_equal(d.A, fresh.A)
