"""The ``scvx-reentry`` command.

``scvx-reentry reproduce`` solves the six cases of the seed study (Rizvi et al. 2012,
Table 2), prints them beside the paper's Table 3 and writes the results as JSON. Each
case's solution and result are written as soon as it is solved; a rerun into the same
folder skips the cases already solved with the same inputs (``--fresh`` to redo them).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

__all__ = ["main"]


def _write_atomic(path: Path, text: str) -> None:
    from scvx_reentry.solution.io import atomic_write

    with atomic_write(path) as fh:
        fh.write(text.encode("utf-8"))


def _previous(out_dir: Path, case, inputs: str, model):
    """A case's saved result and solution if they were made from the same inputs."""
    from scvx_reentry import Solution
    from scvx_reentry.errors import ScvxError

    meta, npz = out_dir / f"{case.name}.json", out_dir / f"{case.name}.npz"
    try:
        saved = json.loads(meta.read_text())
        if saved.get("inputs") != inputs:
            return None
        return saved["result"], Solution.load(npz, model=model)
    except (OSError, ValueError, KeyError, ScvxError):
        return None  # missing, older, truncated or another model's: solve again


def _solve_and_save(case, nodes: int, out_dir: Path, verify: bool, inputs: str) -> dict:
    """Solve one case, write its solution and then its result; return the result."""
    import problems.rizvi2012 as study

    sol, veh = study.solve_case(case, nodes=nodes)
    res = study.summarize(case, sol, veh, verify=verify)
    sol.save(out_dir / f"{case.name}.npz")
    _write_atomic(out_dir / f"{case.name}.json",
                  json.dumps(dict(inputs=inputs, result=res), indent=2, default=float))
    return res


def reproduce(args) -> int:
    from problems.rizvi2012 import CASES, TABLE3
    from problems.rizvi2012.cases import Case
    from problems.rizvi2012.study import REPRODUCE_NODES, case_inputs, model_of
    from scvx_reentry import Solution

    if args.nodes is None:
        args.nodes = REPRODUCE_NODES

    cases = [Case(c.vehicle, c.heat_limit_MW, args.drag) for c in CASES]
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    n = len(cases)
    results: list[dict | None] = [None] * n
    t_all = time.perf_counter()
    todo = []
    for i, case in enumerate(cases):
        inputs = case_inputs(case, nodes=args.nodes)
        prev = None if args.fresh else _previous(out_dir, case, inputs, model_of(case)[0])
        if prev is not None:
            results[i] = prev[0]
            print(f"[{i + 1}/{n}] {case.name}: already solved with the same inputs "
                  f"({out_dir / (case.name + '.npz')}); skipped (--fresh solves again)",
                  flush=True)
        else:
            todo.append((i, case, inputs))

    def done(i, res):
        results[i] = res
        # every finished case is kept, whatever happens to the others
        _write_atomic(out_dir / "results.partial.json",
                      json.dumps([r for r in results if r is not None], indent=2, default=float))
        print(f"[{i + 1}/{n}] {res['case']}: {res['status'].upper()} in {res['iterations']} "
              f"iterations, {res['solve_s']:.1f} s: R_cross {res['Rcross_km']:.1f} km, "
              f"T {res['T_s']:.1f} s", flush=True)

    jobs = max(1, min(args.jobs or os.cpu_count() or 1, len(todo)))
    for i, case, _ in todo:
        print(f"[{i + 1}/{n}] {case.name}: solving at N={args.nodes} ...", flush=True)
    if jobs == 1:
        for i, case, inputs in todo:
            done(i, _solve_and_save(case, args.nodes, out_dir, not args.no_verify, inputs))
    elif todo:
        from concurrent.futures import ProcessPoolExecutor, as_completed

        # one case per process: the cases are independent and each solve is single-threaded
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(_solve_and_save, case, args.nodes, out_dir,
                                   not args.no_verify, inputs): i for i, case, inputs in todo}
            for fut in as_completed(futures):
                done(futures[fut], fut.result())
    solved = []
    for case in cases:
        model, veh = model_of(case)
        solved.append((case, Solution.load(out_dir / f"{case.name}.npz", model=model), veh))
    head = (f"{'case':<10} {'status':<15} {'T s':>8} {'Rdown km':>9} {'Rcross km':>10} "
            f"{'nz g':>6} {'Q GJ':>7} {'Qdot MW':>8} {'q kPa':>7} {'iter':>5} {'time s':>7}")
    print("\n" + head)
    print("-" * len(head))
    for r in results:
        print(f"{r['case']:<10} {r['status']:<15} {r['T_s']:8.1f} {r['Rdown_km']:9.1f} "
              f"{r['Rcross_km']:10.1f} {r['nzmax_g']:6.1f} {r['Qtotal_GJ']:7.3f} "
              f"{r['Qdot_peak_MW']:8.2f} {r['q_peak_kPa']:7.1f} {r['iterations']:5d} "
              f"{r['solve_s']:7.1f}")
        ref = TABLE3.get(r["case"]) if args.drag == "study" else None
        if ref:
            print(f"{'  paper':<10} {'(GPOPS)':<15} {ref['T_s']:8.1f} {ref['Rdown_km']:9.1f} "
                  f"{ref['Rcross_km']:10.1f} {ref['nzmax_g']:6.1f} {ref['Qtotal_GJ']:7.3f}")
        elif r["case"] in TABLE3:
            print(f"{'  paper':<10} no viable solution reported")
    path = Path(args.json) if args.json else out_dir / "results.json"
    _write_atomic(path, json.dumps(results, indent=2, default=float))
    (out_dir / "results.partial.json").unlink(missing_ok=True)
    if not args.no_figures:
        from problems.rizvi2012.figures import write_figures

        figs = write_figures(solved, out_dir / "figures")
        print(f"{len(figs)} figures written to {out_dir / 'figures'}")
    print(f"\nresults written to {path} ({time.perf_counter() - t_all:.1f} s in all)")
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="scvx-reentry", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("reproduce", help="solve the seed study's six cases (Table 3)")
    r.add_argument("--nodes", type=int, default=None,
                   help="grid size N (default 200: problems.rizvi2012.study.REPRODUCE_NODES)")
    r.add_argument("--out", default="results", help="output folder (default ./results)")
    r.add_argument("--json", default=None, help="write the results JSON here")
    r.add_argument("--drag", choices=("study", "printed"), default="study",
                   help="drag model: the study's -0.01 a (default) or the printed -0.1 a")
    r.add_argument("--no-verify", action="store_true",
                   help="do not store the re-integration checks in the JSON")
    r.add_argument("--no-figures", action="store_true", help="skip the figures")
    r.add_argument("--jobs", type=int, default=None,
                   help="cases solved in parallel processes (default: the number of CPUs)")
    r.add_argument("--fresh", action="store_true",
                   help="solve every case again, even one already solved in --out with the "
                        "same inputs")
    args = p.parse_args(argv)
    if args.command == "reproduce":
        return reproduce(args)
    return 2


if __name__ == "__main__":
    sys.exit(main())
