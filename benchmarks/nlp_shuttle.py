"""NLP peer for the Space Shuttle's maximum-crossrange reentry (Betts 2010): CasADi + IPOPT.

The transcription of tests/reference/nlp_reference.py (separated Hermite-Simpson on ``n``
uniform intervals, free final time on a normalized grid, controls piecewise linear in
time: the midpoint control is the mean of the node controls; benchmarks/
hermite_simpson.py), applied to Betts's problem
written here in his own English units from his statement (J. T. Betts, *Practical
Methods for Optimal Control and Estimation Using Nonlinear Programming*, 2nd ed., SIAM
2010, p. 248):

    h' = v sin(gamma)
    phi' = v cos(gamma) sin(psi) / (r cos(theta))              (longitude)
    theta' = v cos(gamma) cos(psi) / r                         (latitude)
    v' = -D / m - g sin(gamma)
    gamma' = L cos(beta) / (m v) + cos(gamma) (v / r - g / v)
    psi' = L sin(beta) / (m v cos(gamma)) + v cos(gamma) sin(psi) sin(theta) / (r cos(theta))

with r = R_e + h, g = mu / r^2, rho = rho0 exp(-h / h_r), L, D = C_L, C_D rho v^2 S / 2,
maximize theta(t_f), and optionally q = q_a q_r <= q_max at the nodes and midpoints. It
does NOT import ``scvx_reentry`` (whose model, problems/shuttle, converts the same data to
SI), so it also checks that conversion. Only this module and the other peers import
casadi, the optional ``bench`` extra.

    from nlp_shuttle import solve_case
    res = solve_case(heat_limit=70.0, n_intervals=99, guess=(t, X (6, m), U (2, m), T))
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

import casadi as ca

sys.path.insert(0, str(Path(__file__).resolve().parent))

from hermite_simpson import HSLayout, ipopt_options  # noqa: E402

DEG = math.pi / 180.0
R_E, MU = 20902900.0, 0.14076539e17  # ft, ft^3/s^2
RHO0, H_R = 0.002378, 23800.0  # slug/ft^3, ft
S_REF, MASS = 2690.0, 203000.0 / 32.174  # ft^2, slug
A0, A1 = -0.20704, 0.029244
B0, B1, B2 = 0.07854, -0.61592e-2, 0.621408e-3
C0, C1, C2, C3 = 1.0672181, -0.19213774e-1, 0.21286289e-3, -0.10117249e-5
X0 = (260000.0, 0.0, 0.0, 25600.0, -1.0 * DEG, 90.0 * DEG)  # h, phi, theta, v, gamma, psi
HF, VF, GF = 80000.0, 2500.0, -5.0 * DEG
LBZ = np.array([0.0, -2 * math.pi, -89 * DEG, 1.0, -89 * DEG, -math.pi])
UBZ = np.array([300000.0, 2 * math.pi, 89 * DEG, 40000.0, 89 * DEG, 2 * math.pi])
LBU, UBU = np.array([-90 * DEG, -89 * DEG]), np.array([90 * DEG, 1 * DEG])
TF_MIN, TF_MAX = 500.0, 4000.0
SC = np.array([1e5, 1.0, 1.0, 1e4, 1.0, 1.0])  # the NLP's states are the physical ones / SC


def rhs(x, u, lib=np):
    """Betts's equations of motion (English units, angles in rad)."""
    h, _phi, theta, v, gamma, psi = x
    alpha, beta = u
    a = alpha / DEG
    r = R_E + h
    g = MU / r**2
    rho = RHO0 * lib.exp(-h / H_R)
    qs = 0.5 * rho * v**2 * S_REF
    L, D = (A0 + A1 * a) * qs, (B0 + B1 * a + B2 * a**2) * qs
    return [v * lib.sin(gamma),
            v * lib.cos(gamma) * lib.sin(psi) / (r * lib.cos(theta)),
            v * lib.cos(gamma) * lib.cos(psi) / r,
            -D / MASS - g * lib.sin(gamma),
            L * lib.cos(beta) / (MASS * v) + lib.cos(gamma) * (v / r - g / v),
            L * lib.sin(beta) / (MASS * v * lib.cos(gamma))
            + v * lib.cos(gamma) * lib.sin(psi) * lib.sin(theta) / (r * lib.cos(theta))]


def heat_rate(x, u, lib=np):
    """Leading-edge heat rate (BTU/ft^2/s)."""
    a = u[0] / DEG
    rho = RHO0 * lib.exp(-x[0] / H_R)
    return (C0 + C1 * a + C2 * a**2 + C3 * a**3) * 17700.0 * lib.sqrt(rho) * (1e-4 * x[3]) ** 3.07


class _HS:
    def __init__(self, n: int, heat_limit: float | None):
        self.n = N = n
        self.lay = lay = HSLayout(n, SC, 2, rhs)
        g, lbg, ubg = [lay.defects()], [np.zeros(12 * N)], [np.zeros(12 * N)]
        if heat_limit is not None:  # at the nodes and the midpoints
            z, u = ca.SX.sym("z", 6), ca.SX.sym("u", 2)
            Q = ca.Function("Q", [z, u], [heat_rate([SC[i] * z[i] for i in range(6)],
                                                    [u[0], u[1]], ca)])
            g += [ca.vec(Q.map(N + 1)(lay.Z, lay.U)) / heat_limit,
                  ca.vec(Q.map(N)(lay.Zm, lay.Um)) / heat_limit]
            lbg += [np.full(2 * N + 1, -np.inf)]
            ubg += [np.ones(2 * N + 1)]
        self.g = ca.vertcat(*g)
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        self.lbx, self.ubx = lay.bounds(LBZ, UBZ, LBU, UBU, (TF_MIN, TF_MAX), X0,
                                        {0: HF, 3: VF, 4: GF})
        theta_f = lay.Z[2, N]
        self.nlp = {"x": lay.w, "f": -theta_f / 0.5, "g": self.g}  # max theta, scaled as scvx's

    def pack(self, t, X, U, T):
        return self.lay.pack(t, X, U, T, self.lbx, self.ubx)

    def unpack(self, w):
        """The nodes: ``(t (n+1,), X (6, n+1), U (2, n+1), T)``."""
        t, X, U, T = self.lay.nodes_and_midpoints(w)
        return t[0::2], X[:, 0::2], U[:, 0::2], T


def solve_case(heat_limit: float | None = None, n_intervals: int = 99, guess=None,
               tol: float = 1e-8, print_level: int = 0) -> dict:
    """Solve on ``n_intervals`` uniform intervals from ``guess = (t, X (6, m), U (2, m), T)``
    (English units, the state order of :func:`rhs`). Returns status, iterations, the
    time in IPOPT (``ipopt_s``) and in all (``solve_time_s``, with the CasADi graph and the
    ``nlpsol`` object), the final latitude (deg) and time (s), the largest constraint
    violation and the node trajectory ``raw = (t, X, U, T)``."""
    t_start = time.perf_counter()
    prob = _HS(n_intervals, heat_limit)
    w0 = prob.pack(*guess)
    S = ca.nlpsol("S", "ipopt", prob.nlp, ipopt_options(tol, print_level))
    t0 = time.perf_counter()
    sol = S(x0=w0, lbx=prob.lbx, ubx=prob.ubx, lbg=prob.lbg, ubg=prob.ubg)
    t_ipopt = time.perf_counter() - t0
    st = S.stats()
    w = np.asarray(sol["x"]).ravel()
    gval = np.asarray(sol["g"]).ravel()
    viol = np.maximum(np.maximum(prob.lbg - gval, gval - prob.ubg), 0.0)
    raw = prob.unpack(w)
    return {"status": st["return_status"], "success": bool(st["success"]),
            "iter": int(st["iter_count"]), "ipopt_s": t_ipopt,
            "solve_time_s": time.perf_counter() - t_start,
            "latitude_deg": float(raw[1][2, -1]) / DEG, "T_s": raw[3],
            "max_violation": float(viol.max()) if viol.size else 0.0, "raw": raw}
