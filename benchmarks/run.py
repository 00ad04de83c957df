#!/usr/bin/env python
"""Performance of scvx_reentry side by side with an NLP peer (issue 4).

One command measures, for each seed case of the Rizvi et al. (2012) study and for the
brachistochrone of docs/quickstart.md, scvx_reentry at several grid sizes (iterations,
rejected steps, median wall time of R solves, first-solve compile, the split of a solve
into discretization / CVXPY / Clarabel / the rest, peak memory) and the same problems
solved by CasADi + IPOPT (Hermite-Simpson collocation, tests/reference/nlp_reference.py and
benchmarks/nlp_brachistochrone.py), at N = 100 also each seed case warm-started from its
neighbouring case's solution (as in a heat-limit sweep) by both, then writes ``<out>/performance.md`` and the plots
under ``<out>/figures/performance/``.

    python benchmarks/run.py                        # full: 5 seed cases + brachistochrone, N = 50..400, R = 5
    python benchmarks/run.py --quick                # < 2 min: brachistochrone + WB_1.5, N = 50, 100, R = 1, peer at 100
    python benchmarks/run.py --cases WB_1.5 --nodes 50 100 200 --repeats 1
    python benchmarks/run.py --cases all            # also the infeasible WR_5
    python benchmarks/run.py --json results.json    # also keep the raw results
    python benchmarks/run.py --from-json results.json   # only re-render the page from saved results

Every configuration (problem, solver, N) runs in its own worker process, one at a time, so
that its peak resident memory (``getrusage(RUSAGE_SELF).ru_maxrss`` of the worker) is its own;
the workers run single-threaded (OMP/OPENBLAS/MKL_NUM_THREADS=1 unless already set).
Nothing on the page is typed in by hand: every number comes from the run (or the JSON).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import shlex
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from importlib.util import find_spec
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BENCH_DIR = Path(__file__).resolve().parent
REFERENCE_DIR = ROOT / "tests" / "reference"
BRACH = "brachistochrone"
DEFAULT_NODES = [50, 100, 200, 400]
DEFAULT_REPEATS = 5
QUICK = dict(cases=[BRACH, "WB_1.5"], nodes=[50, 100], repeats=1, peer_nodes=[100])
SKIP_BY_DEFAULT = {"WR_5": "no viable solution in the paper (INFEASIBLE); run it with --cases WR_5 or --cases all"}
PEER_MESH = (50, 100, 200)  # nlp_reference.solve_case's default mesh continuation (coarse grids < n first)
GUESS_POINTS = 401          # samples of the initial guess handed to the NLP peer
PRIMER_ITERATIONS = 1       # the compile-paying first solve stops after this many iterations
# goals of issue 4
GOAL_RATIO = 1.0            # (1) scvx time / peer time at N = 100
GOAL_GAP = 0.2              # (1) crossrange gap to the peer, %
GOAL_OUTSIDE = 50.0         # (2) (discretization + cvxpy) / Clarabel, %
GOAL_GROWTH = 5.0           # (3) solve time at N = 400 / at N = 100
GOAL_ITERS = 30             # (5) SCvx iterations at N = 100
GOAL_N, GOAL_N_BIG = 100, 400

if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


# ----------------------------------------------------------------------------------------
# problems
# ----------------------------------------------------------------------------------------
def brachistochrone_model():
    """The brachistochrone of docs/quickstart.md (problems/brachistochrone.py)."""
    from problems.brachistochrone import brachistochrone

    return brachistochrone(BRACH)


def seed_cases():
    from problems.rizvi2012.cases import CASES
    return {c.name: c for c in CASES}


def normalize_case(name: str, cases) -> str:
    """'WB_1.0' -> 'WB_1', 'wr_5.0' -> 'WR_5', 'brachistochrone' stays."""
    if name.lower().startswith("brach"):
        return BRACH
    if name in cases:
        return name
    veh, _, lim = name.partition("_")
    veh = veh.upper()
    if lim.lower() in ("inf", "none", ""):
        cand = f"{veh}_inf"
    else:
        try:
            cand = f"{veh}_{float(lim):g}"
        except ValueError:
            cand = name
    if cand not in cases:
        raise SystemExit(f"unknown case {name!r}; known: {BRACH}, {', '.join(cases)}, all")
    return cand


def sibling_of(case, cases):
    """Another case with the same subproblem structure and other numbers: the same vehicle
    at another heat-rate limit, or (no limit) the other vehicle without a limit."""
    same_vehicle = [c for c in cases.values() if c.vehicle == case.vehicle and c is not case
                    and (c.heat_limit_MW is None) == (case.heat_limit_MW is None) and c.drag == case.drag]
    if same_vehicle:
        return same_vehicle[0]
    other = [c for c in cases.values() if c.vehicle != case.vehicle and c.drag == case.drag
             and (c.heat_limit_MW is None) == (case.heat_limit_MW is None)]
    return other[0] if other else case


def job_order(jobs: list[dict], problems: list[str]) -> list[dict]:
    """The workers in the order they run: problem by problem, and within a problem each N's
    scvx and peer workers back to back (scvx first), so that the two sides of a ratio are
    measured within a minute of each other. This machine has phases of minutes in which
    whole workers run up to 2x slower (at c530b9e the four WB 1.5 scvx workers, histories
    identical to the bit, took twice their times at 0095003, the peer's a minute later
    1.3x). A problem's first worker is an scvx one, which writes the initial guess the
    peer reads."""
    first = {p: min((j["N"] for j in jobs if j["problem"] == p and j["kind"] == "scvx"),
                    default=0) for p in problems}

    def key(j):
        n = j["N"] if j["kind"] == "scvx" else max(j["N"], first[j["problem"]])
        return problems.index(j["problem"]), n, j["kind"] != "scvx", j["N"]

    return sorted(jobs, key=key)


def neighbour_of(case, cases):
    """The case a heat-limit sweep would have solved just before this one: the same vehicle
    (and drag) at the nearest looser heat-rate limit (no limit is the loosest), or, for the
    loosest case, at the nearest tighter one; cases without a solution (SKIP_BY_DEFAULT) are
    never a start. None if the vehicle has no other case."""
    limit = (lambda c: math.inf if c.heat_limit_MW is None else c.heat_limit_MW)
    same = [c for c in cases.values() if c.vehicle == case.vehicle and c.drag == case.drag
            and c is not case and c.name not in SKIP_BY_DEFAULT]
    looser = [c for c in same if limit(c) > limit(case)]
    if looser:
        return min(looser, key=limit)
    return max(same, key=limit) if same else None


# ----------------------------------------------------------------------------------------
# workers (each configuration in its own process)
# ----------------------------------------------------------------------------------------
def _maxrss_mb() -> float:
    import resource
    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / 1024.0 if sys.platform != "darwin" else kb / 2**20


def _run_record(sol, wall: float) -> dict:
    h = sol.history
    tm = dict(sol.timing)
    disc = float(sum(getattr(r, "t_discretize", 0.0) for r in h))
    cvx = float(sum(getattr(r, "t_cvxpy", 0.0) for r in h))
    clar = float(sum(getattr(r, "t_solver", 0.0) for r in h))
    kkt = float(sum(getattr(r, "t_active_set", 0.0) for r in h))
    total = float(tm.get("total_s", wall))
    compile_s = float(tm.get("compile_s", 0.0) or 0.0)
    # the iterations on the requested grid (a grid continuation solves coarser grids first)
    fine = [r for r in h if getattr(r, "nodes", sol.N) in (sol.N, 0)]
    grids = tm.get("grids") or [dict(nodes=sol.N, iterations=int(sol.iterations))]
    return dict(status=sol.status.name, success=bool(sol.success), iterations=int(sol.iterations),
                grids=[dict(nodes=int(g["nodes"]), iterations=int(g["iterations"])) for g in grids],
                fine_iterations=len(fine),
                fine_t_iteration=float(sum(r.t_iteration for r in fine)),
                fine_t_solver=float(sum(r.t_solver for r in fine)),
                fine_t_active_set=float(sum(r.t_active_set for r in fine)),
                rejected=int(sum(1 for r in h if not r.accepted)),
                corrected=int(sum(1 for r in h if getattr(r, "corrected", False))),
                solver_iterations=int(sum(getattr(r, "solver_iterations", 0) for r in h)),
                total_s=total, compile_s=compile_s, cached=bool(tm.get("cached_subproblem", False)),
                build_s=float(tm.get("build_s", 0.0) or 0.0), wall_s=wall,
                t_discretize=disc, t_cvxpy=cvx, t_solver=clar, t_other=total - disc - cvx - clar,
                t_active_set=kkt,
                objective=float(sol.objective), tf=float(sol.tf))


def _worker_scvx(job: dict) -> dict:
    rss_start = _maxrss_mb()
    import scvx_reentry as sr
    from scvx_reentry import physics
    from scvx_reentry.convex import clear_cache
    from scvx_reentry.model.guess import guess_on_grid

    problem, N, R = job["problem"], int(job["N"]), int(job["repeats"])
    tau_g = np.linspace(0.0, 1.0, GUESS_POINTS)
    if problem == BRACH:
        model = brachistochrone_model()

        def run():
            return sr.solve(model, nodes=N)

        primer_label = f"{BRACH} with g = 9.0 m/s^2"

        def primer():
            return sr.solve(model, nodes=N, max_iterations=PRIMER_ITERATIONS, parameters={"g": 9.0})

        spec = model.freeze()
        Xg, Ug, tfg = guess_on_grid(spec, tau_g)
        grid = "uniform"
    else:
        from problems.rizvi2012 import study
        cases = seed_cases()
        case = cases[problem]
        sib = sibling_of(case, cases)

        def run():
            return study.solve_case(case, nodes=N)[0]

        primer_label = sib.name

        def primer():
            opts = study.STUDY_OPTIONS.replace(max_iterations=PRIMER_ITERATIONS)
            return study.solve_case(sib, nodes=N, options=opts)[0]

        model, guess, _veh = study.build(case)
        spec = model.freeze()
        Xg, Ug, tfg = guess_on_grid(spec, tau_g, guess)
        grid = f"clustered (strength {getattr(study, 'GRID_CLUSTERING', '?')})"
    gp = job.get("guess_path")
    if gp and not os.path.exists(gp):
        np.savez(gp, t=tau_g * tfg, X=Xg, U=Ug, tf=tfg,
                 states=np.array([v.name for v in spec.states]),
                 controls=np.array([v.name for v in spec.controls]))
    rss_import = _maxrss_mb()

    # first solve: pays the compile (cache cleared), on a sibling problem, stopped early
    clear_cache()
    t0 = time.perf_counter()
    p = primer()
    pw = time.perf_counter() - t0
    primer_rec = dict(problem=primer_label, max_iterations=PRIMER_ITERATIONS, **_run_record(p, pw))

    runs = []
    sol = None
    for _ in range(R):
        t0 = time.perf_counter()
        sol = run()
        runs.append(_run_record(sol, time.perf_counter() - t0))
    rss_peak = _maxrss_mb()

    # at the goals' N, the same case warm-started from its neighbour's solution, as in a sweep
    warm = None
    if problem != BRACH and N == GOAL_N and neighbour_of(case, cases) is not None:
        src = neighbour_of(case, cases)
        start = study.solve_case(src, nodes=N)[0]
        warm_runs = []
        for _ in range(R):
            t0 = time.perf_counter()
            ws = study.solve_case(case, nodes=N, guess=start)[0]
            warm_runs.append(dict(_run_record(ws, time.perf_counter() - t0),
                                  crossrange_km=float(physics.crossrange(ws["phi"][-1]) / 1e3)))
        warm = dict(source=src.name, source_status=start.status.name,
                    source_iterations=int(start.iterations), runs=warm_runs)

    t0 = time.perf_counter()
    ver = sol.verify()
    t_verify = time.perf_counter() - t0
    names = [v.name for v in spec.states]
    te = dict(ver.terminal_errors)
    check = dict(success=bool(ver.success), verify_s=t_verify,
                 path_max_violation={k: float(d["max_violation"]) for k, d in ver.path.items()},
                 bounds_max_violation=max([0.0] + [float(v) for v in ver.bounds.values()]))
    if problem == BRACH:
        out_obj = dict(objective_name="t_f [s]", objective=float(sol.tf), objective_reint=float(sol.tf))
        check.update(terminal={"x [m]": te.get("x"), "y [m]": te.get("y")})
    else:
        i_phi = names.index("phi")
        out_obj = dict(objective_name="crossrange [km]",
                       objective=float(physics.crossrange(sol["phi"][-1]) / 1e3),
                       objective_reint=float(physics.crossrange(ver.X[-1, i_phi]) / 1e3))
        check.update(terminal={"h [m]": te.get("r"), "V [m/s]": te.get("V"),
                               "gamma [deg]": None if te.get("gamma") is None else math.degrees(te["gamma"])})
    return dict(kind="scvx", problem=problem, N=N, repeats=R, grid=grid, primer=primer_rec, runs=runs,
                rss_start_mb=rss_start, rss_import_mb=rss_import, rss_peak_mb=rss_peak,
                check=check, warm=warm, **out_obj)


def _load_guess(job):
    gp = job.get("guess_path")
    if gp and os.path.exists(gp):
        d = np.load(gp)
        return d["t"], d["X"], d["U"], float(d["tf"]), "scvx_reentry's initial guess"
    return None


def _worker_peer(job: dict) -> dict:
    rss_start = _maxrss_mb()
    try:
        import casadi
    except ImportError:
        return dict(kind="peer", problem=job["problem"], N=job["N"], error="casadi is not installed")
    problem, N, R = job["problem"], int(job["N"]), int(job["repeats"])
    n_int = N - 1
    g = _load_guess(job)
    if problem == BRACH:
        sys.path.insert(0, str(BENCH_DIR))
        import nlp_brachistochrone as nb
        if g is None:
            samples, guess_label = None, "the peer's own default guess"
        else:
            t, X, U, tf, guess_label = g
            samples = (t, X.T, U.T, tf)

        def run():
            return nb.solve_case(n_intervals=n_int, guess=samples)
    else:
        sys.path.insert(0, str(REFERENCE_DIR))
        import nlp_reference as nr
        veh, lim, drag = job["vehicle"], job["heat_limit_MW"], job["drag"]
        if g is None:
            samples, guess_label = None, "nlp_reference.first_guess (the script's own forward simulation)"
        else:
            t, X, U, tf, guess_label = g
            Z = np.vstack([nr.to_scaled(X[j]) for j in range(X.shape[0])]).T
            samples = (t, Z, U.T.copy(), tf)

        mesh0 = tuple(job.get("peer_mesh", PEER_MESH))

        def run(samples=samples, mesh=mesh0):
            return nr.solve_case(veh, lim, drag, n_intervals=n_int, guess=samples, mesh=mesh, verify=False)
    rss_import = _maxrss_mb()

    def record(res, wall):
        """One timed peer solve as the page reads it."""
        if problem == BRACH:
            ipopt_s, obj = res["ipopt_s"], res["T_s"]
            stages = [dict(N=n_int, status=res["status"], iter=int(res["iter"]), time_s=round(res["ipopt_s"], 2))]
        else:
            ipopt_s, obj = float(sum(s["time_s"] for s in res["stages"])), res["Rcross_km"]
            stages = res["stages"]
        return dict(status=res["status"], success=bool(res["success"]), iterations=int(res["iter"]),
                    iterations_total=int(sum(s["iter"] for s in stages)), stages=stages,
                    wall_s=wall, ipopt_s=float(ipopt_s), objective=float(obj), T_s=float(res["T_s"]))

    runs, res, fallback = [], None, None
    for _ in range(R):
        t0 = time.perf_counter()
        res = run()
        runs.append(record(res, time.perf_counter() - t0))
        if not res["success"]:
            break
    if not res["success"] and problem != BRACH:
        # from the scvx guess IPOPT failed: the script's own path (its first guess and
        # mesh continuation 50 -> 100 -> 200 -> n), reported as a fallback
        t0 = time.perf_counter()
        res = run(samples=None, mesh=(50, 100, 200))
        fallback = dict(status=res["status"], success=bool(res["success"]), iterations=int(res["iter"]),
                        wall_s=time.perf_counter() - t0, objective=float(res["Rcross_km"]),
                        stages=res["stages"])
    rss_peak = _maxrss_mb()
    # at the goals' N, warm-started from its neighbour's solution, as the scvx worker does
    # (the neighbour solved by the script's own path; then the same procedure as above)
    warm = None
    cases = seed_cases()
    src = neighbour_of(cases[problem], cases) if problem != BRACH else None
    if N == GOAL_N and src is not None:
        start = nr.solve_case(src.vehicle, src.heat_limit_MW, src.drag, n_intervals=n_int,
                              verify=False)
        warm_runs = []
        for _ in range(R if start["success"] else 0):
            t0 = time.perf_counter()
            w = run(samples=start["raw"])
            warm_runs.append(record(w, time.perf_counter() - t0))
        warm = dict(source=src.name, source_status=start["status"], runs=warm_runs)
    check = {}
    if res["success"]:
        if problem == BRACH:
            c = nb.reintegrate(res["raw"])
            check = dict(success=c["success"], terminal={"x [m]": c["x_final_err_m"], "y [m]": c["y_final_err_m"]},
                         objective_reint=c["T_s"])
        else:
            raw = res["raw"]
            c = nr.reintegrate(nr.VEHICLES[veh], nr.DRAG_K[drag], raw[0], raw[2], raw[3])
            check = dict(success=c["success"], terminal={"h [m]": c["h_final_err_m"], "V [m/s]": c["V_final_err_mps"],
                                                         "gamma [deg]": c["gamma_final_err_deg"]},
                         objective_reint=c["Rcross_km"])
    return dict(kind="peer", problem=problem, N=N, n_intervals=n_int, repeats=R, guess=guess_label,
                casadi=casadi.__version__, runs=runs, fallback=fallback, check=check, warm=warm,
                rss_start_mb=rss_start, rss_import_mb=rss_import, rss_peak_mb=rss_peak)


def _worker_main(job_json: str, out_path: str) -> int:
    job = json.loads(job_json)
    try:
        res = _worker_scvx(job) if job["kind"] == "scvx" else _worker_peer(job)
    except Exception as exc:  # reported on the page, the run goes on
        import traceback
        res = dict(kind=job["kind"], problem=job["problem"], N=job["N"],
                   error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc()[-3000:])
    with open(out_path, "w") as fh:
        json.dump(res, fh, default=float)
    return 0


def _spawn(job: dict, tmpdir: str, threads: int) -> dict:
    out = os.path.join(tmpdir, f"res_{job['kind']}_{job['problem']}_{job['N']}.json")
    env = dict(os.environ)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, str(threads))
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    cmd = [sys.executable, str(Path(__file__).resolve()), "--_worker", json.dumps(job), "--_result", out]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=str(ROOT), env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0 or not os.path.exists(out):
        return dict(kind=job["kind"], problem=job["problem"], N=job["N"], process_s=wall,
                    error=f"worker exited with code {proc.returncode}", stderr=proc.stderr[-3000:])
    with open(out) as fh:
        res = json.load(fh)
    res["process_s"] = wall
    return res


# ----------------------------------------------------------------------------------------
# environment
# ----------------------------------------------------------------------------------------
def _version(pkg):
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return None


def _git(*args):
    try:
        return subprocess.run(["git", *args], cwd=str(ROOT), capture_output=True, text=True,
                              timeout=30).stdout
    except Exception:
        return ""


def machine_info() -> dict:
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    dirty = [ln[3:] for ln in _git("status", "--porcelain").splitlines() if ln.strip()]
    return dict(cpu=cpu, cpu_count=os.cpu_count(), platform=platform.platform(),
                python=platform.python_version(),
                versions={k: _version(k) for k in ("scvx-reentry", "cvxpy", "clarabel", "casadi", "numpy",
                                                   "scipy", "matplotlib", "numba")},
                commit=_git("rev-parse", "--short", "HEAD").strip(), dirty=dirty,
                loadavg_start=list(os.getloadavg()) if hasattr(os, "getloadavg") else None)


# ----------------------------------------------------------------------------------------
# statistics
# ----------------------------------------------------------------------------------------
def run_time(r: dict) -> float:
    """Seconds of one solve without the compile (nonzero only if the solve was not cached)."""
    return r["total_s"] - (0.0 if r["cached"] else r["compile_s"])


def scvx_stats(res: dict) -> dict:
    runs = res["runs"]
    t = np.array([run_time(r) for r in runs])
    it = np.array([r["iterations"] for r in runs])
    med = float(np.median(t))
    k = int(np.argmin(np.abs(t - med)))
    sums = {key: float(np.mean([r.get(key, 0.0) for r in runs]))
            for key in ("t_discretize", "t_cvxpy", "t_solver", "t_other", "t_active_set")}
    tot = float(np.mean([r["total_s"] for r in runs]))
    clarabel = max(sums["t_solver"] - sums["t_active_set"], 1e-12)
    fine_it = max(int(runs[k].get("fine_iterations", runs[k]["iterations"])), 1)
    fine = {key: float(np.mean([r.get(key, 0.0) for r in runs]))
            for key in ("fine_t_iteration", "fine_t_solver", "fine_t_active_set")}
    fine_clarabel = fine["fine_t_solver"] - fine["fine_t_active_set"]
    return dict(median_s=med, min_s=float(t.min()), max_s=float(t.max()), iterations=int(runs[k]["iterations"]),
                fine_iterations=fine_it, grids=runs[k].get("grids", []),
                grids_text=" + ".join(f"{g['iterations']} on {g['nodes']}" for g in runs[k].get("grids", [])),
                # per iteration on the requested grid: whole iteration, QP solvers, outside them
                fine_iter_s=fine["fine_t_iteration"] / fine_it, fine_solver_s=fine["fine_t_solver"] / fine_it,
                fine_clarabel_s=fine_clarabel / fine_it,
                fine_outside_pct=100.0 * (fine["fine_t_iteration"] - fine["fine_t_solver"])
                / max(fine["fine_t_solver"], 1e-12),
                fine_outside_clarabel_pct=100.0 * (fine["fine_t_iteration"] - fine_clarabel)
                / max(fine_clarabel, 1e-12),
                iter_set=sorted(set(it.tolist())), rejected=int(runs[k]["rejected"]),
                per_iter_s=float(np.median(t / np.maximum(it, 1))), status=runs[k]["status"],
                success=all(r["success"] for r in runs), total_mean_s=tot,
                # everything but the QP solvers (Clarabel, working set) against them
                outside_pct=100.0 * (tot - sums["t_solver"]) / max(sums["t_solver"], 1e-12),
                outside_clarabel_pct=100.0 * (tot - clarabel) / clarabel,
                all_cached=all(r["cached"] for r in runs), compile_in_runs=any(not r["cached"] for r in runs),
                objective_spread=float(np.ptp([r["objective"] for r in runs])), **sums)


def peer_stats(res: dict) -> dict:
    runs = res["runs"]
    t = np.array([r["wall_s"] for r in runs])
    ok = [r for r in runs if r["success"]]
    last = runs[-1]
    return dict(median_s=float(np.median(t)), min_s=float(t.min()), max_s=float(t.max()),
                ipopt_s=float(np.median([r["ipopt_s"] for r in runs])), iterations=last["iterations"],
                iterations_total=last.get("iterations_total", last["iterations"]),
                stages=" -> ".join(str(x["N"]) for x in last.get("stages", [])) or "–",
                status=last["status"], success=bool(ok) and len(ok) == len(runs), objective=last["objective"],
                per_iter_s=float(np.median(t / np.maximum([r.get("iterations_total", r["iterations"])
                                                           for r in runs], 1))))


def fit_slope(Ns, ts):
    Ns, ts = np.asarray(Ns, float), np.asarray(ts, float)
    m = np.isfinite(ts) & (ts > 0)
    if m.sum() < 2:
        return None
    return float(np.polyfit(np.log(Ns[m]), np.log(ts[m]), 1)[0])


# ----------------------------------------------------------------------------------------
# the page
# ----------------------------------------------------------------------------------------
def _f(x, fmt="{:.2f}", none="–"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return none
    return fmt.format(x)


def _err_text(term: dict) -> str:
    return ", ".join(f"{k.split(' ')[0]} {v:.1e}" for k, v in term.items() if v is not None) or "–"


def _ok(results, kind):
    return [r for r in results if r.get("kind") == kind and "error" not in r]


def evaluate_goals(data: dict) -> list[dict]:
    scvx = {(r["problem"], r["N"]): r for r in _ok(data["results"], "scvx")}
    peer = {(r["problem"], r["N"]): r for r in _ok(data["results"], "peer") if r["runs"]}
    # the goals are about the cases with a solution: WR_5 (no viable solution) only in the tables
    seeds = [p for p in data["problems"] if p != BRACH and p not in SKIP_BY_DEFAULT]
    goals = []

    def verdict(vals):
        if not vals:
            return "not measured"
        return "PASS" if all(vals) else "MISS"

    def at_goal_n():
        """``(case, record, stats)`` of every seed case measured at N = GOAL_N."""
        for p in seeds:
            s = scvx.get((p, GOAL_N))
            if s is not None:
                yield p, s, scvx_stats(s)

    # (1)
    parts, oks = [], []
    for p in seeds:
        s, q = scvx.get((p, GOAL_N)), peer.get((p, GOAL_N))
        if s is None or q is None:
            continue
        ss, qs = scvx_stats(s), peer_stats(q)
        ratio = ss["median_s"] / qs["median_s"]
        # signed: the seed cases maximize the crossrange, a positive gap is a better one
        gap = 100.0 * (s["objective"] - qs["objective"]) / abs(qs["objective"])
        ok = ratio <= GOAL_RATIO and gap >= -GOAL_GAP and ss["success"] and qs["success"]
        oks.append(ok)
        parts.append(f"{p}: {ss['median_s']:.2f} s / {qs['median_s']:.2f} s = **{ratio:.1f}x** "
                     f"(against the IPOPT calls alone, {qs['ipopt_s']:.2f} s: "
                     f"{ss['median_s'] / qs['ipopt_s']:.1f}x), "
                     f"crossrange {s['objective']:.2f} vs {qs['objective']:.2f} km, gap **{gap:+.3f} %**"
                     + ("" if ss["success"] and qs["success"] else f" ({ss['status']} / {qs['status']})"))
    goals.append(dict(goal=f"(1) per solve at N = {GOAL_N}: scvx time / peer time <= {GOAL_RATIO:g}, "
                           f"crossrange within {GOAL_GAP:g} % of the peer's or better (gap = (scvx - peer) / peer); "
                           "the verdict takes the peer's whole solve, which builds its CasADi graphs and "
                           "`nlpsol` objects every time (the like-for-like comparison with scvx's cached "
                           "compile is the one against the IPOPT calls alone, in parentheses)",
                      value="; ".join(parts) or "needs scvx and the peer at N = 100", verdict=verdict(oks)))
    # (2)
    parts, oks = [], []
    for p, s, ss in at_goal_n():
        oks.append(ss["fine_outside_pct"] < GOAL_OUTSIDE)
        out = ss["fine_iter_s"] - ss["fine_solver_s"]
        parts.append(f"{p}: {1e3 * out:.1f} ms vs {1e3 * ss['fine_solver_s']:.1f} ms = "
                     f"**{ss['fine_outside_pct']:.0f} %** (Clarabel alone: "
                     f"{1e3 * ss['fine_clarabel_s']:.1f} ms, outside it "
                     f"{ss['fine_outside_clarabel_pct']:.0f} %; {ss['fine_iterations']} iterations on N = {GOAL_N})")
    goals.append(dict(goal=f"(2) per iteration at N = {GOAL_N}: time outside the QP solvers (discretization, "
                           f"CVXPY, the loop) < {GOAL_OUTSIDE:g} % of the QP solvers' time (the Clarabel calls "
                           "and the working-set solves of hot starts and corrections), over the iterations on "
                           f"the N = {GOAL_N} grid (`IterationRecord.t_iteration` and `t_solver`)",
                      value="; ".join(parts) or "needs N = 100", verdict=verdict(oks)))
    # (3)
    parts, oks = [], []
    for p in seeds:
        a, b = scvx.get((p, GOAL_N)), scvx.get((p, GOAL_N_BIG))
        if a is None or b is None:
            continue
        sa, sb = scvx_stats(a), scvx_stats(b)
        ratio = sb["median_s"] / sa["median_s"]
        oks.append(ratio <= GOAL_GROWTH)
        parts.append(f"{p}: {sb['median_s']:.1f} s / {sa['median_s']:.1f} s = **{ratio:.1f}x** "
                     f"({sb['iterations']} vs {sa['iterations']} iterations)")
    goals.append(dict(goal=f"(3) a solve at N = {GOAL_N_BIG} at most {GOAL_GROWTH:g}x a solve at N = {GOAL_N}",
                      value="; ".join(parts) or f"needs N = {GOAL_N} and N = {GOAL_N_BIG}", verdict=verdict(oks)))
    # (4)
    parts, oks = [], []
    for p in seeds:
        for N in data["nodes"]:
            s = scvx.get((p, N))
            if s is None:
                continue
            r0, pr = s["runs"][0], s["primer"]
            oks.append(bool(r0["cached"]) and r0["compile_s"] == 0.0)
            parts.append(f"{p} N={N} after {pr['problem']}: cached_subproblem={r0['cached']}, "
                         f"compile {r0['compile_s']:.2f} s (first solve: {pr['compile_s']:.2f} s)")
    goals.append(dict(goal="(4) a second solve of the same structure (another heat limit / vehicle) pays no compile",
                      value="; ".join(parts) or "needs a seed case", verdict=verdict(oks)))
    # (5)
    parts, oks = [], []
    for p, s, ss in at_goal_n():
        oks.append(ss["success"] and ss["iterations"] <= GOAL_ITERS)
        parts.append(f"{p}: **{ss['iterations']}** ({ss['grids_text'] or ss['iterations']}; {ss['status']})")
    warm = [f"{p} {scvx_stats(s['warm'])['iterations']} (from {s['warm']['source']})"
            for p, s, _ in at_goal_n() if s.get("warm")]
    value = "; ".join(parts) or "needs N = 100"
    if warm:
        value += ("; not the goal's start, but as in a heat-limit sweep, from the solution of the "
                  "neighbouring case (section *Warm start from a neighbouring case*): " + ", ".join(warm))
    goals.append(dict(goal=f"(5) seed cases converge in at most {GOAL_ITERS} SCvx iterations at N = {GOAL_N} "
                           "(all iterations counted, those of the coarse grids of the grid continuation too; "
                           "from the case's own initial guess)",
                      value=value, verdict=verdict(oks)))
    return goals


def make_figures(data: dict, figdir: Path) -> dict:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figdir.mkdir(parents=True, exist_ok=True)
    scvx = _ok(data["results"], "scvx")
    peer = [r for r in _ok(data["results"], "peer") if r["runs"]]
    slopes = {}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.3))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, p in enumerate(data["problems"]):
        c = colors[i % len(colors)]
        for kind, rows, stats, fmt, extra, name in (("scvx", scvx, scvx_stats, "o-", {}, "scvx"),
                                                   ("peer", peer, peer_stats, "s--", {"mfc": "none"}, "IPOPT")):
            rs = sorted([r for r in rows if r["problem"] == p], key=lambda r: r["N"])
            if not rs:
                continue
            Ns = [r["N"] for r in rs]
            st = [stats(r) for r in rs]
            it_key = "fine_iter_s" if kind == "scvx" else "per_iter_s"
            for ax, key, lab in ((axes[0], "median_s", "solve"), (axes[1], it_key, "iteration")):
                ts = [s[key] for s in st]
                k = fit_slope(Ns, ts)
                slopes[(p, kind, lab)] = k
                ax.loglog(Ns, ts, fmt, color=c, **extra,
                          label=f"{p} {name}" + (f" (slope {k:.2f})" if k is not None else ""))
    from matplotlib.ticker import NullFormatter, ScalarFormatter
    allN = sorted({r["N"] for r in scvx} | {r["N"] for r in peer})
    for ax, title in ((axes[0], "wall time per solve (median)"), (axes[1], "wall time per iteration")):
        if allN:
            ax.set_xticks(allN)
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("nodes N")
        ax.set_ylabel("s")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.suptitle("cost growth (slope: numpy polyfit of log time on log N)", fontsize=10)
    fig.tight_layout()
    files = {}
    fn = figdir / "cost_growth.png"
    fig.savefig(fn, dpi=110)
    plt.close(fig)
    files["cost_growth"] = fn

    rows = sorted(scvx, key=lambda r: (data["problems"].index(r["problem"]), r["N"]))
    if rows:
        fig, ax = plt.subplots(figsize=(max(5, 0.7 * len(rows) + 2), 4))
        short = {BRACH: "brach."}
        labels = [f"{short.get(r['problem'], r['problem'])}\nN={r['N']}" for r in rows]
        bottom = np.zeros(len(rows))
        for key, lab in (("t_discretize", "discretization"), ("t_cvxpy", "CVXPY overhead"),
                         ("t_solver", "Clarabel"), ("t_other", "other")):
            vals = np.array([1e3 * scvx_stats(r)[key] / max(scvx_stats(r)["iterations"], 1) for r in rows])
            ax.bar(labels, vals, bottom=bottom, label=lab)
            bottom += vals
        ax.set_ylabel("ms per SCvx iteration")
        ax.set_title("where an SCvx iteration goes (mean over the R solves)", fontsize=9)
        ax.legend(fontsize=8)
        ax.tick_params(axis="x", labelsize=7)
        fig.tight_layout()
        fn = figdir / "breakdown.png"
        fig.savefig(fn, dpi=110)
        plt.close(fig)
        files["breakdown"] = fn
    return dict(files=files, slopes=slopes)


def render(data: dict, out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    figdir = out / "figures" / "performance"
    figs = make_figures(data, figdir)
    m = data["machine"]
    v = m["versions"]
    goals = evaluate_goals(data)
    L = []
    L.append("# Performance: scvx_reentry and an NLP peer\n")
    L.append("Generated by `benchmarks/run.py` (issue 4); every number and figure on this page comes from "
             "the run recorded below. Do not edit by hand: rerun the command.\n")
    L.append("## Run\n")
    dirty = m["dirty"]
    L.append(f"* command: `{data['command']}`")
    L.append(f"* date: {data['date']}; the run took {data['elapsed_s'] / 60:.1f} min")
    L.append(f"* commit: `{m['commit']}`" + (f", **working tree dirty** ({len(dirty)} changed/untracked paths: "
                                               f"{', '.join('`' + d + '`' for d in dirty[:12])}"
                                               f"{', ...' if len(dirty) > 12 else ''}): the code measured is the "
                                               "working tree, not exactly the commit" if dirty else ", clean tree"))
    L.append(f"* machine: {m['cpu'] or 'unknown CPU'}, {m['cpu_count']} logical CPUs, {m['platform']}; "
             f"load average at start {', '.join(f'{x:.2f}' for x in (m.get('loadavg_start') or []))}"
             + (f", at end {', '.join(f'{x:.2f}' for x in data['loadavg_end'])}" if data.get("loadavg_end") else ""))
    L.append(f"* Python {m['python']}; cvxpy {v.get('cvxpy')}, Clarabel {v.get('clarabel')}, "
             f"CasADi {v.get('casadi') or 'not installed'}, numpy {v.get('numpy')}, scipy {v.get('scipy')}")
    L.append(f"* numba {v['numba']}: the RK4 propagations and discretizations of the reentry model ran "
             "compiled (the `fast` extra, `Options.compiled_dynamics`), loaded from numba's on-disk cache "
             "in the first solve of each worker (the compilation itself, once per machine, is not timed)"
             if v.get("numba") else
             "* numba not installed: every propagation ran in numpy (`pip install '.[fast]'` compiles them)")
    L.append(f"* problems: {', '.join(data['problems'])}; scvx at N = {', '.join(map(str, data['nodes']))}, "
             f"R = {data['repeats']} solves each; peer at N = {', '.join(map(str, data['peer_nodes'])) or 'none'}")
    for note in data.get("notes", []):
        L.append(f"* {note}")
    L.append("")

    L.append("## Goals of issue 4\n")
    L.append("| goal | measured | verdict |\n|---|---|---|")
    for g in goals:
        L.append(f"| {g['goal']} | {g['value']} | **{g['verdict']}** |")
    L.append("")

    L.append("## What is measured\n")
    L.append(
        "* **scvx_reentry**: the seed cases through `problems.rizvi2012.study.solve_case(case, nodes=N)` "
        "(clustered grid, the library's default options, its constant-control initial guess); the "
        "brachistochrone through `scvx_reentry.solve(model, nodes=N)` (uniform grid, defaults). "
        "The defaults include the **grid continuation** (`Options.grid_continuation`, docs/algorithm.md): "
        "N = 100 is solved as 50 -> 100, N = 200 as 50 -> 100 -> 200, N = 400 as 50 -> 100 -> 200 -> 400, "
        "each grid from the coarser solution, and N = 50 directly; *iterations* count every grid's "
        "(*per grid* splits them), *solve time* is the whole sequence, *per iteration on N* is the "
        "mean `t_iteration` of the iterations on the requested grid only. "
        "The first solve of a configuration compiles every grid of its sequence. "
        "Each configuration runs in a fresh worker process, problem by problem, each N's scvx and peer workers "
        "back to back (`job_order`: the two sides of a ratio within a minute of each other, since this machine "
        "has phases of minutes in which whole workers run slower): `scvx_reentry.convex.clear_cache()`, then a "
        f"**first solve** that pays the compile (DPP canonicalization + first Clarabel call, `sol.timing['compile_s']`), "
        f"made on a problem of the same structure with other numbers (for a seed case its sibling case, e.g. WB_1 for "
        f"WB_1.5; stopped after {PRIMER_ITERATIONS} iteration since only its compile is wanted), then the R timed "
        "solves. **solve time** = `sol.timing['total_s']` (transcription, SCvx loop, subproblems; not the model "
        "declaration or the guess simulation), median of the R solves; if a timed solve was not cached its compile "
        "is subtracted. Split of a solve: discretization = sum of the history's `t_discretize`, CVXPY overhead = "
        "sum of `t_cvxpy` (CVXPY's parameter update, problem data and result unpacking around the solvers), "
        "QP solves = sum of `t_solver` (each Clarabel call including its setup, and every attempt of the "
        "working-set method, scvx_reentry/convex/active_set.py, on hot-started subproblems and second-order "
        "corrections, whether it solved the QP, KKT-checked, or handed it to Clarabel; `t_active_set` is that "
        "part), other = the rest of `total_s` (the loop's bookkeeping, cost evaluation, BFGS updates, ...); "
        "means over the R solves. Rejected = history records with `accepted == False`.")
    L.append(
        "* **peak memory**: `resource.getrusage(RUSAGE_SELF).ru_maxrss` of the worker process at the end of its "
        "solves (so it includes the interpreter and the imports: *after imports* gives that baseline); not "
        "tracemalloc, which would miss Clarabel's, IPOPT's and MUMPS' native allocations.")
    mesh = data.get("peer_mesh", list(PEER_MESH))
    mesh_txt = (f"with nlp_reference's mesh continuation: the grids of {', '.join(map(str, mesh))} intervals below "
                "the target are solved first, each from the previous solution (so N = 50 is one solve, N = 400 "
                f"four: {' -> '.join(map(str, [m for m in mesh if m < 399] + [399]))})" if mesh else
                "on the target grid directly (`mesh=()`, no continuation)")
    L.append(
        "* **NLP peer**: CasADi + IPOPT (MUMPS), separated Hermite-Simpson collocation on N - 1 uniform intervals "
        "(N nodes + N - 1 midpoints), tol 1e-8: `tests/reference/nlp_reference.py`'s `solve_case` for the seed cases "
        "and `benchmarks/nlp_brachistochrone.py` (the same transcription, one grid) for the brachistochrone. Its "
        "initial guess is **scvx_reentry's own initial guess** (sampled at 401 uniform times and passed as "
        f"`guess=`, in place of the script's `first_guess`), {mesh_txt}; only if IPOPT fails that way is the "
        "script's own path (`first_guess`: forward simulation at alpha = 12 deg, bank -30 deg, with mesh "
        "continuation 50 -> 100 -> 200 -> N) tried and reported as a fallback. **peer time** = wall time of "
        "`solve_case` (CasADi graphs, `nlpsol` creation, every stage's IPOPT, unpacking; no guess generation), "
        "median of R; *IPOPT* = the IPOPT calls alone (CasADi's function evaluations included). Building the "
        "graphs and `nlpsol` objects is the peer's counterpart of scvx's compile, which scvx caches and leaves "
        "out of its solve time, so *scvx / IPOPT calls* is the like-for-like ratio for repeated solves of one "
        "structure, *scvx / peer time* the one for a peer that rebuilds its NLP for every solve, as "
        "`solve_case` does. Iterations = of the last stage (all stages). The grids "
        "differ: scvx is first-order-hold on clustered nodes (seed cases), the peer Hermite-Simpson on uniform "
        "intervals, so part of the objective gap is discretization error.")
    L.append(
        "* **checks by re-integration**: scvx `sol.verify()` (DOP853, rtol 1e-10, the first-order-hold controls "
        "from the initial state); the peer's `reintegrate` (DOP853, rtol 1e-10, its piecewise-linear controls). "
        "Both are single shooting, so the terminal errors of the long reentry flights are sensitive; the "
        "re-integrated crossrange is shown next to the optimizer's. The gap of goal (1) compares the "
        "optimizers' own final crossranges.\n")

    scvx = sorted(_ok(data["results"], "scvx"), key=lambda r: (data["problems"].index(r["problem"]), r["N"]))
    peer = sorted([r for r in _ok(data["results"], "peer") if r["runs"]],
                  key=lambda r: (data["problems"].index(r["problem"]), r["N"]))
    L.append("## scvx_reentry\n")
    if scvx:
        L.append("| problem | N | status | iterations | per grid (grid continuation) | rejected | first-solve compile [s] | "
                 "solve [s] (min–max) | per iteration on N [ms] | objective | re-integrated | terminal errors (re-integration) | "
                 "peak RSS [MB] (after imports) |")
        L.append("|---|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---|---:|")
        for r in scvx:
            s = scvx_stats(r)
            its = s["iterations"] if len(s["iter_set"]) == 1 else "/".join(map(str, s["iter_set"]))
            L.append(f"| {r['problem']} | {r['N']} | {s['status']} | {its} | {s['grids_text'] or '–'} | {s['rejected']} | "
                     f"{r['primer']['compile_s']:.2f} | {s['median_s']:.2f} ({s['min_s']:.2f}–{s['max_s']:.2f}) | "
                     f"{1e3 * s['fine_iter_s']:.1f} | {r['objective']:.5f} | {r['objective_reint']:.5f} | "
                     f"{_err_text(r['check']['terminal'])} | {r['rss_peak_mb']:.0f} ({r['rss_import_mb']:.0f}) |")
        L.append("\nObjective: crossrange [km] for the seed cases, t_f [s] for the brachistochrone "
                 "(analytic optimum 1.80130 s).\n")
        L.append("### Split of a solve\n")
        L.append("| problem | N | discretization [s] | CVXPY overhead [s] | QP solves (Clarabel + working set) [s] | other [s] | total [s] | "
                 "(disc + CVXPY) / QP solves | QP iterations of the kept candidates (Clarabel interior-point, or working-set changes) |")
        L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
        for r in scvx:
            s = scvx_stats(r)
            tot = s["total_mean_s"]
            pct = (lambda x: f"{x:.2f} ({100 * x / tot:.0f} %)") if tot > 0 else (lambda x: f"{x:.2f}")
            k = int(np.argmin([abs(run_time(x) - s["median_s"]) for x in r["runs"]]))
            L.append(f"| {r['problem']} | {r['N']} | {pct(s['t_discretize'])} | {pct(s['t_cvxpy'])} | "
                     f"{pct(s['t_solver'])} | {pct(s['t_other'])} | {tot:.2f} | {s['outside_pct']:.0f} % | "
                     f"{r['runs'][k]['solver_iterations']} |")
        L.append("")
        if "breakdown" in figs["files"]:
            L.append(f"![time per iteration by part]({figs['files']['breakdown'].relative_to(out).as_posix()})\n")
    else:
        L.append("No scvx configuration finished.\n")

    warm = [r for r in scvx if r.get("warm")]
    if warm:
        L.append("### Warm start from a neighbouring case\n")
        L.append(f"At N = {GOAL_N}, each seed case solved again from the solution of the case a heat-limit "
                 "sweep would have solved just before it (`neighbour_of`: the same vehicle at the nearest "
                 "looser limit; for the loosest case, the nearest tighter one), that solution computed in the "
                 "same worker from its own guess, then R timed solves `study.solve_case(case, nodes=N, "
                 "guess=neighbour_solution)` with the same default options (grid continuation included). "
                 "The difference compares the crossrange with the one from the case's own guess above.\n")
        L.append("The NLP peer does the same where it ran at this N: the neighbour solved by the "
                 "script's own path (`nlp_reference.solve_case` from its `first_guess`), then R timed solves "
                 "from that solution by the procedure of its cold start (the same mesh continuation).\n")
        L.append("| problem | started from | status | iterations | per grid (grid continuation) | rejected | "
                 "solve [s] (min–max) | crossrange [km] | from its own guess [km] | difference | "
                 "peer: IPOPT iterations (all stages) | peer solve [s] | peer crossrange [km] | "
                 "scvx / peer time |")
        L.append("|---|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        peer_warm = {q["problem"]: q["warm"] for q in peer
                     if q["N"] == GOAL_N and q.get("warm") and q["warm"]["runs"]}
        for r in warm:
            w = r["warm"]
            ws = scvx_stats(w)
            its = ws["iterations"] if len(ws["iter_set"]) == 1 else "/".join(map(str, ws["iter_set"]))
            km = float(np.median([x["crossrange_km"] for x in w["runs"]]))
            pw = peer_warm.get(r["problem"])
            if pw is not None:
                ps = peer_stats(pw)
                peer_cols = (f"{ps['iterations']} ({ps['iterations_total']}); {ps['status']} | "
                             f"{ps['median_s']:.2f} | {ps['objective']:.2f} | "
                             f"{ws['median_s'] / ps['median_s']:.1f}x")
            else:
                peer_cols = "– | – | – | –"
            L.append(f"| {r['problem']} | {w['source']} ({w['source_status']}, {w['source_iterations']} "
                     f"iterations) | {ws['status']} | {its} | {ws['grids_text'] or '–'} | {ws['rejected']} | "
                     f"{ws['median_s']:.2f} ({ws['min_s']:.2f}–{ws['max_s']:.2f}) | {km:.2f} | "
                     f"{r['objective']:.2f} | {100 * (km - r['objective']) / abs(r['objective']):+.3f} % | "
                     f"{peer_cols} |")
        L.append("")

    L.append("## NLP peer (CasADi + IPOPT) and ratios\n")
    if not data.get("peer_available", True):
        L.append("**casadi is not installed** (`pip install '.[bench]'`): the peer was skipped.\n")
    elif peer:
        sidx = {(r["problem"], r["N"]): r for r in scvx}
        L.append("| problem | N (intervals) | stages | status | IPOPT iterations | peer solve [s] (min–max) | IPOPT [s] | "
                 "objective | re-integrated | terminal errors (re-integration) | peak RSS [MB] (after imports) | "
                 "scvx / peer time | scvx / IPOPT calls | objective gap (scvx − peer) |")
        L.append("|---|---:|---|---|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|")
        for q in peer:
            ps = peer_stats(q)
            s = sidx.get((q["problem"], q["N"]))
            ratio = ratio_ipopt = gap = "–"
            if s is not None:
                ss = scvx_stats(s)
                ratio = f"{ss['median_s'] / ps['median_s']:.1f}x"
                ratio_ipopt = f"{ss['median_s'] / ps['ipopt_s']:.1f}x"
                gap = f"{100 * (s['objective'] - ps['objective']) / abs(ps['objective']):+.4f} %"
            L.append(f"| {q['problem']} | {q['N']} ({q['n_intervals']}) | {ps['stages']} | {ps['status']} | "
                     f"{ps['iterations']} ({ps['iterations_total']}) | "
                     f"{ps['median_s']:.2f} ({ps['min_s']:.2f}–{ps['max_s']:.2f}) | {ps['ipopt_s']:.2f} | "
                     f"{ps['objective']:.5f} | {_f(q['check'].get('objective_reint'), '{:.5f}')} | "
                     f"{_err_text(q['check'].get('terminal', {}))} | {q['rss_peak_mb']:.0f} ({q['rss_import_mb']:.0f}) | "
                     f"{ratio} | {ratio_ipopt} | {gap} |")
            if q.get("fallback"):
                fb = q["fallback"]
                L.append(f"| ↳ fallback (own guess + mesh continuation) | | "
                         f"{' -> '.join(str(x['N']) for x in fb['stages'])} | {fb['status']} | {fb['iterations']} | "
                         f"{fb['wall_s']:.2f} | | {fb['objective']:.5f} | | | | | | |")
        guesses = sorted({q["guess"] for q in peer})
        L.append(f"\nPeer initial guess: {'; '.join(guesses)}.\n")
    else:
        L.append("No peer configuration ran.\n")

    L.append("## Cost growth\n")
    L.append(f"![cost growth]({figs['files']['cost_growth'].relative_to(out).as_posix()})\n")
    rows = []
    for p in data["problems"]:
        for who in ("scvx", "peer"):
            a, b = figs["slopes"].get((p, who, "solve")), figs["slopes"].get((p, who, "iteration"))
            if a is not None or b is not None:
                rows.append(f"| {p} | {'scvx_reentry' if who == 'scvx' else 'IPOPT'} | {_f(a)} | {_f(b)} |")
    if rows:
        L.append("Fitted exponent k of time ∝ N^k (numpy polyfit of log time on log N over the N measured):\n")
        L.append("| problem | solver | per solve | per iteration |\n|---|---|---:|---:|")
        L.extend(rows)
        L.append("")
    else:
        L.append("Fewer than two grid sizes per problem: no slope fitted.\n")

    errors = [r for r in data["results"] if "error" in r]
    skipped = data.get("skipped", {})
    if errors or skipped:
        L.append("## Not measured\n")
        for name, why in skipped.items():
            L.append(f"* {name}: skipped, {why}")
        for r in errors:
            L.append(f"* {r['kind']} {r['problem']} N={r['N']}: **failed**, {r['error']}")
        L.append("")
    page = out / "performance.md"
    page.write_text("\n".join(L) + "\n")
    return page


# ----------------------------------------------------------------------------------------
# driver
# ----------------------------------------------------------------------------------------
def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--quick", action="store_true",
                    help="brachistochrone + WB_1.5 at N = 50, 100, R = 1, peer at N = 100 (< 2 min)")
    ap.add_argument("--cases", nargs="+", default=None,
                    help=f"problems: {BRACH}, seed case names (WB_inf, WB_1.5, WB_1, WR_inf, WR_7.5, WR_5) or all "
                         "(default: brachistochrone and every seed case but WR_5)")
    ap.add_argument("--nodes", nargs="+", type=int, default=None, help="grid sizes N (default 50 100 200 400)")
    ap.add_argument("--repeats", type=int, default=None, help=f"timed solves per configuration (default {DEFAULT_REPEATS})")
    ap.add_argument("--peer-nodes", nargs="*", type=int, default=None,
                    help="N for the NLP peer (default: the same as --nodes; --quick: 100)")
    ap.add_argument("--no-peer", action="store_true", help="skip the NLP peer")
    ap.add_argument("--peer-mesh", nargs="*", type=int, default=None,
                    help="coarse interval counts the seed-case peer solves first, those below N - 1 "
                         f"(default {' '.join(map(str, PEER_MESH))}, nlp_reference's own; give none for a "
                         "single-grid solve from the guess)")
    ap.add_argument("--out", default="docs", help="folder of performance.md (figures in <out>/figures/performance)")
    ap.add_argument("--json", default=None, help="also write the raw results to this JSON file")
    ap.add_argument("--from-json", default=None, help="do not measure: render the page from a JSON of an earlier run")
    ap.add_argument("--threads", type=int, default=1, help="OMP/OPENBLAS/MKL threads of the workers (default 1)")
    ap.add_argument("--_worker", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--_result", default=None, help=argparse.SUPPRESS)
    return ap.parse_args(argv)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    a = parse_args(argv)
    if a._worker is not None:
        return _worker_main(a._worker, a._result)
    out = Path(a.out) if Path(a.out).is_absolute() else Path.cwd() / a.out
    if a.from_json:
        data = json.loads(Path(a.from_json).read_text())
        page = render(data, out)
        print(f"wrote {page}")
        return 0

    q = QUICK if a.quick else {}
    cases = seed_cases()
    req = a.cases or q.get("cases")
    skipped = {}
    if req is None:
        problems = [BRACH] + [c for c in cases if c not in SKIP_BY_DEFAULT]
        skipped = {c: why for c, why in SKIP_BY_DEFAULT.items() if c in cases}
    elif any(x.lower() == "all" for x in req):
        problems = [BRACH] + list(cases)
    else:
        problems = list(dict.fromkeys(normalize_case(x, cases) for x in req))
    nodes = sorted(set(a.nodes or q.get("nodes") or DEFAULT_NODES))
    repeats = a.repeats or q.get("repeats") or DEFAULT_REPEATS
    peer_nodes = sorted(set(a.peer_nodes if a.peer_nodes is not None else (q.get("peer_nodes") or nodes)))
    peer_available = find_spec("casadi") is not None
    peer_mesh = list(PEER_MESH) if a.peer_mesh is None else sorted(set(a.peer_mesh))
    notes = []
    if a.no_peer:
        peer_nodes = []
        notes.append("NLP peer not run (--no-peer)")
    elif not peer_available:
        notes.append("**casadi is not installed**: the NLP peer was skipped (install the `bench` extra)")
        peer_nodes = []
    if a.threads != 1:
        notes.append(f"workers with {a.threads} BLAS/OpenMP threads")
    else:
        notes.append("workers single-threaded (OMP/OPENBLAS/MKL_NUM_THREADS=1 unless set), one at a time")

    cmd = "python benchmarks/run.py" + ("" if not argv else " " + " ".join(shlex.quote(x) for x in argv))
    data = dict(command=cmd, date=_dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
                machine=machine_info(), problems=problems, nodes=nodes, repeats=repeats,
                peer_nodes=peer_nodes, peer_mesh=peer_mesh, peer_available=peer_available, skipped=skipped,
                notes=notes, results=[])
    jobs = []
    with tempfile.TemporaryDirectory(prefix="scvx_bench_") as tmp:
        for p in problems:
            gpath = os.path.join(tmp, f"guess_{p}.npz")
            extra = {}
            if p != BRACH:
                c = cases[p]
                extra = dict(vehicle=c.vehicle, heat_limit_MW=c.heat_limit_MW, drag=c.drag)
            for N in nodes:
                jobs.append(dict(kind="scvx", problem=p, N=N, repeats=repeats, guess_path=gpath, **extra))
            for N in peer_nodes:
                jobs.append(dict(kind="peer", problem=p, N=N, repeats=repeats, guess_path=gpath,
                                 peer_mesh=peer_mesh, **extra))
        jobs = job_order(jobs, problems)
        t_start = time.perf_counter()
        for i, job in enumerate(jobs, 1):
            print(f"[{i}/{len(jobs)}] {job['kind']:4s} {job['problem']} N={job['N']} R={job['repeats']} ...",
                  end="", flush=True)
            res = _spawn(job, tmp, a.threads)
            data["results"].append(res)
            if "error" in res:
                print(f" FAILED ({res['process_s']:.1f} s): {res['error']}", flush=True)
                tb = res.get("traceback") or res.get("stderr")
                if tb:
                    print("    " + tb.strip().splitlines()[-1], flush=True)
            elif res["kind"] == "scvx":
                s = scvx_stats(res)
                print(f" {res['process_s']:.1f} s: {s['status']}, {s['iterations']} it, {s['rejected']} rejected, "
                      f"solve {s['median_s']:.2f} s, compile {res['primer']['compile_s']:.2f} s, "
                      f"objective {res['objective']:.4f}, {res['rss_peak_mb']:.0f} MB", flush=True)
            else:
                s = peer_stats(res)
                print(f" {res['process_s']:.1f} s: {s['status']}, {s['iterations']} it, solve {s['median_s']:.2f} s, "
                      f"objective {s['objective']:.4f}, {res['rss_peak_mb']:.0f} MB", flush=True)
        data["elapsed_s"] = time.perf_counter() - t_start
    data["loadavg_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(data, indent=1, default=float))
        print(f"wrote {a.json}")
    page = render(data, out)
    print(f"wrote {page} ({data['elapsed_s']:.0f} s of measurement)")
    for g in evaluate_goals(data):
        print(f"  {g['verdict']:12s} {g['goal']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
