"""The README's Python example runs on the built FMUs and prints what the README shows (its own
lines; the FMU's log lines, which the README abridges, are left out of the comparison), and the
README's quick-start output names every FMU the registry builds."""

import re
import subprocess
import sys

from conftest import FMU_NAMES, ROOT, fmu_dir

README = (ROOT / "README.md").read_text()


def _ours(text):
    """The lines the example prints itself (not the FMU's [WARNING]/[DISCARD] log lines)."""
    return [line for line in text.splitlines() if line and not line.startswith("[")]


def test_the_python_example_prints_what_the_readme_shows(tmp_path):
    code = re.search(r"^```python\n(.*?)^```", README, re.S | re.M).group(1)
    shown = re.search(r"Saved as `example.py`.*?^```text\n(.*?)^```", README, re.S | re.M).group(1)
    (tmp_path / "dist").symlink_to(fmu_dir())
    (tmp_path / "example.py").write_text(code)
    p = subprocess.run([sys.executable, "example.py"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert _ours(p.stdout) == _ours(shown), p.stdout
    # The Discard the example shows is the FMU's, with its message.
    assert "[DISCARD]" in p.stdout + p.stderr and "material.pressureLimit" in p.stdout + p.stderr


def test_the_quick_start_output_names_every_fmu():
    block = README.split("## Quick start", 1)[1].split("## ", 1)[0]
    for name in FMU_NAMES:
        assert f"{name}: default experiment" in block, name
