"""The Space Shuttle's reentry (problems/shuttle) by scvx_reentry and by an NLP peer.

For each case (no heat limit; q <= 70 BTU/ft^2/s) at N nodes: scvx_reentry with the
library's defaults from ``shuttle_guess()``, a first solve paying the compile and then R
timed ones (``Solution.timing['total_s']``, median); the NLP peer, CasADi + IPOPT with
Hermite-Simpson on N - 1 intervals (benchmarks/nlp_shuttle.py, written in Betts's
English units without the library), from the same guess, R times (median of the whole
solve, which builds the CasADi graph and ``nlpsol`` object, and of the IPOPT call alone).
Both are compared with Betts (2010). Needs the ``bench`` extra (casadi). One process,
one solve after the other. Run:

    python benchmarks/shuttle_peer.py [--nodes 100] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from problems.shuttle import (BETTS, DEG, FT, GRAVITY, HEAT_LIMIT, shuttle_guess,  # noqa: E402
                              shuttle_model)
from scvx_reentry import solve  # noqa: E402


def peer_guess(guess) -> tuple:
    """The scvx guess (SI, the library's state names) in the peer's English units and
    state order ``h, longitude, latitude, v, gamma, psi``."""
    s, c = guess.states, guess.controls
    X = np.vstack([(np.asarray(s["r"]) - GRAVITY.radius) / FT, s["theta"], s["phi"],
                   np.asarray(s["V"]) / FT, s["gamma"], s["psi"]])
    U = np.vstack([c["alpha"], c["sigma"]])
    t = np.asarray(guess.t, float)
    return t, X, U, float(t[-1])


def peer_from(sol, limit) -> dict:
    """The peer started from an scvx_reentry solution ``sol`` of the case ``limit``, on
    ``sol.N - 1`` intervals (its ``solve_case`` result): whether IPOPT stays near a point
    tells a local optimum of the NLP from an artefact of SCvx."""
    import nlp_shuttle

    return nlp_shuttle.solve_case(limit, n_intervals=sol.N - 1, guess=peer_guess(sol.as_guess()))


def scvx_runs(limit, nodes: int, repeats: int) -> dict:
    model, guess = shuttle_model(limit), shuttle_guess()
    solve(model, nodes=nodes, guess=guess)  # compiles the subproblems of every grid
    runs = [solve(model, nodes=nodes, guess=guess) for _ in range(repeats)]
    sol = runs[-1]
    return dict(status=sol.status.name, iterations=sol.iterations,
                time=statistics.median(r.timing["total_s"] for r in runs), core=None,
                latitude=float(sol["phi"][-1]) / DEG, tf=sol.tf)


def peer_runs(limit, nodes: int, repeats: int) -> dict:
    import nlp_shuttle

    guess = peer_guess(shuttle_guess())
    runs = [nlp_shuttle.solve_case(limit, n_intervals=nodes - 1, guess=guess)
            for _ in range(repeats)]
    res = runs[-1]
    return dict(status=res["status"], iterations=res["iter"],
                time=statistics.median(r["solve_time_s"] for r in runs),
                core=statistics.median(r["ipopt_s"] for r in runs),
                latitude=res["latitude_deg"], tf=res["T_s"])


def row(limit, solver: str, r: dict) -> str:
    ref = BETTS[limit]
    case = "no heat limit" if limit is None else f"q <= {limit:g} BTU/ft^2/s"
    core = "" if r["core"] is None else f" ({r['core']:.2f} in IPOPT)"
    return (f"| {case} | {solver} | {r['status']} | {r['iterations']} | {r['time']:.2f}{core} | "
            f"{r['latitude']:.4f} | {100 * (r['latitude'] / ref['latitude_deg'] - 1):+.4f} % | "
            f"{r['tf']:.2f} | {100 * (r['tf'] / ref['tf_s'] - 1):+.4f} % |")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    print(f"N = {args.nodes} nodes (the peer: {args.nodes - 1} Hermite-Simpson intervals), "
          f"median of {args.repeats} solves\n")
    print("| case | solver | status | iterations | solve [s] | final latitude [deg] | gap "
          "to Betts | t_f [s] | gap |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|")
    for limit in (None, HEAT_LIMIT):
        print(row(limit, "scvx_reentry", scvx_runs(limit, args.nodes, args.repeats)),
              flush=True)
        print(row(limit, "CasADi + IPOPT", peer_runs(limit, args.nodes, args.repeats)),
              flush=True)


if __name__ == "__main__":
    main()
