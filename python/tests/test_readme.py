"""The README's Python example runs as it is written."""

import re
import subprocess
import sys

from conftest import REPO


def test_the_readmes_python_runs() -> None:
    text = (REPO / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "the README has no Python example"
    for code in blocks:
        out = subprocess.run(
            [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120
        )
        assert out.returncode == 0, out.stderr
        assert "True" in out.stdout and "/dev/pts/" in out.stdout, out.stdout
