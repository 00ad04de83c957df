"""Per-iteration records of the SCvx loop and the iteration table printed when verbose."""

from __future__ import annotations

from dataclasses import asdict, dataclass

__all__ = ["IterationRecord", "COLUMNS", "format_header", "format_row"]


@dataclass(frozen=True)
class IterationRecord:
    """One SCvx iteration (a solved subproblem and its ratio test).

    Attributes
    ----------
    iteration : int
    objective : float
        User objective (physical units) at the candidate.
    penalized_cost : float
        Nonlinear penalized cost ``J`` of the candidate (scaled).
    predicted, actual : float
        Predicted and actual decrease of ``J`` from the reference.
    rho : float
        ``actual / predicted``.
    virtual : float
        max |nu| of the subproblem solution (scaled).
    buffer : float
        max buffer of the subproblem solution (scaled).
    defect : float
        max scaled nonlinear defect of the candidate.
    violation : float
        max scaled nonlinear path-constraint violation of the candidate at the nodes and
        at the points inside the intervals.
    step : float
        max scaled change from the reference.
    radius : float
        Trust radius used for this subproblem.
    accepted : bool
    subproblem : str
        Clarabel status as mapped.
    t_discretize, t_solver, t_cvxpy : float
        Seconds in linearization/discretization, in the QP solvers (the Clarabel calls, and
        the working-set attempts of hot starts and corrections, convex/active_set.py), and
        in CVXPY around them (parameter canonicalization, recovery of the variables).
    solver_iterations : int
        Iterations of the QP solve that gave the candidate: Clarabel's interior-point
        iterations, or the working-set changes (0 to ``ActiveSetQP.MAX_CHANGES``) of a
        subproblem or correction solved from the last active set.
    corrected : bool
        Whether the candidate came from the second-order-corrected subproblem.
    step_length : float
        Fraction of the subproblem's step taken: 1, or the backtracking factor (0.5,
        0.25, ...) when the full step failed the ratio test and a shorter one passed.
    f_type : bool
        Whether the step was accepted, or its radius kept, on its objective alone (an
        f-type step, ``Options.theta_max``): the penalized cost ``J`` may have risen, and
        ``rho`` is then the ratio of the objective's actual to predicted decrease.
    t_active_set : float
        Part of ``t_solver`` spent in working-set attempts (KKT factorizations and solves,
        not Clarabel), whether they solved the correction or handed it to Clarabel.
    t_iteration : float
        Wall time of the whole iteration (s); what is not in the three parts above is the
        loop's own work (parameter values, curvature update, ratio test).
    solves : int
        Clarabel solves of this iteration: the subproblem and the second-order corrections
        that the working-set method (``convex/active_set.py``) did not solve from the
        previous solution's active set (0 when it solved them all).
    nodes : int
        Grid size ``N`` of the subproblem (the coarse grids of a grid continuation come
        first, ``Options.grid_continuation``); 0 in files saved before it was recorded.
    """

    iteration: int
    objective: float
    penalized_cost: float
    predicted: float
    actual: float
    rho: float
    virtual: float
    buffer: float
    defect: float
    violation: float
    step: float
    radius: float
    accepted: bool
    subproblem: str
    t_discretize: float
    t_solver: float
    t_cvxpy: float
    solver_iterations: int
    corrected: bool = False
    step_length: float = 1.0
    f_type: bool = False
    solves: int = 1
    t_active_set: float = 0.0
    t_iteration: float = 0.0
    nodes: int = 0

    def as_dict(self) -> dict:
        return asdict(self)


# (header, width, formatter)
COLUMNS = (
    ("iter", 4, lambda r: f"{r.iteration:4d}"),
    ("N", 4, lambda r: f"{r.nodes:4d}"),
    ("objective", 13, lambda r: f"{r.objective:13.6e}"),
    ("J", 11, lambda r: f"{r.penalized_cost:11.4e}"),
    ("virtual", 8, lambda r: f"{r.virtual:8.1e}"),
    ("buffer", 8, lambda r: f"{r.buffer:8.1e}"),
    ("defect", 8, lambda r: f"{r.defect:8.1e}"),
    ("step", 8, lambda r: f"{r.step:8.1e}"),
    ("radius", 8, lambda r: f"{r.radius:8.1e}"),
    ("rho", 8, lambda r: f"{r.rho:8.2f}" if abs(r.rho) < 1e3 else f"{r.rho:8.1e}"),
    ("acc", 3, lambda r: "yes" if r.accepted else " no"),
    ("soc", 3, lambda r: "yes" if r.corrected else "  -"),
    ("ls", 4, lambda r: "   1" if r.step_length == 1.0 else f"{r.step_length:4.2f}"[-4:]),
    ("f", 1, lambda r: "f" if r.f_type else "-"),
    ("disc ms", 7, lambda r: f"{1e3 * r.t_discretize:7.1f}"),
    ("solve ms", 8, lambda r: f"{1e3 * r.t_solver:8.1f}"),
    ("cvxpy ms", 8, lambda r: f"{1e3 * r.t_cvxpy:8.1f}"),
)


def format_header() -> str:
    return " ".join(f"{h:>{w}}" for h, w, _ in COLUMNS)


def format_row(rec: IterationRecord) -> str:
    return " ".join(fmt(rec) for _, _, fmt in COLUMNS)
