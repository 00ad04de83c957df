"""Figures of a solution (matplotlib, imported lazily; figures returned, never shown)."""

from __future__ import annotations

import numpy as np

__all__ = ["plot_convergence", "plot_trajectory"]


def _figure(nrows, ncols, size):
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def plot_convergence(sol, title: str | None = None):
    """Per iteration, on log axes: change of cost, virtual control and buffers, defect,
    trust radius and step; rejected iterations marked with x, the first iteration on each
    finer grid of a grid continuation by a dotted vertical line.

    Returns
    -------
    matplotlib.figure.Figure
    """
    h = sol.history
    it = np.array([r.iteration for r in h])
    acc = np.array([r.accepted for r in h], dtype=bool)
    fig, ax = _figure(2, 2, (10, 7))
    tiny = 1e-16

    def series(a, y, label, **kw):
        y = np.maximum(np.abs(np.asarray(y, float)), tiny)
        a.semilogy(it, y, marker="o", ms=3, label=label, **kw)
        if (~acc).any():
            a.semilogy(it[~acc], y[~acc], "kx", ms=7)

    if len(h):
        J = np.array([r.objective for r in h])
        final = J[acc][-1] if acc.any() else J[-1]
        series(ax[0, 0], np.abs(J - final) / max(abs(final), 1e-12), "|cost - final| / |final|")
        ax[0, 0].set_title("objective")
        series(ax[0, 1], [r.virtual for r in h], "max |virtual control|")
        series(ax[0, 1], [r.buffer for r in h], "max buffer")
        series(ax[0, 1], [r.defect for r in h], "max defect")
        ax[0, 1].set_title("feasibility (scaled)")
        series(ax[1, 0], [r.radius for r in h], "trust radius (controls, t_f)")
        if sol.options is not None:
            k = sol.options.state_radius_factor
            series(ax[1, 0], [k * r.radius for r in h], f"states' radius ({k:g} r)")
        series(ax[1, 0], [r.step for r in h], "step")
        ax[1, 0].set_title("trust region (scaled)")
        rho = np.array([r.rho for r in h], float)
        ax[1, 1].plot(it, np.clip(rho, -1, 2), marker="o", ms=3)
        if sol.options is not None:
            for v in (sol.options.rho0, sol.options.rho1, sol.options.rho2):
                ax[1, 1].axhline(v, color="0.6", lw=0.8, ls="--")
        ax[1, 1].set_title("ratio rho (clipped to [-1, 2])")
    nodes = [getattr(r, "nodes", 0) for r in h]
    switches = [(h[i].iteration, nodes[i]) for i in range(1, len(h)) if nodes[i] != nodes[i - 1]]
    for a in ax.flat:
        for x, n in switches:
            a.axvline(x - 0.5, color="0.4", lw=0.9, ls=":")
            a.annotate(f"N = {n}", (x - 0.5, 1.0), xycoords=("data", "axes fraction"),
                       xytext=(2, -10), textcoords="offset points", fontsize=7, color="0.3")
        a.set_xlabel("iteration")
        a.grid(True, which="both", alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=8)
    fig.suptitle(title or f"{getattr(sol.spec, 'name', '')}: {sol.status.name}, "
                 f"{sol.iterations} iterations")
    return fig


def plot_trajectory(sol, names=None):
    """States and controls against time, one panel each.

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = list(names or (list(sol.state_names) + list(sol.control_names)))
    k = len(names)
    ncols = 2 if k > 1 else 1
    nrows = int(np.ceil(k / ncols))
    fig, ax = _figure(nrows, ncols, (10, 2.4 * nrows))
    for a, name in zip(ax.flat, names):
        a.plot(sol.t, sol[name], marker=".", ms=3)
        a.set_ylabel(name)
        a.set_xlabel("t [s]")
        a.grid(True, alpha=0.3)
    for a in list(ax.flat)[k:]:
        a.set_visible(False)
    return fig
