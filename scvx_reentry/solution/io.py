"""Saving and loading solutions: one ``.npz`` file, arrays plus JSON metadata.

Writes are atomic (a temporary file in the same folder, flushed and fsynced, then
``os.replace``), so a crash mid-write leaves any previous file intact. The format is
versioned and carries the model's fingerprint; loading checks both.
"""

from __future__ import annotations

import json
import os
import tempfile
from contextlib import contextmanager
import zipfile
from pathlib import Path

import numpy as np

from ..errors import SolutionFileError

__all__ = ["save_solution", "load_solution", "atomic_write", "FORMAT", "FORMAT_VERSION"]

FORMAT = "scvx_reentry.solution"
FORMAT_VERSION = 1


def _options_dict(opts) -> dict:
    if opts is None:
        return {}
    from dataclasses import fields

    return {f.name: (dict(getattr(opts, f.name)) if f.name == "clarabel" else getattr(opts, f.name))
            for f in fields(opts)}


def save_solution(sol, path) -> None:
    """Write ``sol`` to ``path`` atomically (``.npz`` is appended if missing)."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_suffix(path.suffix + ".npz")
    meta = {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "model": sol.spec.name if sol.spec is not None else None,
        "fingerprint": sol.spec.fingerprint() if sol.spec is not None else None,
        "state_names": list(sol.state_names),
        "control_names": list(sol.control_names),
        "tf": sol.tf,
        "status": sol.status.value,
        "message": sol.message,
        "objective": sol.objective,
        "history": [r.as_dict() for r in sol.history],
        "report": list(sol.report),
        "parameters": dict(sol.parameters),
        "options": _options_dict(sol.options),
        "timing": dict(sol.timing),
    }
    if sol.spec is None and "fingerprint" in sol.timing:
        meta["fingerprint"] = sol.timing["fingerprint"]
    text = json.dumps(meta)
    with atomic_write(path) as fh:
        np.savez(fh, tau=sol.tau, X=sol.X, U=sol.U,
                 meta=np.frombuffer(text.encode("utf-8"), dtype=np.uint8))


@contextmanager
def atomic_write(path):
    """Binary file handle whose content replaces ``path`` only once it is complete: a
    temporary file in the same folder, flushed and fsynced, then renamed over ``path``. A
    crash or an exception mid-write leaves any previous ``path`` intact and no temporary."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def load_solution(path, model=None):
    """Read a solution written by :func:`save_solution`.

    Parameters
    ----------
    model : Model or ProblemSpec, optional
        If given, the file's fingerprint must match it (else SolutionFileError); the
        solution is attached to it so ``verify()`` works.
    """
    from ..model.builder import Model
    from ..scvx.options import Options
    from ..scvx.status import Status
    from .history import IterationRecord
    from .solution import Solution

    path = Path(path)
    if not path.exists() and path.with_suffix(path.suffix + ".npz").exists():
        path = path.with_suffix(path.suffix + ".npz")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in ("tau", "X", "U", "meta")}
    except FileNotFoundError:
        raise
    except (zipfile.BadZipFile, KeyError, ValueError, OSError, EOFError) as exc:
        raise SolutionFileError(
            f"{path}: not a readable scvx_reentry solution file ({type(exc).__name__}: {exc}); "
            "it may be truncated or corrupted: solve again or restore a backup"
        ) from exc
    try:
        meta = json.loads(arrays["meta"].tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SolutionFileError(f"{path}: metadata is corrupted ({exc})") from exc
    if meta.get("format") != FORMAT:
        raise SolutionFileError(f"{path}: format {meta.get('format')!r} is not {FORMAT!r}")
    if meta.get("version") != FORMAT_VERSION:
        raise SolutionFileError(f"{path}: format version {meta.get('version')} is not supported "
                                f"(this library reads version {FORMAT_VERSION})")
    tau, X, U = arrays["tau"], arrays["X"], arrays["U"]
    n, m = len(meta["state_names"]), len(meta["control_names"])
    if X.shape != (tau.size, n) or U.shape != (tau.size, m):
        raise SolutionFileError(f"{path}: array shapes {X.shape}, {U.shape} do not match "
                                f"{tau.size} nodes, {n} states, {m} controls")
    spec = None
    if model is not None:
        spec = model.freeze() if isinstance(model, Model) else model
        if spec.fingerprint() != meta["fingerprint"]:
            raise SolutionFileError(
                f"{path}: saved for model {meta['model']!r} (fingerprint {meta['fingerprint']}), "
                f"which differs from {spec.name!r} ({spec.fingerprint()}): names, bounds or "
                "conditions changed; load without model= to read it anyway"
            )
    opts = meta.get("options") or None
    timing = dict(meta.get("timing", {}))
    timing["fingerprint"] = meta["fingerprint"]
    return Solution(
        spec=spec, tau=tau, X=X, U=U, tf=float(meta["tf"]), status=Status(meta["status"]),
        message=meta["message"], objective=float(meta["objective"]),
        history=tuple(IterationRecord(**r) for r in meta["history"]),
        report=tuple(meta["report"]), options=Options(**opts) if opts else None,
        parameters=dict(meta["parameters"]), timing=timing,
        state_names=tuple(meta["state_names"]), control_names=tuple(meta["control_names"]))
