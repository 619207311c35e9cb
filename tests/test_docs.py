"""Every console example in the README and docs/ is run, and its printed output must match.

This keeps the documentation from rotting (scikit-fem's practice): an example whose numbers change
fails here until the docs are updated.
"""

import re
import shlex
from pathlib import Path

import pytest

from geardyn.cli import main

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def console_examples():
    for path in DOCS:
        for block in re.findall(r"```console\n(.*?)```", path.read_text(), flags=re.S):
            lines = block.rstrip("\n").split("\n")
            assert lines[0].startswith("$ geardyn "), f"{path.name}: console block must start with '$ geardyn'"
            yield pytest.param(lines[0][2:], "\n".join(lines[1:]), id=f"{path.name}:{lines[0][10:50]}")


@pytest.mark.parametrize("command, expected", list(console_examples()))
def test_console_example(command, expected, capsys):
    code = main(shlex.split(command)[1:])
    assert code == 0
    assert capsys.readouterr().out.rstrip("\n") == expected


def test_python_example_in_readme():
    # The README's Python block, run as written (plotting to the Agg backend).
    import matplotlib

    matplotlib.use("Agg")
    block = re.search(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S).group(1)
    namespace = {}
    exec(compile(block, "README.md", "exec"), namespace)
    assert 0.7e9 < namespace["k"].mean < 0.9e9
