"""The SCvx method: options, trust-region rule, status, diagnostics and the loop."""

from .continuation import solve_continuation
from .loop import solve
from .options import Options
from .status import Status
from .trust_region import ratio, update_radius

__all__ = ["solve", "solve_continuation", "Options", "Status", "ratio", "update_radius"]
