"""problems/rizvi2012/robustness.py writes its page from the rows of the runs (no solve here)."""

from problems.rizvi2012.cases import Case
from problems.rizvi2012.robustness import _reference_crossrange, write_docs


def _row(run, km, status="converged", **extra):
    return dict(case="WB_1", run=run, kind="simulation" if run % 2 == 0 else "linear",
                status=status, Rcross_km=km, iterations=40 + run, solve_s=1.0 + run,
                stages="", message="" if status == "converged" else "stalled", **extra)


def test_page_counts_successes_and_reports_the_ipopt_polish_and_the_stages(tmp_path):
    case = Case("WB", 1.0)
    ref = _reference_crossrange(case)
    direct = [_row(0, ref), _row(1, 0.97 * ref, ipopt_km=0.975 * ref),
              _row(2, 0.98 * ref, ipopt_km=ref), _row(3, ref, status="max_iterations")]
    cont = [dict(_row(i, ref), stages="10: 799.2 km -> 1: 543.1 km") for i in range(2)]
    path = write_docs({"WB_1": (case, direct), "WB_1 continuation": (case, cont)}, tmp_path,
                      "python -m problems.rizvi2012.robustness", 2012, "abc1234")
    text = path.read_text()
    assert "**1 of 4** runs converged within 0.5 %" in text
    assert "3 ended CONVERGED" in text
    assert "From 1 of them it stays more than 0.5 % below" in text
    assert "From 1 it reaches the reference within 0.5 %" in text
    assert "| IPOPT from it km |" in text and "| – |" in text  # a run that was not polished
    assert "**2 of 2** runs" in text and "10: 799.2 km -> 1: 543.1 km" in text
    assert "run 3 (linear): max_iterations: stalled" in text
    assert (tmp_path / "figures" / "rizvi2012" / "robustness.png").exists()
    assert text.startswith("# Robust convergence from 4 initial guesses")
    assert "with the study's options (library defaults) from random" in text
    changed = write_docs({"WB_1": (case, direct)}, tmp_path, "cmd", 7, "abc1234",
                         {"coarse_substeps": None}).read_text()
    assert "library defaults) changed by `coarse_substeps = None`" in changed


def test_one_polished_run_is_described_in_the_singular(tmp_path):
    case = Case("WB", 1.0)
    ref = _reference_crossrange(case)
    rows = [_row(0, ref), _row(1, 0.97 * ref, ipopt_km=0.975 * ref)]
    text = write_docs({"WB_1": (case, rows)}, tmp_path, "cmd", 2012, "abc1234").read_text()
    assert "IPOPT was started from the run that converged outside 0.5 %" in text
    assert f"From it IPOPT stays more than 0.5 % below the reference ({0.975 * ref:.1f} km)" in text


def test_options_given_as_json_reach_every_series(monkeypatch, tmp_path):
    """``--options`` changes the study's options for the direct and the continued series."""
    from problems.rizvi2012 import robustness

    seen = []

    def fake_run(case, guesses, seed, continuation=False, ipopt_check=False,
                 options=robustness.STUDY_OPTIONS):
        seen.append((case.name, continuation, options.coarse_substeps, options.substeps))
        return []

    monkeypatch.setattr(robustness, "run", fake_run)
    monkeypatch.setattr(robustness, "write_docs", lambda *a, **k: tmp_path / "r.md")
    robustness.main(["--cases", "WB_inf", "--continuation", "WB_1", "--guesses", "1",
                     "--options", '{"coarse_substeps": null}', "--out", str(tmp_path)])
    assert seen == [("WB_inf", False, None, 8), ("WB_1", True, None, 8)]
    # in worker processes too: the changes travel as a dict (Options does not pickle)
    seen.clear()
    import pickle
    task = (robustness.CASES[0], 1, 7, False, False, {"coarse_substeps": None})
    robustness._task(pickle.loads(pickle.dumps(task)))
    assert seen == [("WB_inf", False, None, 8)]
