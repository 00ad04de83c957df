"""The fixed grid of nodes on normalized time ``tau in [0, 1]`` (``t = t_f * tau``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ModelError

__all__ = ["Grid", "continuation_sizes"]


def continuation_sizes(nodes: int, coarsest: int) -> list[int]:
    """Grid sizes of a grid continuation ending at ``nodes``, coarsest first: ``nodes``
    halved (rounded up) as long as the half has at least ``coarsest`` nodes, e.g.
    ``continuation_sizes(400, 40) == [50, 100, 200, 400]``; ``[nodes]`` alone when even
    one halving would go below ``coarsest``."""
    sizes = [int(nodes)]
    while (sizes[-1] + 1) // 2 >= max(int(coarsest), 3):
        sizes.append((sizes[-1] + 1) // 2)
    return sizes[::-1]


@dataclass(frozen=True)
class Grid:
    """Nodes ``tau`` (N,) with ``tau[0] = 0``, ``tau[-1] = 1``, strictly increasing.

    Controls are first-order hold between nodes; ``K = N - 1`` intervals.
    """

    tau: np.ndarray

    @classmethod
    def uniform(cls, nodes: int) -> "Grid":
        """Uniform grid of ``nodes`` points (at least 3)."""
        if isinstance(nodes, bool) or not isinstance(nodes, (int, np.integer)):
            raise ModelError(f"nodes must be an integer >= 3, got {nodes!r}")
        if nodes < 3:
            raise ModelError(
                f"nodes = {nodes} is too few; the transcription needs N >= 3 nodes "
                "(typically 50-200)"
            )
        return cls(np.linspace(0.0, 1.0, int(nodes)))

    @classmethod
    def from_nodes(cls, nodes) -> "Grid":
        """A uniform grid from a node count, or the given normalized times (N,) that
        start at 0, end at 1 and increase strictly (e.g. clustered where the dynamics
        are fast)."""
        if np.ndim(nodes) == 0:
            return cls.uniform(nodes)
        tau = np.asarray(nodes, dtype=float)
        if tau.ndim != 1 or tau.size < 3:
            raise ModelError(f"nodes: an array of normalized times needs >= 3 entries, got "
                             f"shape {tau.shape}")
        if not (np.all(np.isfinite(tau)) and tau[0] == 0.0 and tau[-1] == 1.0
                and np.all(np.diff(tau) > 0)):
            raise ModelError("nodes: normalized times must increase strictly from 0.0 to 1.0 "
                             "(t = t_f * tau); e.g. numpy.linspace(0, 1, N)")
        return cls(tau.copy())

    @classmethod
    def clustered(cls, nodes: int, strength: float = 0.5) -> "Grid":
        """``nodes`` points denser near both ends: ``tau = s - strength * sin(2 pi s)/(2 pi)``
        with ``s`` uniform (``strength`` in [0, 1); 0 is uniform). Entry pull-outs and
        terminal dives are the fast parts of a reentry."""
        s = cls.uniform(nodes).tau
        if not 0.0 <= strength < 1.0:
            raise ModelError(f"strength={strength}: must be in [0, 1)")
        tau = s - strength * np.sin(2 * np.pi * s) / (2 * np.pi)
        tau[0], tau[-1] = 0.0, 1.0
        return cls(tau)

    def coarsened(self, nodes: int) -> "Grid":
        """A grid of ``nodes`` points with the same distribution: the node times
        interpolated at ``nodes`` evenly spaced fractional node indices of this grid (so a
        clustered grid stays clustered where it was)."""
        N = self.tau.size
        tau = np.interp(np.linspace(0.0, N - 1.0, int(nodes)), np.arange(N), self.tau)
        tau[0], tau[-1] = 0.0, 1.0
        return Grid(tau)

    @property
    def N(self) -> int:
        return self.tau.size

    @property
    def dtau(self) -> np.ndarray:
        """Interval lengths (N-1,)."""
        return np.diff(self.tau)

    def trapezoid_weights(self) -> np.ndarray:
        """Weights ``w`` (N,) such that ``sum(w * y) ~ integral_0^1 y dtau``."""
        d = self.dtau
        w = np.zeros(self.N)
        w[:-1] += 0.5 * d
        w[1:] += 0.5 * d
        return w
