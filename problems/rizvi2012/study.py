"""Model, guess, solve and post-processing of one case of the study."""

from __future__ import annotations


import numpy as np

from scvx_reentry import physics, reentry, solve
from scvx_reentry.scvx.options import Options
from scvx_reentry.transcription import Grid

from .cases import Case

__all__ = ["solve_case", "summarize", "case_inputs", "STUDY_OPTIONS"]

# The study runs with the library's defaults: no case-specific tuning.
STUDY_OPTIONS = Options()


# The study's domain of the longitude and the latitude (rad): the one the library declared
# before its defaults were widened. No case comes near it (the largest ranges are 0.3 rad:
# `Solution.active_bounds()` is empty for every case), but the bounds are rows of every
# subproblem, and the documented iteration histories were computed with these.
GROUND_TRACK_BOUNDS = (-1.0, 1.5)


def model_of(case: Case):
    """The declared model of a case and its vehicle, ``(model, vehicle)``, without the
    initial guess (whose forward simulation takes about 60 ms)."""
    veh = physics.vehicle(case.vehicle, drag=case.drag)
    lim = None if case.heat_limit_MW is None else case.heat_limit_MW * 1e6
    return reentry.reentry_model(veh, heat_rate_limit=lim, name=f"rizvi2012-{case.name}",
                                 longitude_bounds=GROUND_TRACK_BOUNDS,
                                 latitude_bounds=GROUND_TRACK_BOUNDS), veh


def build(case: Case):
    """The declared model, the initial guess and the vehicle of a case."""
    model, veh = model_of(case)
    return model, reentry.constant_control_guess(veh), veh


# Nodes denser near both ends, where the entry pull-out (peak n_z, heat limit reached) and
# the terminal dive are fast: with 100 uniform nodes the waverider at 7.5 MW/m^2 ends at
# 1585.9 km and n_z 7.8 g; clustered, 1589.8 km and 9.2 g (IPOPT at N = 400: 1590.2, 9.0).
GRID_CLUSTERING = 0.5

# The grid of `scvx-reentry reproduce` and of docs/rizvi2012.md. At N = 100 the final values
# are settled (T, R_down, R_cross, Q_total move by at most 0.2 % up to N = 400) but the
# peak normal load is not: WB 1.0 has n_z max 8.48 g at N = 100, 8.91 g at N = 200 and
# 8.97 g at N = 400 against 8.9 g in Table 3 (docs/grid_study.md). N = 200 resolves every
# case's n_z max to 1.4 % of Table 3 and the whole command still takes under a minute.
REPRODUCE_NODES = 200


def solve_case(case: Case, nodes: int = 100, options: Options = STUDY_OPTIONS, guess=None):
    """Solve one case on ``nodes`` clustered nodes; returns ``(solution, vehicle)``.

    ``guess`` (e.g. the Solution of a neighbouring case) replaces the case's constant-control
    initial guess."""
    if guess is None:
        model, guess, veh = build(case)
    else:
        model, veh = model_of(case)
    tau = Grid.clustered(nodes, GRID_CLUSTERING).tau
    return solve(model, nodes=tau, guess=guess, options=options), veh


def _source_hash() -> str:
    """SHA-256 of the Python sources of scvx_reentry and of problems/rizvi2012."""
    import hashlib
    from pathlib import Path

    import scvx_reentry

    h = hashlib.sha256()
    for root in (Path(scvx_reentry.__file__).parent, Path(__file__).parent):
        for f in sorted(root.rglob("*.py")):
            h.update(f.relative_to(root).as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def case_inputs(case: Case, nodes: int = 100, options: Options = STUDY_OPTIONS) -> str:
    """Hash of everything that determines a case's solution: the model (fingerprint and
    parameter values), the grid, the guess, the options, the package version and the source
    of the library and of this study (a changed solver with the same version number must
    not reuse old results). Two runs with the same hash give the same result, so
    ``scvx-reentry reproduce`` can skip a case it has already solved."""
    import hashlib
    import json

    from scvx_reentry import __version__
    from scvx_reentry.solution.io import _options_dict

    model, guess, veh = build(case)
    spec = model.freeze()
    arrays = [np.asarray(guess.t)] + [np.asarray(d[k]) for d in (guess.states, guess.controls)
                                      for k in sorted(d)]
    guess_hash = hashlib.sha256(b"".join(a.astype(float).tobytes() for a in arrays)
                                + repr(sorted(guess.states) + sorted(guess.controls)).encode())
    desc = dict(case=case.name, vehicle=case.vehicle, heat_limit_MW=case.heat_limit_MW,
                drag=case.drag, nodes=nodes, clustering=GRID_CLUSTERING,
                fingerprint=spec.fingerprint(), parameters=dict(spec.parameters),
                vehicle_data=repr(veh), guess=guess_hash.hexdigest(), options=_options_dict(options),
                version=__version__, source=_source_hash())
    text = json.dumps(desc, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def summarize(case: Case, sol, veh, verify: bool = True) -> dict:
    """Table 3 quantities of a solution.

    Final values come from the nodes; for a converged solution peaks (n_z, heat rate, q)
    and the heat load come from the independent re-integration of the controls on a dense
    grid (``sol.verify()``), so a peak between nodes is not missed; for any other status
    from the nodes. ``verify`` also stores the terminal errors and the
    worst path-constraint excess of that re-integration.
    """
    ver = sol.verify() if (sol.success or verify) else None
    if sol.success:
        fq = physics.flight_quantities(*ver.X.T, *ver.U.T, vehicle=veh, t=ver.t)
    else:
        # the nodes of an unconverged iterate are not a trajectory of the dynamics and an
        # open-loop re-integration of its controls is another path: report the nodes
        fq = physics.flight_quantities(*sol.X.T, *sol.U.T, vehicle=veh, t=sol.t)
    out = dict(case=case.name, vehicle=case.vehicle, heat_limit_MW=case.heat_limit_MW,
               drag_model=case.drag, status=sol.status.value, message=sol.message,
               T_s=sol.tf, Rdown_km=float(physics.downrange(sol["theta"][-1]) / 1e3),
               Rcross_km=float(physics.crossrange(sol["phi"][-1]) / 1e3),
               nzmax_g=float(np.max(fq["n_z"])),
               Qtotal_GJ=float(np.asarray(fq["heat_load"]).ravel()[-1] / 1e9),
               Qdot_peak_MW=float(np.max(fq["heat_rate"]) / 1e6),
               q_peak_kPa=float(np.max(fq["q"]) / 1e3), N=sol.N, iterations=sol.iterations,
               solve_s=sol.timing.get("total_s", 0.0))
    if verify:
        out["verify"] = dict(terminal_errors=ver.terminal_errors,
                             path={k: d["max_violation"] for k, d in ver.path.items()})
    return out
