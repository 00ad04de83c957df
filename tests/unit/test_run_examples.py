"""docs/run_examples.py, the script that writes the outputs of the docs' examples."""

from __future__ import annotations


def test_outputs_follow_their_blocks_in_one_session(tmp_path, load_script):
    page = tmp_path / "page.md"
    page.write_text("# T\n\n```python\nx = 2\nprint(x * 3)\n```\n\n```text\nold\n```\n\n"
                    "prose\n\n```python\nprint(x + 1)\n```\n\n```text\n3\n```\n\n"
                    "```python\ny = 1\n```\nend\n")
    run = load_script("docs/run_examples.py")
    assert run.main([str(page), "--check"]) == 1  # block 1 would change
    assert run.main([str(page)]) == 0
    text = page.read_text()
    assert "```text\n6\n```" in text and "```text\n3\n```" in text and text.endswith("end\n")
    assert run.main([str(page), "--check"]) == 0  # nothing left to change
