"""Run the examples of a docs page and write what they print under them.

Usage::

    python docs/run_examples.py docs/quickstart.md [--out OUT.md] [--check]

Every ```python block of the page is executed in order, in one namespace (as one Python
session would), in a fresh temporary folder (files the examples write, such as a saved
solution or a figure, land there; the repository stays importable); the ```text block
that directly follows a python block is replaced by what that block printed. The page is rewritten in place
unless ``--out`` is given. ``--check`` writes nothing and exits 1 when any output would
change (times in milliseconds change from run to run, so expect those).
This is how the outputs in docs/quickstart.md and docs/troubleshooting.md are made.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

_BLOCK = re.compile(r"(```python\n.*?```\n)", flags=re.S)
_OUTPUT = re.compile(r"(\s*)```text\n(.*?)```\n", flags=re.S)


def run_page(text: str) -> tuple[str, list[tuple[int, str, str]]]:
    """``(new_text, changes)`` with ``changes`` = ``(block index, old, new)`` outputs."""
    parts = _BLOCK.split(text)
    namespace = {"__name__": "__main__"}
    out, changes, i = [], [], 0
    while i < len(parts):
        part = parts[i]
        if not part.startswith("```python\n"):
            out.append(part)
            i += 1
            continue
        code = part[len("```python\n"):-len("```\n")]
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            exec(compile(code, f"<python block {i // 2 + 1}>", "exec"), namespace)
        out.append(part)
        after = parts[i + 1] if i + 1 < len(parts) else ""
        m = _OUTPUT.match(after)
        if m:
            printed = buf.getvalue()
            if printed != m.group(2):
                changes.append((i // 2 + 1, m.group(2), printed))
            after = m.group(1) + "```text\n" + printed + "```\n" + after[m.end():]
        out.append(after)
        i += 2
    return "".join(out), changes


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("page", type=Path)
    ap.add_argument("--out", type=Path, help="write here instead of in place")
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 on changes")
    args = ap.parse_args(argv)
    text = args.page.read_text()
    here = os.getcwd()
    sys.path.insert(0, str(REPO))
    with tempfile.TemporaryDirectory() as folder:
        os.chdir(folder)
        try:
            new, changes = run_page(text)
        finally:
            os.chdir(here)
    for block, old, printed in changes:
        print(f"--- block {block}: was\n{old}+++ now\n{printed}", file=sys.stderr)
    print(f"{args.page}: {len(changes)} output blocks changed", file=sys.stderr)
    if args.check:
        return 1 if changes else 0
    (args.out or args.page).write_text(new)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
