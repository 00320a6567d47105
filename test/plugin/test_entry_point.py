"""The plugin as a user's project meets it: the README's user test, alone in a directory with no
conftest, run by pytest; the fixtures must come from the installed package's entry point."""
import re
import textwrap
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]


def test_readme_user_test_runs_in_a_bare_project(tmp_path):
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```python\n( *import sys\n *from diagnostic_msgs.*?)\n *```", text,
                      re.S)
    assert block, "the README's user test"
    code = textwrap.dedent(block.group(1)) + "\n"
    assert len([ln for ln in code.splitlines() if ln.strip()]) <= 12     # "a ten-line test"
    (tmp_path / "test_user.py").write_text(code)
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          "test_user.py"], cwd=tmp_path, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "1 passed" in out.stdout
