"""Replay the working-set QP attempts of some solves, to compare two versions of
``scvx_reentry/convex/active_set.py`` on exactly the same QPs.

A change of the working-set method changes which QPs the SCvx loop meets (a QP it now
solves, Clarabel solved before, to a slightly different point), so comparing two
versions by whole solves mixes the method with the path. This script records every
``ActiveSetQP.build`` (the QP data and the earlier solution it starts from) and every
``ActiveSetQP.solve`` (the constraint vector) of the solves (made with this tree's code,
whatever ``PYTHONPATH`` says), then replays that sequence
with the ``ActiveSetQP`` of a source tree (``--root``, default this one), the
factorization of the last one built reused as in the loop. It prints the time of the
replay (best of ``--repeats``), how many attempts were solved, their working-set changes
and why the others were refused; with ``--against ROOT2`` it replays with both trees and
compares their answers where both solved (the QPs are strictly convex: one solution).
Run, e.g. with the old version checked out in /tmp/old (``git worktree add``):

    python benchmarks/working_set_replay.py record --nodes 100 --out /tmp/ws100.pkl
    python benchmarks/working_set_replay.py replay /tmp/ws100.pkl --root /tmp/old --against .

The recording is large (about 160 MB for the five feasible seed cases at N = 100).
"""

from __future__ import annotations

import argparse
import collections
import importlib.util
import pickle
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def record_events(run) -> list:
    """The working-set events of ``run()``: ``("build", key, data, has_previous)`` for
    every ``ActiveSetQP.build`` (``key`` None when it returned None) and
    ``("solve", key, b, solved)`` for every ``ActiveSetQP.solve``."""
    from scvx_reentry.convex import active_set

    cls = active_set.ActiveSetQP
    build, solve = cls.build.__func__, cls.solve
    events = []

    def recorded_build(klass, P, q, A, b, zero, nonneg, s, z, previous=None):
        act = build(klass, P, q, A, b, zero, nonneg, s, z, previous)
        data = (P.copy(), np.array(q), A.copy(), np.array(b), zero, nonneg, np.array(s),
                np.array(z))
        events.append(("build", None if act is None else id(act), data, previous is not None))
        return act

    def recorded_solve(self, b):
        b = np.array(b)
        out = solve(self, b)
        events.append(("solve", id(self), b, out is not None))
        return out

    cls.build, cls.solve = classmethod(recorded_build), recorded_solve
    try:
        run()
    finally:
        cls.build, cls.solve = classmethod(build), solve
    return events


def record(cases, nodes: int, out: Path) -> int:
    """Solve ``cases`` at ``nodes`` with the study's options and pickle the events."""
    from problems.rizvi2012.cases import CASES
    from problems.rizvi2012.study import STUDY_OPTIONS, solve_case

    by_name = {c.name: c for c in CASES}
    events = record_events(lambda: [solve_case(by_name[name], nodes, options=STUDY_OPTIONS)
                                    for name in cases])
    with open(out, "wb") as f:
        pickle.dump(events, f)
    print(f"{sum(e[0] == 'solve' for e in events)} attempts on "
          f"{sum(e[0] == 'build' for e in events)} built working sets -> {out}")
    return 0


def active_set_class(root: Path):
    """``ActiveSetQP`` of the source tree ``root``."""
    path = root / "scvx_reentry" / "convex" / "active_set.py"
    spec = importlib.util.spec_from_file_location(f"active_set_{abs(hash(root))}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ActiveSetQP


def replay_events(cls, events):
    """``(seconds, results, refusals)`` of one replay: ``results[i]`` is ``(x, changes)``
    of the i-th attempt or None."""
    solvers, last, seconds, results, refusals = {}, None, 0.0, [], []
    for event in events:
        if event[0] == "build":
            _, key, data, has_previous = event
            t0 = time.perf_counter()
            act = cls.build(*data, previous=last if has_previous else None)
            seconds += time.perf_counter() - t0
            if act is not None:
                last = solvers[key] = act
            continue
        key, b = event[1], event[2]
        act = solvers.get(key)
        if act is None:
            continue
        t0 = time.perf_counter()
        out = act.solve(b)
        seconds += time.perf_counter() - t0
        results.append(None if out is None else (np.array(out.x), int(out.iterations)))
        refusals.append(act.refusal)
    return seconds, results, refusals


def replay(path: Path, root: Path, against: Path | None, repeats: int) -> int:
    with open(path, "rb") as f:
        events = pickle.load(f)
    answers = {}
    for tree in [root] + ([against] if against is not None else []):
        cls = active_set_class(tree.resolve())
        best = None
        for _ in range(repeats):
            seconds, results, refusals = replay_events(cls, events)
            best = seconds if best is None else min(best, seconds)
        solved = [r for r in results if r is not None]
        kinds = collections.Counter(cls.refusal_kind(x)
                                    for x in refusals if x)
        print(f"{tree}: {best * 1e3:.0f} ms, {len(results)} attempts, {len(solved)} solved "
              f"({sum(r[1] for r in solved)} changes); refused: "
              + (", ".join(f"{n} {k}" for k, n in kinds.most_common()) or "none"))
        answers[tree] = results
    if against is not None:
        a, b = answers[root], answers[against]
        both = [(p[0], q[0]) for p, q in zip(a, b) if p is not None and q is not None]
        diff = max((np.max(np.abs(p - q)) / (1.0 + np.max(np.abs(p))) for p, q in both),
                   default=0.0)
        print(f"both solved {len(both)}; only {root}: "
              f"{sum(p is not None and q is None for p, q in zip(a, b))}; only {against}: "
              f"{sum(p is None and q is not None for p, q in zip(a, b))}; largest relative "
              f"difference of x where both solved: {diff:.1e}")
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("record", help="solve and record the working-set attempts")
    r.add_argument("--nodes", type=int, default=100)
    r.add_argument("--cases", nargs="+",
                   default=["WB_inf", "WB_1.5", "WB_1", "WR_inf", "WR_7.5"])
    r.add_argument("--out", type=Path, required=True)
    q = sub.add_parser("replay", help="replay a recording with one or two source trees")
    q.add_argument("recording", type=Path)
    q.add_argument("--root", type=Path, default=ROOT, help="source tree (default: this one)")
    q.add_argument("--against", type=Path, default=None, help="a second source tree")
    q.add_argument("--repeats", type=int, default=3)
    a = p.parse_args(argv)
    if a.command == "record":
        return record(a.cases, a.nodes, a.out)
    return replay(a.recording, a.root, a.against, a.repeats)


if __name__ == "__main__":
    raise SystemExit(main())
