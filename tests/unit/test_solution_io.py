"""Saving and loading solutions (scvx_reentry.solution.io), solutions as guesses, and the
first-order-hold interpolation of controls."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

import scvx_reentry as sr
from scvx_reentry import SolutionFileError


def energy_model(xf: float = 1.0, name: str = "energy") -> sr.Model:
    """Minimum-energy double integrator with a drift parameter ``a`` (converges with the
    default options; see tests/integration/test_engine_problems.py for its answer)."""
    m = sr.Model(name)
    m.state("x", initial=0.0, final=xf)
    m.state("v", initial=0.0, final=0.0)
    m.control("u")
    m.parameter("a", 0.0)
    m.final_time(fixed=1.0)
    m.dynamics(lambda s, c, p: {"x": s.v, "v": c.u + p.a})
    m.minimize(lagrange=lambda s, c, p: c.u ** 2)
    return m


@pytest.fixture(scope="module")
def solved():
    sol = sr.solve(energy_model(), nodes=21, parameters={"a": 0.5})
    assert sol.status is sr.Status.CONVERGED
    return sol


@pytest.fixture(scope="module")
def infeasible():
    m = sr.Model("energy_infeasible")  # x from 0 to 10 in 1 s with |u| <= 1: impossible
    m.state("x", initial=0.0, final=10.0)
    m.state("v", initial=0.0)
    m.control("u", bounds=(-1, 1))
    m.final_time(fixed=1.0)
    m.dynamics(lambda s, c, p: {"x": s.v, "v": c.u})
    m.minimize(lagrange=lambda s, c, p: c.u ** 2)
    sol = sr.solve(m, nodes=11)
    assert sol.status is not sr.Status.CONVERGED and sol.report
    return m, sol


def assert_same_solution(a, b):
    for name in ("tau", "X", "U"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape
        assert np.array_equal(x, y), name  # bit-identical
    assert a.tf == b.tf
    assert a.status is b.status
    assert a.message == b.message
    assert a.objective == b.objective
    assert a.history == b.history
    assert a.report == b.report
    assert a.parameters == b.parameters
    assert a.options == b.options
    assert a.state_names == b.state_names and a.control_names == b.control_names


def test_round_trip_is_exact(solved, tmp_path):
    path = tmp_path / "sol.npz"
    solved.save(path)
    loaded = sr.Solution.load(path, model=energy_model())
    assert_same_solution(solved, loaded)
    assert loaded.parameters == {"a": 0.5}
    assert len(loaded.history) == solved.iterations > 1
    assert loaded.spec.fingerprint() == solved.spec.fingerprint()
    assert loaded.timing["total_s"] == solved.timing["total_s"]
    # a loaded solution can be verified: it is the same trajectory
    v1, v2 = solved.verify(), loaded.verify()
    assert v1.terminal_errors == v2.terminal_errors


def test_round_trip_of_a_failed_solve_keeps_its_report(infeasible, tmp_path):
    m, sol = infeasible
    sol.save(tmp_path / "bad")
    loaded = sr.Solution.load(tmp_path / "bad", model=m)
    assert_same_solution(sol, loaded)
    assert loaded.report[0]["constraint"].startswith("dynamics of")


def test_npz_suffix_is_appended(solved, tmp_path):
    solved.save(tmp_path / "run1")
    assert (tmp_path / "run1.npz").is_file()
    assert not (tmp_path / "run1").exists()
    assert np.array_equal(sr.Solution.load(tmp_path / "run1").X, solved.X)


def test_load_without_model(solved, tmp_path):
    solved.save(tmp_path / "s.npz")
    loaded = sr.Solution.load(tmp_path / "s.npz")
    assert loaded.spec is None
    assert loaded.state_names == ("x", "v") and loaded.control_names == ("u",)
    assert np.array_equal(loaded["u"], solved["u"])
    with pytest.raises(sr.ModelError, match=r"verify\(\) needs the model"):
        loaded.verify()
    # it still saves again with the same fingerprint, and then loads against the model
    loaded.save(tmp_path / "again.npz")
    again = sr.Solution.load(tmp_path / "again.npz", model=energy_model())
    assert_same_solution(solved, again)


def _extra_parameter_model():
    m = energy_model()
    m.parameter("b", 1.0)
    return m


@pytest.mark.parametrize("other", [
    lambda: energy_model(xf=2.0),                  # another boundary value
    lambda: energy_model(name="renamed"),          # another model name
    _extra_parameter_model,                        # another parameter set
])
def test_load_with_mismatched_model_raises(solved, tmp_path, other):
    solved.save(tmp_path / "s.npz")
    with pytest.raises(SolutionFileError, match=r"saved for model 'energy' \(fingerprint"):
        sr.Solution.load(tmp_path / "s.npz", model=other())


def test_load_checks_fingerprint_against_a_frozen_spec_too(solved, tmp_path):
    solved.save(tmp_path / "s.npz")
    assert sr.Solution.load(tmp_path / "s.npz", model=energy_model().freeze()).spec is not None
    with pytest.raises(SolutionFileError):
        sr.Solution.load(tmp_path / "s.npz", model=energy_model(xf=3.0).freeze())


@pytest.mark.parametrize("fraction", [0.0, 0.1, 0.5, 0.9, 0.999])
def test_truncated_file_raises(solved, tmp_path, fraction):
    path = tmp_path / "s.npz"
    solved.save(path)
    data = path.read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(SolutionFileError, match=r"truncated or corrupted|corrupted"):
        sr.Solution.load(cut)


def test_garbage_file_raises(tmp_path):
    path = tmp_path / "g.npz"
    path.write_bytes(b"this is not a zip file at all" * 10)
    with pytest.raises(SolutionFileError):
        sr.Solution.load(path)


def test_missing_file_raises_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        sr.Solution.load(tmp_path / "nope.npz")


def _npz(path, meta, **arrays):
    arrays.setdefault("tau", np.linspace(0, 1, 3))
    arrays.setdefault("X", np.zeros((3, 2)))
    arrays.setdefault("U", np.zeros((3, 1)))
    if meta is not None:
        raw = meta if isinstance(meta, bytes) else json.dumps(meta).encode()
        arrays["meta"] = np.frombuffer(raw, dtype=np.uint8)
    np.savez(path, **arrays)


def _meta(solved_path):
    with np.load(solved_path) as d:
        return json.loads(d["meta"].tobytes().decode())


@pytest.mark.parametrize("change, match", [
    ("no meta", r"not a readable scvx_reentry solution file"),
    ("bad json", r"metadata is corrupted"),
    ("other format", r"format 'something.else' is not"),
    ("future version", r"format version 99 is not supported"),
    ("wrong shapes", r"array shapes"),
])
def test_malformed_contents_raise(solved, tmp_path, change, match):
    good = tmp_path / "good.npz"
    solved.save(good)
    meta = _meta(good)
    path = tmp_path / "bad.npz"
    if change == "no meta":
        _npz(path, None)
    elif change == "bad json":
        _npz(path, b"{not json")
    elif change == "other format":
        _npz(path, dict(meta, format="something.else"))
    elif change == "future version":
        _npz(path, dict(meta, version=99))
    else:
        _npz(path, meta, X=np.zeros((4, 2)))
    with pytest.raises(SolutionFileError, match=match):
        sr.Solution.load(path)


def test_failed_write_keeps_previous_file(solved, tmp_path, monkeypatch):
    path = tmp_path / "s.npz"
    solved.save(path)
    before = path.read_bytes()

    def broken_savez(fh, **arrays):
        fh.write(b"partial")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", broken_savez)
    with pytest.raises(OSError, match="disk full"):
        solved.save(path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.npz"]  # no temporary left
    assert zipfile.is_zipfile(path)


# --- solutions as guesses --------------------------------------------------------------------
def test_saved_solution_as_guess_on_another_grid(solved, tmp_path):
    solved.save(tmp_path / "coarse.npz")
    coarse = sr.Solution.load(tmp_path / "coarse.npz", model=energy_model())
    cold = sr.solve(energy_model(), nodes=41, parameters={"a": 0.5})
    warm = sr.solve(energy_model(), nodes=41, parameters={"a": 0.5}, guess=coarse)
    assert warm.status is sr.Status.CONVERGED and cold.status is sr.Status.CONVERGED
    assert warm.N == 41
    # both stop on a predicted decrease <= tol_cost |J| (1e-6 relative): the remaining gap
    # of either is a small multiple of that
    assert warm.objective == pytest.approx(cold.objective, rel=1e-5)
    assert warm.iterations < cold.iterations
    # a file loaded without its model works as a guess as well (names suffice)
    bare = sr.Solution.load(tmp_path / "coarse.npz")
    warm2 = sr.solve(energy_model(), nodes=41, parameters={"a": 0.5}, guess=bare)
    assert warm2.iterations == warm.iterations
    np.testing.assert_array_equal(warm2.X, warm.X)


def test_as_guess_is_the_trajectory(solved):
    g = solved.as_guess()
    np.testing.assert_array_equal(g.t, solved.t)
    np.testing.assert_array_equal(g.states["v"], solved["v"])
    np.testing.assert_array_equal(g.controls["u"], solved["u"])
    g.states["v"][:] = 0.0  # a copy: the solution is unchanged
    assert np.any(solved["v"] != 0.0)


# --- interpolation ------------------------------------------------------------------------------
def test_interpolate_control_is_exact_first_order_hold(solved):
    t, u = solved.t, solved["u"]
    np.testing.assert_array_equal(solved.interpolate("u", t), u)
    lam = np.array([0.1, 0.5, 0.73])
    for k in (0, 7, len(t) - 2):
        tk = t[k] + lam * (t[k + 1] - t[k])
        np.testing.assert_allclose(solved.interpolate("u", tk), (1 - lam) * u[k] + lam * u[k + 1],
                                   rtol=1e-13, atol=1e-13)


def test_interpolate_control_equals_the_controls_verify_integrates(solved):
    # verify() builds the FOH control on its dense grid independently
    v = solved.verify(points_per_interval=7)
    np.testing.assert_allclose(solved.interpolate("u", v.t), v.U[:, 0], rtol=1e-12, atol=1e-12)


def test_getitem_and_unknown_name(solved):
    np.testing.assert_array_equal(solved["t"], solved.t)
    with pytest.raises(KeyError, match=r"'w' is not a state or control"):
        solved["w"]  # noqa: B018
