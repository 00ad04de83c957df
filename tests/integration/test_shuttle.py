"""The Space Shuttle's maximum-crossrange reentry against Betts (2010).

Reference: J. T. Betts, Practical Methods for Optimal Control and Estimation Using
Nonlinear Programming, 2nd ed., SIAM 2010, p. 248; the values (``problems.shuttle.
BETTS``) are those dymos checks its solutions against, to 1 %. Each solve takes about a
second at N = 100.
"""

from __future__ import annotations

import numpy as np
import pytest

import scvx_reentry as sr
from problems import shuttle
from problems.shuttle import BETTS, HEAT_LIMIT, shuttle_guess, shuttle_model
from scvx_reentry import reentry

DEG = np.pi / 180.0


@pytest.fixture(scope="module", params=[None, HEAT_LIMIT], ids=["no-limit", "q70"])
def solved(request):
    limit = request.param
    return limit, sr.solve(shuttle_model(limit), nodes=100, guess=shuttle_guess())


def test_matches_betts(solved):
    limit, sol = solved
    assert sol.status is sr.Status.CONVERGED, sol.message
    ref = BETTS[limit]
    # Betts's values are given to 6 figures from a finer collocation; on 100 nodes our
    # FOH + RK4 transcription is within 0.01 % of both (0.05 % on 50 nodes with the limit)
    assert sol["phi"][-1] / DEG == pytest.approx(ref["latitude_deg"], rel=2e-4)
    assert sol.tf == pytest.approx(ref["tf_s"], rel=2e-4)


def test_reintegrated_trajectory_meets_the_conditions(solved):
    limit, sol = solved
    ver = sol.verify()
    assert ver.success
    # the re-integrated final altitude within 1 m of 24.4 km, speed within 0.01 m/s
    assert abs(ver.terminal_errors["r"]) < 1.0
    assert abs(ver.terminal_errors["V"]) < 1e-2
    if limit is not None:
        # imposed at the nodes and every RK4 substep: between them q exceeds 70 by at most
        # 1e-4 of the limit on the dense re-integrated grid (the constraint is q - q_max)
        assert 0.0 < ver.path["heat_rate"]["max"] < HEAT_LIMIT * 1e-4
        q = shuttle.heat_rate(sol["alpha"], sol["r"] - shuttle.GRAVITY.radius, sol["V"])
        assert q.max() == pytest.approx(HEAT_LIMIT, rel=1e-6)  # the limit is active


def test_no_declared_bound_shapes_the_solution(solved):
    limit, sol = solved
    assert sol.active_bounds() == []
    if limit is not None:
        # past the longitude bound of 1.5 rad that the library once declared (next test)
        assert sol["theta"][-1] > 1.5


def test_the_old_longitude_bound_is_reported_where_it_binds():
    model = shuttle_model(HEAT_LIMIT, longitude_bounds=(-1.0, 1.5))
    sol = sr.solve(model, nodes=50, guess=shuttle_guess())
    assert sol.status is sr.Status.CONVERGED, sol.message
    bounds = sol.active_bounds()
    assert [(e["name"], e["side"]) for e in bounds] == [("theta", "upper")]
    assert bounds[0]["nodes"][-1] == sol.N - 1 and bounds[0]["bound"] == 1.5
    assert "state theta at its upper bound 1.5 rad" in sol.summary()
    assert sol.tf < BETTS[HEAT_LIMIT]["tf_s"] - 30.0  # cut short by the bound


def test_the_heat_limit_is_the_parameter_q_max():
    model = shuttle_model(HEAT_LIMIT)
    sol = sr.solve(model, nodes=50, guess=shuttle_guess(), parameters={"q_max": 80.0})
    assert sol.status is sr.Status.CONVERGED, sol.message
    q = shuttle.heat_rate(sol["alpha"], sol["r"] - shuttle.GRAVITY.radius, sol["V"])
    assert q.max() == pytest.approx(80.0, rel=1e-6)  # the new limit, active
    # a looser limit, a longer crossrange (between the 70-limited and the free optimum)
    assert BETTS[HEAT_LIMIT]["latitude_deg"] < sol["phi"][-1] / DEG < BETTS[None]["latitude_deg"]


def test_make_docs_writes_the_page_and_the_figure(tmp_path):
    from problems.shuttle import make_docs

    records = make_docs.run([50], limits=(None,))
    make_docs.write_figure(records, tmp_path / make_docs.FIGURE, 50)
    page = make_docs.write_page(records, tmp_path, "python -m problems.shuttle.make_docs",
                                "2026-12-18 00:00 UTC", 1.0, "abc1234", 50)
    text = page.read_text()
    assert "| no heat limit | 50 | CONVERGED |" in text
    assert "| no heat limit | 34.1412 | 2008.59 |" in text  # Betts's row
    assert (tmp_path / make_docs.FIGURE).stat().st_size > 10_000


def test_guess_runs_and_their_section(tmp_path):
    from problems.shuttle import make_docs

    runs = make_docs.guess_runs(1, seed=1, limits=(None,), nodes=50)
    assert len(runs) == 1 and 5.0 <= runs[0]["alpha_deg"] <= 40.0
    assert -85.0 <= runs[0]["sigma_deg"] <= -5.0
    assert runs[0]["sol"].status is sr.Status.CONVERGED
    text = "\n".join(make_docs._guess_lines(runs, 1))
    assert "**no heat limit**: 1 of 1 CONVERGED" in text and "seed 1" in text
    assert "from the same 1 constant-control guesses" in text
    make_docs.restart_low_runs(runs)  # within 0.1 % of Betts on 50 nodes: not restarted
    assert "restart_deg" not in runs[0]
    runs[0]["restart_deg"], runs[0]["ipopt_from_deg"] = 30.62294, None
    row = make_docs._guess_lines(runs, 1)[-1]
    c = runs[0]["confirmed"]
    assert row.endswith(f"| 30.6229 | failed | {c.iterations}, {c['phi'][-1] / DEG:.4f} |")
    assert c.status is sr.Status.CONVERGED and c.iterations > runs[0]["sol"].iterations


def test_a_nan_between_the_nodes_is_a_rejected_step():
    # at q_max = 80 on 50 nodes a trial step took an RK4 substep to a negative speed,
    # where the heat rate's (1e-4 v)^3.07 is NaN; the NaN cost passed the ratio test as an
    # accepted step and the solve ended SUBPROBLEM_FAILED at 7.3 deg. Rejected, the step is
    # backtracked and the solve converges (the 100-node solve: 32.205 deg)
    sol = sr.solve(shuttle_model(HEAT_LIMIT), nodes=50, guess=shuttle_guess(),
                   parameters={"q_max": 80.0})
    assert sol.status is sr.Status.CONVERGED, sol.message
    assert all(np.isfinite(r.penalized_cost) for r in sol.history if r.accepted)
    assert sol["phi"][-1] / DEG == pytest.approx(32.2, abs=0.02)


def test_confirm_convergence_reaches_betts_where_the_default_stops_short():
    # the 6th guess of make_docs.guess_runs(10, seed=1): with the defaults the heat-limited
    # solve ends CONVERGED 0.38 % below Betts, on quasi-Newton blocks grown stiff
    rng = np.random.default_rng(1)
    alpha, sigma = [(rng.uniform(5.0, 40.0), rng.uniform(-85.0, -5.0)) for _ in range(10)][5]
    guess = reentry.constant_control_guess(
        shuttle.VEHICLE, alpha=alpha * DEG, sigma=sigma * DEG, entry=shuttle.ENTRY,
        terminal=shuttle.TERMINAL, atmosphere=shuttle.ATMOSPHERE, gravity=shuttle.GRAVITY)
    model = shuttle_model(HEAT_LIMIT)
    short = sr.solve(model, nodes=100, guess=guess)
    assert short.status is sr.Status.CONVERGED
    assert short["phi"][-1] / DEG < BETTS[HEAT_LIMIT]["latitude_deg"] * (1 - 2e-3)
    sol = sr.solve(model, nodes=100, guess=guess, confirm_convergence=True)
    assert sol.status is sr.Status.CONVERGED, sol.message
    assert sol["phi"][-1] / DEG == pytest.approx(BETTS[HEAT_LIMIT]["latitude_deg"], rel=2e-4)


def test_sweep_of_the_heat_limit():
    from problems.shuttle import make_docs

    limits = (80.0, 70.0)
    sols = make_docs.sweep_run(limits, nodes=50)
    assert [s.status for s in sols] == [sr.Status.CONVERGED] * 2
    # a tighter limit, a shorter crossrange; 70 on 50 nodes within 0.1 % of Betts
    assert sols[0]["phi"][-1] > sols[1]["phi"][-1]
    assert sols[1]["phi"][-1] / DEG == pytest.approx(BETTS[HEAT_LIMIT]["latitude_deg"], rel=1e-3)
    lines = make_docs._sweep_lines(limits, sols)
    assert lines[-1].startswith("| 70 | CONVERGED |") and lines[-1].endswith("| none |")
