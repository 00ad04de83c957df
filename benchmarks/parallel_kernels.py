"""What threads would buy the compiled RK4 loops: the intervals split over the cores.

Every interval's propagation and sensitivities are independent of the others'
(``transcription/compiled.py``), so the loops over the intervals can run on several
threads without changing a single operation of any interval. This script makes that
variant of the library's generated loops, an experiment outside the library: the source of
``compiled._module_source`` with each ``for k in range(K)`` split into chunks under
``numba.prange``, its scratch arrays allocated per chunk, and ``parallel=True``. It times
both versions (compiled in memory) on the wing-body at 1.5 MW/m^2, its solution at N = 100
interpolated to each grid size, with the substeps of a solve (4 on the 50-node coarse
grid, 8 on the others), and checks that the results agree to the bit. numba's thread
count is ``NUMBA_NUM_THREADS`` (default: all cores). Needs numba. Run:

    python benchmarks/parallel_kernels.py [--nodes 50 100 200]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from problems.rizvi2012.cases import CASES  # noqa: E402
from problems.rizvi2012.study import GRID_CLUSTERING, solve_case  # noqa: E402
from scvx_reentry.physics.eom import point_mass_3dof_point, point_mass_3dof_point_jacobian  # noqa: E402,E501
from scvx_reentry.transcription import Grid, compiled  # noqa: E402

# the scratch arrays of each loop, allocated before its loop over the intervals: (first,
# last) statement of that block
_SCRATCH = {"_propagate": ("k1, k2, k3, k4", "x = np.empty(n)"),
            "_sensitivities": ("a = np.empty((4, n, n))", "Phi_n, G_n")}


def _chunked(lines: list[str], name: str) -> list[str]:
    """The function ``name`` of the module's ``lines`` with its loop over the intervals run
    as chunks under ``numba.prange``, each chunk with its own scratch arrays."""
    first, last = _SCRATCH[name]
    top = next(i for i, ln in enumerate(lines) if ln.startswith(f"def {name}("))
    a = next(i for i in range(top, len(lines)) if lines[i].strip().startswith(first))
    b = next(i for i in range(a, len(lines)) if lines[i].strip().startswith(last))
    loop = next(i for i in range(b, len(lines)) if lines[i].strip() == "for k in range(K):")
    end = next(i for i in range(loop, len(lines)) if lines[i].startswith("    return"))
    return (lines[:a] + lines[b + 1:loop]
            + ["    T = numba.get_num_threads()", "    for t in numba.prange(T):"]
            + ["    " + s for s in lines[a:b + 1]]
            + ["        for k in range(t * K // T, (t + 1) * K // T):"]
            + ["    " + s for s in lines[loop + 1:end]] + lines[end:])


def modules(n: int = 6, m: int = 2):
    """``(serial, parallel)`` namespaces of the library's loops for the reentry kernels,
    the second with its interval loops under ``numba.prange``."""
    source = compiled._module_source(True, False, "", n, m)
    lines = source.splitlines()
    for name in _SCRATCH:
        lines = _chunked(lines, name)
    parallel = "\n".join(lines)
    for name in _SCRATCH:
        parallel = parallel.replace(f"cache=False)\ndef {name}(",
                                    f"cache=False, parallel=True)\ndef {name}(")
    out = []
    for text in (source, parallel):
        namespace = {"_point_fun": point_mass_3dof_point,
                     "_point_jacobian": point_mass_3dof_point_jacobian}
        exec(compile(text, "<parallel_kernels>", "exec"), namespace)
        out.append(namespace)
    return out[0], out[1]


def _median_ms(fun, repeats: int = 200) -> float:
    fun()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fun()
        ts.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(ts))


def compare(serial, parallel, X, U, tau, tf, substeps, c) -> dict:
    """Times (ms) of both versions' propagation and sensitivities, and whether every
    output array agrees to the bit."""
    interior = np.arange(1, substeps, dtype=np.int64)
    prop_s = serial["_propagate"](X, U, tau, tf, substeps, c)
    prop_p = parallel["_propagate"](X, U, tau, tf, substeps, c)
    args = (prop_s[1], prop_s[2], U, tau, tf, substeps, c, interior)
    sens_s, sens_p = serial["_sensitivities"](*args), parallel["_sensitivities"](*args)
    same = (all(np.array_equal(a, b) for a, b in zip(prop_s, prop_p))
            and all(np.array_equal(a, b) for a, b in zip(sens_s, sens_p)))
    return dict(
        propagate=(_median_ms(lambda: serial["_propagate"](X, U, tau, tf, substeps, c)),
                   _median_ms(lambda: parallel["_propagate"](X, U, tau, tf, substeps, c))),
        sensitivities=(_median_ms(lambda: serial["_sensitivities"](*args)),
                       _median_ms(lambda: parallel["_sensitivities"](*args))),
        identical=same)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, nargs="+", default=[50, 100, 200])
    args = ap.parse_args()
    try:
        import numba
    except ImportError:
        raise SystemExit("numba is not installed (pip install '.[fast]')")
    case = {c.name: c for c in CASES}["WB_1.5"]
    sol, _ = solve_case(case, nodes=100)
    c = _constants(case)
    tau100 = Grid.clustered(100, GRID_CLUSTERING).tau
    serial, parallel = modules()
    print("| N | substeps | propagation, serial / threads [ms] | sensitivities, serial / "
          "threads [ms] | results |")
    print("|---:|---:|---:|---:|---|")
    for N in args.nodes:
        tau = np.ascontiguousarray(Grid.clustered(N, GRID_CLUSTERING).tau)
        X = np.ascontiguousarray(np.array([np.interp(tau, tau100, sol.X[:, i])
                                           for i in range(sol.X.shape[1])]).T)
        U = np.ascontiguousarray(np.array([np.interp(tau, tau100, sol.U[:, i])
                                           for i in range(sol.U.shape[1])]).T)
        S = 4 if N <= 50 else 8
        r = compare(serial, parallel, X, U, tau, float(sol.tf), S, c)
        print(f"| {N} | {S} | {r['propagate'][0]:.3f} / {r['propagate'][1]:.3f} | "
              f"{r['sensitivities'][0]:.3f} / {r['sensitivities'][1]:.3f} | "
              f"{'identical to the bit' if r['identical'] else 'DIFFERENT'} |", flush=True)
    print(f"\nnumba {numba.__version__}: {numba.get_num_threads()} threads, threading layer "
          f"{numba.threading_layer()}")


def _constants(case):
    from problems.rizvi2012.study import model_of

    return model_of(case)[0].freeze().dynamics_kernel[1]


if __name__ == "__main__":
    main()
