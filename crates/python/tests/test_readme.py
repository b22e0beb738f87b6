"""The README's Python quick start runs as written."""
import os
import re


def test_the_readme_python_lines_run(root, tmp_path):
    text = (root / "README.md").read_text()
    section = text[text.index("## From Python"):]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert blocks, "the README has no Python block under 'From Python'"
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        scope = {}
        exec(compile(blocks[0], "README.md", "exec"), scope)
    finally:
        os.chdir(here)
    assert scope["scores"].shape == (8, 2)
    assert len(scope["run"].generations) > 0
    assert (tmp_path / "runs" / "py" / "manifest.json").is_file()
