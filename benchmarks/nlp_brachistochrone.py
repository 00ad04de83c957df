"""NLP peer for the brachistochrone of docs/quickstart.md: CasADi + IPOPT.

The same transcription as tests/reference/nlp_reference.py (separated Hermite-Simpson on
``n`` uniform intervals, free final time on a normalized grid, controls piecewise linear
in time: the midpoint control is the mean of the node controls), applied to

    x' = v sin(theta),  y' = -v cos(theta),  v' = g cos(theta),   min t_f
    (x, y, v)(0) = (0, 0, 0),  (x, y)(t_f) = (10, -5) m,  theta in [0, pi],  t_f in [0.1, 10] s

with the bounds of the quickstart model. It does NOT import ``scvx_reentry``. Only this
module (and the seed-study peer) imports casadi, the optional ``bench`` extra.

    from nlp_brachistochrone import solve_case, reintegrate
    res = solve_case(n_intervals=99, guess=(t, X (3, m), U (1, m), T))
    chk = reintegrate(res["raw"])
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import solve_ivp

import casadi as ca

G = 9.81
X0 = (0.0, 0.0, 0.0)
XF, YF = 10.0, -5.0
LBZ = np.array([0.0, -20.0, 0.0])
UBZ = np.array([20.0, 0.0, 30.0])
TH_MIN, TH_MAX = 0.0, math.pi
TF_MIN, TF_MAX = 0.1, 10.0
SC = 10.0  # the states enter the NLP divided by 10 (the quickstart model's scale)


def _rhs(x, th, lib=np):
    return [x[2] * lib.sin(th), -x[2] * lib.cos(th), G * lib.cos(th)]


class _HS:
    def __init__(self, n: int):
        self.n = N = n
        z, u = ca.SX.sym("z", 3), ca.SX.sym("u", 1)
        f = _rhs([SC * z[0], SC * z[1], SC * z[2]], u[0], ca)
        F = ca.Function("F", [z, u], [ca.vertcat(*f) / SC])
        nZ, nZm, nU = 3 * (N + 1), 3 * N, N + 1
        self.nw = nw = nZ + nZm + nU + 1
        w = ca.SX.sym("w", nw)
        Z = ca.reshape(w[:nZ], 3, N + 1)
        Zm = ca.reshape(w[nZ:nZ + nZm], 3, N)
        U = ca.reshape(w[nZ + nZm:nZ + nZm + nU], 1, N + 1)
        Um = 0.5 * (U[:, :-1] + U[:, 1:])
        tf = w[nw - 1]
        Fk = F.map(N + 1)(Z, U)
        Fc = F.map(N)(Zm, Um)
        h = tf / N
        d_mid = Zm - 0.5 * (Z[:, :-1] + Z[:, 1:]) - h / 8 * (Fk[:, :-1] - Fk[:, 1:])
        d_simp = Z[:, 1:] - Z[:, :-1] - h / 6 * (Fk[:, :-1] + 4 * Fc + Fk[:, 1:])
        g = ca.vertcat(ca.vec(d_mid), ca.vec(d_simp))
        self.ng = int(g.numel())
        self.sl = dict(Z=(0, nZ), Zm=(nZ, nZ + nZm), U=(nZ + nZm, nZ + nZm + nU))
        lbx, ubx = np.full(nw, -np.inf), np.full(nw, np.inf)
        lZ = np.tile((LBZ / SC)[:, None], (1, N + 1))
        uZ = np.tile((UBZ / SC)[:, None], (1, N + 1))
        lZ[:, 0] = uZ[:, 0] = np.array(X0) / SC
        lZ[0, -1] = uZ[0, -1] = XF / SC
        lZ[1, -1] = uZ[1, -1] = YF / SC
        self._put(lbx, "Z", lZ); self._put(ubx, "Z", uZ)
        self._put(lbx, "Zm", np.tile((LBZ / SC)[:, None], (1, N)))
        self._put(ubx, "Zm", np.tile((UBZ / SC)[:, None], (1, N)))
        self._put(lbx, "U", np.full((1, N + 1), TH_MIN)); self._put(ubx, "U", np.full((1, N + 1), TH_MAX))
        lbx[-1], ubx[-1] = TF_MIN, TF_MAX
        self.lbx, self.ubx = lbx, ubx
        self.nlp = {"x": w, "f": tf, "g": g}

    def _put(self, vec, name, mat):
        a, b = self.sl[name]
        vec[a:b] = np.asarray(mat, float).reshape(-1, order="F")

    def _get(self, vec, name, rows):
        a, b = self.sl[name]
        return np.asarray(vec[a:b]).reshape(rows, -1, order="F")

    def pack(self, t, X, U, T):
        N = self.n
        tn = np.linspace(0.0, 1.0, 2 * N + 1)
        src = np.asarray(t, float) / t[-1]
        Xi = np.vstack([np.interp(tn, src, X[i]) for i in range(3)]) / SC
        Ui = np.interp(tn, src, U[0])[None, :]
        w = np.zeros(self.nw)
        self._put(w, "Z", Xi[:, 0::2]); self._put(w, "Zm", Xi[:, 1::2]); self._put(w, "U", Ui[:, 0::2])
        w[-1] = T
        return np.clip(w, self.lbx, self.ubx)

    def unpack(self, w):
        N = self.n
        Z, Zm, U = self._get(w, "Z", 3), self._get(w, "Zm", 3), self._get(w, "U", 1)
        Xall = np.empty((3, 2 * N + 1)); Uall = np.empty((1, 2 * N + 1))
        Xall[:, 0::2], Xall[:, 1::2] = SC * Z, SC * Zm
        Uall[:, 0::2], Uall[:, 1::2] = U, 0.5 * (U[:, :-1] + U[:, 1:])
        T = float(w[-1])
        return np.linspace(0.0, T, 2 * N + 1), Xall, Uall, T


def default_guess(n_pts=201):
    """Straight line between the boundary points, v linear to 15 m/s, theta = pi/2, t_f = 2 s."""
    t = np.linspace(0.0, 2.0, n_pts)
    s = t / t[-1]
    X = np.vstack([XF * s, YF * s, 15.0 * s])
    return t, X, np.full((1, n_pts), 0.5 * math.pi), 2.0


def solve_case(n_intervals: int = 100, guess=None, tol: float = 1e-8, print_level: int = 0):
    """Solve on ``n_intervals`` uniform intervals. ``guess``: ``(t, X (3, m), U (1, m), T)``
    samples (physical units) over [0, T], e.g. the scvx_reentry default guess."""
    t_start = time.perf_counter()
    prob = _HS(n_intervals)
    w0 = prob.pack(*(guess if guess is not None else default_guess()))
    opts = {"ipopt.tol": tol, "ipopt.constr_viol_tol": 1e-9, "ipopt.acceptable_tol": 1e-6,
            "ipopt.acceptable_iter": 15, "ipopt.max_iter": 3000, "ipopt.print_level": print_level,
            "ipopt.mu_strategy": "adaptive", "ipopt.linear_solver": "mumps",
            "print_time": False, "ipopt.sb": "yes"}
    S = ca.nlpsol("S", "ipopt", prob.nlp, opts)
    t0 = time.perf_counter()
    sol = S(x0=w0, lbx=prob.lbx, ubx=prob.ubx, lbg=np.zeros(prob.ng), ubg=np.zeros(prob.ng))
    t_ipopt = time.perf_counter() - t0
    st = S.stats()
    w = np.asarray(sol["x"]).ravel()
    gval = np.asarray(sol["g"]).ravel()
    raw = prob.unpack(w)
    return {"status": st["return_status"], "success": bool(st["success"]),
            "iter": int(st["iter_count"]), "ipopt_s": t_ipopt,
            "solve_time_s": time.perf_counter() - t_start, "T_s": raw[3],
            "max_defect": float(np.max(np.abs(gval))) if gval.size else 0.0, "raw": raw}


def reintegrate(raw):
    """Integrate from the initial state under the NLP control law (piecewise linear between
    the 2n+1 collocation points): terminal errors of x and y at t_f."""
    t_all, _X, Uall, T = raw

    def f(t, x):
        return _rhs(x, np.interp(t, t_all, Uall[0]))

    sol = solve_ivp(f, (0.0, T), np.array(X0), method="DOP853", rtol=1e-10, atol=1e-10,
                    max_step=T / (len(t_all) - 1))
    xf = sol.y[:, -1]
    return {"success": bool(sol.success), "x_final_err_m": float(xf[0] - XF),
            "y_final_err_m": float(xf[1] - YF), "T_s": float(T)}
