"""Map a physical-units linearization to the scaled Parameter values of the subproblem.

With ``x = Px x_hat + ox``, ``u = Pu u_hat + ou``, ``t_f = pt tf_hat + ot``:

    M_k   = [Px^-1 A_k Px | Px^-1 Bm_k Pu | Px^-1 Bp_k Pu | Px^-1 S_k pt]
    c_k^  = Px^-1 (A_k ox + Bm_k ou + Bp_k ou + S_k ot + c_k - ox)
    G^    = G P,       g0 = g_ref - G^ . z_hat_ref    (buffered constraint rows)
    c_z^  = dJ/dz P,   c_tf^ = dJ/dt_f pt              (linear cost)
"""

from __future__ import annotations

import numpy as np

from ..model.spec import ProblemSpec
from ..transcription.discretize import interval_blocks
from ..transcription.linearize import Linearization, Reference
from ..transcription.scaling import Scaling
from .subproblem import Subproblem

__all__ = ["scaled_bounds", "static_values", "iteration_values", "scaled_reference", "scaled_dynamics"]


def scaled_reference(sc: Scaling, ref: Reference) -> tuple[np.ndarray, np.ndarray, float]:
    """``(X_hat (N, n), U_hat (N, m), tf_hat)`` of a reference."""
    return sc.scale_x(ref.X), sc.scale_u(ref.U), sc.scale_tf(ref.tf)


def scaled_bounds(spec: ProblemSpec, sc: Scaling) -> dict[str, np.ndarray | float]:
    """Scaled bounds ``x_lo, x_hi (n,)``, ``u_lo, u_hi (m,)``, ``tf_lo, tf_hi`` (+-inf
    where a side is unbounded)."""
    out: dict[str, np.ndarray | float] = {}
    for var, kind, scale, off in (("x", "state", sc.x_scale, sc.x_offset),
                                  ("u", "control", sc.u_scale, sc.u_offset)):
        for side, attr in (("lo", "lower"), ("hi", "upper")):
            out[f"{var}_{side}"] = (spec.vectors(attr, kind) - off) / scale
    ft = spec.final_time
    out["tf_lo"], out["tf_hi"] = sc.scale_tf(ft.lower), sc.scale_tf(ft.upper)
    return out


def static_values(sub: Subproblem, spec: ProblemSpec, sc: Scaling) -> dict:
    """Values that change only with the spec's numbers: conditions, linear rows (and,
    with a 2-norm trust region, the bounds)."""
    N = sub.N
    vals: dict[str, object] = {}
    if sub.trust_region_norm != "inf":
        bounds = scaled_bounds(spec, sc)
        for tag in ("x_lo", "x_hi", "u_lo", "u_hi"):
            idx = sub._idx[tag]
            if idx.size:
                vals[tag] = np.broadcast_to(bounds[tag][idx], (N, idx.size)).copy()
    for which in ("initial", "final"):
        lo, hi = spec.boundary_arrays(which)
        for tag, arr in ((f"{which}_eq", lo), (f"{which}_lo", lo), (f"{which}_hi", hi)):
            idx = sub._idx[tag]
            if idx.size:
                vals[tag] = (arr[idx] - sc.x_offset[idx]) / sc.x_scale[idx]
    ft = spec.final_time
    if ft.fixed:
        vals["tf_eq"] = sc.scale_tf(ft.lower)
    elif sub.trust_region_norm != "inf":
        vals["tf_lo"], vals["tf_hi"] = sc.scale_tf(ft.lower), sc.scale_tf(ft.upper)
    names = spec.state_names + spec.control_names
    zs, zo = sc.z_scale, sc.z_offset
    for j, lc in enumerate(spec.linear_constraints):
        a = np.array([lc.coefficients.get(k, 0.0) for k in names])
        vals[f"lin{j}_a"] = a * zs
        const = float(a @ zo)
        if np.isfinite(lc.lower):
            vals[f"lin{j}_lo"] = lc.lower - const
        if np.isfinite(lc.upper):
            vals[f"lin{j}_hi"] = lc.upper - const
    return vals


def scaled_dynamics(sc: Scaling, disc) -> tuple[np.ndarray, np.ndarray]:
    """``(M (K, n, d), c_hat (K, n))`` of the scaled discretized dynamics."""
    K, n = disc.c.shape
    m = disc.Bm.shape[2]
    Px, Pu, pt = sc.x_scale, sc.u_scale, sc.tf_scale
    inv = (1.0 / Px)[None, :, None]
    M = np.empty((K, n, n + 2 * m + 1))
    M[:, :, :n] = inv * disc.A * Px[None, None, :]
    M[:, :, n:n + m] = inv * disc.Bm * Pu[None, None, :]
    M[:, :, n + m:n + 2 * m] = inv * disc.Bp * Pu[None, None, :]
    M[:, :, -1] = disc.S / Px[None, :] * pt
    ox, ou = sc.x_offset, sc.u_offset
    chat = (disc.A @ ox + (disc.Bm + disc.Bp) @ ou + disc.S * sc.tf_offset + disc.c - ox) / Px
    return M, chat


def iteration_values(sub: Subproblem, sc: Scaling, ref: Reference, lin: Linearization,
                     radius: float, w_virtual, w_buffer: float,
                     w_proximal: float, state_radius_factor: float,
                     hess_chol: np.ndarray, bounds: dict,
                     dynamics: tuple[np.ndarray, np.ndarray] | None = None) -> dict:
    """Values that change every iteration: dynamics, constraint rows, cost, trust region.

    ``hess_chol (K, d, d)`` are the Cholesky factors of the quasi-Newton blocks,
    ``bounds`` the :func:`scaled_bounds` of the spec, ``dynamics`` the
    :func:`scaled_dynamics` of ``lin.disc`` if already computed.
    """
    M, chat = scaled_dynamics(sc, lin.disc) if dynamics is None else dynamics
    K, n = chat.shape
    pt = sc.tf_scale
    Xh, Uh, tfh = scaled_reference(sc, ref)
    Zh = np.hstack([Xh, Uh])
    Wh = interval_blocks(Zh, tfh, n)
    Ct = np.swapaxes(hess_chol, 1, 2)  # C_k'
    zs = sc.z_scale
    vals = {
        "M": M,
        "hess": Ct,
        "hess_ref": np.einsum("kij,kj->ki", Ct, Wh),
        "c": chat,
        "x_ref": Xh,
        "u_ref": Uh,
        "tf_ref": tfh,
        "c_z": lin.cost_grad_z * zs,
        "c_tf": lin.cost_grad_tf * pt,
        "w_virtual": np.broadcast_to(np.asarray(w_virtual, float), (sub.n,)).copy(),
        "w_buffer": w_buffer,
    }
    rx = state_radius_factor * radius
    if sub.trust_region_norm == "inf":
        # bounds intersected with the box trust region (the reference is within bounds)
        vals["x_lo"] = np.maximum(bounds["x_lo"], Xh - rx)
        vals["x_hi"] = np.minimum(bounds["x_hi"], Xh + rx)
        vals["u_lo"] = np.maximum(bounds["u_lo"], Uh - radius)
        vals["u_hi"] = np.minimum(bounds["u_hi"], Uh + radius)
        if "tf_lo" in sub.P:
            vals["tf_lo"] = max(bounds["tf_lo"], tfh - radius)
            vals["tf_hi"] = min(bounds["tf_hi"], tfh + radius)
    else:
        vals["radius"], vals["radius_states"] = radius, rx
    if sub.proximal:
        sw = float(np.sqrt(w_proximal))
        vals.update(prox_w=sw, prox_ref=sw * Zh, prox_tf=sw * tfh)
    if sub.q:
        Gh = np.swapaxes(lin.G, 0, 1) * zs  # (N, q, n + m)
        vals["pc_G"] = Gh
        vals["pc_g0"] = lin.g.T - np.einsum("kij,kj->ki", Gh, Zh)
    if sub.P_int:
        um = sc.u_scale
        ws = np.concatenate([sc.x_scale, um, um, [pt]])
        q, _, npt, d = lin.G_int.shape
        Gh = np.swapaxes(lin.G_int * ws, 0, 1).reshape(K, q * npt, d)  # rows (side, point)
        vals["pci_G"] = Gh
        vals["pci_g0"] = (np.swapaxes(lin.g_int, 0, 1).reshape(K, q * npt)
                          - np.einsum("kij,kj->ki", Gh, Wh))
    return vals
