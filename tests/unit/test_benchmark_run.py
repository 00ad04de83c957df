"""benchmarks/run.py's choice of the neighbouring case a warm start comes from, and the
study's solve_case handing a given start to the solver."""

from __future__ import annotations

import pytest

from problems.rizvi2012 import study
from problems.rizvi2012.cases import CASES


@pytest.fixture(scope="module")
def run_module(load_script):
    return load_script("benchmarks/run.py")


def test_neighbour_is_the_same_vehicle_at_the_nearest_looser_limit(run_module):
    cases = {c.name: c for c in CASES}
    got = {name: run_module.neighbour_of(c, cases).name for name, c in cases.items()}
    # looser first (no limit is the loosest); the loosest case takes the nearest tighter
    # one; WR_5, which has no solution, is never a start
    assert got == {"WB_inf": "WB_1.5", "WB_1.5": "WB_inf", "WB_1": "WB_1.5",
                   "WR_inf": "WR_7.5", "WR_7.5": "WR_inf", "WR_5": "WR_7.5"}
    only = {"WB_1": cases["WB_1"]}
    assert run_module.neighbour_of(cases["WB_1"], only) is None


def test_solve_case_starts_from_a_given_guess(monkeypatch):
    seen, simulated = [], []
    monkeypatch.setattr(study, "solve", lambda model, nodes, guess, options: seen.append(guess))
    own = study.reentry.constant_control_guess
    monkeypatch.setattr(study.reentry, "constant_control_guess",
                        lambda veh: simulated.append(veh) or own(veh))
    case = next(c for c in CASES if c.name == "WB_1")
    start = object()
    study.solve_case(case, nodes=20, guess=start)
    assert seen == [start] and simulated == []  # a given start: no forward simulation
    study.solve_case(case, nodes=20)
    assert seen[1] is not start and seen[1] is not None and len(simulated) == 1


def test_job_order_runs_each_ratio_back_to_back_after_an_scvx_worker(run_module):
    """Within a problem, each N's scvx and peer workers run one after the other, and the
    problem's first worker is an scvx one (it writes the guess the peer reads), also when
    the peer has an N below every scvx N."""
    jobs = [dict(kind=k, problem=p, N=N) for p in ("B", "A")
            for k, Ns in (("peer", (25, 50, 100)), ("scvx", (50, 100, 200)))
            for N in Ns]
    got = [(j["problem"], j["kind"], j["N"]) for j in run_module.job_order(jobs, ["A", "B"])]
    want = [("scvx", 50), ("peer", 25), ("peer", 50), ("scvx", 100), ("peer", 100),
            ("scvx", 200)]
    assert got == [("A", k, N) for k, N in want] + [("B", k, N) for k, N in want]
    peers_only = [dict(kind="peer", problem="A", N=N) for N in (100, 50)]
    assert [j["N"] for j in run_module.job_order(peers_only, ["A"])] == [50, 100]
