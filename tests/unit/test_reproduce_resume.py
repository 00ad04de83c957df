"""``scvx-reentry reproduce`` keeps every finished case and a rerun resumes.

The real solves are replaced by one-iteration solves (a MAX_ITERATIONS result is still a
result to keep); what is tested is the bookkeeping: each case written as soon as it is
solved, skipped on a rerun with the same inputs, solved again with --fresh or when its
file is damaged.
"""

from __future__ import annotations

import json

import pytest

import problems.rizvi2012 as study
from scvx_reentry.cli import main

REAL_SOLVE = study.solve_case


@pytest.fixture
def calls(monkeypatch):
    seen = []

    def quick(case, nodes=100, **_):
        seen.append(case.name)
        from scvx_reentry import Options

        return REAL_SOLVE(case, nodes=nodes, options=Options(max_iterations=1))

    monkeypatch.setattr(study, "solve_case", quick)
    return seen


def run(out):
    return main(["reproduce", "--out", str(out), "--nodes", "12", "--no-figures", "--no-verify",
                 "--jobs", "1"])


def test_rerun_skips_cases_solved_with_the_same_inputs(calls, tmp_path, capsys):
    assert run(tmp_path) == 0
    assert len(calls) == 6
    first = json.loads((tmp_path / "results.json").read_text())
    for case in first:
        assert (tmp_path / f"{case['case']}.npz").exists()
        assert json.loads((tmp_path / f"{case['case']}.json").read_text())["result"] == case
    capsys.readouterr()
    assert run(tmp_path) == 0
    assert len(calls) == 6  # nothing solved again
    assert "already solved with the same inputs" in capsys.readouterr().out
    assert json.loads((tmp_path / "results.json").read_text()) == first


def test_damaged_case_is_solved_again_and_fresh_solves_all(calls, tmp_path):
    assert run(tmp_path) == 0
    (tmp_path / "WB_1.5.npz").write_bytes(b"truncated")
    assert run(tmp_path) == 0
    assert calls[6:] == ["WB_1.5"]
    assert main(["reproduce", "--out", str(tmp_path), "--nodes", "12", "--no-figures",
                 "--no-verify", "--fresh", "--jobs", "1"]) == 0
    assert len(calls) == 13


def test_other_inputs_are_not_reused(calls, tmp_path):
    assert run(tmp_path) == 0
    assert main(["reproduce", "--out", str(tmp_path), "--nodes", "13", "--no-figures",
                 "--no-verify", "--jobs", "1"]) == 0
    assert len(calls) == 12



def test_parallel_run_writes_every_case_in_order(calls, tmp_path):
    # two worker processes (forked: they inherit the one-iteration solve)
    assert main(["reproduce", "--out", str(tmp_path), "--nodes", "12", "--no-figures",
                 "--no-verify", "--jobs", "2"]) == 0
    names = [r["case"] for r in json.loads((tmp_path / "results.json").read_text())]
    assert names == [c.name for c in study.CASES]
    assert all((tmp_path / f"{name}.npz").exists() for name in names)


def test_a_change_of_the_library_source_changes_the_case_inputs(monkeypatch):
    """A solver changed under the same version number must not reuse old results."""
    from problems.rizvi2012 import study
    from problems.rizvi2012.cases import CASES

    before = study.case_inputs(CASES[0])
    assert study.case_inputs(CASES[0]) == before  # deterministic
    monkeypatch.setattr(study, "_source_hash", lambda: "edited")
    assert study.case_inputs(CASES[0]) != before
