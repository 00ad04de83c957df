"""The result of a solve: named trajectories, status, history, verification, save/load."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Solution"]


@dataclass(frozen=True, eq=False)
class Solution:
    """Optimal (or best) trajectory found by :func:`scvx_reentry.solve`.

    Attributes
    ----------
    spec : ProblemSpec or None
        The frozen problem (``None`` for a solution loaded without its model).
    tau : (N,) normalized grid; ``t = tau * tf`` (s).
    X : (N, n) states, U : (N, m) controls, physical units, at the nodes.
    tf : float
        Final time (s).
    status : Status
        Only ``Status.CONVERGED`` means the stopping test passed.
    message : str
    objective : float
        The user's objective (its own sign and units) at the returned trajectory.
    history : tuple of IterationRecord
    report : tuple of dict
        Constraints whose virtual controls/buffers/defects exceed tolerance (empty when
        converged), see :func:`scvx_reentry.scvx.diagnostics.feasibility_report`.
    options, parameters, timing
        What the solve used and how long it took (``timing['total_s']``, ``compile_s``...).
    """

    spec: Any
    tau: np.ndarray
    X: np.ndarray
    U: np.ndarray
    tf: float
    status: Any
    message: str
    objective: float
    history: tuple = ()
    report: tuple = ()
    options: Any = None
    parameters: dict = field(default_factory=dict)
    timing: dict = field(default_factory=dict)
    state_names: tuple = ()
    control_names: tuple = ()

    def __post_init__(self):
        if self.spec is not None and not self.state_names:
            object.__setattr__(self, "state_names", self.spec.state_names)
            object.__setattr__(self, "control_names", self.spec.control_names)

    # --- access --------------------------------------------------------------------
    @property
    def t(self) -> np.ndarray:
        """Node times (N,) in s."""
        return self.tau * self.tf

    @property
    def success(self) -> bool:
        return self.status.success

    @property
    def iterations(self) -> int:
        return len(self.history)

    @property
    def N(self) -> int:
        return self.tau.size

    def __getitem__(self, name: str) -> np.ndarray:
        """Node values (N,) of a state or control, physical units."""
        if name in self.state_names:
            return self.X[:, self.state_names.index(name)]
        if name in self.control_names:
            return self.U[:, self.control_names.index(name)]
        if name in ("t", "time"):
            return self.t
        raise KeyError(f"{name!r} is not a state or control; states: {list(self.state_names)}, "
                       f"controls: {list(self.control_names)}")

    def interpolate(self, name: str, t) -> np.ndarray:
        """Value of ``name`` at times ``t`` (s): linear between nodes.

        Exact for controls (first-order hold); for states use :meth:`verify` ``.X`` for
        the re-integrated trajectory between nodes.
        """
        return np.interp(np.asarray(t, dtype=float), self.t, self[name])

    @property
    def final(self) -> dict:
        """Final state values by name."""
        return {k: float(self.X[-1, i]) for i, k in enumerate(self.state_names)}

    def as_guess(self):
        """This trajectory as an initial guess (any grid size)."""
        from ..model.guess import Guess

        return Guess(t=self.t.copy(),
                     states={k: self.X[:, i].copy() for i, k in enumerate(self.state_names)},
                     controls={k: self.U[:, i].copy() for i, k in enumerate(self.control_names)})

    # --- diagnostics -----------------------------------------------------------------
    def verify(self, rtol: float = 1e-10, points_per_interval: int = 10):
        """Re-integrate the controls with solve_ivp and check every condition.

        Returns
        -------
        Verification
            Terminal errors, path-constraint and bound violations on a dense grid.
        """
        if self.spec is None:
            from ..errors import ModelError

            raise ModelError("verify() needs the model: load the file with "
                             "Solution.load(path, model=...)")
        from .verify import verify_solution

        return verify_solution(self, rtol=rtol, points_per_interval=points_per_interval)

    def active_bounds(self, tol: float = 1e-6) -> list[dict]:
        """The declared bounds of the variables that this trajectory reaches.

        A bound that a solution sits on shapes it as much as a path constraint does, and
        is easy to miss when it was meant only as the model's domain (the Space Shuttle
        of ``problems/shuttle`` once ended on a longitude bound the library declared).
        A state's fixed initial or final value is a boundary condition, not a bound: those
        nodes are left out.

        Parameters
        ----------
        tol : float
            A variable is at a bound within ``tol`` times its scale.

        Returns
        -------
        list of dict
            One entry per variable and side: ``name``, ``kind`` ("state", "control" or
            "final time"), ``side`` ("lower" or "upper"), ``bound`` (physical units),
            ``nodes`` (indices), ``times`` (s) and ``summary`` (text).
        """
        if self.spec is None:
            from ..errors import ModelError

            raise ModelError("active_bounds() needs the model: load the file with "
                             "Solution.load(path, model=...)")
        from ..scvx.diagnostics import nodes_text

        out = []
        t = self.t
        for kind, values, specs in (("state", self.X, self.spec.states),
                                    ("control", self.U, self.spec.controls)):
            for i, v in enumerate(specs):
                free = np.ones(self.N, bool)
                if kind == "state":
                    free[0] = v.initial.kind != "fixed"
                    free[-1] = v.final.kind != "fixed"
                for side, bound in (("lower", v.lower), ("upper", v.upper)):
                    if not np.isfinite(bound):
                        continue
                    at = np.flatnonzero(free & (np.abs(values[:, i] - bound) <= tol * v.scale))
                    if at.size:
                        out.append(dict(
                            name=v.name, kind=kind, side=side, bound=float(bound),
                            nodes=at.tolist(), times=t[at].tolist(),
                            summary=(f"{kind} {v.name} at its {side} bound {bound:.6g} "
                                     f"{v.units} at {nodes_text(at, t[at])}")))
        ft = self.spec.final_time
        if not ft.fixed:
            for side, bound in (("lower", ft.lower), ("upper", ft.upper)):
                if abs(self.tf - bound) <= tol * ft.scale:
                    out.append(dict(name="tf", kind="final time", side=side, bound=float(bound),
                                    nodes=[self.N - 1], times=[self.tf],
                                    summary=f"final time at its {side} bound {bound:.6g} s"))
        return out

    def history_table(self) -> str:
        """The iteration table as printed in verbose mode."""
        from .history import format_header, format_row

        return "\n".join([format_header()] + [format_row(r) for r in self.history])

    def summary(self) -> str:
        lines = [f"status {self.status.name}: {self.message}",
                 f"objective {self.objective:.8g}, t_f = {self.tf:.6g} s, N = {self.N}, "
                 f"{self.iterations} iterations, {self.timing.get('total_s', 0.0):.2f} s"]
        for e in self.report:
            lines.append("  " + e["summary"])
        if self.spec is not None:
            for e in self.active_bounds():
                lines.append("  " + e["summary"])
        return "\n".join(lines)

    # --- persistence ---------------------------------------------------------------------
    def save(self, path) -> None:
        """Write the solution atomically to ``path`` (``.npz`` with JSON metadata)."""
        from .io import save_solution

        save_solution(self, path)

    @classmethod
    def load(cls, path, model=None) -> "Solution":
        """Read a saved solution; with ``model`` (Model or ProblemSpec) its fingerprint is
        checked and ``verify()`` becomes available."""
        from .io import load_solution

        return load_solution(path, model)

    # --- plots (thin delegates) ------------------------------------------------------------
    def plot_convergence(self):
        """Figure of cost, virtual control, trust radius and step per iteration."""
        from ..plotting import plot_convergence

        return plot_convergence(self)

    def plot_trajectory(self, names=None):
        """Figure of the state and control histories."""
        from ..plotting import plot_trajectory

        return plot_trajectory(self, names)
