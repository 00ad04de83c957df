"""NLP peer for the brachistochrone of docs/quickstart.md: CasADi + IPOPT.

The same transcription as tests/reference/nlp_reference.py (separated Hermite-Simpson on
``n`` uniform intervals, free final time on a normalized grid, controls piecewise linear
in time: the midpoint control is the mean of the node controls; benchmarks/
hermite_simpson.py), applied to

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
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import casadi as ca

sys.path.insert(0, str(Path(__file__).resolve().parent))

from hermite_simpson import HSLayout, ipopt_options  # noqa: E402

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
        self.n = n
        self.lay = lay = HSLayout(n, np.full(3, SC), 1, lambda x, u, lib: _rhs(x, u[0], lib))
        g = lay.defects()
        self.ng = int(g.numel())
        self.lbx, self.ubx = lay.bounds(LBZ, UBZ, [TH_MIN], [TH_MAX], (TF_MIN, TF_MAX), X0,
                                        {0: XF, 1: YF})
        self.nlp = {"x": lay.w, "f": lay.tf, "g": g}

    def pack(self, t, X, U, T):
        return self.lay.pack(t, X, U, T, self.lbx, self.ubx)

    def unpack(self, w):
        return self.lay.nodes_and_midpoints(w)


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
    S = ca.nlpsol("S", "ipopt", prob.nlp, ipopt_options(tol, print_level))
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
