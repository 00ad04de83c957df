"""docs/run_examples.py, the script that writes the outputs of the docs' examples."""

from __future__ import annotations

import importlib.util
from pathlib import Path

DOCS = Path(__file__).resolve().parents[2] / "docs"


def _runner():
    spec = importlib.util.spec_from_file_location("run_examples", DOCS / "run_examples.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_outputs_follow_their_blocks_in_one_session(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("# T\n\n```python\nx = 2\nprint(x * 3)\n```\n\n```text\nold\n```\n\n"
                    "prose\n\n```python\nprint(x + 1)\n```\n\n```text\n3\n```\n\n"
                    "```python\ny = 1\n```\nend\n")
    run = _runner()
    assert run.main([str(page), "--check"]) == 1  # block 1 would change
    assert run.main([str(page)]) == 0
    text = page.read_text()
    assert "```text\n6\n```" in text and "```text\n3\n```" in text and text.endswith("end\n")
    assert run.main([str(page), "--check"]) == 0  # nothing left to change
