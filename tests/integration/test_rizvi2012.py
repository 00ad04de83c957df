"""End-to-end: the seed study's cases against Table 3 and an independent reference.

References
----------
* Table 3 of Rizvi, He & Rahman (2012), GPOPS 4.0: ``problems/rizvi2012/cases.py`` (TABLE3).
* An independent Hermite-Simpson collocation of the same model solved with IPOPT (CasADi),
  N = 400, made by ``tests/reference/nlp_reference.py``: ``tests/reference/data/*.json``.

Each case is solved once per test session (module fixtures) at N = 100, and at N = 200 for
the grid checks, from the guess of ``problems/rizvi2012`` (a constant-control simulation),
with the study's options.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import scvx_reentry as sr
from scvx_reentry import physics
from problems.rizvi2012 import TABLE3, solve_case, summarize
from problems.rizvi2012.cases import Case

DATA = Path(__file__).resolve().parents[1] / "reference" / "data"
FEASIBLE = [Case("WB", None), Case("WB", 1.5), Case("WB", 1.0), Case("WR", None),
            Case("WR", 7.5)]
DEG = np.pi / 180


def reference(case: Case) -> dict:
    lim = "inf" if case.heat_limit_MW is None else f"{case.heat_limit_MW:.1f}"
    suffix = "" if case.drag == "study" else f"_{case.drag}"
    return json.loads((DATA / f"rizvi2012_{case.vehicle}_{lim}{suffix}.json").read_text())


def _solve_feasible(nodes: int) -> dict:
    """``{name: (case, solution, vehicle, Table-3 quantities)}`` of every feasible case."""
    out = {}
    for case in FEASIBLE:
        sol, veh = solve_case(case, nodes=nodes)
        out[case.name] = (case, sol, veh, summarize(case, sol, veh, verify=False))
    return out


@pytest.fixture(scope="module")
def solved():
    return _solve_feasible(100)


@pytest.mark.parametrize("name", [c.name for c in FEASIBLE])
def test_converged_and_verified(solved, name):
    case, sol, veh, res = solved[name]
    assert_converged_and_verified(case, sol, veh)


def assert_converged_and_verified(case, sol, veh):
    assert sol.status is sr.Status.CONVERGED, sol.message
    ver = sol.verify()
    # terminal conditions met by the independent re-integration of the controls
    assert abs(ver.terminal_errors["r"]) < 50.0  # h within 50 m
    assert abs(ver.terminal_errors["V"]) < 1.0  # m/s
    assert abs(ver.terminal_errors["gamma"]) < 0.1 * DEG
    # q and heat rate within 0.5 % of their limits everywhere on the dense grid
    fq = physics.flight_quantities(*ver.X.T, *ver.U.T, vehicle=veh)
    assert np.max(fq["q"]) <= 320e3 * 1.005
    if case.heat_limit_MW is not None:
        assert np.max(fq["heat_rate"]) <= case.heat_limit_MW * 1e6 * 1.005


@pytest.mark.parametrize("name", [c.name for c in FEASIBLE])
def test_table3(solved, name):
    case, sol, veh, res = solved[name]
    paper = TABLE3[name]
    for key in ("T_s", "Rdown_km", "Qtotal_GJ"):
        assert res[key] == pytest.approx(paper[key], rel=0.015), key
    # crossrange: within 1.5 % below, or more if the independent reference confirms it
    assert res["Rcross_km"] >= paper["Rcross_km"] * (1 - 0.015)
    assert res["Rcross_km"] <= max(paper["Rcross_km"], reference(case)["Rcross_km"]) * 1.015
    # n_z max sits at the pull-out (WB 1.0: t ~ 36 s, alpha ~ 44 deg), a short transient
    # in a direction the crossrange is nearly flat in, and 100 nodes do not resolve it:
    # WB 1.0 8.45 g at N = 100, 8.91 g at N = 200, 8.97 g at N = 400, 8.9 g in the paper;
    # WR 7.5 9.16-9.17 g, 8.94 g, 8.97 g, 8.9 g (docs/grid_study.md). The 3 % of the paper
    # are checked at N = 200 (test_nz_max_on_a_finer_grid); here only 6 %.
    assert res["nzmax_g"] == pytest.approx(paper["nzmax_g"], rel=0.06)


@pytest.mark.parametrize("name", [c.name for c in FEASIBLE])
def test_against_independent_reference(solved, name):
    case, sol, veh, res = solved[name]
    ref = reference(case)
    assert res["Rcross_km"] == pytest.approx(ref["Rcross_km"], rel=5e-3)
    assert res["Rdown_km"] == pytest.approx(ref["Rdown_km"], rel=1e-2)
    assert res["T_s"] == pytest.approx(ref["T_s"], rel=1e-2)
    # time histories on normalized time: altitude and speed close to the reference
    tr = ref["trajectory"]
    tau_ref = np.asarray(tr["t"]) / tr["t"][-1]
    h = np.interp(tau_ref, sol.tau, sol["r"] - physics.R_EARTH)
    V = np.interp(tau_ref, sol.tau, sol["V"])
    assert np.max(np.abs(h - np.asarray(tr["h"]))) < 3e3  # m, out of 80 km
    assert np.max(np.abs(V - np.asarray(tr["V"]))) < 60.0  # m/s, out of 4113


@pytest.fixture(scope="module")
def solved200():
    return _solve_feasible(200)


@pytest.mark.parametrize("name", [c.name for c in FEASIBLE])
def test_grid_independence(solved, solved200, name):
    case, sol, veh, res200 = solved200[name]
    # the grid of scvx-reentry reproduce (study.REPRODUCE_NODES): converged and verified too
    assert_converged_and_verified(case, sol, veh)
    assert res200["Rcross_km"] == pytest.approx(solved[name][3]["Rcross_km"], rel=5e-3)


@pytest.mark.parametrize("name", [c.name for c in FEASIBLE])
def test_nz_max_on_a_finer_grid(solved200, name):
    # the peak normal load is a short transient: at N = 200 every case is within 3 % of
    # Table 3 (the paper rounds it to 0.1 g), WB 1.0 included (docs/grid_study.md)
    assert solved200[name][3]["nzmax_g"] == pytest.approx(TABLE3[name]["nzmax_g"], rel=0.03)


def test_waverider_takes_f_type_steps(solved):
    """The waverider without a heat limit meets steps whose objective gain is real but
    whose second-order defects the exact penalty counts (Options.theta_max): they are
    accepted on the objective's ratio (>= rho1), some with the penalized cost risen."""
    sol = solved["WR_inf"][1]
    f = [r for r in sol.history if r.f_type]
    assert f, "no f-type step"
    assert all(r.accepted and r.rho >= sr.Options().rho1 for r in f)
    assert any(r.actual < 0 for r in f)


def test_waverider_at_5_MW_is_infeasible_with_the_reason():
    # IPOPT (tests/reference, --min-peak): the waverider cannot fly this entry below a peak
    # heat rate of 6.74 MW/m^2, so 5.0 MW/m^2 must end INFEASIBLE, naming the heat limit
    case = Case("WR", 5.0)
    sol, veh = solve_case(case, nodes=100)
    assert sol.status is sr.Status.INFEASIBLE, sol.message
    assert "heat_rate" in sol.message
    assert any(e["kind"] in ("dynamics", "path") for e in sol.report)
    assert any(e["kind"] == "active" and e["constraint"] == "heat_rate" for e in sol.report)


def test_wing_body_at_half_a_MW_is_infeasible_with_the_reason():
    # IPOPT (tests/reference, --min-peak): the wing-body's minimum achievable peak heat
    # rate on this entry is 0.898 MW/m^2, so 0.5 MW/m^2 must end INFEASIBLE
    sol, veh = solve_case(Case("WB", 0.5), nodes=100)
    assert sol.status is sr.Status.INFEASIBLE, sol.message
    assert "heat_rate" in sol.message
    assert any(e["kind"] == "active" and e["constraint"] == "heat_rate" for e in sol.report)
