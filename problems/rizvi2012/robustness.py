"""Robust convergence: the same case from many different initial guesses (20 by default).

Run ``python -m problems.rizvi2012.robustness [--cases WB_inf WB_1] [--guesses 20]
[--seed 2012] [--out docs] [--options JSON]``: solves each case from ``--guesses`` guesses
made by :func:`random_guess` (seeded, so the run is reproducible) with the study's options
(or those changed by ``--options``, e.g. ``'{"coarse_substeps": null}'``) and grid,
and writes ``docs/robustness.md`` and ``docs/figures/rizvi2012/robustness.png``: status,
crossrange, iterations and time of every run, and the spread of the converged crossranges
around the independent IPOPT reference (tests/reference/data).

The guesses need no knowledge of the answer:

* ``simulation`` (half of them): a forward simulation at constant angle of attack
  alpha ~ U(5, 25) deg and bank sigma ~ U(-60, -5) deg, switched at a speed of
  U(1.5, 3) times the terminal speed to a straight-line blend to the terminal state
  (:func:`scvx_reentry.reentry.constant_control_guess`);
* ``linear`` (the other half): every state linear in time from the entry state to the
  terminal state, with the free final longitude and latitude drawn from U(0, 0.15) rad, the
  final time from U(300, 900) s and constant controls alpha ~ U(5, 25) deg,
  sigma ~ U(-60, -5) deg.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from scvx_reentry import Guess, Options, physics, reentry, solve, solve_continuation
from scvx_reentry.transcription import Grid

from .cases import CASES, Case
from .make_docs import _git
from .study import GRID_CLUSTERING, STUDY_OPTIONS, model_of

__all__ = ["random_guess", "random_guesses", "run"]

DEG = np.pi / 180
REFERENCE = Path(__file__).resolve().parents[2] / "tests" / "reference" / "data"


def random_guess(rng: np.random.Generator, vehicle, kind: str) -> Guess:
    """One random initial guess of the study's entry (see the module docstring)."""
    alpha = rng.uniform(5, 25) * DEG
    sigma = rng.uniform(-60, -5) * DEG
    if kind == "simulation":
        return reentry.constant_control_guess(vehicle, alpha=alpha, sigma=sigma,
                                              blend_speed_factor=rng.uniform(1.5, 3.0))
    if kind != "linear":
        raise ValueError(f"guess kind {kind!r}: must be 'simulation' or 'linear'")
    entry, term = reentry.EntryConditions(), reentry.TerminalConditions()
    R = physics.R_EARTH
    tf = rng.uniform(300, 900)
    t = np.linspace(0.0, tf, 50)
    s = t / tf
    start = dict(r=R + entry.h, theta=entry.theta, phi=entry.phi, V=entry.V,
                 gamma=entry.gamma, psi=entry.psi)
    end = dict(r=R + term.h, theta=rng.uniform(0, 0.15), phi=rng.uniform(0, 0.15),
               V=term.V, gamma=term.gamma, psi=entry.psi)
    states = {k: start[k] + (end[k] - start[k]) * s for k in start}
    controls = dict(alpha=np.full_like(t, alpha), sigma=np.full_like(t, sigma))
    return Guess(t=t, states=states, controls=controls)


def random_guesses(case: Case, veh, seed: int, count: int):
    """The ``count`` random guesses that :func:`run` solves ``case`` from with ``seed``,
    as ``(kind, guess)``: a forward simulation and a linear interpolation in turn, each
    drawn from one generator seeded by ``(seed, the case's index)``."""
    rng = np.random.default_rng([seed, CASES.index(case)])
    for i in range(count):
        kind = "simulation" if i % 2 == 0 else "linear"
        yield kind, random_guess(rng, veh, kind)


def _reference_crossrange(case: Case) -> float:
    lim = "inf" if case.heat_limit_MW is None else f"{case.heat_limit_MW:.1f}"
    data = json.loads((REFERENCE / f"rizvi2012_{case.vehicle}_{lim}.json").read_text())
    return float(data["Rcross_km"])


# heat limits (MW/m^2) of the continuation runs: from a limit the vehicle does not reach
# to the case's own, each stage started from the last solution
CONTINUATION_MW = (10.0, 2.0, 1.5, 1.2)


def run(case: Case, guesses: int, seed: int, nodes: int = 100,
        continuation: bool = False, ipopt_check: bool = False,
        options: Options = STUDY_OPTIONS) -> list[dict]:
    """Solve ``case`` from ``guesses`` random guesses; one dict per run.

    With ``continuation`` (cases with a heat limit), every run is a
    :func:`scvx_reentry.solve_continuation` along the heat limit through
    ``CONTINUATION_MW`` (the loose values above the case's limit) to the case's limit.
    With ``ipopt_check``, every run that converged outside 0.5 % of the reference is
    polished by IPOPT (:func:`ipopt_from`): if IPOPT stays near it, the point is a local
    optimum of the NLP too, not an artefact of SCvx. ``options``: the study's by default.
    """
    ref = _reference_crossrange(case)
    model, veh = model_of(case)
    spec = model.freeze()
    tau = Grid.clustered(nodes, GRID_CLUSTERING).tau
    label = case.name + (" continuation" if continuation else "")
    rows = []
    for i, (kind, guess) in enumerate(random_guesses(case, veh, seed, guesses)):
        t0 = time.perf_counter()
        if continuation:
            path = [v for v in CONTINUATION_MW if v > case.heat_limit_MW] + [case.heat_limit_MW]
            stages = solve_continuation(spec, "qdot_max", [v * 1e6 for v in path],
                                        guess=guess, nodes=tau, options=options)
            sol = stages[-1]  # the last stage solved (not CONVERGED if it stopped early)
            stage_text = " -> ".join(
                f"{v:g}: {physics.crossrange(st['phi'][-1]) / 1e3:.1f} km"
                for v, st in zip(path, stages))
            iterations = sum(st.iterations for st in stages)
        else:
            sol = solve(spec, nodes=tau, guess=guess, options=options)
            stage_text, iterations = "", sol.iterations
        complete = not continuation or len(stages) == len(path)
        rows.append(dict(case=label, run=i, kind=kind,
                         status=sol.status.value if complete else "stage " + sol.status.value,
                         Rcross_km=float(physics.crossrange(sol["phi"][-1]) / 1e3),
                         iterations=iterations, solve_s=time.perf_counter() - t0,
                         stages=stage_text,
                         message=sol.message if not sol.success else ""))
        r = rows[-1]
        if (ipopt_check and r["status"] == "converged"
                and abs(r["Rcross_km"] / ref - 1) > 5e-3):
            r["ipopt_km"] = ipopt_from(case, sol)
        print(f"  {label} run {i:2d} ({kind:10s}): {r['status']:15s} "
              f"R_cross {r['Rcross_km']:8.2f} km, {r['iterations']:3d} it, "
              f"{r['solve_s']:5.1f} s {stage_text}", flush=True)
    return rows


def ipopt_from(case: Case, sol, n_intervals: int = 99) -> float | None:
    """Crossrange (km) IPOPT reaches from ``sol`` on the reference NLP (Hermite-Simpson,
    ``n_intervals``; tests/reference/nlp_reference.py, needs the ``bench`` extra), or None
    when CasADi is missing or IPOPT fails."""
    import sys

    try:
        import casadi  # noqa: F401
    except ImportError:
        return None
    sys.path.insert(0, str(REFERENCE.parent))
    import nlp_reference as nr

    tt = np.linspace(0.0, sol.tf, 4 * n_intervals + 1)
    X = np.array([sol.interpolate(k, tt) for k in ("r", "theta", "phi", "V", "gamma", "psi")])
    U = np.array([sol.interpolate(k, tt) for k in ("alpha", "sigma")])
    Z = np.vstack([nr.to_scaled(X[:, j]) for j in range(X.shape[1])]).T
    res = nr.solve_case(case.vehicle, case.heat_limit_MW, case.drag, n_intervals=n_intervals,
                        guess=(tt, Z, U, sol.tf), mesh=(), verify=False)
    return float(res["Rcross_km"]) if res["success"] else None


def write_docs(results: dict, out: Path, command: str, seed: int, git_state: str,
               changes: dict | None = None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_dir = out / "figures" / "rizvi2012"
    fig_dir.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, len(results), figsize=(5 * len(results), 3.6), squeeze=False)
    guesses = max((len(rows) for _, rows in results.values()), default=0)
    opts = ("the study's options (library defaults)" if not changes else
            "the study's options (library defaults) changed by " +
            ", ".join(f"`{k} = {v!r}`" for k, v in changes.items()))
    lines = [f"# Robust convergence from {guesses} initial guesses", "",
             f"Generated by `{command}` at commit {git_state} (seed {seed}). Each case of the "
             f"seed study is solved at N = 100 clustered nodes with {opts} "
             "from random initial guesses made by "
             "`problems.rizvi2012.robustness.random_guess`: half are forward simulations "
             "at a random constant angle of attack and bank, half are straight lines "
             "between the entry and terminal states with a random final time and random "
             "final longitude and latitude (see the module docstring for the "
             "distributions). A run counts as a success when it ends CONVERGED with a "
             "crossrange within 0.5 % of the independent IPOPT reference "
             "(tests/reference/data, N = 400).", ""]
    for ax, (name, (case, rows)) in zip(axes[0], results.items()):
        ref = _reference_crossrange(case)
        conv = [r for r in rows if r["status"] == "converged"]
        ok = [r for r in conv if abs(r["Rcross_km"] / ref - 1) <= 5e-3]
        dev = np.array([100 * (r["Rcross_km"] / ref - 1) for r in conv])
        its = np.array([r["iterations"] for r in conv])
        secs = np.array([r["solve_s"] for r in conv])
        lines += [f"## {name}", "",
                  f"**{len(ok)} of {len(rows)}** runs converged within 0.5 % of the reference "
                  f"crossrange {ref:.1f} km; {len(conv)} ended CONVERGED."]
        if conv:
            lines += [f"Converged runs: crossrange deviation from the reference "
                      f"{dev.min():+.3f} % to {dev.max():+.3f} % (median {np.median(dev):+.3f} "
                      f"%), iterations {its.min()}-{its.max()} (median {int(np.median(its))}), "
                      f"solve time {secs.min():.1f}-{secs.max():.1f} s (median "
                      f"{np.median(secs):.1f} s)."]
        cont = any(r.get("stages") for r in rows)
        polished = [r for r in rows if "ipopt_km" in r]
        if cont:
            lines += ["", "Every run is a `solve_continuation` along the heat limit (MW/m^2, "
                      "stage by stage, each from the last solution); iterations and time are "
                      "those of all stages."]
        if polished:
            got = [r["ipopt_km"] for r in polished if r["ipopt_km"] is not None]
            below = [v for v in got if v / ref - 1 < -5e-3]
            up = len(got) - len(below)
            one = len(polished) == 1
            text = ("IPOPT was started from "
                    + ("the run" if one else f"each of the {len(polished)} runs")
                    + " that converged outside 0.5 % (column *IPOPT from it*: the reference "
                    "NLP, Hermite-Simpson with 99 intervals, a different transcription). ")
            span = (f"{below[0]:.1f} km" if len(below) == 1 else
                    f"{min(below):.1f}-{max(below):.1f} km") if below else ""
            if below:
                text += ((f"From it IPOPT stays more than 0.5 % below the reference ({span}): "
                          "a local optimum of the NLP as well. ") if one else
                         (f"From {len(below)} of them it stays more than 0.5 % below the "
                          f"reference ({span}): local optima of the NLP as well. "))
            if up:
                text += (("From it IPOPT reaches the reference within 0.5 %: near that point "
                          "the two transcriptions' landscapes differ. ") if one else
                         (f"From {up} it reaches the reference within 0.5 %: near those "
                          "points the two transcriptions' landscapes differ. "))
            if len(got) < len(polished):
                text += f"IPOPT failed from {len(polished) - len(got)}."
            lines += ["", text.strip()]
        head = "| run | guess | status | R_cross km | vs reference | iterations | time s |"
        rule = "|---|---|---|---|---|---|---|"
        if polished:
            head, rule = head + " IPOPT from it km |", rule + "---|"
        if cont:
            head, rule = head + " stages |", rule + "---|"
        lines += ["", head, rule]
        for r in rows:
            row = (f"| {r['run']} | {r['kind']} | {r['status']} | {r['Rcross_km']:.2f} | "
                   f"{100 * (r['Rcross_km'] / ref - 1):+.3f} % | {r['iterations']} | "
                   f"{r['solve_s']:.1f} |")
            if polished:
                v = r.get("ipopt_km")
                row += " – |" if "ipopt_km" not in r else (" failed |" if v is None else f" {v:.2f} |")
            if cont:
                row += f" {r.get('stages', '')} |"
            lines.append(row)
        bad = [r for r in rows if r["status"] != "converged"]
        if bad:
            lines += ["", "Runs that did not converge:", ""]
            lines += [f"* run {r['run']} ({r['kind']}): {r['status']}: {r['message'][:300]}"
                      for r in bad]
        lines.append("")
        colors = ["tab:green" if r in ok else "tab:red" for r in rows]
        ax.scatter([r["run"] for r in rows],
                   [100 * (r["Rcross_km"] / ref - 1) for r in rows], c=colors)
        ax.axhspan(-0.5, 0.5, color="0.9")
        ax.set_xlabel("run (even: simulation guess, odd: linear guess)")
        ax.set_ylabel("R_cross vs IPOPT reference, %")
        ax.set_title(f"{name}: {len(ok)}/{len(rows)} within 0.5 %")
    fig.tight_layout()
    fig.savefig(fig_dir / "robustness.png", dpi=110)
    plt.close(fig)
    lines += ["![crossrange of every run](figures/rizvi2012/robustness.png)", ""]
    path = out / "robustness.md"
    path.write_text("\n".join(lines))
    return path


def _task(args):
    # the option changes travel as a dict: Options holds a mappingproxy, which does not
    # pickle to a worker process
    case, guesses, seed, continuation, ipopt_check, changes = args
    return run(case, guesses, seed, continuation=continuation, ipopt_check=ipopt_check,
               options=STUDY_OPTIONS.replace(**changes))


def main(argv=None) -> int:
    from concurrent.futures import ProcessPoolExecutor

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--cases", nargs="*", default=["WB_inf", "WB_1"])
    p.add_argument("--continuation", nargs="*", default=["WB_1"],
                   help="cases also run by heat-limit continuation (CONTINUATION_MW)")
    p.add_argument("--ipopt-check", action="store_true",
                   help="polish every converged run outside 0.5 %% with IPOPT (bench extra)")
    p.add_argument("--guesses", type=int, default=20)
    p.add_argument("--seed", type=int, default=2012)
    p.add_argument("--jobs", type=int, default=1, help="cases solved in parallel processes")
    p.add_argument("--out", default="docs")
    p.add_argument("--json", default=None, help="also write the raw rows here")
    p.add_argument("--options", default="{}",
                   help="changes to the study's options as a JSON object, e.g. "
                        "'{\"coarse_substeps\": null}'")
    args = p.parse_args(argv)
    changes = json.loads(args.options)
    STUDY_OPTIONS.replace(**changes)  # bad options fail here, before any solve
    by_name = {c.name: c for c in CASES}
    git_state = _git()  # the code this run uses (taken before the solves)
    tasks = [(name, (by_name[name], args.guesses, args.seed, False, args.ipopt_check,
                     changes)) for name in args.cases]
    tasks += [(name + " continuation", (by_name[name], args.guesses, args.seed, True, False,
                                        changes)) for name in args.continuation]
    print(f"{len(tasks)} series of {args.guesses} guesses: {[t[0] for t in tasks]}", flush=True)
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as ex:
            rows = list(ex.map(_task, [t[1] for t in tasks]))
    else:
        rows = [_task(t[1]) for t in tasks]
    results = {name: (t[0], r) for (name, t), r in zip(tasks, rows)}
    if args.json:
        Path(args.json).write_text(json.dumps({k: v[1] for k, v in results.items()}, indent=2))
    cmd = "python -m problems.rizvi2012.robustness " + " ".join(argv if argv else sys.argv[1:])
    path = write_docs(results, Path(args.out), cmd.strip(), args.seed, git_state, changes)
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
