"""scvx_reentry: lifting-reentry trajectory optimization by successive convexification.

Declare a problem with :class:`Model`, solve it with :func:`solve`, read the
:class:`Solution`. See docs/quickstart.md.
"""

from .errors import (GuessError, ModelError, ModelTypeError, OptionsError, ScvxError,
                     SolutionFileError)
from .model import Guess, Model, ProblemSpec, Symbol
from .scvx import Options, Status, solve, solve_continuation
from .solution import IterationRecord, Solution, Verification

__version__ = "0.1.0"

__all__ = [
    "Model", "Symbol", "ProblemSpec", "Guess", "solve", "solve_continuation", "Options", "Status", "Solution",
    "IterationRecord", "Verification", "ScvxError", "ModelError", "ModelTypeError",
    "OptionsError", "GuessError", "SolutionFileError", "__version__",
]
