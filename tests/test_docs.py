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


def _update_examples():
    """Rewrite every console example's output with what geardyn prints now.

    Run ``python tests/test_docs.py`` after a change that moves the numbers, then read the diff:
    a change in the docs is a change users see.
    """
    import contextlib
    import io

    for path in DOCS:
        text = path.read_text()

        def rerun(match):
            command = match.group(1).split("\n")[0][2:]
            out = io.StringIO()
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
                main(shlex.split(command)[1:])
            return f"```console\n$ {command}\n{out.getvalue()}```"

        new = re.sub(r"```console\n(.*?)```", rerun, text, flags=re.S)
        if new != text:
            path.write_text(new)
            print(f"updated {path.relative_to(ROOT)}")


if __name__ == "__main__":
    _update_examples()
