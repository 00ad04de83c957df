"""The separated Hermite-Simpson transcription shared by the benchmark's NLP peers.

The transcription of tests/reference/nlp_reference.py (which stays self-contained: it is
the independent reference): ``n`` uniform intervals on a normalized grid with a free
final time, the decision vector ``w = [Z (nx, n+1), Zm (nx, n), U (nu, n+1), t_f]`` (node
states, midpoint states, node controls, column-major), the midpoint controls the means
of the node controls (piecewise linear in time), and the defects

    Zm - (Z_k + Z_k+1) / 2 - h / 8 (F_k - F_k+1) = 0,
    Z_k+1 - Z_k - h / 6 (F_k + 4 F_m + F_k+1) = 0,      h = t_f / n.

The states enter divided by their scale ``sc``. Used by benchmarks/nlp_brachistochrone.py
and benchmarks/nlp_shuttle.py; imports casadi (the optional ``bench`` extra).
"""

from __future__ import annotations

import numpy as np

import casadi as ca

__all__ = ["HSLayout", "ipopt_options"]


def ipopt_options(tol: float = 1e-8, print_level: int = 0) -> dict:
    """The peers' IPOPT settings (those of tests/reference/nlp_reference.py): MUMPS, an
    adaptive barrier, ``tol`` and constraint violations to 1e-9."""
    return {"ipopt.tol": tol, "ipopt.constr_viol_tol": 1e-9, "ipopt.acceptable_tol": 1e-6,
            "ipopt.acceptable_iter": 15, "ipopt.max_iter": 3000, "ipopt.print_level": print_level,
            "ipopt.mu_strategy": "adaptive", "ipopt.linear_solver": "mumps",
            "print_time": False, "ipopt.sb": "yes"}


class HSLayout:
    """Variables, defects, bounds and packing of a Hermite-Simpson NLP.

    Parameters
    ----------
    n : int
        Intervals.
    sc : (nx,) array
        Scale of each state: the NLP's node and midpoint states are ``x / sc``.
    nu : int
        Controls.
    rhs : callable
        ``rhs(x, u, lib) -> list of nx`` state derivatives of the physical state ``x`` and
        controls ``u`` (lists of scalars), with ``lib`` casadi.
    """

    def __init__(self, n: int, sc, nu: int, rhs):
        self.n = N = n
        self.sc = sc = np.asarray(sc, float)
        self.nx = nx = sc.size
        self.nu = nu
        z, u = ca.SX.sym("z", nx), ca.SX.sym("u", nu)
        x = [sc[i] * z[i] for i in range(nx)]
        self.F = ca.Function("F", [z, u], [ca.vertcat(*rhs(x, [u[i] for i in range(nu)], ca))
                                          / sc])
        nZ, nZm, nU = nx * (N + 1), nx * N, nu * (N + 1)
        self.nw = nw = nZ + nZm + nU + 1
        self.w = w = ca.SX.sym("w", nw)
        self.Z = ca.reshape(w[:nZ], nx, N + 1)
        self.Zm = ca.reshape(w[nZ:nZ + nZm], nx, N)
        self.U = ca.reshape(w[nZ + nZm:nZ + nZm + nU], nu, N + 1)
        self.Um = 0.5 * (self.U[:, :-1] + self.U[:, 1:])
        self.tf = w[nw - 1]
        self.sl = dict(Z=(0, nZ), Zm=(nZ, nZ + nZm), U=(nZ + nZm, nZ + nZm + nU))

    def defects(self):
        """The ``2 nx n`` collocation defects (midpoint, then Simpson), one column."""
        N, F = self.n, self.F
        Fk, Fc = F.map(N + 1)(self.Z, self.U), F.map(N)(self.Zm, self.Um)
        h = self.tf / N
        d_mid = self.Zm - 0.5 * (self.Z[:, :-1] + self.Z[:, 1:]) - h / 8 * (Fk[:, :-1] - Fk[:, 1:])
        d_simp = self.Z[:, 1:] - self.Z[:, :-1] - h / 6 * (Fk[:, :-1] + 4 * Fc + Fk[:, 1:])
        return ca.vertcat(ca.vec(d_mid), ca.vec(d_simp))

    def bounds(self, lbz, ubz, lbu, ubu, tf_bounds, initial, final):
        """``(lbx, ubx)`` of ``w``: the physical state bounds ``lbz, ubz (nx,)`` at every
        node and midpoint, the fixed ``initial`` states ``(nx,)`` and ``final = {index:
        value}``, the control bounds ``lbu, ubu (nu,)`` and ``t_f`` in ``tf_bounds``."""
        N, sc = self.n, self.sc
        lbx, ubx = np.full(self.nw, -np.inf), np.full(self.nw, np.inf)
        lZ, uZ = (np.tile((np.asarray(B, float) / sc)[:, None], (1, N + 1)) for B in (lbz, ubz))
        lZ[:, 0] = uZ[:, 0] = np.asarray(initial, float) / sc
        for i, value in final.items():
            lZ[i, -1] = uZ[i, -1] = value / sc[i]
        self.put(lbx, "Z", lZ)
        self.put(ubx, "Z", uZ)
        self.put(lbx, "Zm", np.tile((np.asarray(lbz, float) / sc)[:, None], (1, N)))
        self.put(ubx, "Zm", np.tile((np.asarray(ubz, float) / sc)[:, None], (1, N)))
        self.put(lbx, "U", np.tile(np.asarray(lbu, float)[:, None], (1, N + 1)))
        self.put(ubx, "U", np.tile(np.asarray(ubu, float)[:, None], (1, N + 1)))
        lbx[-1], ubx[-1] = tf_bounds
        return lbx, ubx

    def put(self, vec, name, mat):
        a, b = self.sl[name]
        vec[a:b] = np.asarray(mat, float).reshape(-1, order="F")

    def get(self, vec, name, rows):
        a, b = self.sl[name]
        return np.asarray(vec[a:b]).reshape(rows, -1, order="F")

    def pack(self, t, X, U, T, lbx, ubx):
        """``w`` from samples ``X (nx, m)``, ``U (nu, m)`` at times ``t`` over ``[0, T]``
        (physical units), interpolated to the 2n+1 uniform points and clipped to the
        bounds."""
        N = self.n
        tn = np.linspace(0.0, 1.0, 2 * N + 1)
        src = np.asarray(t, float) / t[-1]
        Xi = np.vstack([np.interp(tn, src, X[i]) for i in range(self.nx)]) / self.sc[:, None]
        Ui = np.vstack([np.interp(tn, src, U[i]) for i in range(self.nu)])
        w = np.zeros(self.nw)
        self.put(w, "Z", Xi[:, 0::2])
        self.put(w, "Zm", Xi[:, 1::2])
        self.put(w, "U", Ui[:, 0::2])
        w[-1] = T
        return np.clip(w, lbx, ubx)

    def nodes_and_midpoints(self, w):
        """``(t (2n+1,), X (nx, 2n+1), U (nu, 2n+1), T)`` in physical units, the nodes and
        midpoints interleaved."""
        N = self.n
        Z, Zm, U = self.get(w, "Z", self.nx), self.get(w, "Zm", self.nx), self.get(w, "U", self.nu)
        X = np.empty((self.nx, 2 * N + 1))
        Uall = np.empty((self.nu, 2 * N + 1))
        X[:, 0::2], X[:, 1::2] = self.sc[:, None] * Z, self.sc[:, None] * Zm
        Uall[:, 0::2], Uall[:, 1::2] = U, 0.5 * (U[:, :-1] + U[:, 1:])
        T = float(w[-1])
        return np.linspace(0.0, T, 2 * N + 1), X, Uall, T
