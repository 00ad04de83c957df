"""The path of the iterates: how far the accepted steps go, and how much of it cancels.

Goal (5) of issue 4 asks for at most 30 iterations per seed case; most of them are spent on
the 50-node grid of the grid continuation (docs/algorithm.md, section 9). This script
solves each seed case with the study's options (``problems.rizvi2012.study.solve_case``)
and records, for every grid, the reference it starts from and every accepted candidate
(the solve itself is unchanged: ``_Loop._linearize`` is wrapped for the run, and the
candidates are those it is called with). In scaled units (every variable of order one),
per grid it prints:

* ``steps``: accepted steps of the grid's iterations;
* ``path / net``: the summed length of the accepted control steps over the length of
  their sum, the controls' net displacement on the grid (both the 2-norm over every node
  and control): 1 for steps that all point the same way, large when the iterates move
  back and forth;
* per control, the largest net displacement over the nodes and the largest summed
  path of one node's control;
* ``cos``: the median cosine between consecutive accepted control steps;
* ``at the box``: the accepted full steps (not shortened by backtracking) with at least one
  control entry on the trust region's box (``|du| >= 0.99 r``), and the largest share of
  a step's control entries there.

Run:

    python benchmarks/iterate_path.py [--cases WR_inf WB_inf] [--nodes 100]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from seed_cases import FEASIBLE  # noqa: E402

from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import solve_case  # noqa: E402
from scvx_reentry.convex.data import scaled_reference  # noqa: E402
from scvx_reentry.scvx import loop  # noqa: E402


class PathRecorder:
    """While installed (``with PathRecorder() as rec: ...``), every grid's loop, its
    starting reference and its chosen candidates, scaled: ``rec.loops`` is a list of
    ``(loop, start, candidates)`` with ``start = (U_hat (N, m), tf_hat)`` and
    ``candidates = [(j, U_hat, tf_hat), ...]``, ``j`` the index of the candidate's
    record in ``loop.history``."""

    def __init__(self):
        self.loops: list = []
        self._saved = None

    def __enter__(self):
        self._saved = loop._Loop._linearize
        original, loops = self._saved, self.loops

        def recorded(obj, ref, evaluated=None):
            _, U, tf = scaled_reference(obj.sc, ref)
            if evaluated is None:  # the grid's starting reference
                loops.append((obj, (U.copy(), float(tf)), []))
            else:  # the chosen candidate of iteration len(obj.history) + 1
                entry = next(e for e in reversed(loops) if e[0] is obj)
                entry[2].append((len(obj.history), U.copy(), float(tf)))
            return original(obj, ref, evaluated)

        loop._Loop._linearize = recorded
        return self

    def __exit__(self, *exc):
        loop._Loop._linearize = self._saved


def path_summary(start, candidates, records) -> dict:
    """Summary of one grid's accepted control steps (see the module docstring): from the
    starting controls ``start[0] (N, m)``, the candidates ``(j, U, tf)`` and the grid's
    iteration records (``accepted``, ``radius``, ``step_length``)."""
    U_ref = start[0]
    steps, bound = [], []
    for j, U, _ in candidates:
        rec = records[j]
        if not rec.accepted:
            continue
        du = U - U_ref
        steps.append(du)
        if rec.step_length == 1.0:
            bound.append(float(np.mean(np.abs(du) >= 0.99 * rec.radius)))  # share at the box
        U_ref = U
    if not steps:
        return dict(steps=0)
    S = np.array(steps)  # (steps, N, m)
    net = S.sum(axis=0)
    flat = S.reshape(len(S), -1)
    norms = np.linalg.norm(flat, axis=1)
    cos = [float(a @ b / (na * nb)) for a, b, na, nb in zip(flat[:-1], flat[1:], norms[:-1],
                                                            norms[1:]) if na > 0 and nb > 0]
    net_norm = float(np.linalg.norm(net))
    return dict(steps=len(S), path_over_net=float(norms.sum()) / net_norm if net_norm > 0
                else np.inf, net_max=np.abs(net).max(axis=0),
                path_max=np.abs(S).sum(axis=0).max(axis=0),
                cos=float(np.median(cos)) if cos else np.nan,
                full=len(bound), at_box=sum(b > 0 for b in bound),
                box_share=max(bound, default=0.0))


def row(case: str, nodes: int, iterations: int, s: dict, controls) -> str:
    if not s["steps"]:
        return f"| {case} | {nodes} | {iterations} | 0 | - | - | - | - |"
    per = ", ".join(f"{c} {n:.2f} / {p:.2f}" for c, n, p in zip(controls, s["net_max"],
                                                                 s["path_max"]))
    return (f"| {case} | {nodes} | {iterations} | {s['steps']} | {s['path_over_net']:.1f} | "
            f"{per} | {s['cos']:.2f} | {s['at_box']} of {s['full']} "
            f"(up to {100 * s['box_share']:.0f} %) |")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=list(FEASIBLE),
                    choices=[c.name for c in CASES])
    ap.add_argument("--nodes", type=int, default=100)
    args = ap.parse_args(argv)
    by_name = {c.name: c for c in CASES}
    print("| case | grid | iterations | accepted steps | path / net | per control: largest "
          "net / largest path of a node | median cos of consecutive steps | full steps "
          "with a control on the box (largest share of the entries) |")
    print("|---|---:|---:|---:|---:|---|---:|---:|")
    for name in args.cases:
        with PathRecorder() as rec:
            solve_case(by_name[name], nodes=args.nodes)
        for obj, start, candidates in rec.loops:
            s = path_summary(start, candidates, obj.history)
            print(row(name, obj.grid.N, len(obj.history), s, obj.spec.control_names),
                  flush=True)


if __name__ == "__main__":
    main()
