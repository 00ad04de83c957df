"""How low goal (2)'s ratio could go with this method: the compiled RK4 kernels' share.

Goal (2) of issue 4 asks that the time outside the QP solvers be under 50 % of the QP
solvers' time per iteration on the N = 100 grid. Part of that outside time is not Python
overhead but arithmetic already compiled (the ``fast`` extra): the RK4 propagations of
every trial point and correction, and the sensitivities of every linearization
(``transcription/compiled.py``). This script solves each seed case with the study's
options, times every call of those two compiled loops (wrapped for the run; the solve is
unchanged) and attributes it to the grid it ran on by the size of its arrays. Per
iteration on the requested grid it prints the whole iteration, the QP solvers (Clarabel
and the working-set method, ``IterationRecord.t_solver``), the time outside them, and of
that the compiled kernels; ``floor`` is the kernels' time over the QP solvers': the
ratio goal (2) would measure if everything else outside the QP solvers (CVXPY, the path
constraints' complex steps, the loop's bookkeeping) took no time at all. Needs numba.
Run:

    python benchmarks/outside_floor.py [--cases WB_inf WR_inf] [--nodes 100]
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from seed_cases import FEASIBLE  # noqa: E402

from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import solve_case  # noqa: E402
from scvx_reentry.transcription import compiled  # noqa: E402

# the array whose second-to-last axis has one entry per interval, per compiled loop
# (``_propagate(X (N, n), ...)``, ``_sensitivities(x_stage (S, 4, K, n), ...)``)
_INTERVALS = {"_propagate": lambda args: args[0].shape[0] - 1,
              "_sensitivities": lambda args: args[0].shape[2]}


class KernelTimer:
    """Seconds and calls of the compiled loops, by loop and by the number of nodes of
    the grid they ran on, while installed (``with KernelTimer() as t: ...``)."""

    def __init__(self):
        self.seconds = defaultdict(float)  # (loop, nodes) -> s
        self.calls = defaultdict(int)
        self._saved = None

    def _wrap(self, name, fun):
        def timed(*args):
            t0 = time.perf_counter()
            out = fun(*args)
            key = (name, _INTERVALS[name](args) + 1)
            self.seconds[key] += time.perf_counter() - t0
            self.calls[key] += 1
            return out
        return timed

    def __enter__(self):
        self._saved = {key: dict(loops) for key, loops in compiled._COMPILED.items()}
        for loops in compiled._COMPILED.values():
            for name in list(loops):
                loops[name] = self._wrap(name, loops[name])
        return self

    def __exit__(self, *exc):
        compiled._COMPILED.update(self._saved)

    def on(self, nodes: int) -> tuple[float, dict]:
        """Seconds on the grid of ``nodes`` nodes, and calls per loop there."""
        return (sum(s for (_, N), s in self.seconds.items() if N == nodes),
                {name: c for (name, N), c in self.calls.items() if N == nodes})


def floor(case, nodes: int) -> dict:
    """One solve of ``case`` (after an untimed one that loads the kernels and compiles the
    subproblems) with the kernels timed; per iteration on the ``nodes`` grid, in seconds:
    ``iteration``, ``qp``, ``outside``, ``kernels``, and ``iterations``, ``calls``."""
    solve_case(case, nodes=nodes)
    if not compiled._COMPILED:
        raise SystemExit("numba is not installed (pip install '.[fast]'): nothing compiled "
                         "to time")
    with KernelTimer() as timer:
        sol, _ = solve_case(case, nodes=nodes)
    fine = [r for r in sol.history if r.nodes == nodes]
    k = max(len(fine), 1)
    iteration = sum(r.t_iteration for r in fine) / k
    qp = sum(r.t_solver for r in fine) / k
    kernels, calls = timer.on(nodes)
    return dict(iterations=len(fine), iteration=iteration, qp=qp, outside=iteration - qp,
                kernels=kernels / k, calls={name: c / k for name, c in calls.items()},
                status=sol.status.name)


def row(name: str, f: dict) -> str:
    ms = {key: 1e3 * f[key] for key in ("iteration", "qp", "outside", "kernels")}
    calls = f["calls"]
    return (f"| {name} | {f['iterations']} | {ms['iteration']:.1f} | {ms['qp']:.1f} | "
            f"{ms['outside']:.1f} ({100 * f['outside'] / f['qp']:.0f} %) | "
            f"{ms['kernels']:.1f} ({calls.get('_propagate', 0):.1f} propagations, "
            f"{calls.get('_sensitivities', 0):.1f} sensitivities) | "
            f"{ms['outside'] - ms['kernels']:.1f} | **{100 * f['kernels'] / f['qp']:.0f} %** |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=list(FEASIBLE))
    ap.add_argument("--nodes", type=int, default=100)
    args = ap.parse_args()
    by_name = {c.name: c for c in CASES}
    print(f"Per iteration on the N = {args.nodes} grid [ms]:\n")
    print("| case | iterations | iteration | QP solvers | outside them (goal 2) | of it, "
          "compiled RK4 kernels (calls per iteration) | the rest | floor: kernels / QP |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name in args.cases:
        print(row(name, floor(by_name[name], args.nodes)), flush=True)


if __name__ == "__main__":
    main()
