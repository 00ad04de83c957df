"""Regenerate docs/rizvi2012.md, docs/convergence.md and docs/figures/rizvi2012/*.png.

    python -m problems.rizvi2012.make_docs [--nodes 100] [--out docs] [--from DIR] [--save DIR]
                                           [--no-printed]

Solves the six cases of the seed study (Rizvi, He & Rahman 2012, Table 2) with
``problems.rizvi2012.solve_case`` (or loads ``DIR/<case>.npz`` written by
``scvx-reentry reproduce --out DIR``), plus the printed-drag variants WB inf and WR inf
(``DIR/<case>_printed.npz`` if present, e.g. from ``scvx-reentry reproduce --drag printed``,
else solved here), re-integrates every solution (``Solution.verify``), draws the figures
(``figures.write_figures``) and writes the two pages. Every number on the pages comes from
this run, from Table 3 of the paper (``cases.TABLE3``) or from the independent IPOPT
reference (``tests/reference/data/*.json``), each labelled as such.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np

from scvx_reentry import Solution, physics
from scvx_reentry.transcription.grid import continuation_sizes

from .cases import CASES, TABLE3, Case
from .figures import Q_MAX, columns_to_histories, histories, write_figures
from .study import REPRODUCE_NODES, STUDY_OPTIONS, model_of, solve_case

__all__ = ["main", "run_cases", "write_pages"]

ROOT = Path(__file__).resolve().parents[2]
REF_DIR = ROOT / "tests" / "reference" / "data"
PRINTED = (Case("WB", None, "printed"), Case("WR", None, "printed"))
DEG = 180.0 / np.pi
FIG_SUBDIR = Path("figures") / "rizvi2012"


# ------------------------------------------------------------------------------------------
# solving / loading
# ------------------------------------------------------------------------------------------
def reference(case: Case) -> dict | None:
    """The IPOPT reference of a case (tests/reference/data), or None if absent."""
    lim = "inf" if case.heat_limit_MW is None else f"{case.heat_limit_MW:.1f}"
    suffix = "" if case.drag == "study" else f"_{case.drag}"
    path = REF_DIR / f"rizvi2012_{case.vehicle}_{lim}{suffix}.json"
    return json.loads(path.read_text()) if path.exists() else None


def _label(case: Case) -> str:
    lim = "inf" if case.heat_limit_MW is None else f"{case.heat_limit_MW:.1f}"
    return f"{case.vehicle} {lim}" + ("" if case.drag == "study" else f", {case.drag} drag")


def run_case(case: Case, nodes: int, from_dir: Path | None) -> dict:
    """Solve (or load) and verify one case; everything the pages need about it."""
    path = None if from_dir is None else from_dir / f"{case.name}.npz"
    t0 = time.perf_counter()
    if path is not None and path.exists():
        model, veh = model_of(case)
        sol = Solution.load(path, model=model)
        origin = f"loaded from {path}"
        print(f"{case.name}: loaded {path}", flush=True)
    else:
        print(f"{case.name}: solving at N={nodes} ...", flush=True)
        sol, veh = solve_case(case, nodes=nodes)
        origin = "solved by this run"
    t_solve = time.perf_counter() - t0
    t0 = time.perf_counter()
    ver = None
    ver_error = ""
    try:
        ver = sol.verify()
    except Exception as exc:  # the docs report it instead of failing
        ver_error = f"{type(exc).__name__}: {exc}"
    t_verify = time.perf_counter() - t0
    rec = dict(case=case, sol=sol, veh=veh, ver=ver, ver_error=ver_error, origin=origin,
               t_wall=t_solve, t_verify=t_verify, ref=reference(case),
               paper=TABLE3.get(case.name) if case.drag == "study" else None)
    rec["dense"] = dense_check(rec)
    rec["res"] = res = our_numbers(rec)
    print(f"    {sol.status.name} in {sol.iterations} iterations, "
          f"{sol.timing.get('total_s', t_solve):.1f} s (+{t_verify:.1f} s verification): "
          f"R_cross {res['Rcross_km']:.1f} km, T {res['T_s']:.1f} s", flush=True)
    return rec


def run_cases(nodes: int = REPRODUCE_NODES, from_dir: Path | None = None, printed: bool = True) -> list:
    cases = list(CASES) + (list(PRINTED) if printed else [])
    return [run_case(c, nodes, from_dir) for c in cases]


# ------------------------------------------------------------------------------------------
# numbers computed from the solutions
# ------------------------------------------------------------------------------------------
def dense_check(rec: dict) -> dict | None:
    """Terminal errors and worst q / heat-rate excess of the re-integrated trajectory."""
    ver, case, veh = rec["ver"], rec["case"], rec["veh"]
    if ver is None:
        return None
    cols = {k: ver.X[:, i] for i, k in enumerate(rec["sol"].state_names)}
    cols.update({k: ver.U[:, i] for i, k in enumerate(rec["sol"].control_names)})
    fq = physics.flight_quantities(cols["r"], cols["theta"], cols["phi"], cols["V"],
                                   cols["gamma"], cols["psi"], cols["alpha"], cols["sigma"],
                                   vehicle=veh, t=ver.t)
    q_max = float(np.max(fq["q"]))
    hr_max = float(np.max(fq["heat_rate"]))
    out = dict(success=ver.success, message=ver.message,
               h_err_m=ver.terminal_errors.get("r", np.nan),
               V_err=ver.terminal_errors.get("V", np.nan),
               gamma_err_deg=ver.terminal_errors.get("gamma", np.nan) * DEG,
               node_err_h_m=ver.node_errors.get("r", np.nan),
               q_max_kPa=q_max / 1e3, q_excess_pct=100.0 * (q_max - Q_MAX) / Q_MAX,
               t_q_max=float(ver.t[int(np.argmax(fq["q"]))]),
               hr_max_MW=hr_max / 1e6, Rcross_km=float(fq["crossrange"][-1] / 1e3),
               Qtotal_GJ=float(fq["heat_load"][-1] / 1e9), nzmax_g=float(np.max(fq["n_z"])))
    if case.heat_limit_MW is not None:
        lim = case.heat_limit_MW * 1e6
        out["hr_excess_pct"] = 100.0 * (hr_max - lim) / lim
        out["t_hr_max"] = float(ver.t[int(np.argmax(fq["heat_rate"]))])
    return out


def our_numbers(rec: dict) -> dict:
    """Our Table-3 quantities: T, R_down and R_cross from the nodes; n_z max, Q_total and
    the peaks of heat rate and q from the dense re-integration for a converged solution
    (so a peak between nodes is not missed), from the nodes otherwise (``source``)."""
    sol, veh, d = rec["sol"], rec["veh"], rec["dense"]
    out = dict(T_s=float(sol.tf), Rdown_km=float(physics.downrange(sol["theta"][-1]) / 1e3),
               Rcross_km=float(physics.crossrange(sol["phi"][-1]) / 1e3))
    if sol.status.success and d is not None and d["success"]:
        out.update(nzmax_g=d["nzmax_g"], Qtotal_GJ=d["Qtotal_GJ"], Qdot_peak_MW=d["hr_max_MW"],
                   q_peak_kPa=d["q_max_kPa"], source="re-integrated")
    else:
        X = {k: sol[k] for k in sol.state_names}
        fq = physics.flight_quantities(X["r"], X["theta"], X["phi"], X["V"], X["gamma"],
                                       X["psi"], sol["alpha"], sol["sigma"], vehicle=veh,
                                       t=sol.t)
        out.update(nzmax_g=float(np.max(fq["n_z"])), Qtotal_GJ=float(fq["heat_load"][-1] / 1e9),
                   Qdot_peak_MW=float(np.max(fq["heat_rate"]) / 1e6),
                   q_peak_kPa=float(np.max(fq["q"]) / 1e3), source="nodes")
    return out


def _rel(a, b):
    if a is None or b is None or not np.isfinite(a) or not np.isfinite(b) or b == 0:
        return None
    return 100.0 * (a - b) / b


def _peaks(y, prominence):
    from scipy.signal import find_peaks

    return find_peaks(y, prominence=prominence)[0]


def _lab(name: str) -> str:
    parts = name.split("_")
    if len(parts) > 1 and parts[1] != "inf":
        parts[1] = f"{float(parts[1]):.1f}"
    return " ".join(parts)


def _by_limit(H, veh):
    """Names of vehicle ``veh``'s cases in H, highest heat-rate limit first."""
    return sorted((n for n in H if n.split("_")[0] == veh),
                  key=lambda n: -(np.inf if n.endswith("_inf") else float(n.split("_")[1])))


def _c_wb_peak(H):
    if "WB_inf" not in H:
        return None
    p = float(np.max(H["WB_inf"]["heat_rate"]))
    return f"peak {p:.3f} MW/m^2", p > 3.0, False


def _c_twice(H):
    if "WB_inf" not in H or "WR_inf" not in H:
        return None
    a, b = H["WR_inf"]["Rcross_km"], H["WB_inf"]["Rcross_km"]
    return f"WR inf {a:.1f} km / WB inf {b:.1f} km = {a / b:.2f}", a / b > 2.0, False


def _c_lowering(veh):
    def check(H):
        names = _by_limit(H, veh)
        if len(names) < 2:
            return None
        T = [H[n]["T_s"] for n in names]
        Q = [H[n]["Qtotal_GJ"] for n in names]
        P = [float(np.max(H[n]["heat_rate"])) for n in names]
        ok = all(np.diff(T) < 0) and all(np.diff(Q) < 0) and all(np.diff(P) < 0)
        return (f"{', '.join(map(_lab, names))}: peak {', '.join(f'{x:.2f}' for x in P)} "
                f"MW/m^2; T {', '.join(f'{x:.1f}' for x in T)} s; Q_total "
                f"{', '.join(f'{x:.4f}' for x in Q)} GJ/m^2"), ok, False
    return check


def _c_wb1_reach(H):
    if "WB_1" not in H:
        return None
    d = H["WB_1"]
    hit = np.flatnonzero(d["heat_rate"] >= 0.995 * 1.0)
    if not hit.size:
        return "never within 0.5 % of the limit", False, False
    k = hit[0]
    t, h, V, s = d["t"][k], d["h"][k], d["V"][k], d["sigma"][k]
    ok = t <= 30.0 and abs(h - 45.0) <= 3.0 and abs(V - 3.8) <= 0.1
    partly = t <= 40.0 and abs(h - 45.0) <= 6.0 and abs(V - 3.8) <= 0.25
    return (f"first at 99.5 % of the limit at t = {t:.1f} s, h = {h:.1f} km, V = {V:.2f} km/s "
            f"(bank {s:.1f} deg)"), ok, partly


def _c_alpha_max(name, target, tol, saturate=False):
    def check(H):
        if name not in H:
            return None
        d = H[name]
        k = int(np.argmax(d["alpha"]))
        am = float(d["alpha"][k])
        txt = (f"alpha max {am:.1f} deg at t = {d['t'][k]:.1f} s (bank there "
               f"{d['sigma'][k]:.1f} deg)")
        if saturate:
            return txt, am >= 49.5, am >= 45.0
        return txt, abs(am - target) <= tol, abs(am - target) <= 2 * tol
    return check


def _c_wr_q(H):
    if "WR_inf" not in H:
        return None
    d = H["WR_inf"]
    T = d["t"][-1]
    arc = np.flatnonzero((d["q"] >= 0.995 * Q_MAX / 1e3) & (d["t"] < 0.9 * T))
    if arc.size:
        return (f"q >= 99.5 % of 320 kPa for t in [{d['t'][arc[0]]:.1f}, {d['t'][arc[-1]]:.1f}] s "
                f"(max {np.max(d['q']):.1f} kPa), heat rate up to {np.max(d['heat_rate']):.2f} "
                "MW/m^2 (no limit)"), True, False
    return f"q below 99.5 % of 320 kPa before 0.9 T (max {np.max(d['q']):.1f} kPa)", False, False


def _c_trim(H):
    if not H:
        return None
    parts, ok, some = [], True, False
    for name, d in H.items():
        T = d["t"][-1]
        mid = (d["t"] >= 0.3 * T) & (d["t"] <= 0.7 * T)
        med = float(np.median(d["alpha"][mid]))
        ok &= abs(med - 12.0) <= 2.0
        some |= abs(med - 12.0) <= 2.0
        parts.append(f"{_lab(name)} {med:.1f}")
    return "median alpha over 0.3 T..0.7 T [deg]: " + "; ".join(parts), ok, some


def _c_skips(H):
    if not H:
        return None
    parts, counts = [], {}
    for name, d in H.items():
        pk = _peaks(d["h"], 1.0)
        counts[name] = len(pk)
        top = f", highest apogee {np.max(d['h'][pk]):.1f} km" if len(pk) else ""
        parts.append(f"{_lab(name)}: {len(pk)} skip{'s' if len(pk) != 1 else ''}{top}")
    mono = all(all(np.diff([counts[n] for n in _by_limit(H, v)]) <= 0) for v in ("WB", "WR"))
    return "; ".join(parts), mono and max(counts.values()) > 0, False


def _c_terminal(H):
    if not H:
        return None
    parts, ok, some = [], True, False
    for name, d in H.items():
        end = d["t"] >= 0.8 * d["t"][-1]
        amin, nmin = float(np.min(d["alpha"][end])), float(np.min(d["n_z"]))
        good = amin < 0.0 and -5.5 <= nmin <= -2.5
        ok &= good
        some |= good
        parts.append(f"{_lab(name)}: alpha min {amin:.1f} deg, n_z min {nmin:.2f} g")
    return "; ".join(parts), ok, some


def _c_same_instant(H):
    if not H:
        return None
    parts, ok, some = [], True, False
    for name, d in H.items():
        T = d["t"][-1]
        k_hr, k_nz, k_q = (int(np.argmax(d[k])) for k in ("heat_rate", "n_z", "q"))
        qp = _peaks(d["q"], 5.0)
        qp = qp[d["t"][qp] < 0.9 * T]
        k_q1 = int(qp[np.argmin(np.abs(d["t"][qp] - d["t"][k_hr]))]) if qp.size else k_q
        ts = [d["t"][k_hr], d["t"][k_q1], d["t"][k_nz]]
        spread = max(ts) - min(ts)
        good = spread <= 0.02 * T
        ok &= good
        some |= good
        parts.append(f"{_lab(name)}: Qdot peak {ts[0]:.1f} s, q peak {ts[1]:.1f} s "
                     f"({d['q'][k_q1]:.0f} kPa), n_z peak {ts[2]:.1f} s (bank "
                     f"{d['sigma'][k_nz]:.0f} deg): spread {spread:.1f} s = "
                     f"{100 * spread / T:.1f} % of T; global q max {d['q'][k_q]:.1f} kPa at "
                     f"t = {d['t'][k_q]:.1f} s")
    return "<br>".join(parts), ok, some


#: (statement of the paper, rule, check); a check maps {case name: histories} to
#: (text, ok, partly) or None when its cases are missing.
CHECKS = (
    ("WB without a heat-rate limit: the heat rate peaks above 3.0 MW/m^2", "peak > 3.0",
     _c_wb_peak),
    ("the waverider has more than twice the crossrange of the wing-body", "ratio > 2",
     _c_twice),
    ("WB: lowering the heat-rate limit lowers the peak heat rate, the flight time and the "
     "heat load", "all three strictly decreasing", _c_lowering("WB")),
    ("WR: the same", "all three strictly decreasing", _c_lowering("WR")),
    ("WB 1.0 MW/m^2 reaches its limit near 45 km and 3.8 km/s in the first 30 s",
     "t <= 30 s, \\|h - 45\\| <= 3 km, \\|V - 3.8\\| <= 0.1 km/s (partly: 40 s, 6 km, 0.25 km/s)",
     _c_wb1_reach),
    ("WB 1.0: alpha saturates at its 50 deg maximum, at a bank of about -30 deg",
     "alpha max >= 49.5 deg (partly: >= 45)", _c_alpha_max("WB_1", 50.0, 0.5, saturate=True)),
    ("WB 1.5 MW/m^2: alpha goes to a maximum of 35 deg", "within 2 deg (partly: 4)",
     _c_alpha_max("WB_1.5", 35.0, 2.0)),
    ("WR 7.5 MW/m^2: alpha saturates at 50 deg", "alpha max >= 49.5 deg (partly: >= 45)",
     _c_alpha_max("WR_7.5", 50.0, 0.5, saturate=True)),
    ("WR without a heat-rate limit: the limiting bound is q = 320 kPa, not the heat rate",
     "q reaches >= 99.5 % of the limit before 0.9 T", _c_wr_q),
    ("WR without a heat-rate limit: alpha peaks near 18 deg", "within 1.5 deg (partly: 3)",
     _c_alpha_max("WR_inf", 18.0, 1.5)),
    ("both vehicles trim near alpha = 12 deg (max L/D) in mid-course",
     "every median within 2 deg of 12 (partly: some)", _c_trim),
    ("skipping at high heat-rate limits, diminishing as the limit drops",
     "altitude maxima of prominence >= 1 km; count non-increasing as the limit drops",
     _c_skips),
    ("terminal phase: negative alpha, -3 to -5 g",
     "alpha < 0 in the last 20 % of T and n_z min in [-5.5, -2.5] g (partly: some cases)",
     _c_terminal),
    ("peak q, peak heat rate and peak n_z at almost the same instant, bank near its maximum",
     "Qdot peak, the q peak (before 0.9 T) nearest to it and the n_z peak within 2 % of T "
     "(partly: some cases)", _c_same_instant),
)


def _verdict(res):
    if res is None:
        return "not checked"
    _t, ok, partly = res
    return "matches" if ok else ("partly" if partly else "does not match")


def reference_histories(case: Case, ref: dict, veh) -> dict | None:
    """The IPOPT trajectory of a case (201 uniform collocation nodes) as histories."""
    tr = (ref or {}).get("trajectory")
    if not tr:
        return None
    t = np.asarray(tr["t"], float)
    cols = {k: np.asarray(tr[k], float) for k in
            ("theta", "phi", "V", "gamma", "psi", "alpha", "sigma")}
    cols["r"] = np.asarray(tr["h"], float) + physics.EARTH_GRAVITY.radius
    d = columns_to_histories(t, cols, veh, "IPOPT nodes")
    d.update(Rcross_km=ref["Rcross_km"], T_s=ref["T_s"], Qtotal_GJ=ref["Qtotal_GJ"])
    return d


def qualitative(recs: dict) -> list[dict]:
    """The paper's section-6 statements, each checked on our trajectories (re-integrated,
    dense) and, with the same rule, on the IPOPT reference's (201 nodes).

    ``recs`` maps case names to records. Every entry has ``statement``, ``rule``,
    ``ours``/``ipopt`` (text with numbers) and ``verdict``/``verdict_ipopt``.
    """
    H, R = {}, {}
    for name, r in recs.items():
        if r["case"].drag != "study":
            continue
        if r["sol"].status.success:
            d = histories(r["case"], r["sol"], r["veh"], r["ver"])
            d.update({k: r["res"][k] for k in ("Rcross_km", "T_s", "Qtotal_GJ")})
            H[name] = d
        rd = reference_histories(r["case"], r["ref"], r["veh"])
        if rd is not None:
            R[name] = rd
    out = []
    for statement, rule, check in CHECKS:
        a, b = check(H), check(R)
        out.append(dict(statement=statement, rule=rule, ours=a[0] if a else "-",
                        verdict=_verdict(a), ipopt=b[0] if b else "-",
                        verdict_ipopt=_verdict(b)))
    wb, wr = reference(Case("WB", 1.0)) or {}, reference(Case("WR", 7.5)) or {}
    mw = wb.get("min_peak_heat_rate", {}).get("Qdot_peak_min_MW")
    mr = wr.get("min_peak_heat_rate", {}).get("Qdot_peak_min_MW")
    st = recs["WR_5"]["sol"].status.name if "WR_5" in recs else "-"
    ok = None if mw is None or mr is None else (mw <= 1.0 and mr <= 7.5)
    out.append(dict(
        statement="WB 1.0 and WR 7.5 MW/m^2 are close to the lowest limits each vehicle can meet",
        rule="minimum achievable peak below (and near) the limit",
        ours=f"WR 5.0 ended {st} (section 4); no minimum-peak study of ours",
        verdict="not checked",
        ipopt=(f"minimum achievable peak heat rate WB {mw} MW/m^2 (limit 1.0), WR {mr} MW/m^2 "
               "(limit 7.5)"),
        verdict_ipopt="not checked" if ok is None else ("matches" if ok else "does not match")))
    return out


# ------------------------------------------------------------------------------------------
# page text
# ------------------------------------------------------------------------------------------
def _f(x, fmt="{:.1f}"):
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    return fmt.format(x)


def _pct(x):
    return "-" if x is None else f"{x:+.2f} %"


def _git() -> str:
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "scvx_reentry",
                                "problems"], cwd=ROOT, capture_output=True, text=True,
                               check=True).stdout.split("\n")
        files = [ln[3:] for ln in dirty if ln.strip()]
        return head + (f" plus uncommitted changes to {', '.join(files)}" if files else
                       " (no uncommitted changes to scvx_reentry/ or problems/)")
    except Exception:
        return "unknown commit"


def _versions() -> str:
    out = []
    for pkg in ("cvxpy", "clarabel", "numpy", "scipy"):
        try:
            out.append(f"{pkg} {metadata.version(pkg)}")
        except metadata.PackageNotFoundError:
            pass
    return ", ".join(out)


def _grid_text(records) -> str:
    """How the nodes of our solutions are distributed (read from the solutions)."""
    kinds = set()
    for r in records:
        d = np.diff(r["sol"].tau)
        kinds.add("uniform" if np.allclose(d, d[0], rtol=1e-9) else
                  f"non-uniform (interval lengths {d.min() / d.mean():.2f}.."
                  f"{d.max() / d.mean():.2f} "
                  "of the mean)")
    return ", ".join(sorted(kinds))


def header(command: str, started: str, wall: float, from_dir, git_start: str = "",
           git_end: str = "") -> str:
    src = (f" Solutions with a `.npz` in `{from_dir}` were loaded from it (written by "
           "`scvx-reentry reproduce`), the others solved here." if from_dir else "")
    return (f"> Generated by `{command}` on {started} on this {os.cpu_count()}-core machine "
            f"({platform.machine()}, Python {platform.python_version()}; {_versions()}), "
            f"code at commit {git_start or _git()}"
            + (f" (the repository moved to {git_end} while it ran; the solves used the code "
               "as imported at the start)" if git_end and git_end != git_start else "")
            + f"; {wall:.0f} s in all.{src} Regenerate with the same "
            "command; every number below comes from that run, from the paper's Table 3 or from "
            "`tests/reference/data/*.json`, as labelled. Times vary by up to 2x from run to run "
            "on this shared machine.\n")


def _ours_row(r):
    res, s = r["res"], r["sol"]
    return [s.status.name, _f(res["T_s"]), _f(res["Rdown_km"]), _f(res["Rcross_km"]),
            _f(res["nzmax_g"], "{:.2f}"), _f(res["Qtotal_GJ"], "{:.4f}"),
            _f(res["Qdot_peak_MW"], "{:.3f}"), _f(res["q_peak_kPa"]), str(s.iterations),
            _f(s.timing.get("total_s", r["t_wall"]))]


def _ref_row(ref):
    if ref is None:
        return ["-"] * 10
    it = sum(st.get("iter", 0) for st in ref.get("stages", [])) or ref.get("ipopt_iterations")
    return [ref["status"], _f(ref.get("T_s"), "{:.1f}"), _f(ref.get("Rdown_km")),
            _f(ref.get("Rcross_km")), _f(ref.get("nzmax_g"), "{:.2f}"),
            _f(ref.get("Qtotal_GJ"), "{:.4f}"), _f(ref.get("Qdot_peak_MW"), "{:.3f}"),
            _f(ref.get("q_peak_kPa")), str(it), _f(ref.get("solve_time_s"))]


def _paper_row(paper):
    if paper is None:
        return ["no viable solution reported"] + ["-"] * 9
    return ["(GPOPS)", _f(paper["T_s"]), _f(paper["Rdown_km"]), _f(paper["Rcross_km"]),
            _f(paper["nzmax_g"]), _f(paper["Qtotal_GJ"], "{:.3f}"), "-", "-", "-", "-"]


def _table(head, rows) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


KEYS = (("T_s", "T"), ("Rdown_km", "R_down"), ("Rcross_km", "R_cross"), ("nzmax_g", "n_z max"),
        ("Qtotal_GJ", "Q_total"), ("Qdot_peak_MW", "peak Qdot"), ("q_peak_kPa", "peak q"))


def table3_section(study, nodes) -> str:
    head = ["case", "source", "status", "T s", "R_down km", "R_cross km", "n_z max g",
            "Q_total GJ/m^2", "peak Qdot MW/m^2", "peak q kPa", "iterations", "solve time s"]
    rows = []
    for r in study:
        lab = _label(r["case"])
        rows.append([f"**{lab}**", f"ours (SCvx, N = {r['sol'].N})"] + _ours_row(r))
        rows.append(["", "paper"] + _paper_row(r["paper"]))
        rows.append(["", "IPOPT reference (N = 400)"] + _ref_row(r["ref"]))
    rel_head = ["case", "ours vs"] + [k[1] for k in KEYS]
    rel = []
    for r in study:
        if not r["sol"].status.success:
            rel.append([_label(r["case"]), f"({r['sol'].status.name}: no comparison)"]
                       + [""] * len(KEYS))
            continue
        for what, src in (("paper", r["paper"]), ("IPOPT", r["ref"])):
            if not src or src.get("T_s") is None:
                continue
            rel.append([_label(r["case"]) if what == "paper" else "", what]
                       + [_pct(_rel(r["res"][k], src.get(k))) for k, _ in KEYS])
    conv = [r for r in study if r["sol"].status.success and r["paper"]]
    worst = {k: max(abs(_rel(r["res"][k], r["paper"][k])) for r in conv)
             for k, _ in KEYS[:5]} if conv else {}
    worst_ref = {k: max(abs(_rel(r["res"][k], r["ref"][k]) or 0.0) for r in conv if r["ref"])
                 for k, _ in KEYS} if conv else {}
    txt = [
        "## 1. Table 3 side by side\n",
        f"Ours: `solve_case(case, nodes={nodes})` with the library's default options (no "
        f"case-specific tuning); nodes of our solutions: {_grid_text(study)}. "
        "T, R_down and R_cross are the final node values; n_z max, "
        "Q_total (trapezoidal rule) and the peaks of heat rate and q are taken on the dense "
        "re-integration of section 2 for converged cases (between nodes too) and on the nodes "
        "for a case that did not converge. Iterations are SCvx iterations (convex "
        "subproblems); solve time is `Solution.timing['total_s']` (compilation included). "
        "Paper: Table 3 (GPOPS 4.0). IPOPT: the independent Hermite-Simpson collocation of "
        "tests/reference (N = 400 intervals, values over nodes and midpoints; iterations "
        "summed over its 50/100/200/400 mesh stages, time for all stages).\n",
        _table(head, rows), "",
        "Relative differences, (ours - other) / other:\n",
        _table(rel_head, rel), "",
    ]
    if worst:
        txt.append("Largest |difference| from the paper over the converged cases: "
                   + ", ".join(f"{lab} {worst[k]:.2f} %" for k, lab in KEYS[:5])
                   + "; from the IPOPT reference: "
                   + ", ".join(f"{lab} {worst_ref[k]:.2f} %" for k, lab in KEYS) + ".\n")
    txt.append("The same quantities at N = 50, 100, 200 and 400 are in "
               "[grid_study.md](grid_study.md) (`python -m problems.rizvi2012.grid_study`): "
               "from N = 100 to N = 400 the final values move by a few tenths of a percent at "
               "most, the peak normal load n_z max by several percent (a short pull-out "
               "transient whose shape the crossrange hardly depends on).\n")
    return "\n".join(txt)


def verification_section(study) -> str:
    head = ["case", "status", "h(T) err m", "V(T) err m/s", "gamma(T) err deg",
            "max node gap h m", "max q kPa", "q excess % of 320 kPa", "max Qdot MW/m^2",
            "Qdot excess % of limit", "R_cross km (re-int.)"]
    rows = []
    for r in study:
        d = r["dense"]
        if d is None:
            rows.append([_label(r["case"]), r["sol"].status.name,
                         f"verification failed: {r['ver_error']}"] + [""] * 8)
            continue
        rows.append([_label(r["case"]), r["sol"].status.name, _f(d["h_err_m"], "{:+.2f}"),
                     _f(d["V_err"], "{:+.3f}"), _f(d["gamma_err_deg"], "{:+.4f}"),
                     _f(d["node_err_h_m"], "{:.2f}"), _f(d["q_max_kPa"], "{:.2f}"),
                     _f(d["q_excess_pct"], "{:+.3f}"), _f(d["hr_max_MW"], "{:.4f}"),
                     _f(d.get("hr_excess_pct"), "{:+.3f}"), _f(d["Rcross_km"], "{:.2f}")])
    return "\n".join([
        "## 2. Verification by re-integration\n",
        "`Solution.verify()`: the first-order-hold controls integrated open loop from the "
        "initial state with solve_ivp (DOP853, rtol 1e-10), interval by interval, 10 output "
        "points per interval. Terminal errors are simulated minus required final values; the "
        "node gap is the largest |simulated - optimized| altitude at a node; q and heat rate "
        "are evaluated on the dense grid (between nodes too); an excess <= 0 means the limit "
        "holds everywhere on that grid. A non-converged iterate is re-integrated too, but its "
        "nodes are not a trajectory, so its row shows how far its controls miss.\n",
        _table(head, rows), ""])


def figures_section(study) -> str:
    src = {r["case"].name: ("re-integrated" if r["sol"].status.success else "nodes")
           for r in study}
    bad = [(_label(r["case"]), r["sol"].status.name) for r in study if not r["sol"].status.success]
    note = (" Not converged: " + ", ".join(f"{a} ({b})" for a, b in bad)
            + ", drawn dashed from its node values (they do not form a trajectory of the "
            "dynamics).") if bad else ""
    fig = FIG_SUBDIR.as_posix()
    out = ["## 3. Figures (the paper's Figs. 4-11)\n",
           "Solid lines: converged cases, from the re-integrated trajectory (dense output of "
           "`Solution.verify()`)." + note + " Boundaries in the h-V plane are "
           "V = Vmax(h) from `physics.heat_rate_velocity_bound` (each heat-rate limit of the "
           "vehicle) and `physics.dynamic_pressure_velocity_bound` (q = 320 kPa); the "
           "feasible side is to the left of each.\n"]
    for veh, name in (("WB", "wing-body"), ("WR", "waverider")):
        cases = [c for c, s in src.items() if c.startswith(veh)]
        if not cases:
            continue
        out += [f"### {name.capitalize()} ({veh})\n",
                f"Altitude vs velocity (paper Fig. {4 if veh == 'WB' else 5}):\n",
                f"![{veh} altitude vs velocity]({fig}/{veh}_altitude_velocity.png)\n",
                f"Heat rate and dynamic pressure vs time (Fig. {6 if veh == 'WB' else 7}):\n",
                f"![{veh} heat rate and q]({fig}/{veh}_heat_rate_q.png)\n",
                f"Angle of attack and bank vs time (Fig. {8 if veh == 'WB' else 9}):\n",
                f"![{veh} controls]({fig}/{veh}_controls.png)\n",
                f"Altitude, speed, flight-path angle and normal load vs time "
                f"(Fig. {10 if veh == 'WB' else 11}):\n",
                f"![{veh} flight parameters]({fig}/{veh}_flight.png)\n"]
    out.append("One convergence plot per case is in [convergence.md](convergence.md).\n")
    return "\n".join(out)


def wr5_section(recs) -> str:
    r = recs.get("WR_5")
    if r is None:
        return ""
    s = r["sol"]
    ref = r["ref"] or {}
    mp = ref.get("min_peak_heat_rate", {})
    wb = (reference(Case("WB", 1.0)) or {}).get("min_peak_heat_rate", {})
    out = ["## 4. The WR 5.0 MW/m^2 case\n",
           f"Our solver: **{s.status.name}** after {s.iterations} iterations "
           f"({s.timing.get('total_s', r['t_wall']):.1f} s): {s.status.meaning}"
           + (f"; its penalty weights grew at iteration{'s' if len(_weight_jumps(s)) > 1 else ''} "
              f"{', '.join(map(str, _weight_jumps(s)))}" if _weight_jumps(s) else "") + ".\n",
           "Message:\n", "```", s.message, "```\n"]
    if s.report:
        out.append("Report (`Solution.report`, largest first: which constraint, where, how "
                   "much):\n")
        for e in s.report:
            out.append(f"- {e['summary']}")
        out.append("")
    X = {k: s[k] for k in s.state_names}
    fq = physics.flight_quantities(X["r"], X["theta"], X["phi"], X["V"], X["gamma"], X["psi"],
                                   s["alpha"], s["sigma"], vehicle=r["veh"])
    k = int(np.argmax(fq["heat_rate"]))
    out.append(f"At the returned iterate's nodes the heat rate peaks at "
               f"{fq['heat_rate'][k] / 1e6:.3f} MW/m^2 at t = {s.t[k]:.1f} s (h = "
               f"{fq['h'][k] / 1e3:.1f} km, V = {X['V'][k] / 1e3:.2f} km/s, alpha = "
               f"{s['alpha'][k] * DEG:.1f} deg); alpha reaches {np.max(s['alpha']) * DEG:.1f} "
               f"deg; the largest nonlinear defect is {s.history[-1].defect:.2e} (scaled) and "
               f"the largest buffer {s.history[-1].buffer:.2e} in the last iteration.\n"
               if s.history else "")
    d = r["dense"]
    if d is not None:
        out.append(f"Re-integrating its controls open loop misses the final state by "
                   f"{d['h_err_m']:+.0f} m in h, {d['V_err']:+.1f} m/s in V and "
                   f"{d['gamma_err_deg']:+.2f} deg in gamma (peak heat rate on that path "
                   f"{d['hr_max_MW']:.3f} MW/m^2): no trajectory of the dynamics meets every "
                   "condition with these controls.\n")
    if ref:
        li = ref.get("last_iterate", {})
        out.append(
            ("The IPOPT reference finds no feasible point either" if not s.status.success
             else "The IPOPT reference, however, does not find a feasible point")
            + f": status `{ref.get('status')}` at every mesh level ("
            + ", ".join(f"N = {st['N']}: {st['iter']} iterations" for st in ref.get("stages", []))
            + f"; {ref.get('solve_time_s')} s). At its last iterate the bounds and the q and "
            "heat-rate limits hold and the residual sits in the collocation defects "
            f"(max {li.get('max_constraint_violation', {}).get('defect_simpson')}, scaled). "
            "Minimizing the peak heat rate under the same dynamics, boundary conditions and "
            f"q limit gives a **minimum achievable peak of {mp.get('Qdot_peak_min_MW')} "
            f"MW/m^2 for WR** ({mp.get('Qdot_peak_min_MW_2N')} at 2N, "
            f"{mp.get('Qdot_peak_reintegrated_MW')} re-integrated; alpha max "
            f"{mp.get('alpha_max_deg')} deg), and {wb.get('Qdot_peak_min_MW')} MW/m^2 for WB "
            "(tests/reference/README.md). 5.0 MW/m^2 is below the WR minimum, so the case "
            "has no solution, as the paper reports (\"no viable solution\")"
            + ("; our solver's non-convergence is consistent with that, though only IPOPT's "
               "minimum-peak study shows it" if s.status.name != "INFEASIBLE" else "")
            + ".\n")
    return "\n".join(out)


def printed_section(recs) -> str:
    out = ["## 5. The printed-drag variant (-0.1 alpha)\n",
           "REFERENCE.md reads the linear drag term as -0.01 alpha (the study's model, "
           "default); the paper prints -0.1 alpha in eqs. 3 and 5. Both are in the library "
           "(`physics.vehicle(name, drag='study' | 'printed')`).\n"]
    rows = []
    for veh in ("WB", "WR"):
        for drag in ("study", "printed"):
            aero = physics.vehicle(veh, drag=drag).aero
            a, ld = aero.max_lift_to_drag()
            rows.append([veh, drag, f"{a * DEG:.1f}", f"{ld:.2f}"])
    out += ["Maximum lift-to-drag ratio (`PolynomialAero.max_lift_to_drag`, alpha in "
            "[-10, 50] deg); the paper's text says \"close to 2.0\" (WB) and \"close to 4 / "
            "greater than 3\" (WR), at about 12 deg:\n",
            _table(["vehicle", "drag", "alpha* deg", "max L/D"], rows), ""]
    head = ["case", "source", "status", "T s", "R_down km", "R_cross km", "n_z max g",
            "Q_total GJ/m^2", "peak Qdot MW/m^2", "peak q kPa", "iterations", "time s"]
    rows = []
    for veh in ("WB", "WR"):
        for name in (f"{veh}_inf", f"{veh}_inf_printed"):
            r = recs.get(name)
            if r is None:
                continue
            lab = _label(r["case"])
            rows.append([f"**{lab}**", f"ours (N = {r['sol'].N})"] + _ours_row(r))
            rows.append(["", "IPOPT reference"] + _ref_row(r["ref"]))
        rows.append([f"{veh} paper", "Table 3"] + _paper_row(TABLE3.get(f"{veh}_inf")))
    out += ["No heat-rate limit, both drag models:\n", _table(head, rows), ""]
    ev = []
    for veh in ("WB", "WR"):
        paper = TABLE3.get(f"{veh}_inf")
        for name in (f"{veh}_inf", f"{veh}_inf_printed"):
            r = recs.get(name)
            if r is None:
                continue
            src = ("ours" if r["sol"].status.success else f"ours ({r['sol'].status.name})")
            ours = _rel(r["res"]["Rcross_km"], paper["Rcross_km"])
            refv = _rel((r["ref"] or {}).get("Rcross_km"), paper["Rcross_km"])
            ev.append(f"- {_label(r['case'])}: R_cross {src} {r['res']['Rcross_km']:.1f} km "
                      f"({_pct(ours)} from Table 3's {paper['Rcross_km']} km), IPOPT "
                      f"{(r['ref'] or {}).get('Rcross_km')} km ({_pct(refv)}).")
    conv = [r for n, r in recs.items() if r["case"].drag == "study" and r["paper"]
            and r["sol"].status.success]
    w4 = max((abs(_rel(r["res"][k], r["paper"][k])) for r in conv
              for k in ("T_s", "Rdown_km", "Rcross_km", "Qtotal_GJ")), default=None)
    wn = max(conv, key=lambda r: abs(_rel(r["res"]["nzmax_g"], r["paper"]["nzmax_g"])),
             default=None)
    pr = [recs[n] for n in ("WB_inf_printed", "WR_inf_printed") if n in recs]
    bad = [f"{_label(r['case'])} ended {r['sol'].status.name}" for r in pr
           if not r["sol"].status.success]
    summary = ("With -0.01 alpha our converged solutions reproduce Table 3 "
               + (f"within {w4:.2f} % in T, R_down, R_cross and Q_total, and within "
                  f"{abs(_rel(wn['res']['nzmax_g'], wn['paper']['nzmax_g'])):.1f} % in n_z max "
                  f"(worst: {_label(wn['case'])}; section 1)" if w4 is not None else "(no "
                  "converged case)")
               + ". With the printed -0.1 alpha the optimal crossranges are far above Table 3 "
               "(above) and the maximum L/D contradicts the paper's own text. The IPOPT "
               "reference shows both for both vehicles"
               + (f"; our solver confirms it where it converged ({'; '.join(bad)}: its "
                  "last iterate is shown only as a lower bound on what the printed model "
                  "allows, not as a solution)" if bad else
                  ("; so does our solver" if pr else " (our solver's printed-drag cases were "
                   "not run: --no-printed)"))
               + ". So Table 3 was computed with -0.01, and the -0.1 of eqs. 3 and 5 is a "
               "misprint.\n")
    out += ["Evidence for the -0.01 reading:\n"] + ev + ["", summary]
    return "\n".join(out)


def statements_section(checks) -> str:
    rows = [[c["statement"], c["ours"], f"**{c['verdict']}**", c["ipopt"], c["verdict_ipopt"],
             c["rule"]] for c in checks]
    n = {v: sum(c["verdict"] == v for c in checks) for v in
         ("matches", "partly", "does not match", "not checked")}
    return "\n".join([
        "## 6. The paper's section-6 statements against our trajectories\n",
        "Computed by this script from our converged solutions (re-integrated, dense grid) and, "
        "with the same rule, from the IPOPT reference trajectories (201 uniform collocation "
        "nodes, so their peaks are sampled more coarsely). The rule behind each verdict is in "
        f"the last column. Ours: {n['matches']} match, {n['partly']} partly, "
        f"{n['does not match']} do not, {n['not checked']} not checked.\n",
        _table(["paper (section 6)", "ours", "verdict", "IPOPT reference", "verdict (IPOPT)",
                "rule"], rows), ""])


def page_rizvi(records, nodes, hdr) -> str:
    recs = {r["case"].name: r for r in records}
    study = [r for r in records if r["case"].drag == "study"]
    checks = qualitative(recs)
    return "\n".join([
        "# The seed study: Rizvi, He & Rahman (2012), reproduced\n", hdr,
        "Maximum-crossrange reentry of a wing-body (WB) and a waverider (WR) at 4.113 km/s "
        "and -15 deg under q <= 320 kPa and a stagnation heat-rate limit (Table 2 cases); "
        "model and our reading of the paper's misprints in shared/REFERENCE.md, cases in "
        "problems/rizvi2012/cases.py.\n",
        table3_section(study, nodes), verification_section(study), figures_section(study),
        wr5_section(recs), printed_section(recs), statements_section(checks)])


def page_convergence(records, hdr) -> str:
    study = [r for r in records if r["case"].drag == "study"]
    opts = STUDY_OPTIONS
    nodes = study[0]["sol"].N if study else REPRODUCE_NODES
    fig = FIG_SUBDIR.as_posix()
    out = ["# Convergence of the seed-study solves\n", hdr,
           "For each case of [rizvi2012.md](rizvi2012.md): the iteration table "
           "(`Solution.history_table()`, the rows printed with `verbose=True`) and its plot "
           "(`Solution.plot_convergence()`).\n",
           "## How to read the table\n",
           "All quantities except `objective` are in scaled units (docs/algorithm.md, "
           "section 2). One row per solved convex subproblem:\n",
           "- `N`: the grid of the subproblem. With the grid continuation (docs/algorithm.md, "
           "end of section 9; on by default) a solve at N = "
           f"{nodes} solves N = {' -> '.join(map(str, continuation_sizes(nodes, opts.coarsest_nodes)))}, "
           "the first from the guess, each next one from the last solution: at each switch (a "
           "dotted line in the plot) the trust radius, the curvature model and the penalty "
           "weights start again, and the objective moves by the difference between the grids' "
           "optima.",
           "- `objective`: the user's objective at the candidate, here the final latitude "
           "phi(t_f) in rad (crossrange / 6378 km).",
           "- `J`: the nonlinear penalized cost of the candidate: the scaled cost (minus "
           "phi / 0.1 rad) plus w_virtual times the L1 norm of its true dynamics defects plus "
           "w_buffer times its path-constraint violations. A jump in `J` without a change of "
           "trajectory is the penalty weights growing (x10, up to 1e5) when the iterates are "
           "stationary but still infeasible.",
           "- `virtual`, `buffer`: the largest virtual control (slack on the linearized "
           "dynamics) and buffer (slack on the linearized path constraints) the subproblem "
           "used. `defect`: the largest nonlinear defect of the candidate, i.e. how far "
           "integrating its controls over one interval misses the next node.",
           "- `step`: the largest change of any scaled variable from the reference; "
           "`radius`: the trust radius r of the controls and t_f (the states' radius is "
           f"{opts.state_radius_factor:g} r).",
           "- `rho`: actual / predicted decrease of J. Below "
           f"{opts.rho0:g} the candidate is rejected (`acc` no) and r becomes half the step "
           f"taken; below {opts.rho1:g} it is accepted and r becomes half the step taken; "
           f"above {opts.rho2:g} r doubles if the step reached the trust-region boundary "
           f"(cap {opts.radius_max:g}).",
           "- `soc`: yes when the candidate came from a second-order correction (the "
           "subproblem re-solved with the candidate's linearization errors).",
           "- `ls`: 1, or the fraction (0.5, 0.25) of a rejected step that backtracking "
           "accepted instead.",
           "- `f`: f when the step was accepted (or its radius kept) on its objective alone, "
           "an f-type step (docs/algorithm.md, section 8): the objective fell by at least "
           f"{opts.rho1:g} times the model's prediction while the summed scaled defects and "
           f"violations stayed within {opts.theta_max:g} (or the reference's own); J may "
           "have risen, and rho is then the objective's ratio.",
           "- `disc ms`, `solve ms`, `cvxpy ms`: time to linearize and discretize, inside "
           "Clarabel, and in CVXPY around it (the first row includes compilation).\n",
           "The plot shows, per iteration on log axes, |objective - final| / |final|, the "
           "virtual control, buffer and defect, the trust radius and the step, and rho "
           "(clipped to [-1, 2], the thresholds dashed); rejected iterations are marked x.\n",
           "**A converged run** ends with `virtual` and `buffer` at ~0 (below "
           f"{opts.tol_virtual:g}) and `defect` below {opts.tol_defect:g}; the last steps lie "
           "strictly inside the trust region (step < radius, so they minimize the quadratic "
           "model itself), rho is near 1, and the solve stops on the Newton decrement: the "
           "predicted decrease of J of such an interior step is at most "
           f"tol_cost * max(1, |J|) = {opts.tol_cost:g} * max(1, |J|) (or the step is below "
           f"tol_step = {opts.tol_step:g}). Note that `step` is the largest change over the "
           "states too, whose box is state_radius_factor * r: a step/radius ratio of "
           f"{opts.state_radius_factor:g} means the states sit on their trust-region boundary.\n",
           "**A failing run** keeps nonzero virtual controls or buffers. By design "
           "(docs/algorithm.md, section 9) the penalty weights then grow x"
           f"{opts.penalty_growth:g} at a stationary point (a small step) or after "
           f"{opts.stall_iterations} iterations of less than {100 * opts.stall_decrease:g} % "
           "progress (the stall test), and the solve ends INFEASIBLE when that increase does "
           "not halve the sum of virtual controls and buffers, or at w_max = "
           f"{opts.w_max:g}, with a report naming the constraints that cannot be met and the "
           "limits that are active. What the failing case of this run did is described under "
           "it below.\n",
           "## Summary\n"]
    rows = []
    for r in study:
        s = r["sol"]
        h = s.history
        if not h:
            rows.append([_label(r["case"]), s.status.name, "0"] + ["-"] * 8)
            continue
        last = h[-1]
        nacc = sum(x.accepted for x in h)
        nsoc = sum(x.corrected for x in h)
        Jref = last.penalized_cost + last.actual
        rows.append([_label(r["case"]), s.status.name, str(len(h)), str(len(h) - nacc),
                     str(nsoc), f"{last.virtual:.1e}", f"{last.buffer:.1e}",
                     f"{last.defect:.1e}",
                     f"{last.step:.1e} / {last.radius:.1e} = {last.step / last.radius:.3g}",
                     f"{last.rho:.3f}",
                     f"{last.predicted:.1e} ({opts.tol_cost * max(1.0, abs(Jref)):.1e})"])
    out += [_table(["case", "status", "iterations", "rejected", "soc", "last virtual",
                    "last buffer", "last defect", "last step / radius", "last rho",
                    "last predicted decrease (stop threshold)"], rows), ""]
    for r in study:
        s = r["sol"]
        out += [f"## {_label(r['case'])}: {s.status.name}, {s.iterations} iterations, "
                f"{s.timing.get('total_s', r['t_wall']):.1f} s\n"]
        if not s.status.success:
            out.append(f"Message: `{s.message}`\n")
            out.append(failing_note(s) + "\n")
        out += [f"![convergence {r['case'].name}]({fig}/convergence_{r['case'].name}.png)\n",
                "```", s.history_table(), "```", ""]
    return "\n".join(out)


def _weight_jumps(s) -> list[int]:
    """Iterations where J of the candidates jumps >5x and stays there (three rows): the
    signature of the penalty weights growing (the weights themselves are not recorded)."""
    J = np.array([x.penalized_cost for x in s.history], float)
    out = []
    for k in range(1, len(J)):
        nxt = J[k:k + 3]
        if np.all(np.isfinite(nxt)) and np.min(nxt) > 5.0 * max(abs(J[k - 1]), 1.0):
            out.append(s.history[k].iteration)
    return out


def failing_note(s) -> str:
    """What a non-converged run's history shows, computed from it."""
    h = s.history
    if not h:
        return "No iteration was recorded."
    tail = h[-min(20, len(h)):]
    v = np.array([x.virtual for x in tail])
    b = np.array([x.buffer for x in tail])
    ratio_sr = np.array([x.step / x.radius for x in tail])
    rej = sum(not x.accepted for x in tail)
    Ja = np.array([x.penalized_cost for x in tail if x.accepted])
    inside = ratio_sr < 0.99
    factor = s.options.state_radius_factor if s.options else 10.0
    return (f"Over its last {len(tail)} iterations: virtual controls "
            f"{v.min():.2e}..{v.max():.2e} and buffers {b.min():.2e}..{b.max():.2e} (they do not "
            f"go to zero); step / radius {ratio_sr.min():.2f}..{ratio_sr.max():.2f} "
            f"({int(np.sum(np.isclose(ratio_sr, factor, rtol=0.02)))} "
            f"rows with the states on their trust-region boundary, {int(inside.sum())} with the "
            f"whole step below 0.99 r); {rej} of {len(tail)} rejected; radius "
            f"{tail[0].radius:.1e} -> {tail[-1].radius:.1e}; J of the accepted rows "
            f"{(f'{Ja.min():.4g}..{Ja.max():.4g}' if Ja.size else '-')}. Penalty-weight "
            "increases (J jumping >5x and staying there) at iterations: "
            f"{', '.join(map(str, _weight_jumps(s))) or 'none'}. Final objective "
            f"{h[-1].objective:.6g} rad.")


def write_pages(records, out: Path, nodes: int, command: str, started: str, wall: float,
                from_dir, git_start: str = "") -> list[Path]:
    hdr = header(command, started, wall, from_dir, git_start, _git())
    out.mkdir(parents=True, exist_ok=True)
    p1, p2 = out / "rizvi2012.md", out / "convergence.md"
    p1.write_text(page_rizvi(records, nodes, hdr))
    p2.write_text(page_convergence(records, hdr))
    return [p1, p2]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m problems.rizvi2012.make_docs",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", type=int, default=REPRODUCE_NODES,
                    help=f"grid size N (default {REPRODUCE_NODES}, as scvx-reentry reproduce)")
    ap.add_argument("--out", default="docs", help="docs folder (default ./docs)")
    ap.add_argument("--from", dest="from_dir", default=None,
                    help="load <case>.npz from this `scvx-reentry reproduce` output folder")
    ap.add_argument("--save", default=None,
                    help="also write every solution as <case>.npz into this folder (reload "
                         "with --from)")
    ap.add_argument("--no-printed", action="store_true",
                    help="skip the printed-drag variants (WB inf, WR inf)")
    args = ap.parse_args(argv)
    argv_txt = " ".join(sys.argv[1:] if argv is None else argv)
    command = "python -m problems.rizvi2012.make_docs" + (f" {argv_txt}" if argv_txt else "")
    started = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    t0 = time.perf_counter()
    git_start = _git()
    from_dir = Path(args.from_dir) if args.from_dir else None
    records = run_cases(args.nodes, from_dir, printed=not args.no_printed)
    if args.save:
        for r in records:
            r["sol"].save(Path(args.save) / f"{r['case'].name}.npz")
    out = Path(args.out)
    study = [r for r in records if r["case"].drag == "study"]
    figs = write_figures([(r["case"], r["sol"], r["veh"]) for r in study], out / FIG_SUBDIR,
                         verifications={r["case"].name: r["ver"] for r in study if r["ver"]})
    pages = write_pages(records, out, args.nodes, command, started,
                        time.perf_counter() - t0, args.from_dir, git_start)
    for p in figs + pages:
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
