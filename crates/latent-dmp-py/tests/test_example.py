"""examples/python/punches.py runs and writes its BVH punch into a folder of its own, never
into the current folder (or the repository)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

from conftest import REPO


def test_punches_example(tmp_path: Path) -> None:
    script = REPO / "examples" / "python" / "punches.py"
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    # without --out: a temporary folder, named on stdout; the current folder stays empty
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=cwd)
    assert res.returncode == 0, res.stderr
    assert list(cwd.iterdir()) == []
    written = Path(res.stdout.split(" -> ")[1].splitlines()[0])
    assert written.name == "mid.bvh" and written.parent != cwd and REPO not in written.parents
    bvh = written.read_text()
    shutil.rmtree(written.parent)
    assert bvh.startswith("HIERARCHY") and "Frames: 33" in bvh
    assert "e_m^JS" in res.stdout and "3449:3525" in res.stdout
