"""Regenerate docs/shuttle.md and docs/figures/shuttle/trajectory.png.

    python -m problems.shuttle.make_docs [--nodes 50 100 200] [--out docs] [--peer]
                                         [--guesses 10] [--seed 1]

Solves the Space Shuttle's maximum-crossrange reentry (``problems.shuttle``) without and
with Betts's heat-rate limit, on each grid, from ``shuttle_guess()`` with the library's
default options, re-integrates every solution (``Solution.verify``), and writes the page:
every number on it comes from this run or from Betts (2010), ``problems.shuttle.BETTS``,
labelled as such. It also solves the heat-limited case with fewer path points and with
the longitude bound the library once declared, and both cases at N = 100 from
``--guesses`` random constant-control guesses (seeded), with the defaults and with
``confirm_convergence`` (a run that ends more than 0.1 % below Betts is solved again from
its own solution), and sweeps the heat limit by ``solve_continuation``. With ``--peer``
(the ``bench`` extra) the page also compares both cases at N = 100 with an NLP peer,
CasADi + IPOPT (``benchmarks/shuttle_peer.py``), and starts it from those low runs.
"""

from __future__ import annotations

import argparse
from collections import Counter
import datetime as _dt
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from scvx_reentry import reentry, solve, solve_continuation
from scvx_reentry.transcription import compiled

from ..rizvi2012.make_docs import _git, _versions
from . import (ATMOSPHERE, BETTS, DEG, ENTRY, FT, GRAVITY, GUESS_SIGMA, HEAT_LIMIT, TERMINAL,
               VEHICLE, heat_rate, shuttle_guess, shuttle_model)

__all__ = ["main", "run", "guess_runs", "restart_low_runs", "check_with_peer", "old_bound_run",
           "sweep_run", "peer_rows", "write_page"]

FIGURE = Path("figures") / "shuttle" / "trajectory.png"
CASES = (None, HEAT_LIMIT)  # heat limits, BTU/ft^2/s


def run(nodes, limits=CASES, points=(1, 0)) -> list[dict]:
    """Solve every case on every grid, and the heat-limited case on 100 nodes (if among
    ``nodes``) with ``path_points_per_interval`` each of ``points``: one record per solve
    (``limit``, ``nodes``, ``points``, ``sol``, ``verification``, ``wall_s``)."""
    jobs = [(limit, N, None) for limit in limits for N in nodes]
    if HEAT_LIMIT in limits and 100 in nodes:
        jobs += [(HEAT_LIMIT, 100, p) for p in points]
    out = []
    for limit, N, p in jobs:
        t0 = time.perf_counter()
        sol = solve(shuttle_model(limit), nodes=N, guess=shuttle_guess(),
                    path_points_per_interval=p)
        wall = time.perf_counter() - t0
        out.append(dict(limit=limit, nodes=N, points=p, sol=sol, verification=sol.verify(),
                        wall_s=wall))
    return out


SWEEP = (100.0, 80.0, 70.0, 60.0, 50.0, 40.0)  # heat limits of the sweep, BTU/ft^2/s


def sweep_run(limits=SWEEP, nodes: int = 100) -> list:
    """``solve_continuation`` along the heat limit ``q_max`` from ``shuttle_guess()``:
    the solutions, one per limit, each started from the one before."""
    return solve_continuation(shuttle_model(limits[0]), "q_max", list(limits),
                              guess=shuttle_guess(), nodes=nodes)


def _sweep_lines(limits, sols) -> list[str]:
    lines = ["", "## A sweep of the heat limit", "",
             f"`scvx_reentry.solve_continuation(shuttle_model({limits[0]:g}), \"q_max\", "
             f"{[float(q) for q in limits]}, guess=shuttle_guess(), nodes=100)` "
             "(`sweep_run`): each limit solved from the solution of the one before, the first "
             "from the guess.", "",
             "| q_max [BTU/ft^2/s] | status | iterations | solve [s] | final latitude [deg] | "
             "t_f [s] | bounds reached |", "|---:|---|---:|---:|---:|---:|---|"]
    for q, sol in zip(limits, sols):
        bounds = "; ".join(e["summary"] for e in sol.active_bounds()) or "none"
        lines.append(f"| {q:g} | {sol.status.name} | {sol.iterations} | "
                     f"{sol.timing['total_s']:.2f} | {float(sol['phi'][-1]) / DEG:.4f} | "
                     f"{sol.tf:.2f} | {bounds} |")
    return lines


def old_bound_run(nodes: int = 100) -> dict:
    """The heat-limited case with the longitude bound the library once declared,
    [-1, 1.5] rad (a record as :func:`run`'s)."""
    t0 = time.perf_counter()
    sol = solve(shuttle_model(HEAT_LIMIT, longitude_bounds=(-1.0, 1.5)), nodes=nodes,
                guess=shuttle_guess())
    wall = time.perf_counter() - t0
    return dict(limit=HEAT_LIMIT, nodes=nodes, points=None, sol=sol,
                verification=sol.verify(), wall_s=wall)


def guess_runs(count: int, seed: int, limits=CASES, nodes: int = 100) -> list[dict]:
    """Both cases from ``count`` constant-control guesses (``reentry.constant_control_guess``
    at an angle of attack uniform in [5, 40] deg and a bank uniform in [-85, -5] deg, drawn
    with ``numpy.random.default_rng(seed)``, the same for both cases), each solved with the
    defaults (``sol``) and with ``confirm_convergence=True`` (``confirmed``): one record
    each."""
    rng = np.random.default_rng(seed)
    angles = [(rng.uniform(5.0, 40.0), rng.uniform(-85.0, -5.0)) for _ in range(count)]
    out = []
    for limit in limits:
        model = shuttle_model(limit)
        for alpha, sigma in angles:
            guess = reentry.constant_control_guess(
                VEHICLE, alpha=alpha * DEG, sigma=sigma * DEG, entry=ENTRY, terminal=TERMINAL,
                atmosphere=ATMOSPHERE, gravity=GRAVITY)
            sol = solve(model, nodes=nodes, guess=guess)
            confirmed = solve(model, nodes=nodes, guess=guess, confirm_convergence=True)
            out.append(dict(limit=limit, alpha_deg=alpha, sigma_deg=sigma, sol=sol,
                            confirmed=confirmed))
    return out


def restart_low_runs(runs: list[dict], gap: float = 1e-3) -> None:
    """Solve every run of :func:`guess_runs` more than ``gap`` below Betts's latitude again
    from its own solution on its grid (no grid continuation, so with fresh quasi-Newton
    blocks), and record where it ends (``run["restart_deg"]``, None if not CONVERGED)."""
    for r in runs:
        sol = r["sol"]
        if float(sol["phi"][-1]) / DEG < BETTS[r["limit"]]["latitude_deg"] * (1 - gap):
            again = solve(shuttle_model(r["limit"]), nodes=sol.tau, guess=sol,
                          grid_continuation=False)
            r["restart_deg"] = (float(again["phi"][-1]) / DEG
                                if again.status.name == "CONVERGED" else None)


def check_with_peer(runs: list[dict], gap: float = 1e-3) -> None:
    """Start the NLP peer from every run of :func:`guess_runs` more than ``gap`` below
    Betts's latitude, and record where IPOPT ends (``run["ipopt_from_deg"]``)."""
    peer = _peer_module()
    for r in runs:
        ref = BETTS[r["limit"]]["latitude_deg"]
        if float(r["sol"]["phi"][-1]) / DEG < ref * (1 - gap):
            res = peer.peer_from(r["sol"], r["limit"])
            r["ipopt_from_deg"] = res["latitude_deg"] if res["success"] else None


def _guess_lines(runs: list[dict], seed: int) -> list[str]:
    lines = []
    for limit in CASES:
        rs = [r for r in runs if r["limit"] == limit]
        if not rs:
            continue
        ref = BETTS[limit]
        gaps = [float(r["sol"]["phi"][-1]) / DEG / ref["latitude_deg"] - 1 for r in rs]
        ok = [r["sol"].status.name == "CONVERGED" for r in rs]
        close = sum(o and abs(g) <= 1e-3 for o, g in zip(ok, gaps))
        its = sorted(r["sol"].iterations for r in rs)
        conf = [r["confirmed"] for r in rs]
        conf_close = sum(c.status.name == "CONVERGED" and abs(
            float(c["phi"][-1]) / DEG / ref["latitude_deg"] - 1) <= 1e-3 for c in conf)
        lines += ["", f"**{_label(limit)}**: {sum(ok)} of {len(rs)} CONVERGED, {close} within "
                  f"0.1 % of Betts's final latitude; iterations {its[0]}-{its[-1]} (median "
                  f"{its[len(its) // 2]}, {sum(its)} in all). With `confirm_convergence`: "
                  f"{sum(c.status.name == 'CONVERGED' for c in conf)} CONVERGED, "
                  f"{conf_close} within 0.1 %, {sum(c.iterations for c in conf)} iterations "
                  "in all.", "",
                  "| guess: alpha, bank [deg] | status | iterations | solve [s] | final "
                  "latitude [deg] | gap | t_f [s] | restarted from it [deg] | IPOPT from it "
                  "[deg] | with `confirm_convergence`: iterations, final latitude [deg] |",
                  "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r, g in zip(rs, gaps):
            sol, c = r["sol"], r["confirmed"]
            lines.append(f"| {r['alpha_deg']:.1f}, {r['sigma_deg']:.1f} | {sol.status.name} | "
                         f"{sol.iterations} | {sol.timing['total_s']:.2f} | "
                         f"{float(sol['phi'][-1]) / DEG:.4f} | {100 * g:+.3f} % | "
                         f"{sol.tf:.2f} | {_cell(r, 'restart_deg')} | "
                         f"{_cell(r, 'ipopt_from_deg')} | {c.iterations}, "
                         f"{float(c['phi'][-1]) / DEG:.4f}"
                         f"{'' if c.status.name == 'CONVERGED' else ' ' + c.status.name} |")
    return ["", "## From other initial guesses", "",
            f"Both cases at N = 100 from the same "
            f"{sum(r['limit'] == runs[0]['limit'] for r in runs)} constant-control "
            "guesses (`guess_runs` in `problems/shuttle/make_docs.py`: the guess of "
            "`shuttle_guess()` at random angles, the angle of attack uniform in 5-40 deg and "
            f"the bank in -85 to -5 deg, seed {seed}), defaults otherwise. Every run more "
            "than 0.1 % below Betts is checked twice: *restarted from it*, scvx_reentry "
            "solved again from that solution on the same grid without the grid continuation, "
            "so with fresh quasi-Newton blocks; *IPOPT from it* (with `--peer`), the NLP peer "
            "(`benchmarks/nlp_shuttle.py`, 99 intervals) started from it. If both stay "
            "there, the point is a local optimum; if they move on, the stopping test passed "
            "early, on a quasi-Newton model stiffer than the problem, which predicted less of "
            "the remaining gain than there was (docs/algorithm.md, section 9, *Stopping on "
            "the Newton decrement*). The last column solves every guess again with "
            "`Options.confirm_convergence`, which makes that restart part of the solve: when "
            "the stopping test first passes on the last grid, the quasi-Newton blocks start "
            "again and the solve goes on to the next pass."] + lines


def _cell(r: dict, key: str) -> str:
    value = r.get(key, "-")
    return "failed" if value is None else (value if isinstance(value, str) else f"{value:.4f}")


def _label(limit) -> str:
    return "no heat limit" if limit is None else f"q <= {limit:g} BTU/ft^2/s"


def _row(r: dict) -> str:
    sol, v, ref = r["sol"], r["verification"], BETTS[r["limit"]]
    lat = float(sol["phi"][-1]) / DEG
    grids = " + ".join(f"{k} on {n}"
                       for n, k in sorted(Counter(rec.nodes for rec in sol.history).items()))
    # the constraint is q - q_max: the dense maximum of q is its maximum plus q_max
    dense_q = (f"{v.path['heat_rate']['max'] + sol.parameters['q_max']:.3f}"
               if "heat_rate" in v.path else "-")
    errors = ", ".join(f"{k} {e:.1e}" for k, e in v.terminal_errors.items())
    bounds = "; ".join(e["summary"] for e in sol.active_bounds()) or "none"
    case = _label(r["limit"]) + ("" if r.get("points") is None else
                                  f", path_points_per_interval={r['points']}")
    return (f"| {case} | {r['nodes']} | {sol.status.name} | {sol.iterations} "
            f"({grids}) | {sol.timing['total_s']:.2f} | {lat:.4f} | "
            f"{100 * (lat / ref['latitude_deg'] - 1):+.4f} % | {sol.tf:.2f} | "
            f"{100 * (sol.tf / ref['tf_s'] - 1):+.4f} % | {dense_q} | {errors} | {bounds} |")


def write_figure(records: list[dict], path: Path, nodes: int) -> None:
    """Altitude, speed, controls and heat rate against time for the solutions on
    ``nodes`` nodes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    R = GRAVITY.radius
    fig, axes = plt.subplots(3, 2, figsize=(10, 9), sharex=True)
    for r in records:
        if r["nodes"] != nodes or r.get("points") is not None:
            continue
        sol, label = r["sol"], _label(r["limit"])
        t = sol.t
        h, V = sol["r"] - R, sol["V"]
        alpha, sigma = sol["alpha"], sol["sigma"]
        panels = [(h / FT / 1e3, "altitude [1000 ft]"), (V / FT / 1e3, "speed [1000 ft/s]"),
                  (alpha / DEG, "angle of attack [deg]"), (sigma / DEG, "bank [deg]"),
                  (sol["phi"] / DEG, "latitude (crossrange) [deg]"),
                  (heat_rate(alpha, h, V), "heat rate q [BTU/ft^2/s]")]
        for ax, (y, name) in zip(axes.flat, panels):
            ax.plot(t, y, label=label)
            ax.set_ylabel(name)
    axes.flat[5].axhline(HEAT_LIMIT, color="k", lw=0.8, ls="--", label="limit")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes.flat[0].legend()
    axes.flat[5].legend()
    fig.suptitle(f"Space Shuttle maximum-crossrange reentry, N = {nodes} (scvx_reentry)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _peer_module():
    """``benchmarks/shuttle_peer.py``, imported from its path (a script, not a package)."""
    import importlib.util

    path = Path(__file__).resolve().parents[2] / "benchmarks" / "shuttle_peer.py"
    spec = importlib.util.spec_from_file_location("shuttle_peer", path)
    peer = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(peer)
    return peer


def peer_rows(nodes: int = 100, repeats: int = 3) -> list[str]:
    """The table rows of ``benchmarks/shuttle_peer.py`` (scvx_reentry and CasADi + IPOPT on
    both cases), run here."""
    peer = _peer_module()
    rows = []
    for limit in CASES:
        rows.append(peer.row(limit, "scvx_reentry", peer.scvx_runs(limit, nodes, repeats)))
        rows.append(peer.row(limit, "CasADi + IPOPT", peer.peer_runs(limit, nodes, repeats)))
    return rows


def write_page(records: list[dict], out: Path, command: str, started: str, wall: float,
               git: str, figure_nodes: int, peer: list[str] | None = None,
               guesses: list[dict] | None = None, seed: int = 0,
               old_bound: list[dict] | None = None, sweep: list | None = None) -> Path:
    """docs/shuttle.md from the records of :func:`run` (and the rows of :func:`peer_rows`,
    the records of :func:`guess_runs` drawn with ``seed``, the record of
    :func:`old_bound_run`)."""
    lines = [
        "# The Space Shuttle's maximum-crossrange reentry (Betts 2010)", "",
        f"> Generated by `{command}` on {started} on this {os.cpu_count()}-core machine "
        f"({platform.machine()}, Python {platform.python_version()}; {_versions()}; "
        f"{'numba installed: the RK4 loops ran compiled' if compiled.available() else 'no numba'}"
        f"), code at commit {git}; {wall:.0f} s in all. Every number below comes from that "
        "run, except Betts's, labelled as such. Times vary by up to 2x from run to run on this shared "
        "machine.", "",
        "The classic benchmark of trajectory-optimization codes, here as a second, "
        "independent check of the library beside the seed study: the orbiter glides from "
        "260,000 ft at 25,600 ft/s, flight-path angle -1 deg, heading east, to 80,000 ft at "
        "2,500 ft/s and -5 deg, and maximizes its final latitude; the controls are the angle "
        "of attack (-90 to 90 deg) and the bank (-89 to 1 deg); the final time is free. "
        "With the limit, the leading-edge heat rate "
        "`q = (c0 + c1 a + c2 a^2 + c3 a^3) 17700 sqrt(rho) (1e-4 v)^3.07` (a in deg, rho in "
        "slug/ft^3, v in ft/s) stays below 70 BTU/ft^2/s. Data, reference and units: "
        "`problems/shuttle/__init__.py` (J. T. Betts, *Practical Methods for Optimal Control "
        "and Estimation Using Nonlinear Programming*, 2nd ed., SIAM 2010, p. 248; the "
        "reference values are those the dymos test suite checks against). Betts's longitude "
        "phi and latitude theta are the library's `theta` and `phi`, his bank beta is "
        "`sigma`.", "",
        "Every solve: `scvx_reentry.solve(shuttle_model(limit), nodes=N, "
        "guess=shuttle_guess())`, the library's default options (the grid continuation "
        "included: 100 nodes are solved as 50 -> 100), uniform grid, and the same initial "
        "guess, which needs no knowledge of the answer: a forward simulation at the angle of "
        f"attack of maximum L/D ({VEHICLE.aero.max_lift_to_drag()[0] / DEG:.1f} deg) and a "
        f"constant bank of {GUESS_SIGMA / DEG:.0f} deg, blended to the "
        "terminal conditions. The heat rate is an ordinary nonconvex path constraint of the "
        "declaration (`Model.path_constraint`), linearized every iteration and imposed at the "
        "nodes and at every RK4 substep between them.", "",
        "## Results against Betts", "",
        "*solve*: `Solution.timing['total_s']`, which includes the DPP compile of every "
        "subproblem structure not yet solved in this run (the first rows of each case pay "
        "it). *gap*: (ours - Betts) / Betts. *dense max q*: the largest heat rate on the "
        "re-integrated trajectory (`Solution.verify`, DOP853 at rtol 1e-10 from the initial "
        "state, 10 points per interval), against the limit 70. *terminal errors*: the "
        "re-integrated final altitude (m), speed (m/s) and flight-path angle (rad) minus "
        "their conditions. *bounds reached*: `Solution.active_bounds()`. The last two rows "
        "impose the heat-rate limit at fewer points between the nodes than the default (all "
        "7 RK4 substeps), by `path_points_per_interval`: 1 or none (the nodes only).", "",
        "| case | N | status | iterations (per grid) | solve [s] | final latitude [deg] | "
        "gap | t_f [s] | gap | dense max q | terminal errors | bounds reached |",
        "|---|---:|---|---|---:|---:|---:|---:|---:|---:|---|---|",
    ]
    lines += [_row(r) for r in records]
    lines += ["", "| Betts (2010) | final latitude [deg] | t_f [s] |", "|---|---:|---:|"]
    lines += [f"| {_label(k)} | {v['latitude_deg']} | {v['tf_s']} |" for k, v in BETTS.items()]
    if peer:
        lines += [
            "", "## Against an NLP peer", "",
            "The same two problems, N = 100, solved by scvx_reentry (a first solve pays the "
            "compile, then the median of 3 timed solves) and by CasADi + IPOPT "
            "(`benchmarks/nlp_shuttle.py`: separated Hermite-Simpson on 99 intervals, MUMPS, "
            "tol 1e-8, written in Betts's English units without the library, so it also "
            "checks the SI conversion of `problems/shuttle`; the median of 3 solves, each "
            "building its CasADi graph and `nlpsol` object, with the time in the IPOPT call "
            "alone in parentheses), from the same initial guess; "
            "`benchmarks/shuttle_peer.py`, run as part of this page. scvx_reentry's time is "
            "its whole solve with its compiled subproblems cached; the like-for-like "
            "comparison for a user who builds the CasADi problem once and solves it many "
            "times is the IPOPT call alone.", "",
            "| case | solver | status | iterations | solve [s] | final latitude [deg] | gap "
            "to Betts | t_f [s] | gap |",
            "|---|---|---|---:|---:|---:|---:|---:|---:|", *peer]
    if guesses:
        lines += _guess_lines(guesses, seed)
    if sweep:
        lines += _sweep_lines(SWEEP, sweep)
    lines += [
        "", f"![trajectories at N = {figure_nodes}]({FIGURE.as_posix()})", "",
        "## A bound that the library declared, found by this problem", "",
        "Until this problem was added, `reentry.add_point_mass_3dof` declared the longitude "
        "and the latitude within [-1, 1.5] rad. The heat-limited shuttle flies 90 deg of "
        "longitude, so it ended on that bound, CONVERGED, with nothing in its report; "
        "solved again here with that bound "
        "(`shuttle_model(70.0, longitude_bounds=(-1.0, 1.5))`, N = 100):", "",
        "| case | N | status | iterations (per grid) | solve [s] | final latitude [deg] | "
        "gap | t_f [s] | gap | dense max q | terminal errors | bounds reached |",
        "|---|---:|---|---|---:|---:|---:|---:|---:|---:|---|---|",
        *([_row(r) for r in old_bound] if old_bound else []), "",
        "The bounds are now arguments (`longitude_bounds`, `latitude_bounds`), by default "
        "two turns of longitude and the latitudes off the poles, and "
        "`Solution.active_bounds()` (printed by `Solution.summary()`) lists every declared "
        "bound a solution reaches, as in the last column. The seed study keeps its [-1, "
        "1.5] rad (`problems/rizvi2012/study.py`, `GROUND_TRACK_BOUNDS`), which none of its "
        "cases reaches.", "",
    ]
    path = out / "shuttle.md"
    path.write_text("\n".join(lines))
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, nargs="+", default=[50, 100, 200])
    ap.add_argument("--out", default="docs")
    ap.add_argument("--peer", action="store_true",
                    help="also compare with CasADi + IPOPT at N = 100 (the bench extra)")
    ap.add_argument("--guesses", type=int, default=10,
                    help="random constant-control guesses per case (0: none)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    out = Path(args.out)
    started = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    git = _git()
    t0 = time.perf_counter()
    records = run(args.nodes)
    peer = peer_rows() if args.peer else None
    guesses = guess_runs(args.guesses, args.seed) if args.guesses else None
    if guesses:
        restart_low_runs(guesses)
        if args.peer:
            check_with_peer(guesses)
    old_bound = [old_bound_run()]
    sweep = sweep_run()
    figure_nodes = 100 if 100 in args.nodes else args.nodes[-1]
    write_figure(records, out / FIGURE, figure_nodes)
    command = "python -m problems.shuttle.make_docs " + " ".join(
        a for a in (sys.argv[1:] if argv is None else argv))
    path = write_page(records, out, command.strip(), started, time.perf_counter() - t0, git,
                      figure_nodes, peer, guesses, args.seed, old_bound, sweep)
    for line in [_row(r) for r in records] + (peer or []):
        print(line)
    print(f"wrote {path} and {out / FIGURE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
