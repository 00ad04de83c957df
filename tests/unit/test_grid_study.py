"""The grid-study page (problems/rizvi2012/grid_study.py) from given rows."""

from problems.rizvi2012 import grid_study
from problems.rizvi2012.cases import TABLE3


def _row(case, N, scale):
    ref = TABLE3[case]
    return dict(case=case, N=N, status="converged", iterations=10, solve_s=1.0,
                **{k: ref[k] * scale for k, _, _ in grid_study.QUANTITIES})


def test_the_page_gives_each_quantity_per_grid_and_its_change_from_100_to_400(tmp_path):
    rows = [_row(c.name, N, {100: 1.0, 400: 1.02}[N]) for c in grid_study.FEASIBLE
            for N in (100, 400)]
    text = grid_study.write(rows, tmp_path, "cmd", "today", 1.0, "abc").read_text()
    assert [c.name for c in grid_study.FEASIBLE] == ["WB_inf", "WB_1.5", "WB_1", "WR_inf",
                                                     "WR_7.5"]
    line = next(ln for ln in text.splitlines() if ln.startswith("| WB 1.0 | ")
                and "8.9" in ln)  # the n_z max table: paper 8.9 g
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[1:3] == ["8.90", "9.08"]  # N = 100, N = 400
    assert cells[-2:] == ["+2.00 %", "+2.00 %"]
    assert "converged, 10 it, 1.0 s" in text
